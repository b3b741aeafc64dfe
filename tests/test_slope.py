"""Inclined lines (SPEC §9.1, issue 12): the ``surface.slope`` key, gravity ``g (sin θ, −cos θ)``
in the line frame, the tilted potential in every energy, the rest test on a slope, mirror
symmetry, and θ = 0 bitwise unchanged.

Every DEM run here is short (≤ 1 s simulated at Δt = 1e-6 s, or a few s at the default Δt): the
whole module takes seconds.
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import bumpsim
from bumpsim import SceneError


def _time(ds):
    return ds["time"].values if "time" in ds.variables else ds["t"].values


def run(slope=None, **sections):
    cfg = {k: dict(v) for k, v in sections.items()}
    if slope is not None:
        cfg.setdefault("surface", {})["slope"] = slope
    return bumpsim.run(cfg)


# --------------------------------------------------------------------------- the key
@pytest.mark.parametrize("value", [90, -90, 90.0, 135.5, -1e3])
def test_slope_out_of_range_is_rejected(value):
    with pytest.raises(SceneError) as exc:
        bumpsim.load_scene({"surface": {"slope": value}})
    msg = str(exc.value)
    assert "surface.slope" in msg and repr(value) in msg


@pytest.mark.parametrize("value", ["steep", True, [1, 2], None, float("nan"), float("inf")])
def test_slope_not_a_number_is_rejected(value):
    with pytest.raises(SceneError) as exc:
        bumpsim.load_scene({"surface": {"slope": value}})
    assert "surface.slope" in str(exc.value)


@pytest.mark.parametrize("value", ["90", "-95.5", "abc"])
def test_cli_bad_slope_exit_2_no_file(tmp_path, value):
    out = tmp_path / "out.nc"
    r = subprocess.run([sys.executable, "-m", "bumpsim.cli", "run", "-o", str(out),
                        f"--set=surface.slope={value}"], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert "surface.slope" in r.stderr and value in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists() and not list(tmp_path.iterdir())


def test_default_slope_is_zero_and_resolved():
    sc = bumpsim.load_scene()
    assert sc.config["surface"]["slope"] == 0
    assert bumpsim.load_scene({"surface": {"slope": 2.5}}).config["surface"]["slope"] == 2.5


@pytest.mark.parametrize("deg", [0.0, 3.0, -3.0, 45.0, 89.9])
def test_gravity_vector_in_the_line_frame(deg):
    from bumpsim.solvers.setup import gravity_vector

    sc = bumpsim.load_scene({"surface": {"slope": deg}, "gravity": 9.81})
    gx, gy = gravity_vector(sc)
    th = math.radians(deg)
    assert gx == pytest.approx(9.81 * math.sin(th), rel=1e-15, abs=0)
    assert gy == pytest.approx(-9.81 * math.cos(th), rel=1e-15)
    assert math.hypot(gx, gy) == pytest.approx(9.81, rel=1e-15)
    if deg == 0.0:   # exactly the level line's (0, -g): the θ = 0 bitwise guarantee starts here
        assert (gx, gy) == (0.0, -9.81) and math.copysign(1.0, gx) == 1.0


# --------------------------------------------------------------------------- θ = 0 unchanged
_ZERO_CASES = {
    "disc": {"contact": {"damping": 0.9}, "solver": {"t_max": 10.0}},
    "disc_linear_body": {"contact": {"law": "linear", "damping_mass": "body",
                                     "dashpot": "no_tension", "damping": 0.5},
                         "start": {"vx": 1.0}, "solver": {"t_max": 3.0}},
    "mixed": {"surface": {"kind": "mixed", "count": 80, "seed": 7, "sample": 3},
              "contact": {"damping": 0.9},
              "start": {"disc": 21, "disc_policy": "next_on_envelope"},
              "solver": {"t_max": 4.0}},
    "clump": {"body": {"shape": "clump", "clump": "B", "rotation": "free"},
              "surface": {"clump": "B"}, "contact": {"damping": 0.9}, "start": {"trough": 5},
              "solver": {"t_max": 1.0}},
    "event": {"contact": {"damping": 0.5}, "solver": {"method": "event"}},
    "paper": {"contact": {"damping": 0.5}, "solver": {"method": "paper", "t_max": 5.0}},
}


@pytest.mark.parametrize("name", list(_ZERO_CASES))
def test_zero_slope_is_bitwise_identical_to_no_key(name):
    cfg = _ZERO_CASES[name]
    without = bumpsim.simulate(bumpsim.load_scene(cfg))
    with_key = bumpsim.simulate(bumpsim.load_scene(
        {**cfg, "surface": {**cfg.get("surface", {}), "slope": 0.0}}))
    for group in ("samples", "collisions", "impacts"):
        a, b = getattr(without, group), getattr(with_key, group)
        assert sorted(a) == sorted(b)
        for key in a:
            assert np.asarray(a[key]).tobytes() == np.asarray(b[key]).tobytes(), (group, key)
    assert without.status == with_key.status and without.steps == with_key.steps


def test_zero_slope_reproduces_the_golden_arrays():
    """The golden scenes of tests/golden (written before slopes existed), rerun with the key
    ``surface.slope: 0`` written out, give the stored arrays byte for byte."""
    from test_golden import make_golden

    with np.load(make_golden.OUT) as stored:
        ref = {k: stored[k] for k in stored.files}
    for name, cfg in make_golden.SCENES.items():
        cfg = {**cfg, "surface": {**cfg["surface"], "slope": 0}}
        got = make_golden.arrays_of(name, bumpsim.simulate(bumpsim.load_scene(cfg)))
        for key, arr in got.items():
            assert key in ref, key
            assert arr.tobytes() == ref[key].tobytes(), key


# --------------------------------------------------------------------------- energy ledger
@pytest.mark.parametrize("deg", [3.0, -2.0])
def test_dem_ledger_closes_on_a_slope_with_beta_zero(deg):
    """β = 0, Δt = 1e-6 s: E_k + E_s + U with the tilted U is constant to ≤ 1e-6 of E_k(0)
    over a run with several impacts (1 s, the body gains speed down the slope)."""
    v0 = 0.5 if deg > 0 else -0.5
    ds = run(deg, contact={"damping": 0.0}, surface={"count": 81},
             start={"disc": 41, "vx": v0}, solver={"dt": 1e-6, "t_max": 1.0})
    assert ds.attrs["status"] == "t_max"
    assert ds.sizes["collision"] >= 3
    assert ds.attrs["energy_residual"] <= 1e-6
    # U is the tilted potential -m g·(r - r0) (SPEC §9.1), and it is what the ledger holds
    m, g, th = ds.attrs["body_mass"], ds.attrs["gravity"], math.radians(deg)
    x0, y0 = ds.attrs["x_start"], ds.attrs["y_start"]
    u = m * g * ((ds["y"].values - y0) * math.cos(th) - (ds["x"].values - x0) * math.sin(th))
    assert np.allclose(ds["U"].values, u, rtol=1e-12, atol=1e-9 * m * g)
    # the body really went down the slope, and U says so
    assert np.sign(ds["x"].values[-1] - x0) == np.sign(deg)
    assert ds["U"].values[-1] < -0.25 * ds["E_k"].values[0]


def test_dem_clump_ledger_closes_on_a_slope_with_beta_zero():
    ds = run(3.0, body={"shape": "clump", "clump": "B", "rotation": "free"},
             surface={"clump": "B", "count": 40}, contact={"damping": 0.0},
             start={"trough": 10, "settle": False, "vx": 0.3},
             solver={"dt": 1e-6, "t_max": 0.5})
    assert ds.attrs["energy_residual"] <= 1e-6
    assert ds["U"].values[-1] < 0


# --------------------------------------------------------------------------- mirror symmetry
def _mirror_pair(body=None, surface=None, start=None, deg=2.0, v0=0.4, t_max=1.5):
    """A scene symmetric about the start (a uniform row, started on its middle disc or in its
    middle trough) run at (θ, v0) and at (−θ, −v0)."""
    surf = {"count": 61, **(surface or {})}
    start = start or {"disc": 31}
    common = dict(body=body or {}, surface=surf, contact={"damping": 0.5},
                  solver={"t_max": t_max})
    a = run(deg, start={**start, "vx": v0}, **common)
    b = run(-deg, start={**start, "vx": -v0}, **common)
    return a, b


def test_mirror_symmetry_disc():
    a, b = _mirror_pair()
    xm = 2.0 * a.attrs["x_start"]
    assert a.sizes["time"] == b.sizes["time"]
    assert np.allclose(xm - b["x"].values, a["x"].values, atol=1e-9)
    assert np.allclose(b["y"].values, a["y"].values, atol=1e-9)
    assert np.allclose(-b["vx"].values, a["vx"].values, atol=1e-7)
    for name in ("E_k", "E_s", "U", "E_beta"):
        assert np.allclose(a[name].values, b[name].values, rtol=1e-7, atol=1e-6), name
    assert a.attrs["S_stop"] == pytest.approx(-b.attrs["S_stop"], abs=1e-9)
    # mirrored primary collisions hit the mirrored discs, at the mirrored angle
    n = len(a["base_x"])
    assert list(a["collision_disc"].values) == [n + 1 - d for d in b["collision_disc"].values]
    assert np.allclose(a["collision_angle"].values, np.pi - b["collision_angle"].values,
                       atol=1e-7)


def test_mirror_symmetry_rotating_clump():
    a, b = _mirror_pair(body={"shape": "clump", "clump": "B", "rotation": "free"},
                        surface={"clump": "B", "count": 60},
                        start={"trough": 30, "settle": False},
                        deg=2.0, v0=0.3, t_max=1.0)
    xm = 2.0 * a.attrs["x_start"]
    assert np.allclose(xm - b["x"].values, a["x"].values, atol=1e-8)
    assert np.allclose(b["y"].values, a["y"].values, atol=1e-8)
    assert np.allclose(-b["omega"].values, a["omega"].values, atol=1e-6)


# --------------------------------------------------------------------------- rest on a slope
def test_rest_on_a_slope_leans_on_the_downhill_side():
    """Below the trapping angle a slow body comes to rest; at rest the contact force carries
    the tilted weight, so the body leans on the downhill disc of the trough and sits downhill of
    the trough's corner (SPEC §9.1)."""
    for deg in (0.05, -0.05):
        ds = run(deg, contact={"damping": 0.9}, surface={"count": 61},
                 start={"disc": 31, "vx": 0.1 if deg > 0 else -0.1},
                 solver={"rest_speed": 1e-7})   # at rest to 1e-7 m/s: contact forces balance
        assert ds.attrs["status"] == "rest", deg
        m, g, th = ds.attrs["body_mass"], ds.attrs["gravity"], math.radians(deg)
        fx, fy = ds["contact_force_x"].values[-1], ds["contact_force_y"].values[-1]
        assert fx == pytest.approx(-m * g * math.sin(th), rel=1e-2)
        assert fy == pytest.approx(m * g * math.cos(th), rel=1e-4)
        bx = ds["base_x"].values
        k = ds.attrs["rest_trough"]
        corner = 0.5 * (bx[k - 1] + bx[k])
        x_end = ds["x"].values[-1]
        assert np.sign(x_end - corner) == np.sign(deg), (deg, x_end, corner)


