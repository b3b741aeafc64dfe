"""Coulomb friction and rolling (SPEC §9.2, issue 13): the PFC Hertz shear contact in the
rotating-body kernel, disc spin, slip energy.

Physics checks: μ = 0 is bitwise the frictionless path; the sliding-to-rolling transition on a
flat top (E_mu = E_k(0)/3, v → 2v0/3, slip time v0/(3μg), independent of μ); the Coulomb
limit at every step, reconstructed from the output; a contact that never slides loses nothing;
the ledger closes at second order; mirror symmetry (spin sign); a disc released spinning on a
crest rolls off the way its spin drives it; stress cases end with a status, never NaN.
"""
import math

import numpy as np
import pytest

import bumpsim
from bumpsim.scene import SceneError
from conftest import assert_no_nan

G = 9.81


def _time(ds):
    from bumpsim.result import time_seconds

    return time_seconds(ds)


def _ledger(ds):
    """Relative residual max |E_t − E_t(0)| / E_k(0) of the friction ledger, recomputed from
    its parts (E_t itself must be their sum)."""
    parts = ds["E_k"] + ds["E_s"] + ds["U"] + ds["E_beta"] + ds["E_mu"] + ds["E_shear"]
    np.testing.assert_allclose(ds["E_t"].values, parts.values, rtol=0, atol=1e-9)
    et = parts.values
    return float(np.max(np.abs(et - et[0])) / ds["E_k"].values[0])


def _run(**sections):
    return bumpsim.run({k: v for k, v in sections.items()})


# ----------------------------------------------------------------------------- scene keys
@pytest.mark.parametrize("override,message", [
    ({"contact": {"friction": -0.1}}, "contact.friction = -0.1"),
    ({"contact": {"shear_damping": 1.0}}, "contact.shear_damping = 1.0"),
    ({"contact": {"shear_damping": -0.2}}, "contact.shear_damping = -0.2"),
    ({"contact": {"friction": 0.5}, "solver": {"method": "event"}}, "contact.friction = 0.5"),
    ({"contact": {"friction": 0.5}, "solver": {"method": "paper"}}, "contact.friction = 0.5"),
    ({"start": {"omega": 2.0}}, "start.omega = 2.0"),
])
def test_bad_friction_input_names_key_and_value(override, message):
    with pytest.raises(SceneError, match=message.replace(".", r"\.")):
        bumpsim.load_scene(override)


def test_bad_friction_input_cli_exit_2_no_file(tmp_path, capsys):
    from bumpsim.cli import main

    out = tmp_path / "bad.nc"
    code = main(["run", "-o", str(out), "--set", "contact.friction=0.3", "--set",
                 "solver.method=event"])
    assert code == 2
    err = capsys.readouterr().err
    assert "contact.friction = 0.3" in err and "solver.method" in err
    assert not out.exists() and not list(tmp_path.iterdir())


def test_resolved_scene_shows_the_friction_defaults():
    scene = bumpsim.load_scene()
    assert scene.contact["friction"] == 0.0 and scene.contact["shear_damping"] == 0.0


# ----------------------------------------------------------------------------- μ = 0
def _arrays(traj):
    out = {}
    for group in ("samples", "collisions", "impacts"):
        for k, v in getattr(traj, group).items():
            out[f"{group}/{k}"] = np.asarray(v)
    return out


@pytest.mark.parametrize("extra", [
    {},
    {"body": {"shape": "clump", "clump": "B", "rotation": "free"}, "surface": {"clump": "B"},
     "start": {"trough": 5}, "solver": {"t_max": 0.5}},
])
def test_mu_zero_is_bitwise_the_frictionless_result(extra):
    """Explicit μ = 0 (with a shear damping that then has nothing to act on) gives bitwise the
    scene without the keys: same kernel, same arrays, no friction variables."""
    plain = {k: dict(v) for k, v in extra.items()}
    plain.setdefault("contact", {})["damping"] = 0.9
    keyed = {k: dict(v) for k, v in plain.items()}
    keyed["contact"] = {**keyed["contact"], "friction": 0.0, "shear_damping": 0.7}
    a = bumpsim.simulate(bumpsim.load_scene(plain))
    b = bumpsim.simulate(bumpsim.load_scene(keyed))
    aa, bb = _arrays(a), _arrays(b)
    assert sorted(aa) == sorted(bb)
    assert "samples/E_mu" not in aa
    for k in aa:
        assert aa[k].tobytes() == bb[k].tobytes(), k
    assert a.status == b.status and a.steps == b.steps


