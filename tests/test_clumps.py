"""Clumps (paper §4.8, SPEC §5): geometry, exact mass properties, the clump DEM kernel's
physics (ledger, angular momentum, spin sign, restricted rotation), its equivalence with the
disc kernel, trough starts and scene validation."""
import math
import re

import numpy as np
import pytest

import bumpsim
from bumpsim import clumps
from bumpsim.solvers.driver import simulate_clump
from bumpsim.scene import SceneError, load_scene
from conftest import assert_no_nan


# ----------------------------------------------------------------------------- geometry
def slice_moments(x, y, r, n=40_000):
    """Independent integration of the union: midpoint rule in x, and for every slice the
    union of the discs' chords in closed form. Returns (A, ∫∫x, ∫∫y, ∫∫(x²+y²))."""
    x, y, r = map(np.asarray, (x, y, r))
    x0, x1 = (x - r).min(), (x + r).max()
    h = (x1 - x0) / n
    xs = x0 + h * (np.arange(n) + 0.5)
    half = np.sqrt(np.clip(r[None, :] ** 2 - (xs[:, None] - x[None, :]) ** 2, 0, None))
    lo = np.where(half > 0, y[None, :] - half, np.inf)
    hi = np.where(half > 0, y[None, :] + half, -np.inf)
    order = np.argsort(lo, axis=1)
    lo = np.take_along_axis(lo, order, 1)
    hi = np.take_along_axis(hi, order, 1)
    tot = np.zeros(4)
    cur_lo = lo[:, 0].copy()
    cur_hi = hi[:, 0].copy()

    def add(a, b, ok):
        a, b = np.where(ok, a, 0.0), np.where(ok, b, 0.0)
        length = b - a
        tot[0] += (length * h).sum()
        tot[1] += (xs * length * h).sum()
        tot[2] += (0.5 * (b * b - a * a) * h).sum()
        tot[3] += ((xs * xs * length + (b ** 3 - a ** 3) / 3.0) * h).sum()

    for k in range(1, len(r)):
        new = lo[:, k] > cur_hi                 # disjoint: flush the current interval
        add(cur_lo, cur_hi, new & np.isfinite(cur_lo))
        cur_lo = np.where(new, lo[:, k], cur_lo)
        cur_hi = np.where(new, hi[:, k], np.maximum(cur_hi, hi[:, k]))
    add(cur_lo, cur_hi, np.isfinite(cur_lo))
    return tot


def grid_moments(x, y, r, n=1500):
    """Plain 2-D grid (cell centres inside the union) integration."""
    x, y, r = map(np.asarray, (x, y, r))
    ext = (np.hypot(x, y) + r).max()
    h = 2 * ext / n
    g = -ext + h * (np.arange(n) + 0.5)
    gx, gy = np.meshgrid(g, g, indexing="ij")
    inside = np.zeros_like(gx, dtype=bool)
    for cx, cy, cr in zip(x, y, r):
        inside |= (gx - cx) ** 2 + (gy - cy) ** 2 < cr * cr
    w = inside * h * h
    return np.array([w.sum(), (w * gx).sum(), (w * gy).sum(), (w * (gx * gx + gy * gy)).sum()])


def test_clump_a_is_exactly_the_disc():
    c = clumps.make_clump("A", 0.3)
    rho = 2000.0
    assert c.mass(rho) == pytest.approx(rho * math.pi * 0.09, rel=1e-15)
    assert c.inertia(rho) == pytest.approx(0.5 * rho * math.pi * 0.3 ** 4, rel=1e-15)
    assert (c.x, c.y, c.r) == ([0.0], [0.0], [0.3])


@pytest.mark.parametrize("n", [3, 5, 8, 16, 30])
def test_ring_neighbours_touch_and_area_is_preserved(n):
    r_eq = 0.3
    c = clumps.make_clump("ring", r_eq, n)
    big, rho = c.r[0], c.r[1]
    assert rho == pytest.approx(big * math.sin(math.pi / n), rel=1e-14)
    d = np.hypot(np.diff(c.x[1:]), np.diff(c.y[1:]))
    np.testing.assert_allclose(d, 2 * rho, rtol=1e-12)          # neighbours touching
    np.testing.assert_allclose(np.hypot(c.x[1:], c.y[1:]), big, rtol=1e-12)  # on the perimeter
    assert c.area == pytest.approx(math.pi * r_eq ** 2, rel=1e-13)
    # exact union area against the lens formula: πR² + n (πρ² − lens(R, ρ, d = R))
    lens = clumps.lens_area(big, rho, big)
    assert c.area == pytest.approx(math.pi * big ** 2 + n * (math.pi * rho ** 2 - lens), rel=1e-13)
    assert c.x[0] == 0.0 and c.y[0] == 0.0                       # symmetric: COM at the centre


