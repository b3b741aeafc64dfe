"""The compiled event solver (SPEC §3 ``event``; issue 11.3): its elliptic functions, and its
equivalence with the Python event loop it replaced (``tests/event_oracle.py``) on the scenes of
the workflow -- the validation scene (v0 0.3, 0.5, 1.0 × β 0.1, 0.5, 0.9), the gap sweep
(r̄ 0.04..0.07 × η 0..1, v0 1.0, β 0.9) and mixed surfaces (start disc 21, v0 0.5, β 0.9, both
gap readings, kawaguchi and matched restitution). A handful run by default; the whole set is
``-m slow``.

Equal means: the same statuses and event counts, the event records (discs, positions, normal
speeds, collision velocities and energies) bitwise, and every sample position within 1e-12 m.
The event *states* do not depend on the elliptic functions (the event angles are algebraic),
so the compiled kernel reproduces them bitwise (its ``hypot`` rounds like Python's); only the
times, hence the sample positions, move, at ~1e-15.
"""
import math

import numpy as np
import pytest
from scipy import special

import bumpsim
from bumpsim.solvers import event, setup
from bumpsim.solvers import arc as ek

import event_oracle

POS_TOL = 1e-12          # m


# ---------------------------------------------------------------------------------------------
# elliptic functions implemented in the kernel module, against scipy
# ---------------------------------------------------------------------------------------------
PARAMS = [0.0, 1e-12, 0.1, 0.5, 0.9, 0.99, 1 - 1e-6, 1 - 1e-9, 1 - 1e-12]


@pytest.mark.parametrize("m", PARAMS)
def test_incomplete_elliptic_integral_matches_scipy(m):
    phis = np.linspace(0.0, math.pi, 157)[1:]
    got = np.array([ek.ellip_f(p, m) for p in phis])
    np.testing.assert_allclose(got, special.ellipkinc(phis, m), rtol=3e-15, atol=0)
    if m < 1:
        assert ek.ellip_k(m) == pytest.approx(special.ellipk(m), rel=2e-15)


@pytest.mark.parametrize("m", PARAMS + [1.0])
def test_jacobi_amplitude_matches_scipy(m):
    us = np.linspace(-4.0, 6.0, 101)
    got = np.array([ek.jacobi_am(u, m) for u in us])
    np.testing.assert_allclose(got, special.ellipj(us, m)[3], rtol=1e-14, atol=1e-15)


def test_elliptic_limits():
    assert ek.ellip_f(math.pi / 2, 1.0) == math.inf and ek.ellip_k(1.0) == math.inf
    assert ek.ellip_f(1.0, 1.0) == pytest.approx(math.asinh(math.tan(1.0)), rel=1e-15)
    assert ek.ellip_f(2 * math.pi, 0.7) == pytest.approx(4 * special.ellipk(0.7), rel=2e-15)
    # am inverts F
    for m in (0.3, 0.97):
        for p in (0.2, 1.1, 2.9):
            assert ek.jacobi_am(ek.ellip_f(p, m), m) == pytest.approx(p, rel=1e-14)


def test_arc_samples_stepped_by_the_addition_theorem_match_fresh_evaluations():
    """Samples on an arc are stepped by the addition theorem between fresh evaluations; over a
    long slide they stay at round-off from :func:`arc_psi` evaluated afresh at each time."""
    R, g, every = 0.35, 9.81, 1e-4
    for psi0, S, sig in ((math.pi / 2, 1.02, -1.0), (1.7, 0.995, -1.0), (1.45, 0.999, 1.0)):
        kind, pse = ek.arc_next(psi0, sig, S, 0.05, math.pi - 0.05)
        T = ek.arc_time(psi0, pse, S, R, g, kind == ek.ARC_TURN)
        n = int(T / every)
        out = np.zeros((n, 13))
        ek.arc_samples(out, 0, n, every, 0.0, 0.0, R, psi0, S, sig, g, 1.0, 1.0, 0.0)
        psi = np.array([ek.arc_psi(psi0, S, sig, R, g, k * every) for k in range(n)])
        np.testing.assert_allclose(out[:, 1], R * np.cos(psi), rtol=0, atol=2e-14)
        np.testing.assert_allclose(out[:, 2], R * np.sin(psi), rtol=0, atol=2e-14)


# ---------------------------------------------------------------------------------------------
# equivalence with the Python event loop
# ---------------------------------------------------------------------------------------------
VALIDATION = [(v0, beta) for beta in (0.1, 0.5, 0.9) for v0 in (0.3, 0.5, 1.0)]
GAP = [(r, eta) for r in (0.04, 0.05, 0.06, 0.07)
       for eta in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)]
MIXED = [(reading, k, rest) for reading in ("absolute", "percent") for k in range(25)
         for rest in ("kawaguchi", "matched")]
#: the workflow's mixed-surface scene (config/config.yaml `mixed`, workflow/rules/common.smk)
MIXED_GAP = {"absolute": (0.02, 0.0065), "percent": (20.0, 6.5)}


def validation_scene(v0, beta):
    return {"contact": {"damping": beta}, "start": {"vx": v0}, "solver": {"method": "event"}}