def test_tilted_crests_of_a_uniform_row():
    """The crests the rest test compares with are the maxima of the tilted potential on the
    centroid profile: on circle j the point ``x_j − R sin θ`` (height ``R cos θ``); beyond
    ``sin θ = (pitch/2)/R`` it is covered by the neighbour and the profile has no trough left."""
    from bumpsim.solvers.profile import crest_points

    sc = bumpsim.load_scene({"surface": {"count": 20}})
    R = sc.body_radius + sc.base_r
    g = 9.81
    for deg in (0.0, 3.0, -5.0):
        th = math.radians(deg)
        (lx, ly), (rx, ry) = (c.T for c in crest_points(sc.base_x, R, g * math.sin(th),
                                                         -g * math.cos(th)))
        i = 7   # interval [x_8, x_9): nearest crest on the left is disc 8's, on the right 9's
        assert lx[i] == pytest.approx(sc.base_x[i] - R[i] * math.sin(th), abs=1e-15)
        assert ly[i] == pytest.approx(R[i] * math.cos(th), abs=1e-15)
        assert rx[i] == pytest.approx(sc.base_x[i + 1] - R[i + 1] * math.sin(th), abs=1e-15)
    th0 = math.asin(0.05 / 0.35)          # no crest on the envelope any more
    for deg in (math.degrees(th0) + 0.1, -(math.degrees(th0) + 0.1)):
        th = math.radians(deg)
        (lx, ly), (rx, ry) = (c.T for c in crest_points(sc.base_x, R, g * math.sin(th),
                                                         -g * math.cos(th)))
        assert np.all(np.isinf(ly)) and np.all(np.isinf(ry))
    # θ = 0: exactly the tops used before slopes existed
    (lx, ly), (rx, ry) = (c.T for c in crest_points(sc.base_x, R, 0.0, -g))
    assert np.array_equal(ly[:-1], R[:-1]) and np.array_equal(ry[:-1], R[1:])
    assert ry[-1] == np.inf


