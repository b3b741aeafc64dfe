"""``solver.end: trapped`` (docs/performance.md §4b, bumpsim/solvers/equilibrium.py): the run
ends when the body can never leave its trough, at that trough's static equilibrium."""
from __future__ import annotations

import math

import numpy as np
import pytest

import bumpsim
from bumpsim.contact import LAW_HERTZ, LAW_LINEAR, hertz_coefficient
from bumpsim.solvers import equilibrium as eq
from bumpsim.solvers.driver import disc_arrays
from bumpsim.trajectory import DEM_COLLISION_FIELDS, IMPACT_FIELDS, SAMPLE_FIELDS

TRAPPED = {"solver": {"end": "trapped"}}


def _mixed(reading="absolute", sample=4, **solver):
    g = {"absolute": (0.02, 0.0065), "percent": (20.0, 6.5)}[reading]
    return {"surface": {"kind": "mixed", "count": 80, "seed": 2019, "radius_mean": 0.04,
                        "radius_sd": 0.01, "gap_reading": reading, "gap_mean": g[0],
                        "gap_sd": g[1], "sample": sample},
            "start": {"disc": 21, "disc_policy": "next_on_envelope", "vx": 0.5},
            "contact": {"damping": 0.9}, "solver": {"method": "dem", **solver}}


def _pair(cfg):
    full = bumpsim.simulate(bumpsim.load_scene(cfg))
    cfg = {**cfg, "solver": {**cfg.get("solver", {}), "end": "trapped"}}
    sc = bumpsim.load_scene(cfg)
    return sc, full, bumpsim.simulate(sc)


@pytest.fixture(scope="module")
def validation():
    return _pair({})


@pytest.fixture(scope="module")
def mixed():
    return _pair(_mixed())


def test_rest_is_the_default_and_unchanged():
    """``solver.end: rest`` is the default: the same trajectory, bitwise, and no trap attributes
    (the kernel's trap test is off with -inf barriers)."""
    a = bumpsim.simulate(bumpsim.load_scene({}))
    b = bumpsim.simulate(bumpsim.load_scene({"solver": {"end": "rest"}}))
    for group in ("samples", "collisions", "impacts"):
        ga, gb = getattr(a, group), getattr(b, group)
        assert all(ga[k].tobytes() == gb[k].tobytes() for k in ga)
    assert a.steps == b.steps and a.status == b.status == "rest"
    assert "t_trapped" not in a.extra_attrs and "t_trapped" not in b.extra_attrs
    assert "end" not in bumpsim.load_scene({}).config["solver"]   # no schema default


@pytest.mark.parametrize("cfg, word", [
    ({"solver": {"method": "event"}}, "solver.method = 'event'"),
    ({"contact": {"friction": 0.3}}, "contact.friction = 0.3"),
    ({"body": {"shape": "clump", "clump": "B"}}, "clump"),
    ({"start": {"trough": 5}}, "start.trough = 5"),
    ({"surface": {"slope": 0.1}}, "surface.slope = 0.1"),
])
def test_refused_where_not_proven(cfg, word):
    cfg = {**cfg, "solver": {**cfg.get("solver", {}), "end": "trapped"}}
    with pytest.raises(bumpsim.SceneError) as err:
        bumpsim.load_scene(cfg)
    assert "solver.end = 'trapped'" in str(err.value) and word in str(err.value)


@pytest.mark.parametrize("law, k", [(LAW_HERTZ, 3e9), (LAW_LINEAR, 2e8)])
def test_barrier_drop_is_the_deepest_squash(law, k):
    """``D = max_δ (W δ − E_s(δ))`` against a numerical maximisation."""
    from scipy.optimize import minimize_scalar

    w = 5547.0
    es = (lambda d: 0.4 * k * d ** 2.5) if law == LAW_HERTZ else (lambda d: 0.5 * k * d * d)
    d_star = float(eq.static_overlap(law, k, w))
    res = minimize_scalar(lambda d: es(d) - w * d, bounds=(0.0, 10 * d_star), method="bounded",
                          options={"xatol": 1e-14 * d_star})
    assert float(eq.barrier_drop(law, k, w)) == pytest.approx(-res.fun, rel=1e-9)