# ----------------------------------------------------------------------------- flat top
def _flat_top(mu, v0=0.5, dt=2e-6, **contact):
    """A disc sliding on top of a base disc of radius 1000 m (a flat floor for the ~0.1 m the
    disc travels): after sliding for v0/(3μg) it rolls."""
    t_roll = v0 / (3 * mu * G)
    return bumpsim.run({"surface": {"radius": 1000.0, "count": 2},
                        "contact": {"friction": mu, **contact},
                        "start": {"vx": v0},
                        "solver": {"dt": dt, "t_max": 2.0 * t_roll + 0.01,
                                   "output_every": 1e-4}}), t_roll


@pytest.mark.parametrize("mu", [0.1, 0.5])
def test_sliding_to_rolling_on_a_flat_top(mu):
    """Classic result for a disc (I = ½ m r²) sliding on a floor: friction μ m g spins it up
    until v = r|ω|; then v = 2 v0/3 and the slip work is E_k(0)/3, whatever μ; the slip lasts
    v0/(3 μ g)."""
    ds, t_roll = _flat_top(mu)
    m, v0, r = ds.attrs["body_mass"], 0.5, 0.3
    ek0 = 0.5 * m * v0 ** 2
    assert ds["E_mu"].values[-1] / ek0 == pytest.approx(1.0 / 3.0, abs=5e-4)
    late = _time(ds) > 1.5 * t_roll
    # the stuck contact still vibrates tangentially (β_s = 0): compare means
    assert np.mean(ds["vx"].values[late]) / v0 == pytest.approx(2.0 / 3.0, abs=5e-3)
    assert np.mean(-ds["omega"].values[late] * r) / v0 == pytest.approx(2.0 / 3.0, abs=5e-3)
    assert ds.attrs["time_sliding"] == pytest.approx(t_roll, rel=0.05)
    assert ds.attrs["slide_onsets"] >= 1
    assert ds["omega"].values[-1] < 0          # clockwise: rolling to +x


def test_coulomb_limit_holds_at_every_step():
    """Every step recorded, β = β_s = 0 (the contact force is spring forces only), one contact:
    its tangential part never exceeds μ times its normal part, and reaches it while sliding."""
    mu = 0.3
    ds, t_roll = _flat_top(mu, dt=2e-6, damping=0.0)
    ds2 = bumpsim.run({"surface": {"radius": 1000.0, "count": 2},
                       "contact": {"friction": mu, "damping": 0.0},
                       "solver": {"dt": 2e-6, "t_max": 0.1, "output_every": 2e-6}})
    for d in (ds, ds2):
        x, y = d["x"].values, d["y"].values
        bx = d["base_x"].values[0]
        dist = np.hypot(x - bx, y)
        nx, ny = (x - bx) / dist, y / dist
        fx, fy = d["contact_force_x"].values, d["contact_force_y"].values
        fn = fx * nx + fy * ny
        ft = -fx * ny + fy * nx
        touching = dist < 1000.3
        assert touching.sum() > 1000
        assert np.all(np.abs(ft[touching]) <= mu * fn[touching] * (1 + 1e-9) + 1e-9)
        assert np.max(np.abs(ft[touching]) / (mu * fn[touching])) > 1 - 1e-9    # it slid
        assert d.attrs["coulomb_ratio_max"] <= 1.0 + 1e-12


# ----------------------------------------------------------------------------- energy
def test_contact_that_never_slides_loses_no_energy():
    """β = β_s = 0, μ = 10, a small push in a trough: both contacts stick all along; nothing is
    dissipated and E_k + E_s + U + E_shear is constant to the integrator's O(Δt²)."""
    res = []
    for dt in (4e-6, 2e-6):
        ds = bumpsim.run({"contact": {"friction": 10.0, "damping": 0.0},
                          "start": {"trough": 5, "vx": 0.01},
                          "solver": {"dt": dt, "t_max": 0.1}})
        assert np.all(ds["E_mu"].values == 0.0) and np.all(ds["E_beta"].values == 0.0)
        assert ds.attrs["time_sliding"] == 0.0 and ds.attrs["slide_onsets"] == 0
        assert ds.attrs["coulomb_ratio_max"] < 1.0
        assert np.max(ds["E_shear"].values) > 1e-2 * ds["E_k"].values[0]   # springs loaded
        res.append(_ledger(ds))
    assert res[1] < 1e-5
    assert 3.0 < res[0] / res[1] < 5.0


def _validation(mu, dt, t_max=0.4, **extra):
    cfg = {"contact": {"friction": mu, **extra.pop("contact", {})},
           "solver": {"dt": dt, "t_max": t_max}}
    cfg.update(extra)
    return bumpsim.run(cfg)