@pytest.mark.parametrize("kind", ["B", "C"])
def test_mass_properties_against_independent_integrations(kind):
    c = clumps.make_clump(kind, 0.3)
    exact = np.array([c.area, 0.0, 0.0, c.polar])
    fine = slice_moments(c.x, c.y, c.r)
    assert fine[0] == pytest.approx(exact[0], rel=1e-6)
    assert fine[3] == pytest.approx(exact[3], rel=1e-6)
    assert abs(fine[1]) < 1e-6 * c.area * 0.3 and abs(fine[2]) < 1e-6 * c.area * 0.3
    grid = grid_moments(c.x, c.y, c.r)
    assert grid[0] == pytest.approx(exact[0], rel=1e-4)
    assert grid[3] == pytest.approx(exact[3], rel=1e-4)
    assert abs(grid[1]) < 1e-4 * c.area * 0.3 and abs(grid[2]) < 1e-4 * c.area * 0.3


def test_union_with_a_hole_and_an_offset_centre():
    """Overlapping discs on a ring enclosing a hole, plus one off-centre disc and a duplicate:
    the exact boundary method against the slice integration (COM and inertia too)."""
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    x = np.concatenate((np.cos(ang), [1.3, 1.3]))
    y = np.concatenate((np.sin(ang), [0.4, 0.4]))
    r = np.concatenate((np.full(12, 0.3), [0.25, 0.25]))
    exact = np.array(clumps.union_moments(x, y, r))
    fine = slice_moments(x, y, r, n=80_000)
    np.testing.assert_allclose(fine, exact, rtol=2e-6)
    c = clumps.from_discs(x, y, r)
    assert c.polar == pytest.approx(exact[3] - (exact[1] ** 2 + exact[2] ** 2) / exact[0],
                                    rel=1e-12)
    # re-centred on the centre of mass: its first moments vanish
    _, mx, my, _ = clumps.union_moments(c.x, c.y, c.r)
    assert abs(mx) < 1e-12 and abs(my) < 1e-12


def test_draw_the_clumps(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(9, 3))
    for ax, kind in zip(axes, "ABC"):
        clumps.draw(ax, clumps.make_clump(kind, 0.3))
        ax.set_aspect("equal")
        ax.set_xlim(-0.35, 0.35)
        ax.set_ylim(-0.35, 0.35)
    fig.savefig(tmp_path / "clumps.png")
    plt.close(fig)
    assert (tmp_path / "clumps.png").stat().st_size > 1000


