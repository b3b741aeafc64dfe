"""The incline analysis (issue 12.3, bumpsim.experiments.incline): fits recover known laws,
boundaries and coexistence are read off a constructed map, the per-pitch friction of a constructed
steady run is tan θ, joint sweeps pair their values, and the summaries keep their parts apart."""
from __future__ import annotations

import math

import numpy as np
import pytest

from bumpsim.experiments import expand_sweeps, parse_sweep
from bumpsim.experiments.incline import (nearest_classic_law, phase_boundaries, power_law_fit,
                                         relative_spread, trapping_fit)
from bumpsim.experiments.metrics import pitch_friction


def test_power_law_fit_recovers_exponent_and_prefactor():
    v = np.geomspace(0.2, 2.0, 12)
    fit = power_law_fit(v, 0.04 * v ** 1.6)
    assert fit["n"] == pytest.approx(1.6, abs=1e-12) and fit["c"] == pytest.approx(0.04)
    assert fit["n_err"] < 1e-10 and fit["points"] == 12
    assert nearest_classic_law(fit) == "inertial"
    rng = np.random.default_rng(1)
    noisy = power_law_fit(v, 0.04 * v ** 1.0 * np.exp(rng.normal(0, 0.05, len(v))))
    assert abs(noisy["n"] - 1.0) < 3 * noisy["n_err"] and 0.01 < noisy["n_err"] < 0.1
    assert nearest_classic_law(noisy) == "viscous"
    assert math.isnan(power_law_fit([1.0, 2.0], [1.0, 2.0])["n"])     # too few points


def test_pitch_friction_of_a_steady_slope_run_is_tan_theta():
    m, g, th, p, v = 565.0, 9.81, math.radians(2.0), 0.1, 0.8
    k = np.arange(40)
    x = 0.05 + p * k
    t = k * p / v
    e_m = 70.0 - m * g * math.sin(th) * p * k          # the slope's work is dissipated per pitch
    vv, mu = pitch_friction(t, x, e_m, m, g * math.cos(th))
    assert np.allclose(vv, v) and np.allclose(mu, math.tan(th), rtol=1e-12)
    vv, mu = pitch_friction([0.0, 0.0, 1.0], [0.0, 0.0, 0.1], [1.0, 1.0, 0.5], m, g)
    assert math.isnan(vv[0]) and math.isnan(mu[0]) and np.isfinite(mu[1])


def test_trapping_fit_recovers_the_form():
    th = np.array([0.05, 0.1, 0.15, 0.2, 0.1, 0.2])
    q = np.array([6, 6, 6, 6, 4, 4.0])
    r = np.full(6, 0.05)
    A = 300.0
    L = r * np.exp(A * q ** 3 * np.sin(np.radians(th)) ** 2)
    f = trapping_fit(L, th, q, r)
    assert f["A"] == pytest.approx(A, rel=1e-10) and f["r2"] == pytest.approx(1.0)
    # with an offset per v0 the form through the origin fails and the free intercept finds it
    v0 = np.array([0.1, 0.1, 0.1, 0.5, 0.5, 0.5])
    L2 = L * np.where(v0 > 0.2, 20.0, 3.0)
    g = trapping_fit(L2, th, q, r, v0)
    assert g["A_free"] == pytest.approx(A, rel=1e-8) and g["r2_free"] == pytest.approx(1.0)
    assert g["intercepts"][0.5] == pytest.approx(math.log(20.0))
    assert g["r2"] < 0.99


def test_phase_boundaries_and_coexistence():
    slopes = [0.1, 0.5, 1.0, 4.0, 8.0]
    cells = {0.1: ["trapped", "steady", "steady", "steady", "accelerating"],
             2.0: ["trapped", "undetermined", "steady", "accelerating", "accelerating"]}
    ratio, th, v0, reg = [], [], [], []
    for v, row in cells.items():
        for s, g in zip(slopes, row):
            ratio.append(6.0)
            th.append(s)
            v0.append(v)
            reg.append(g)
    (b,) = phase_boundaries(ratio, th, v0, reg)
    assert b["theta_T"] == {0.1: 0.5, 2.0: 1.0}         # undetermined does not count as free
    assert b["theta_acc"] == {0.1: 8.0, 2.0: 4.0}
    assert b["coexist"] == [(4.0, "accelerating/steady")]  # not 0.5 (undetermined)


def test_relative_spread():
    assert relative_spread([1.0, 1.1, np.nan]) == pytest.approx(0.1 / 1.05)
    assert math.isnan(relative_spread([1.0]))


def test_joint_sweep_pairs_values():
    key, vals = parse_sweep("surface.radius|surface.count=0.15|220,0.1|320")
    assert key == "surface.radius|surface.count" and vals == [(0.15, 220), (0.1, 320)]
    cases = expand_sweeps([(key, vals), ("surface.slope", [1.0, 2.0])])
    assert len(cases) == 4
    assert cases[0] == [("surface.radius", 0.15), ("surface.count", 220), ("surface.slope", 1.0)]
    from bumpsim import SceneError

    with pytest.raises(SceneError, match="2 parts for 2 keys|3 parts"):
        parse_sweep("a.b|c.d=1|2|3")


def test_summaries_keep_their_batches_apart(tmp_path):
    from bumpsim.experiments import run_batch, summarize
    from bumpsim.result import write_netcdf

    common = ["contact.damping=0.9", "solver.t_max=2.0", "surface.count=60"]
    a = run_batch(None, common, [("surface.slope", [0.0, 1.0])], show_progress=False)
    b = run_batch(None, common + ["contact.damping_mass=body"], [("start.vx", [0.3])],
                  show_progress=False)
    write_netcdf(a, tmp_path / "vbar.nc")
    write_netcdf(b, tmp_path / "level.nc")
    s = summarize([tmp_path / "vbar.nc", tmp_path / "level.nc"], show_progress=False)
    assert list(s["batch"].values) == ["vbar", "vbar", "level"]
    assert list(s["slope"].values) == [0.0, 1.0, 0.0]
    assert s["regime"].attrs["flag_meanings"].split() == ["trapped", "steady", "accelerating",
                                                           "undetermined"]
    assert "pitch_v" in s and s["pitch_v"].dims == ("run", "pitch")