def test_ledger_closes_at_second_order_validation_mu_05():
    """Validation scene with μ = 0.5 (slide → roll, the first impacts): residual ≤ 1e-4 at
    Δt = 1e-6 s and falling as Δt² (measured: 2.4e-7, 5.9e-8, 1.5e-8 at 4, 2, 1 µs)."""
    r = {dt: _ledger(_validation(0.5, dt)) for dt in (4e-6, 2e-6, 1e-6)}
    assert r[1e-6] <= 1e-4
    for a, b in ((4e-6, 2e-6), (2e-6, 1e-6)):
        order = math.log2(r[a] / r[b])
        assert 1.7 < order < 2.3, (r, order)


@pytest.mark.parametrize("case", [
    {"contact": {"shear_damping": 0.5, "dashpot": "no_tension", "damping_mass": "body",
                 "damping": 0.9}},
    {"body": {"shape": "clump", "clump": "C", "rotation": "free"}, "surface": {"clump": "B"},
     "start": {"vx": 1.0}, "contact": {"shear_damping": 0.2}},
    {"body": {"shape": "clump", "clump": "C", "rotation": "restricted"},
     "surface": {"clump": "B"}, "start": {"vx": 1.0}},
], ids=["hertz-no_tension-body", "C1B2-free", "C1B2-restricted"])
def test_ledger_second_order_in_every_mode(case):
    r = {dt: _ledger(_validation(0.5, dt, t_max=0.25, **case)) for dt in (4e-6, 2e-6)}
    assert r[2e-6] < 1e-5
    assert 1.6 < math.log2(r[4e-6] / r[2e-6]) < 2.4, r


def test_ledger_linear_law_converges_like_the_frictionless_one():
    """The linear law's force has a kink at contact onset, so its ledger converges irregularly
    between first and second order with or without friction (frictionless: 1.9e-7, 1.3e-8,
    4.7e-9 at 8, 2, 1 µs): at least first order on average, and not worse than frictionless."""
    def res(mu, dt):
        contact = {"law": "linear", "stiffness": 1.0e8, "friction": mu, "shear_damping": 0.3}
        ds = bumpsim.run({"contact": contact, "solver": {"dt": dt, "t_max": 0.25}})
        if mu == 0:
            et = (ds["E_k"] + ds["E_s"] + ds["U"] + ds["E_beta"]).values
            return float(np.max(np.abs(et - et[0])) / ds["E_k"].values[0])
        return _ledger(ds)

    r = {dt: res(0.5, dt) for dt in (8e-6, 1e-6)}
    assert r[1e-6] < 1e-7
    assert r[8e-6] / r[1e-6] > 8.0, r
    assert r[1e-6] < 2.0 * res(0.0, 1e-6)


def test_restricted_clump_does_not_spin_free_one_does():
    base = {"body": {"shape": "clump", "clump": "B"}, "surface": {"clump": "B"},
            "contact": {"friction": 0.5}, "start": {"vx": 1.0}, "solver": {"t_max": 0.5}}
    restricted = bumpsim.run({**base, "body": {**base["body"], "rotation": "restricted"}})
    free = bumpsim.run({**base, "body": {**base["body"], "rotation": "free"}})
    assert np.all(restricted["omega"].values == 0.0) and np.all(restricted["theta"].values == 0.0)
    assert np.max(np.abs(free["omega"].values)) > 0.5
    assert restricted["E_mu"].values[-1] > 0 and free["E_mu"].values[-1] > 0


# ----------------------------------------------------------------------------- symmetry, spin
def test_mirror_symmetry_spin_sign():
    """Start on the middle disc of a symmetric row, v0 = ±0.5: the mirrored run has x − x_start,
    v_x, ω and θ negated, y and the energies equal (anticlockwise positive)."""
    runs = {s: bumpsim.run({"surface": {"count": 199}, "contact": {"friction": 0.3},
                            "start": {"disc": 100, "vx": 0.5 * s},
                            "solver": {"t_max": 0.6}}) for s in (1, -1)}
    a, b = runs[1], runs[-1]
    tol = dict(rtol=0, atol=1e-9)
    np.testing.assert_allclose(a["S"].values, -b["S"].values, **tol)
    np.testing.assert_allclose(a["y"].values, b["y"].values, **tol)
    np.testing.assert_allclose(a["omega"].values, -b["omega"].values, atol=1e-7)
    np.testing.assert_allclose(a["theta"].values, -b["theta"].values, atol=1e-9)
    np.testing.assert_allclose(a["E_mu"].values, b["E_mu"].values, atol=1e-6)
    assert a["omega"].values[-1] < 0 < b["omega"].values[-1]   # rolling right is clockwise


