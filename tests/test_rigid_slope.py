"""The rigid solvers on an inclined line (SPEC §9.1, issue 12.1): gravity ``g (sin θ, −cos θ)``
in the line frame. ``event``: tilted parabolas, the pendulum with a tilted vertical, troughs of
the tilted potential; ``paper``: its equations with the tilted gravity. θ = 0 bitwise unchanged
is checked in tests/test_slope.py (scene key 0 vs none) and tests/test_golden.py.
"""
import math

import numpy as np
import pytest

import bumpsim
from bumpsim.solvers import event, paper, profile

G = 9.81
RB = 0.05
R_BODY = 0.3
MASS = 2000.0 * math.pi * R_BODY ** 2
N = 401                                   # symmetric about the middle disc
BX = RB + 2 * RB * np.arange(N)
BR = np.full(N, RB)
MID = N // 2
PHI_C = math.acos(RB / (R_BODY + RB))     # corner angle on the left arc of a trough
THETA_C = math.degrees(math.asin(RB / (R_BODY + RB)))   # troughs vanish above this slope


def kawaguchi(beta):
    return math.exp(-beta * math.pi / math.sqrt(1.0 - beta * beta))


def run_event(slope, v0, e, t_max=5.0, every=1e-3, x0=None):
    x0 = BX[MID] if x0 is None else x0
    return event.solve_event(BX, BR, R_BODY, MASS, np.full(N, e), x0, R_BODY + RB, v0, 0.0, G,
                             t_max, every, slope=slope)


def e_total(tr):
    s = tr.samples
    return s["E_k"] + s["E_s"] + s["U"] + s["E_beta"]


@pytest.mark.parametrize("slope", [3.0, 10.0, -7.0])
def test_event_with_e_one_conserves_energy_on_a_slope(slope):
    """β = 0 (e = 1): no loss; the tilted potential U = mg[(y-y0)cos θ - (x-x0) sin θ] balances
    the kinetic energy gained down the slope to round-off."""
    tr = run_event(slope, 0.4 * math.copysign(1, slope), 1.0, t_max=3.0)
    s = tr.samples
    assert tr.status == "t_max" and len(tr.impacts["impact_t"]) > 5
    assert s["E_beta"][-1] == 0.0
    assert np.max(s["E_k"]) > 10 * s["E_k"][0]                  # it really went down the slope
    assert math.copysign(1, s["x"][-1] - s["x"][0]) == math.copysign(1, slope)
    e_t = e_total(tr)
    assert np.max(np.abs(e_t - e_t[0])) <= 1e-13 * np.max(s["E_k"])
    th = math.radians(slope)
    u = MASS * G * ((s["y"] - s["y"][0]) * math.cos(th) - (s["x"] - s["x"][0]) * math.sin(th))
    np.testing.assert_allclose(s["U"], u, rtol=0, atol=1e-9 * np.max(s["E_k"]))


def test_event_through_the_scene_on_a_slope_with_beta_zero():
    ds = bumpsim.run({"surface": {"slope": 4.0}, "contact": {"damping": 0.0},
                      "solver": {"method": "event", "t_max": 2.0}})
    assert ds.attrs["slope"] == 4.0 and ds.attrs["energy_residual"] < 1e-12