def test_symmetric_trough_equilibrium(validation):
    """Uniform touching row: the equilibrium is the trough's midpoint (symmetry) at the height
    where two Hertz contacts carry the weight, solved here as one equation; the full run to rest
    ends within its last rocking of it, in the same trough, with the same collisions."""
    from scipy.optimize import brentq

    sc, full, trap = validation
    a = trap.extra_attrs
    assert trap.status == "rest" and a["rest_by"] == "equilibrium" and a["trough_minima"] == 1
    x, y = trap.samples["x"][-1], trap.samples["y"][-1]
    k = int(np.searchsorted(sc.base_x, x)) - 1
    mid = 0.5 * (sc.base_x[k] + sc.base_x[k + 1])
    assert abs(x - mid) < 1e-12
    big_r = sc.body_radius + sc.base_r[k]
    kk = hertz_coefficient(1e11, 0.3, sc.body_radius, sc.base_r[k])
    half = 0.5 * (sc.base_x[k + 1] - sc.base_x[k])
    w = sc.body_mass * sc.gravity

    def balance(yy):
        d = math.hypot(half, yy)
        return 2.0 * kk * (big_r - d) ** 1.5 * yy / d - w

    y_ref = brentq(balance, math.sqrt(big_r ** 2 - half ** 2) - 1e-3,
                   math.sqrt(big_r ** 2 - half ** 2) - 1e-12, xtol=1e-16)
    assert abs(y - y_ref) < 1e-12
    assert abs(full.samples["x"][-1] - x) < 1e-6
    assert np.searchsorted(sc.base_x, full.samples["x"][-1]) == k + 1
    before = full.collisions["collision_t"] < a["t_trapped"]
    for f in DEM_COLLISION_FIELDS:
        assert full.collisions[f][before].tobytes() == trap.collisions[f].tobytes(), f
    assert trap.steps < full.steps / 2


def _independent_potential(sc, y0):
    """V(x, y) over every base disc, written apart from bumpsim.solvers.equilibrium."""
    kk = hertz_coefficient(1e11, 0.3, sc.body_radius, sc.base_r)
    big_r = sc.body_radius + sc.base_r
    w = sc.body_mass * sc.gravity

    def v(p):
        d = np.hypot(p[0] - sc.base_x, p[1])
        dl = np.clip(big_r - d, 0.0, None)
        return w * (p[1] - y0) + float(np.sum(0.4 * kk * dl ** 2.5))
    return v


def test_equilibrium_against_scipy_and_a_longer_run(mixed):
    """Mixed row: scipy's minimiser on an independent potential from the trapped state finds
    the same point; the full run to rest, and a run to a 100x smaller rest speed, end ever
    closer to it (3.6e-7 m, 3.8e-9 m), in its trough."""
    from scipy.optimize import minimize

    sc, full, trap = mixed
    a = trap.extra_attrs
    assert a["rest_by"] == "equilibrium"
    x, y = trap.samples["x"][-1], trap.samples["y"][-1]
    v = _independent_potential(sc, sc.y0)
    res = minimize(v, [a["x_trapped"], a["y_trapped"]], method="Nelder-Mead",
                   options={"xatol": 1e-13, "fatol": 1e-13, "maxiter": 20000})
    assert abs(res.x[0] - x) < 1e-9 and abs(res.x[1] - y) < 1e-9
    e_eq = trap.samples["E_s"][-1] + trap.samples["U"][-1]
    assert e_eq == pytest.approx(v([x, y]), abs=1e-9)
    slow = bumpsim.simulate(bumpsim.load_scene(_mixed(rest_speed=1e-6)))
    d_full = abs(full.samples["x"][-1] - x)
    d_slow = abs(slow.samples["x"][-1] - x)
    assert d_full < 2e-6 and d_slow < 2e-8 and d_slow < d_full / 30
    kb = np.searchsorted(sc.base_x, x)
    assert np.searchsorted(sc.base_x, full.samples["x"][-1]) == kb
    assert np.searchsorted(sc.base_x, slow.samples["x"][-1]) == kb