@pytest.mark.parametrize("spin", [2.0, -2.0])
def test_disc_released_spinning_on_a_crest_rolls_the_way_its_spin_drives_it(spin):
    """At rest on top of disc 100, spinning anticlockwise (ω > 0): the contact point at the
    bottom slips to +x, friction pushes the disc to −x, and it rolls off to the left (and vice
    versa)."""
    ds = bumpsim.run({"contact": {"friction": 0.5, "shear_damping": 0.5},
                      "start": {"disc": 100, "vx": 0.0, "omega": spin},
                      "solver": {"t_max": 3.0}})
    vx = ds["vx"].values
    first = np.flatnonzero(np.abs(vx) > 1e-3)[0]
    assert np.sign(vx[first]) == -np.sign(spin)
    # 2 rad/s (51 J of spin) carries it over several discs (0.1 m apart) that way
    assert np.sign(ds.attrs["S_stop"]) == -np.sign(spin) and abs(ds.attrs["S_stop"]) > 0.3
    assert np.all(np.sign(ds["S"].values[1:]) != np.sign(spin))
    assert ds.attrs["energy_residual"] < 1e-4


# ----------------------------------------------------------------------------- result contract
def test_friction_result_variables_and_attributes():
    ds = _validation(0.3, "auto", t_max=1.0)
    for name in ("E_mu", "E_shear", "rolling_time", "sliding_time"):
        assert ds[name].dims == ds["x"].dims
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds["E_mu"].attrs["units"] == "J"
    assert np.all(np.diff(ds["E_mu"].values) >= 0)
    assert np.all(np.diff(ds["sliding_time"].values) >= 0)
    t_run = ds.attrs["time_rolling"] + ds.attrs["time_sliding"] + ds.attrs["time_flight"]
    assert t_run == pytest.approx(_time(ds)[-1], rel=1e-9)
    assert ds["sliding_time"].values[-1] == pytest.approx(ds.attrs["time_sliding"])
    assert ds.attrs["rotation_integrated"] == 1       # a disc with friction spins
    assert ds.attrs["energy_residual"] < 1e-4
    assert_no_nan(ds)


# ----------------------------------------------------------------------------- stress
@pytest.mark.parametrize("cfg", [
    {"contact": {"friction": 10.0}},
    {"contact": {"friction": 0.5, "shear_modulus": 1e7}},
    {"contact": {"friction": 0.5, "shear_modulus": 1e9}},
    {"contact": {"friction": 0.5, "shear_modulus": 1e13}},
    {"contact": {"friction": 0.5, "damping": 0.0, "shear_damping": 0.99}},
    # grazing: fast enough to fly over the tops, touching them only briefly and slightly
    {"contact": {"friction": 0.5}, "start": {"vx": 3.0}},
    {"contact": {"friction": 0.5}, "start": {"vx": 0.5, "omega": 200.0}},
], ids=["mu10", "G1e7", "G1e9", "G1e13", "beta_s_0.99", "grazing", "fast_spin"])
def test_stress_cases_end_with_a_status_never_nan(cfg):
    cfg = {**cfg, "solver": {"t_max": 0.5}}
    ds = bumpsim.run(cfg)
    assert ds.attrs["status"] in ("rest", "t_max", "off_substrate", "unstable")
    assert_no_nan(ds)
    if ds.attrs["status"] == "unstable":
        assert ds.attrs["status_reason"]
    else:
        assert ds.attrs["energy_residual"] < 1e-3
        assert ds.attrs["coulomb_ratio_max"] <= 1.0 + 1e-12


def test_friction_metrics_of_a_run():
    """The summary's friction metrics (bumpsim.experiments.metrics.friction_metrics) from a
    run: the shares add up with the flight time, the dissipation split is E_mu/(E_beta + E_mu);
    a frictionless run has zero slip work and no rolling share."""
    from bumpsim.experiments.metrics import friction_metrics

    ds = _validation(0.5, "auto", t_max=1.0)
    m = friction_metrics(ds)
    e_b, e_m = ds["E_beta"].values[-1], ds["E_mu"].values[-1]
    assert m["E_mu"] == e_m and m["mu_share"] == pytest.approx(e_m / (e_b + e_m))
    t_end = _time(ds)[-1]
    flight = ds.attrs["time_flight"] / t_end
    assert m["rolling_share"] + m["sliding_share"] + flight == pytest.approx(1.0, rel=1e-9)
    assert 0 < m["sliding_share_travel"] < m["rolling_share_travel"] < 1
    m0 = friction_metrics(bumpsim.run({"solver": {"t_max": 0.5}}))
    assert m0["E_mu"] == 0.0 and m0["mu_share"] == 0.0 and "rolling_share" not in m0
