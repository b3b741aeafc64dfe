"""DEM with matched restitution converges to the exact event solver as G grows (SPEC §3, §7).

Uses the helpers of ``bench/stiffness_convergence.py`` (docs/stiffness_convergence.md) on the
validation scene, v0 = 0.5 m/s, β = 0.5, G = 1e9, 1e11, 1e13 Pa, both ``damping_mass``
conventions (about 15 s).

Bounds, from theory and the measured rates (bench/results/stiffness_convergence.md):

* v_x(S) on a fixed range S ∈ [0, S_fix] (S_fix = the smallest first turning point of the
  runs compared, so the range does not grow with G): the leading finite-stiffness error is
  the impulse of the full-tension dashpot of the contact being left at a trough,
  ∝ √(m_c K) δ_s^{5/4} with the gravity preload δ_s ∝ (mg/K)^{2/3}, i.e. ∝ G^{-1/3}:
  ×4.64 per two decades. The L2 norm also holds the impact smearing of each saw-tooth drop,
  ∝ √(contact time) ∝ G^{-1/5}, whose share grows with G; measured ×4.23–7.7 per two decades.
  Bound: RMS falls monotonically and by ≥ ×4 per two decades. The G^{-2/5} (×6.3) of the impact
  overlap alone is *not* reached by ``damping_mass: body`` (measured ×4.65 and ×4.23).
* Rest trough: it changes when the accumulated energy error leaves the window the event run
  leaves open, (−E_k at the last crest passed, +m g (crest − turn height)), shifted by the
  (3/5) m g (m g/K)^{2/3} by which the Hertz rest overlap lowers a crest. Measured: ``reduced``
  agrees from 1e12 on (at 1e11 the DEM loses 2.5 % of E_k0 too little and passes one more
  crest); ``body`` approaches it one trough per decade or slower and is still one trough short
  at 1e13 (and at 1e15). The test asserts those facts and that the window predicts every one.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench" / "stiffness_convergence.py"
MODULI = (1e9, 1e11, 1e13)
MIN_FACTOR = 4.0          # per two decades; G^{-1/3} gives 4.64 (see the module docstring)


def _bench():
    spec = importlib.util.spec_from_file_location("stiffness_convergence", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module", params=["reduced", "body"])
def series(request):
    sc = _bench()
    dm = request.param
    out = []
    for G in MODULI:
        ev = sc.run_one(G, 0.5, 0.5, dm, "event")
        dem = sc.run_one(G, 0.5, 0.5, dm, "dem")
        assert ev["status"] == "rest" and dem["status"] == "rest"
        out.append((G, dem, ev, sc.compare(dem, ev)))
    return dm, sc, out


def test_vx_of_s_converges_at_the_theoretical_rate(series):
    dm, sc, out = series
    s_fix = min(min(dem["S_turn_sampled"], ev["S_turn_sampled"]) for _, dem, ev, _ in out)
    grid = np.arange(0.0, s_fix, sc.S_STEP)
    rms = []
    for _, dem, ev, _ in out:
        x0 = dem["scene"].x0
        d = sc.vx_of_s(dem["fine"], x0, s_fix, grid) - sc.vx_of_s(ev["fine"], x0, s_fix, grid)
        rms.append(float(np.sqrt(np.mean(d ** 2))))
    factors = [a / b for a, b in zip(rms[:-1], rms[1:])]
    assert all(f >= MIN_FACTOR for f in factors), (dm, rms, factors)
    # and the whole-range RMS (up to the first turning point of each pair) also falls
    whole = [m["vx_rms"] for *_, m in out]
    assert whole[0] > whole[1] > whole[2], (dm, whole)


def test_primary_collisions_converge(series):
    dm, _, out = series
    dq = [m["dratio_max"] for *_, m in out]
    dva = [m["dvx_after_max"] for *_, m in out]
    assert dq[0] > dq[1] > dq[2] and dva[0] > dva[1] > dva[2], (dm, dq, dva)
    assert dq[-1] < 6.5e-3 and dva[-1] < 1.2e-2, (dm, dq, dva)   # measured 2.2e-3/6.0e-3


def test_rest_trough_and_energy_window(series):
    dm, sc, out = series
    miss = []
    for G, dem, ev, m in out:
        down, up = sc.trough_window(ev)
        sag = sc.sag_energy(dem["scene"])        # the Hertz rest overlap lowers every crest
        e_k0 = 0.5 * dem["scene"].body_mass * 0.5 ** 2
        last = max(m["dEm"])
        dE = m["dEm"][last]                       # signed, J; < 0: the DEM lost more
        same = dem["rest_trough"] == ev["rest_trough"]
        # the event's energy window predicts whether the trough agrees
        assert same == (-down - sag < dE < up - sag), (dm, G, dE / e_k0, down / e_k0,
                                                        up / e_k0, sag / e_k0)
        miss.append(dem["rest_trough"] - ev["rest_trough"])
    assert all(abs(a) >= abs(b) for a, b in zip(miss[:-1], miss[1:])), (dm, miss)
    if dm == "reduced":
        assert miss[-1] == 0, miss            # 1e13 (and 1e12, bench) agree; 1e11 is +1
    else:
        assert miss[-1] == -1, miss           # body: one trough short at 1e13 (docs)