def gap_scene(r, eta):
    return {"surface": {"radius": r, "gap_ratio": eta}, "start": {"vx": 1.0},
            "contact": {"damping": 0.9}, "solver": {"method": "event"}}


def mixed_scene(reading, k, restitution="kawaguchi"):
    mean, sd = MIXED_GAP[reading]
    return {"surface": {"kind": "mixed", "count": 80, "seed": 2019, "radius_mean": 0.04,
                        "radius_sd": 0.01, "gap_reading": reading, "gap_mean": mean,
                        "gap_sd": sd, "sample": k},
            "start": {"disc": 21, "disc_policy": "next_on_envelope", "vx": 0.5},
            "contact": {"damping": 0.9},
            "solver": {"method": "event", "restitution": restitution}}


def arrays(scene):
    return dict(base_x=scene.base_x, base_r=scene.base_r, body_radius=scene.body_radius,
                mass=scene.body_mass, restitution=setup.restitution(scene), x0=scene.x0, y0=scene.y0,
                vx0=scene.vx0, vy0=scene.vy0, gravity=scene.gravity,
                t_max=float(scene.solver["t_max"]),
                output_every=float(scene.solver["output_every"]),
                rest_speed=float(scene.solver["rest_speed"]))


def max_position_difference(cfg) -> float:
    """Run both implementations on the scene ``cfg``; assert they agree; return max |Δ| of the
    positions (m) over samples, impacts and collisions."""
    kw = arrays(bumpsim.load_scene(cfg))
    old = event_oracle.solve_event(**kw)
    new = event.solve_event(**kw)
    assert new.status == old.status and new.steps == old.steps
    assert new.extra_attrs["stop_reason"] == old.extra_attrs["stop_reason"]
    assert new.extra_attrs["n_bounce_cuts"] == old.extra_attrs["n_bounce_cuts"]
    # the event states are algebraic: bitwise those of the Python loop
    for name in ("impact_disc", "impact_x", "impact_vn"):
        assert new.impacts[name].tobytes() == old.impacts[name].tobytes(), name
    for name in ("collision_disc", "collision_x", "collision_angle", "collision_vx_before",
                 "collision_vx_after", "collision_E_m", "collision_dE"):
        assert new.collisions[name].tobytes() == old.collisions[name].tobytes(), name
    for grp in ("samples", "collisions", "impacts"):
        a, b = getattr(new, grp), getattr(old, grp)
        assert set(a) == set(b)
        for name in a:
            assert a[name].shape == b[name].shape and a[name].dtype == b[name].dtype, name
    np.testing.assert_array_equal(new.samples["time"][:-1], old.samples["time"][:-1])
    worst = 0.0
    for grp, names in (("samples", ("x", "y")), ("impacts", ("impact_x",)),
                       ("collisions", ("collision_x",))):
        for name in names:
            d = np.abs(getattr(new, grp)[name] - getattr(old, grp)[name])
            worst = max(worst, float(d.max()) if d.size else 0.0)
    # times, velocities and energies at round-off of their scales
    s, o = new.samples, old.samples
    scale_e = max(float(np.max(np.abs(o["E_k"] + o["U"]))), 1e-300)
    for name in ("E_k", "U", "E_beta"):
        assert np.max(np.abs(s[name] - o[name])) <= 1e-9 * scale_e, name
    for name in ("impact_t",):
        np.testing.assert_allclose(new.impacts[name], old.impacts[name], rtol=0, atol=1e-12)
    np.testing.assert_allclose(new.collisions["collision_t"], old.collisions["collision_t"],
                               rtol=0, atol=1e-12)
    assert new.extra_attrs["t_stop"] == pytest.approx(old.extra_attrs["t_stop"], abs=1e-12)
    xt_new, xt_old = new.extra_attrs["x_first_turn"], old.extra_attrs["x_first_turn"]
    assert (math.isnan(xt_new) and math.isnan(xt_old)) or abs(xt_new - xt_old) <= POS_TOL
    assert worst <= POS_TOL, worst
    return worst


FAST = [("validation", validation_scene(0.5, 0.5)), ("validation", validation_scene(1.0, 0.1)),
        ("gap", gap_scene(0.05, 0.5)), ("gap", gap_scene(0.07, 1.0)),
        ("mixed", mixed_scene("absolute", 0)), ("mixed", mixed_scene("percent", 1, "matched"))]


@pytest.mark.parametrize("kind, cfg", FAST, ids=[f"{k}{i}" for i, (k, _) in enumerate(FAST)])
def test_compiled_event_solver_equals_the_python_loop(kind, cfg):
    max_position_difference(cfg)


@pytest.mark.slow
@pytest.mark.parametrize("v0, beta", VALIDATION)
def test_equivalence_validation(v0, beta):
    max_position_difference(validation_scene(v0, beta))


@pytest.mark.slow
@pytest.mark.parametrize("r, eta", GAP)
def test_equivalence_gap_sweep(r, eta):
    max_position_difference(gap_scene(r, eta))


@pytest.mark.slow
@pytest.mark.parametrize("reading, k, rest", MIXED)
def test_equivalence_mixed(reading, k, rest):
    max_position_difference(mixed_scene(reading, k, rest))