def test_ledger_at_the_end(mixed):
    """The last sample is the equilibrium at rest; the energy above it at t_trapped is booked as
    dissipated, so E_t at the end is E_t at t_trapped (the integration error is kept, not
    hidden), and E_β at the end is within the ledger's error of the full run's."""
    sc, full, trap = mixed
    s, a = trap.samples, trap.extra_attrs
    assert s["time"][-1] == a["t_trapped"]
    assert s["vx"][-1] == s["vy"][-1] == s["E_k"][-1] == 0.0
    assert s["E_beta"][-1] == a["E_beta_trapped"] + a["E_rocking"]
    e_t_end = s["E_k"][-1] + s["E_s"][-1] + s["U"][-1] + s["E_beta"][-1]
    assert e_t_end == pytest.approx(a["E_m_trapped"] + a["E_beta_trapped"], abs=1e-9)
    e_0 = s["E_k"][0] + s["E_s"][0]
    resid = abs(full.samples["E_k"][-1] + full.samples["E_s"][-1] + full.samples["U"][-1]
                + full.samples["E_beta"][-1] - e_0)
    assert abs(s["E_beta"][-1] - full.samples["E_beta"][-1]) < 2 * resid + abs(e_t_end - e_0)
    assert a["E_rocking"] > 0
    # the sample times stay strictly increasing (CF time coordinate)
    assert np.all(np.diff(s["time"]) > 0)
    # the full run never came back above the barrier after t_trapped (the argument, checked)
    arr = disc_arrays(sc)
    tl, tr = eq.trap_barriers(sc, dict(arr, y_floor=eq.guard_floor(sc, arr)),
                              full.extra_attrs["dt"], sc.x0, sc.y0, sc.vx0, sc.vy0)
    i = int(np.searchsorted(sc.base_x, a["x_trapped"], side="right") - 1)
    after = full.samples["time"] > a["t_trapped"]
    e_m = (full.samples["E_k"] + full.samples["E_s"] + full.samples["U"])[after]
    assert e_m.max() < min(tl[i], tr[i])


def _hump_row(r_small=0.04):
    """Touching 0.05 m discs with one smaller disc whose top is on the profile but below its
    neighbours' (``r_small`` 0.04: 1.8 mm above the corner the neighbours would make)."""
    radii = [0.05] * 10 + [r_small] + [0.05] * 10
    return bumpsim.load_scene({"surface": {"kind": "explicit", "radii": radii, "gaps": 0.0},
                               "start": {"disc": 10, "vx": 0.02}, "solver": {"end": "trapped"}})


def test_two_minima_are_found():
    """A trough holding two minima of V: taken between the two tall crests either side of the
    small disc (its own crest ignored), ``trough_minima`` finds both, one either side of it; with
    the nearest crests (the kernel's) each half holds one. A start on the saddle itself (the
    small disc's top) would end there, not at a minimum: that counts as undecided."""
    sc = _hump_row()
    a = disc_arrays(sc)
    wide = dict(a, crest_left=a["crest_left"].copy(), crest_right=a["crest_right"].copy())
    for i in (9, 10):
        wide["crest_left"][i] = a["crest_left"][9]
        wide["crest_right"][i] = a["crest_right"][10]
    xb = float(sc.base_x[10]) - 0.02
    mins, undecided = eq.trough_minima(sc, wide, 9, 1e9, xb, 0.335, sc.y0)
    assert undecided == 0 and len(mins) == 2
    assert mins[0][0] < sc.base_x[10] < mins[1][0]
    for i in (9, 10):
        one, undecided = eq.trough_minima(sc, a, i, 1e9, xb + 0.04 * (i - 9), 0.335, sc.y0)
        assert undecided == 0 and len(one) == 1
        assert sc.base_x[i] < one[0][0] < sc.base_x[i + 1]
    _, undecided = eq.trough_minima(sc, wide, 9, 1e9, float(sc.base_x[10]), 0.34, sc.y0)
    assert undecided == 1


def test_several_minima_keep_integrating(monkeypatch):
    """Where the trough holds more than one minimum the run goes on to the ordinary rest test:
    the trajectory is then bitwise the default run's."""
    sc = bumpsim.load_scene(_mixed(sample=1, end="trapped"))
    calls = []
    orig = eq.trough_minima

    def two(*args):
        mins, und = orig(*args)
        calls.append(len(mins))
        return mins + [(mins[0][0] + 1e-3, mins[0][1], mins[0][2], mins[0][3])], und
    monkeypatch.setattr(eq, "trough_minima", two)
    trap = bumpsim.simulate(sc)
    full = bumpsim.simulate(bumpsim.load_scene(_mixed(sample=1)))
    assert calls == [1]
    a = trap.extra_attrs
    assert a["rest_by"] == "rest_test" and a["troughs_integrated"] == 1
    assert trap.status == full.status == "rest" and trap.steps == full.steps
    for group, names in (("samples", SAMPLE_FIELDS), ("collisions", DEM_COLLISION_FIELDS),
                         ("impacts", IMPACT_FIELDS)):
        for k in names:
            assert getattr(trap, group)[k].tobytes() == getattr(full, group)[k].tobytes(), k