def test_steep_slope_never_rests_and_runs_off_downhill():
    """Above the angle where troughs vanish (8.2° on the validation row) there is no equilibrium:
    even a body started at rest leaves the row at its downhill end."""
    ds = run(12.0, contact={"damping": 0.9}, surface={"count": 60}, start={"vx": 0.0})
    assert ds.attrs["status"] == "off_substrate"
    assert ds["x"].values[-1] > ds["base_x"].values[-1]


def test_start_on_a_slope_is_the_line_frame_top():
    """The start is the line-frame top of the start disc, as on the level line (docs/incline.md),
    with velocity (v0, 0) along the line; the slope changes only gravity."""
    flat, tilted = bumpsim.load_scene(), bumpsim.load_scene({"surface": {"slope": 4.0}})
    assert (flat.x0, flat.y0, flat.vx0) == (tilted.x0, tilted.y0, tilted.vx0)


def test_slope_in_the_result_attributes():
    ds = run(2.0, contact={"damping": 0.9}, surface={"count": 120}, solver={"t_max": 2.0})
    assert ds.attrs["slope"] == 2.0
    assert ds.attrs["gravity_x"] == pytest.approx(9.81 * math.sin(math.radians(2.0)))
    assert ds.attrs["gravity_y"] == pytest.approx(-9.81 * math.cos(math.radians(2.0)))
    assert "sin" in ds["U"].attrs["long_name"] or "slope" in ds["U"].attrs["long_name"]