@pytest.mark.parametrize("beta", [0.5, 0.9])
def test_event_mirror_symmetry(beta):
    """−θ with −v0 from the middle crest of a symmetric row mirrors the run (x -> 2x_c - x)."""
    a = run_event(3.0, 0.4, kawaguchi(beta))
    b = run_event(-3.0, -0.4, kawaguchi(beta))
    assert a.status == b.status and a.steps == b.steps
    xc = BX[MID]
    np.testing.assert_allclose(b.samples["x"] - xc, -(a.samples["x"] - xc), rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.samples["y"], a.samples["y"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.samples["vx"], -a.samples["vx"], rtol=0, atol=1e-10)
    np.testing.assert_array_equal(N + 1 - b.impacts["impact_disc"], a.impacts["impact_disc"])
    np.testing.assert_allclose(b.samples["U"], a.samples["U"], rtol=0, atol=1e-9)


def test_event_rests_on_a_gentle_slope_leaning_downhill():
    """0.1°, slow start: trapped in a trough of the tilted potential; at rest on the corner the
    two contacts carry −m g = m g (−sin θ, cos θ)."""
    tr = run_event(0.1, 0.05, kawaguchi(0.9), t_max=60.0)
    assert tr.status == "rest"
    x_end = tr.samples["x"][-1]
    k = np.searchsorted(BX, x_end) - 1
    assert x_end == pytest.approx(BX[k] + RB, abs=1e-12)      # a corner
    th = math.radians(0.1)
    assert tr.samples["contact_force_x"][-1] == pytest.approx(-MASS * G * math.sin(th), rel=1e-12)
    assert tr.samples["contact_force_y"][-1] == pytest.approx(MASS * G * math.cos(th), rel=1e-12)
    e_t = e_total(tr)
    assert np.max(np.abs(e_t - e_t[0])) <= 1e-11 * 0.5 * MASS * 0.05 ** 2 + 1e-9


def test_troughs_of_the_tilted_potential_vanish_above_the_corner_angle():
    """A corner is a minimum of U along the profile while θ < asin(r̄/(r + r̄)) (8.21° here):
    steeper, the down-slope arc's crest lies beyond the corner and the body cannot rest."""
    prof = profile.CentroidProfile(BX[:12], BR[:12], R_BODY)
    for slope, n in ((0.0, 11), (THETA_C - 1e-6, 11), (-(THETA_C - 1e-6), 11),
                     (THETA_C + 1e-6, 0), (-(THETA_C + 1e-6), 0)):
        trough, lo, hi = event.tilted_troughs(prof, math.radians(slope))
        assert trough.sum() == n, slope
    flat = event.tilted_troughs(prof, 0.0)[0]
    np.testing.assert_array_equal(flat, prof.trough)
    tr = run_event(9.0, 0.0, kawaguchi(0.9), t_max=60.0)
    assert tr.status == "off_substrate" and tr.samples["x"][-1] == BX[-1]


def test_event_flight_on_a_slope_is_the_tilted_parabola():
    """A free flight (no contact) follows p0 + v t + g t²/2 with g = g (sin θ, −cos θ)."""
    th = math.radians(20.0)
    x0, y0, vx0, vy0 = BX[MID] + 0.01, 0.9, 0.3, 1.0
    tr = event.solve_event(BX, BR, R_BODY, MASS, np.full(N, 0.5), x0, y0, vx0, vy0, G, 0.05,
                           1e-3, slope=20.0)
    s = tr.samples
    assert len(tr.impacts["impact_t"]) == 0
    t = s["time"]
    np.testing.assert_allclose(s["x"], x0 + vx0 * t + 0.5 * G * math.sin(th) * t * t,
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(s["y"], y0 + vy0 * t - 0.5 * G * math.cos(th) * t * t,
                               rtol=0, atol=1e-15)


def test_slide_on_a_slope_is_the_pendulum_with_a_tilted_vertical():
    """From the crest of a disc the body slides to the corner: its speed there follows from
    the tilted potential, the arrival time from the pendulum ψ'' = -(g/R) cos ψ, ψ = φ - θ."""
    from scipy.integrate import solve_ivp

    slope, v0, R = 5.0, 0.2, R_BODY + RB
    th = math.radians(slope)
    tr = run_event(slope, v0, kawaguchi(0.9), t_max=0.5)
    c = tr.collisions
    # the first collision is the corner to the right: φ = φ_c on the start circle
    xc, yc = BX[MID] + R * math.cos(PHI_C), R * math.sin(PHI_C)
    drop = (R - yc) * math.cos(th) + (xc - BX[MID]) * math.sin(th)
    v_c = math.sqrt(v0 ** 2 + 2 * G * drop)
    assert c["collision_disc"][0] == MID + 2
    assert math.hypot(c["collision_vx_before"][0], 0) == pytest.approx(
        v_c * math.sin(PHI_C), rel=1e-12)
    hit = lambda t, u: u[0] - (PHI_C - th)                      # noqa: E731
    hit.terminal = True
    sol = solve_ivp(lambda t, u: [u[1], -G / R * math.cos(u[0])], (0, 1),
                    [math.pi / 2 - th, -v0 / R], method="DOP853", rtol=1e-13, atol=1e-14,
                    events=hit)
    assert c["collision_t"][0] == pytest.approx(sol.t_events[0][0], rel=1e-10)


# ---------------------------------------------------------------------------------------------
# the paper's algorithm on a slope
# ---------------------------------------------------------------------------------------------
def test_paper_algorithm_converges_to_the_event_solution_on_a_slope():
    """2°, β 0.9: the paper's time-stepped method approaches the exact solution at first order
    (the positions at t = 2 s)."""
    cfg = {"surface": {"slope": 2.0}, "contact": {"damping": 0.9}, "start": {"vx": 0.5},
           "solver": {"method": "event", "t_max": 2.5, "output_every": 1e-3}}
    ref = bumpsim.simulate(bumpsim.load_scene(cfg))
    k = int(np.searchsorted(ref.samples["time"], 2.0))
    errs = {}
    for dt in (1e-4, 1e-5, 1e-6):
        c = {**cfg, "solver": {**cfg["solver"], "method": "paper", "paper_dt": dt}}
        tp = bumpsim.simulate(bumpsim.load_scene(c))
        assert tp.status == "t_max" and tp.samples["time"][k] == ref.samples["time"][k]
        errs[dt] = abs(tp.samples["x"][k] - ref.samples["x"][k])
    assert errs[1e-4] > errs[1e-5] > errs[1e-6]
    assert errs[1e-6] < 5e-5
    order = math.log10(errs[1e-5] / errs[1e-6])
    assert 0.7 < order < 1.5, (errs, order)


def test_paper_mirror_symmetry_and_energy_on_a_slope():
    """The mirrored run on a row symmetric about x = 0. The paper's method takes discontinuous
    slide/fly decisions at O(Δt) resolution, which amplify round-off (docs/rigid.md,
    "Sensitivity"): the mirror holds to ~5e-9 m, far below its discretisation error (~1e-4 m
    here), not to round-off as the event solver's does."""
    bx = 2 * RB * (np.arange(N) - MID)            # exactly symmetric: x_{-k} = -x_k

    def run(slope, v0):
        return paper.solve_paper(bx, BR, R_BODY, MASS, np.full(N, kawaguchi(0.5)), 0.0,
                                 R_BODY + RB, v0, 0.0, G, 2.0, 1e-5, 1e-3, slope=slope)
    a, b = run(3.0, 0.4), run(-3.0, -0.4)
    xc = 0.0
    assert a.status == b.status == "t_max"
    np.testing.assert_allclose(b.samples["x"], -a.samples["x"], rtol=0, atol=1e-7)
    e_t = e_total(a)
    assert np.max(np.abs(e_t - e_t[0])) <= 1e-6 * np.max(a.samples["E_k"])
    assert a.samples["x"][-1] - xc > 1.0                           # down the slope


def test_rigid_solvers_refuse_a_slope_out_of_range():
    for fn in (lambda: run_event(90.0, 0.1, 0.5),
               lambda: paper.solve_paper(BX, BR, R_BODY, MASS, 0.5, BX[0], R_BODY + RB, 0.1, 0,
                                         G, 1.0, 1e-4, 1e-3, slope=-95.0)):
        with pytest.raises(ValueError, match="slope"):
            fn()