def test_result_and_metrics(mixed):
    """The result file's attributes and what the summary metrics see: status rest, S_stop at the
    equilibrium, t_end = t_trapped, fewer impacts (the rocking is not integrated)."""
    from bumpsim.experiments.metrics import run_metrics
    from bumpsim.result import to_dataset

    sc, full, trap = mixed
    ds = to_dataset(sc, trap)
    assert ds.attrs["status"] == "rest" and ds.attrs["rest_by"] == "equilibrium"
    assert ds.attrs["S_stop"] == trap.samples["x"][-1] - sc.x0
    m, _ = run_metrics(ds, 15, sc.config)
    mf, _ = run_metrics(to_dataset(sc, full), 15, sc.config)
    assert m["rest_trough"] == mf["rest_trough"] and m["n_collisions"] == mf["n_collisions"]
    assert m["t_end"] == ds.attrs["t_trapped"] < mf["t_end"]
    assert m["n_impacts"] < mf["n_impacts"]
    assert abs(m["S_stop"] - mf["S_stop"]) < 2e-6


def test_np_sum_is_numpys_sum_bitwise():
    """equilibrium._np_sum (Python floats) adds in numpy's order: bitwise np.sum, 0..300 terms
    over 20 decades."""
    import numpy as np

    from bumpsim.solvers.equilibrium import _np_sum

    rng = np.random.default_rng(5)
    for n in range(301):
        for _ in range(4):
            x = rng.standard_normal(n) * 10.0 ** rng.integers(-10, 10, n)
            assert np.float64(_np_sum(x.tolist())).tobytes() == np.sum(x).tobytes(), n


def test_potential_on_floats_is_the_numpy_potential():
    """equilibrium.Potential (Python floats) gives the bits of the numpy expressions it
    replaced, Hertz and linear, at points in and out of contact."""
    import numpy as np

    from bumpsim.contact import LAW_HERTZ
    from bumpsim.solvers.equilibrium import Potential

    def numpy_potential(law, cx, R, k, w, y0, x, y):
        dx = x - cx
        d = np.sqrt(dx * dx + y * y)
        on = d < R
        dx, d, dl, k = dx[on], d[on], R[on] - d[on], k[on]
        es = float(np.sum(0.4 * k * dl * dl * np.sqrt(dl) if law == LAW_HERTZ
                          else 0.5 * k * dl * dl))
        if law == LAW_HERTZ:
            sq = np.sqrt(dl)
            f, fp = k * dl * sq, 1.5 * k * sq
        else:
            f, fp = k * dl, k
        nx, ny = dx / d, y / d
        g = np.array([-np.sum(f * nx), w - np.sum(f * ny)])
        t = f / d
        h = np.array([[np.sum(fp * nx * nx - t * (1.0 - nx * nx)),
                       np.sum((fp + t) * nx * ny)],
                      [np.sum((fp + t) * nx * ny), np.sum(fp * ny * ny - t * (1.0 - ny * ny))]])
        return (w * (y - y0) + es, es), g, h, len(f)

    rng = np.random.default_rng(3)
    for law in (LAW_HERTZ, 1):
        for m in (1, 3, 9, 12):
            cx = np.sort(rng.uniform(-0.1, 0.1, m))
            R = rng.uniform(0.06, 0.1, m)
            k = rng.uniform(1e5, 1e9, m)
            pot = Potential(law, cx, R, k, 9.81, 0.07)
            for _ in range(50):
                x, y = np.float64(rng.uniform(-0.1, 0.1)), np.float64(rng.uniform(0.0, 0.11))
                (v, es), g, h, n = numpy_potential(law, cx, R, k, 9.81, 0.07, x, y)
                v2, es2 = pot.energy(x, y)
                g2, h2, n2 = pot.gradient_hessian(x, y)
                assert np.float64(v).tobytes() == np.float64(v2).tobytes() and es == es2
                assert g.tobytes() == g2.tobytes() and h.tobytes() == h2.tobytes() and n == n2