# --------------------------------------------------------------------------- DEM -> event
@pytest.mark.parametrize("convention", ["body", "reduced"])
def test_dem_approaches_the_event_solver_on_a_slope_as_g_grows(convention):
    """SPEC §3 / §9.1: with matched restitution the DEM's steady v̄ on a 2° slope converges to
    the exact event solver's as the contacts stiffen (measured: body 0.721, 0.802, 0.842 m/s at
    G = 1e10, 1e11, 1e12 Pa against 0.877; reduced 0.8595, 0.8675, 0.8698 against 0.8723)."""
    base = {"surface": {"slope": 2.0, "count": 400},
            "contact": {"damping": 0.9, "damping_mass": convention},
            "solver": {"t_max": 20.0, "restitution": "matched", "dt_safety": 0.02}}
    ev = bumpsim.run({**base, "solver": {**base["solver"], "method": "event"}})
    assert ev.attrs["regime"] == "steady"
    diffs = []
    for G in (1e10, 1e11, 1e12):
        dem = bumpsim.run({**base, "contact": {**base["contact"], "shear_modulus": G}})
        assert dem.attrs["regime"] == "steady", G
        diffs.append(abs(dem.attrs["v_bar"] - ev.attrs["v_bar"]) / ev.attrs["v_bar"])
    assert diffs[0] > diffs[1] > diffs[2], diffs
    assert all(a / b >= 1.5 for a, b in zip(diffs, diffs[1:])), diffs
    assert diffs[-1] < 0.05, diffs
