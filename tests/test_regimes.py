"""The regime classifier (issue 12.2, SPEC §9.1): constructed collision sequences of each regime,
then one real DEM run per regime on the validation row.

The constructed cases are exact: a steady sequence must give v̄ to round-off, a uniformly
accelerated one must be called accelerating, a decelerating one must not be called steady.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import bumpsim
from bumpsim.regimes import (DRIFT_TOL, N_WINDOWS, SCATTER_TOL, classify, drift,
                             window_means)

PITCH = 0.1


def _steady(v=0.6, n=200, x0=0.05, noise=0.0, seed=0):
    """First touches one pitch apart at speed v (optionally jittered in time)."""
    k = np.arange(n)
    t = 0.3 + k * PITCH / v
    if noise:
        t = t + np.random.default_rng(seed).normal(0.0, noise * PITCH / v, n)
    return t, x0 + k * PITCH


def _accelerating(a=0.5, v0=0.3, n=200):
    x = np.arange(n) * PITCH                       # x = v0 t + a t²/2
    t = (-v0 + np.sqrt(v0 * v0 + 2.0 * a * x)) / a
    return t, x


def test_steady_sequence_gives_its_speed_exactly():
    t, x = _steady(0.6)
    r = classify(t, x, "t_max", +1.0, 0.5, 0.6)
    assert r["regime"] == "steady"
    assert r["v_bar"] == pytest.approx(0.6, rel=1e-12)
    # measured on the second half (the first half is the transient)
    assert r["v_bar_pitches"] == 99
    assert r["v_bar_t_start"] == t[100] and r["v_bar_t_end"] == t[-1]
    assert abs(r["v_bar_drift"]) < 1e-12 and r["v_bar_scatter"] < 1e-12
    assert r["v_bar_error"] < 1e-12


def test_steady_with_chaotic_jitter_is_still_steady():
    t, x = _steady(1.1, n=400, noise=0.3, seed=3)    # a 30 % jitter of single pitch times
    r = classify(t, x, "t_max", +1.0, 0.5, 1.2)
    assert r["regime"] == "steady" and r["v_bar"] == pytest.approx(1.1, rel=0.01)
    assert 0 < r["v_bar_error"] < 0.02 * 1.1


def test_transient_then_steady_uses_the_settled_part():
    # a fast start relaxing to 0.4 m/s within the first half
    k = np.arange(300)
    v = 0.4 + 1.6 * np.exp(-k / 10.0)
    t = np.concatenate([[0.0], np.cumsum(PITCH / v[1:])])
    r = classify(t, k * PITCH, "t_max", +1.0, 2.0, 0.4)
    assert r["regime"] == "steady" and r["v_bar"] == pytest.approx(0.4, rel=1e-4)


def test_accelerating_sequence():
    t, x = _accelerating()
    r = classify(t, x, "off_substrate", +1.0, 0.3, 8.0, left_downhill=True)
    assert r["regime"] == "accelerating" and math.isnan(r["v_bar"])
    _, v, V = window_means(t, x, +1.0)
    assert np.all(np.diff(v) > 0)
    d, se, _ = drift(v, V)
    assert d > DRIFT_TOL and d > 2 * se


def test_slow_acceleration_within_the_tolerance_is_not_accelerating():
    # speed growing by less than DRIFT_TOL over the measured span reads as steady
    t, x = _accelerating(a=1e-4, v0=1.0)
    r = classify(t, x, "t_max", +1.0, 1.0, 1.002)
    assert r["regime"] == "steady"


def test_decelerating_run_is_undetermined_not_steady():
    k = np.arange(120)
    v = 0.2 + 0.3 * np.exp(-k / 40.0)       # still slowing at t_max
    t = np.concatenate([[0.0], np.cumsum(PITCH / v[1:])])
    r = classify(t, k * PITCH, "t_max", +1.0, 0.5, 0.2)
    assert r["regime"] == "undetermined" and math.isnan(r["v_bar"])
    assert "drift" in r["regime_reason"]


def test_trapped_and_unstable():
    t, x = _steady(0.3, n=12)
    assert classify(t, x, "rest", +1.0, 0.5, 0.0)["regime"] == "trapped"
    assert classify(t, x, "rest", +1.0, 0.5, 0.0)["v_bar"] == 0.0
    assert classify(t, x, "unstable", +1.0, 0.5, 0.3)["regime"] == "undetermined"


def test_too_few_pitches():
    t, x = _steady(0.3, n=2 * N_WINDOWS * 3)
    r = classify(t, x, "t_max", +1.0, 0.5, 0.3)
    assert r["regime"] == "undetermined" and "too few" in r["regime_reason"]
    # ... unless the body left the row downhill faster than it started (a few long jumps)
    r = classify(t[:3], x[:3], "off_substrate", +1.0, 0.5, 9.0, left_downhill=True)
    assert r["regime"] == "accelerating"


def test_mirrored_sequence_gives_the_mirrored_speed():
    t, x = _steady(0.6)
    a = classify(t, x, "t_max", +1.0, 0.5, 0.6)
    b = classify(t, -x, "t_max", -1.0, 0.5, 0.6)
    assert b["regime"] == "steady" and b["v_bar"] == pytest.approx(-a["v_bar"], rel=1e-15)
    # moving uphill (against `downhill`) is never steady
    assert classify(t, x, "t_max", -1.0, 0.5, 0.6)["regime"] == "undetermined"


def test_tolerances_are_the_documented_ones():
    assert (N_WINDOWS, DRIFT_TOL, SCATTER_TOL) == (8, 0.05, 0.15)


def test_large_scatter_is_not_steady():
    t, x = _steady(1.0, n=400)
    t = t.copy()
    # alternate fast and slow windows (±30 %): no drift, but no settled speed either
    h = 200
    for k in range(h, 400):
        t[k] = t[k - 1] + PITCH / (1.3 if ((k - h) // 25) % 2 else 0.7)
    r = classify(t, x, "t_max", +1.0, 1.0, 1.0)
    assert r["regime"] == "undetermined" and r["v_bar_scatter"] > SCATTER_TOL


# ------------------------------------------------------------------ real runs, one per regime
def _dem(deg, v0, t_max=30.0, **contact):
    return bumpsim.run({"surface": {"slope": deg, "count": 1000},
                        "contact": {"damping": 0.9, **contact},
                        "start": {"vx": v0}, "solver": {"t_max": t_max}})


def test_dem_regimes_on_the_validation_row():
    trapped = _dem(0.05, 0.1)
    assert trapped.attrs["regime"] == "trapped" and trapped.attrs["v_bar"] == 0.0
    steady = _dem(1.0, 0.5)
    assert steady.attrs["regime"] == "steady"
    assert 0.4 < steady.attrs["v_bar"] < 0.8
    assert steady.attrs["mu_eff"] == pytest.approx(math.tan(math.radians(1.0)))
    acc = _dem(8.0, 0.5)
    assert acc.attrs["regime"] == "accelerating"
    assert math.isnan(acc.attrs["mu_eff"])


def test_steady_speed_does_not_depend_on_the_start():
    """Henrique et al. 1998 (SPEC §9): in the steady regime v̄ forgets the initial velocity."""
    vs = [_dem(1.0, v0).attrs["v_bar"] for v0 in (0.1, 0.5, 2.0)]
    assert max(vs) - min(vs) <= 0.01 * np.mean(vs), vs