# ----------------------------------------------------------------------------- kernel
def test_clump_a_on_discs_reproduces_the_disc_kernel():
    """A1A2 through the clump kernel = the plain disc scene, step for step."""
    common = dict(surface={"count": 40}, contact={"damping": 0.9})
    disc = bumpsim.run(common)
    clump = bumpsim.run({**common, "body": {"shape": "clump", "clump": "A",
                                            "rotation": "restricted"}})
    assert clump.attrs["kernel"] == "dem_clump" and "kernel" not in disc.attrs
    assert disc.attrs["status"] == clump.attrs["status"] == "rest"
    assert clump.attrs["rest_trough"] == disc.attrs["rest_trough"] == 19
    assert clump.attrs["S_stop"] == pytest.approx(disc.attrs["S_stop"], abs=1e-12)
    assert clump.sizes["time"] == disc.sizes["time"]
    for v in ("x", "y", "vx", "vy", "E_k", "E_s", "E_beta"):
        np.testing.assert_allclose(clump[v].values, disc[v].values, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(clump["collision_disc"].values, disc["collision_disc"].values)
    assert clump.sizes["impact"] == disc.sizes["impact"]
    assert (clump["omega"].values == 0).all()


def clump_scene(**over):
    cfg = {"body": {"shape": "clump", "clump": "B"}, "surface": {"clump": "B", "count": 30},
           "contact": {"damping": 0.9}}
    for k, v in over.items():
        cfg[k] = {**cfg.get(k, {}), **v}
    return cfg


def test_elastic_clump_conserves_energy_including_rotation():
    ds = bumpsim.run(clump_scene(contact={"damping": 0.0},
                                 solver={"dt": 1e-6, "t_max": 0.3, "output_every": 1e-4}))
    assert ds.attrs["status"] == "t_max"
    assert np.abs(ds["omega"]).max() > 0.1          # it does spin: rotation is in the ledger
    assert ds.attrs["energy_residual"] <= 1e-6
    assert_no_nan(ds)


@pytest.mark.parametrize("mode", [{"dashpot": "full"}, {"dashpot": "no_tension"},
                                  {"damping_mass": "body"}, {"dashpot_stiffness": "secant"}])
def test_damped_clump_ledger_closes_at_second_order(mode):
    cfg = clump_scene(body={"clump": "C"}, contact=mode, solver={"t_max": 0.4})
    coarse = bumpsim.run(cfg)
    assert np.abs(coarse["omega"]).max() > 0.1
    assert coarse["E_beta"].values[-1] > 0.1 * coarse["E_k"].values[0]
    assert coarse.attrs["energy_residual"] <= 1e-4
    fine = bumpsim.run(clump_scene(body={"clump": "C"}, contact=mode,
                                   solver={"t_max": 0.4, "dt": coarse.attrs["dt"] / 10}))
    ratio = coarse.attrs["energy_residual"] / fine.attrs["energy_residual"]
    assert 40 < ratio < 250, ratio
    assert (np.diff(coarse["E_beta"].values) >= -1e-12).all()


def drop(offset, **scene_over):
    """Clump B dropped vertically (gravity 0) onto base disc 5 of a row with wide gaps, its
    centre of mass ``offset`` m to the side of the disc's centre; returns (scene, trajectory)."""
    cfg = clump_scene(surface={"clump": "A", "gap_ratio": 8.0, "count": 10},
                      solver={"t_max": 0.05, "output_every": 1e-4}, **scene_over)
    cfg["gravity"] = 0.0
    sc = load_scene(cfg)
    j = 4
    x0 = sc.base_x[j] + offset
    y0 = clumps.start_height(sc.body_clump, 0.0, x0, sc.base_x, sc.base_r, None) + 1e-4
    return sc, simulate_clump(sc, x0=x0, y0=y0, vx0=0.0, vy0=-0.5, settle=False)


def test_eccentric_impact_spins_the_right_way():
    """Centre of mass 0.2 m left of the base disc: the sub-disc at -45° lands on it, the
    (nearly vertical) contact force pushes up right of the centre of mass: anticlockwise,
    ω > 0. The mirror image spins clockwise by the same amount."""
    sc, left = drop(-0.2)
    _, right = drop(+0.2)
    assert set(left.impacts["impact_disc"]) == {5.0}
    w_l, w_r = left.samples["omega"][-1], right.samples["omega"][-1]
    assert w_l > 0.1
    assert w_r == pytest.approx(-w_l, rel=1e-9)
    # and the spin is what the contact's lever says: torque = f (r × n) > 0
    assert left.samples["theta"][-1] > 0


def test_angular_momentum_about_the_contact_centre_is_conserved_through_an_impact():
    """Gravity 0, one base disc touched: every contact force passes through its centre, so L
    about that centre is conserved exactly by the scheme (kicks and drifts), dashpot too."""
    for offset in (-0.2, -0.03):
        sc, tr = drop(offset)
        s = tr.samples
        xj = sc.base_x[4]
        inertia = tr.extra_attrs["body_inertia"]
        ang = sc.body_mass * ((s["x"] - xj) * s["vy"] - s["y"] * s["vx"]) + inertia * s["omega"]
        assert np.abs(s["omega"]).max() > 0.01
        scale = sc.body_mass * 0.5 * 0.3 + inertia * np.abs(s["omega"]).max()
        assert np.abs(ang - ang[0]).max() < 1e-10 * scale


def test_angular_momentum_in_flight_changes_only_by_the_gravity_torque():
    sc = load_scene(clump_scene(solver={"t_max": 0.2, "output_every": 1e-3}))
    x0, y0, vx0, vy0, w0 = sc.base_x[10], 3.0, 0.3, 1.0, 2.0
    tr = simulate_clump(sc, x0=x0, y0=y0, vx0=vx0, vy0=vy0, omega0=w0, settle=False)
    s = tr.samples
    assert tr.impacts["impact_t"].size == 0
    inertia, m, g = tr.extra_attrs["body_inertia"], sc.body_mass, sc.gravity
    ang = m * (s["x"] * s["vy"] - s["y"] * s["vx"]) + inertia * s["omega"]
    t = s["time"]
    expected = ang[0] - m * g * (x0 * t + 0.5 * vx0 * t * t)   # dL/dt = -m g x(t)
    np.testing.assert_allclose(ang, expected, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(s["omega"], w0, rtol=1e-14)
    np.testing.assert_allclose(s["theta"], w0 * t, rtol=1e-9, atol=1e-12)


def test_restricted_rotation_never_spins():
    ds = bumpsim.run(clump_scene(body={"clump": "C", "rotation": "restricted"},
                                 solver={"t_max": 0.5}))
    assert ds.attrs["rotation"] == "restricted" and ds.attrs["rotation_integrated"] == 0
    assert (ds["omega"].values == 0).all() and (ds["theta"].values == 0).all()
    assert ds.sizes["impact"] > 3


def test_trough_start_settles_then_travels():
    ds = bumpsim.run(clump_scene(body={"clump": "C"}, start={"trough": 5, "vx": 0.5},
                                 surface={"count": 40}))
    a = ds.attrs
    assert a["status"] == "rest" and a["settle_steps"] > 0
    x_mid = 0.5 * (ds["base_x"].values[4] + ds["base_x"].values[5])
    assert abs(a["x_start"] - x_mid) < 0.02                  # its nest in trough 5
    assert ds["S"].values[0] == 0.0 and ds["vx"].values[0] == 0.5
    assert ds["U"].values[0] == 0.0 and ds["E_s"].values[0] > 0   # at rest on its contacts
    assert a["S_stop"] == pytest.approx(ds["S"].values[-1])
    discs = ds["collision_disc"].values
    assert len(set(discs)) == len(discs) and 5 not in discs and 6 not in discs
    assert ds.sizes["body_disc"] == 17 and ds.sizes["base_clump_disc"] == 9
    assert ds["body_disc_r"].attrs["units"] == "m"
    np.testing.assert_allclose(ds["body_disc_r"].values,
                               clumps.make_clump("C", 0.3).r)


def test_disc_result_has_one_body_disc():
    ds = bumpsim.run({"solver": {"t_max": 0.05}})
    assert ds.sizes["body_disc"] == 1 and float(ds["body_disc_r"][0]) == 0.3
    assert "base_clump_r" not in ds


# ----------------------------------------------------------------------------- scene keys
@pytest.mark.parametrize("cfg, words", [
    ({"body": {"clump": "B"}}, "body.clump is only used with body.shape: clump"),
    ({"body": {"rotation": "free"}}, "body.rotation is only used"),
    ({"body": {"shape": "clump", "clump": "B", "sub_discs": 16}}, "body.sub_discs = 16"),
    ({"body": {"shape": "clump", "clump": "ring"}}, "needs body.sub_discs"),
    ({"body": {"shape": "clump", "clump": "A", "phase": 10}}, "body.phase"),
    ({"body": {"shape": "clump", "clump": "D"}}, "body.clump = 'D'"),
    ({"body": {"shape": "clump", "clump": "ring", "sub_discs": 2}}, "body.sub_discs = 2"),
    ({"body": {"shape": "clump", "rotation": "spin"}}, "body.rotation = 'spin'"),
    ({"surface": {"sub_discs": 8}}, "surface.sub_discs is only used with surface.clump"),
    ({"surface": {"clump": "C", "sub_discs": 8}}, "surface.sub_discs = 8"),
    ({"start": {"trough": 3, "disc": 2}}, "start.trough = 3 and start.disc = 2"),
    ({"start": {"trough": 200}}, "start.trough = 200: must be <= 199"),
    ({"start": {"trough": 0}}, "start.trough = 0"),
    ({"start": {"settle": False}}, "start.settle is only used with start.trough"),
    ({"surface": {"clump": "B"}, "solver": {"method": "event"}}, "solver.method = 'event'"),
])
def test_bad_clump_keys_are_rejected(cfg, words):
    with pytest.raises(SceneError) as err:
        load_scene(cfg)
    assert words in str(err.value)


def test_clump_keys_are_resolved_and_plain_scenes_untouched():
    plain = load_scene()
    assert "clump" not in plain.config["body"] and "trough" not in plain.config["start"]
    assert not plain.uses_clump_kernel
    sc = load_scene({"body": {"shape": "clump", "clump": "C"}, "surface": {"clump": "B"},
                     "start": {"trough": 4}})
    assert sc.config["body"] == {"shape": "clump", "radius": 0.3, "density": 2000.0,
                                 "clump": "C", "sub_discs": 16, "phase": 90.0,
                                 "sub_radius": 1.0, "rotation": "free"}
    assert sc.config["surface"]["sub_discs"] == 8 and sc.config["start"]["settle"] is True
    assert sc.uses_clump_kernel and sc.start_trough == 4
    assert sc.body_mass == pytest.approx(sc.body_clump.mass(2000.0), rel=1e-13)
    ring = load_scene({"body": {"shape": "clump", "clump": "ring", "sub_discs": 5}})
    assert ring.body_clump.n_discs == 6
    # a disc body in a trough uses the clump kernel and starts on the trough's corner
    tr = load_scene({"start": {"trough": 4}})
    assert tr.uses_clump_kernel
    assert tr.x0 == pytest.approx(0.4) and tr.y0 == pytest.approx(math.sqrt(0.35 ** 2 - 0.05 ** 2))


def test_scene_files_of_the_paper_cases_load():
    from pathlib import Path

    folder = Path(__file__).parent.parent / "config" / "scenes" / "clumps"
    files = sorted(folder.glob("*.yaml"))
    names = {f.stem for f in files}
    assert {"A1A2", "A1B2_restricted", "B1B2_restricted", "C1B2_restricted", "A1B2_free",
            "B1B2_free", "C1B2_free"} <= names
    for f in files:
        sc = load_scene(f)
        assert sc.contact["damping"] == 0.9 and sc.vx0 == 0.5


# ------------------------------------------------------------ sub-disc radius (issue 14.4)
@pytest.mark.parametrize("kind", ["B", "C"])
def test_sub_radius_scales_the_sub_discs_and_keeps_the_area(kind):
    n = clumps.NAMED_SUB_DISCS[kind]
    ref = clumps.make_clump(kind, 0.3)
    same = clumps.make_clump(kind, 0.3, sub_radius=1.0)
    assert np.array_equal(ref.r, same.r) and np.array_equal(ref.x, same.x)
    for f in (0.75, 0.5, 0.25):
        c = clumps.make_clump(kind, 0.3, sub_radius=f)
        prim = c.r[0]
        # centres on the primary's perimeter, radius f times the touching one
        np.testing.assert_allclose(np.hypot(c.x[1:] - c.x[0], c.y[1:] - c.y[0]), prim)
        np.testing.assert_allclose(c.r[1:], f * prim * math.sin(math.pi / n))
        area = clumps.union_moments(c.x, c.y, c.r)[0]
        assert area == pytest.approx(math.pi * 0.3 ** 2, rel=1e-12)   # area-equivalent
        # smaller sub-discs: the primary grows towards the equivalent disc
        assert ref.r[0] < prim < 0.3


def test_sub_radius_scene_key_is_validated():
    sc = load_scene({"body": {"shape": "clump", "clump": "B"}, "surface": {"clump": "B"}})
    assert sc.config["body"]["sub_radius"] == 1.0 and sc.config["surface"]["sub_radius"] == 1.0
    half = load_scene({"body": {"shape": "clump", "clump": "C", "sub_radius": 0.5}})
    assert half.body_clump.r[1] / half.body_clump.r[0] == pytest.approx(
        0.5 * math.sin(math.pi / 16))
    for cfg, msg in (
            ({"body": {"shape": "clump", "clump": "B", "sub_radius": 1.5}},
             "body.sub_radius = 1.5: must be in (0, 1]"),
            ({"body": {"shape": "clump", "clump": "B", "sub_radius": 0}},
             "body.sub_radius = 0: must be in (0, 1]"),
            ({"body": {"shape": "clump", "clump": "A", "sub_radius": 0.5}},
             "body.sub_radius = 0.5: clump A is a single disc"),
            ({"surface": {"sub_radius": 0.5}}, "surface.sub_radius is only used with"),
            ({"body": {"shape": "disc", "sub_radius": 0.5}}, "body.sub_radius is only used with")):
        with pytest.raises(SceneError, match=re.escape(msg)):
            load_scene(cfg)
