"""Steady motion on a uniform inclined row as the fixed point of the pitch map (issue 12.2,
SPEC §9.1): :func:`bumpsim.solvers.pitch_map.steady_state`.

Checked against the closed form of the e = 0 orbit (a slide from corner to corner: the corner
impact keeps the fraction cos²(2φ_c) of the kinetic energy, the pitch adds m g P sin θ, so
v*² = 2 g P sin θ / sin²(2φ_c), the map's multiplier is cos²(2φ_c), and the period is the
pendulum's time from corner to corner, by quadrature), against a long event run (its
pitch-synchronous v̄ converges to the fixed point's), and on the cases without a steady state.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad

import bumpsim
from bumpsim.solvers import event, pitch_map

G = 9.81
RB = 0.05
R_BODY = 0.3
R = R_BODY + RB
PITCH = 2 * RB
PHI_C = math.acos(RB / R)
MASS = 2000.0 * math.pi * R_BODY ** 2


def kawaguchi(beta):
    return math.exp(-beta * math.pi / math.sqrt(1.0 - beta * beta))


@pytest.mark.parametrize("slope", [2.0, 5.0, -3.0])
def test_fixed_point_of_the_inelastic_orbit_is_the_closed_form(slope):
    th = math.radians(abs(slope))
    ss = pitch_map.steady_state(RB, 0.0, R_BODY, 0.0, slope)
    assert ss is not None and ss.pitches == 1 and ss.stable
    c2 = math.cos(2 * PHI_C) ** 2
    v_star = math.sqrt(2 * G * PITCH * math.sin(th) / (1 - c2))
    assert math.hypot(ss.vx, ss.vy) == pytest.approx(v_star, rel=1e-10)
    # arrival at the corner, along the tangent of the arc it slid down
    phi_arrive = math.pi - PHI_C if slope > 0 else PHI_C
    assert ss.phi == pytest.approx(phi_arrive, abs=1e-12)
    assert ss.multiplier == pytest.approx(c2, rel=1e-5)
    # period: the pendulum (tilted vertical) from the corner impact to the next corner
    psi0, psi1 = math.pi - PHI_C - th, PHI_C - th
    S = math.sin(psi0) + c2 * v_star ** 2 / (2 * G * R)
    assert 3 * math.sin(psi1) - 2 * S > 0                     # no detachment on the way
    T = quad(lambda p: 1 / math.sqrt(2 * G * (S - math.sin(p)) / R), psi1, psi0,
             epsabs=0, epsrel=1e-13)[0]
    assert ss.period == pytest.approx(T, rel=1e-10)
    assert ss.v_mean == pytest.approx(math.copysign(PITCH / T, slope), rel=1e-10)


def test_a_long_run_converges_to_the_fixed_point():
    """2°, β = 0.9 (e = 0.0015): the run's v̄ between first touches of new discs, over its last
    20 pitches, equals the fixed point's; and the fixed point is approached geometrically (the
    deviation after n pitches shrinks by the multiplier per pitch)."""
    e = kawaguchi(0.9)
    ss = pitch_map.steady_state(RB, 0.0, R_BODY, e, 2.0, v0=0.5)
    assert ss is not None and ss.stable and 0.9 < ss.multiplier < 0.93
    n = 420
    bx = RB + PITCH * np.arange(n)
    tr = event.solve_event(bx, np.full(n, RB), R_BODY, MASS, np.full(n, e), bx[10], R, 0.5, 0.0,
                           G, 200.0, 1e-2, slope=2.0)
    t, x = tr.collisions["collision_t"], tr.collisions["collision_x"]
    assert len(t) > 400
    v_run = (x[-2] - x[-22]) / (t[-2] - t[-22])
    assert v_run == pytest.approx(ss.v_mean, rel=1e-9)
    dev = np.abs(np.diff(x[:-1]) / np.diff(t[:-1]) - ss.v_mean)
    assert dev[100] > dev[300] and dev[300] < 1e-8 * ss.v_mean


def test_mirrored_slope_gives_the_mirrored_orbit():
    a = pitch_map.steady_state(RB, 0.0, R_BODY, kawaguchi(0.9), 3.0)
    b = pitch_map.steady_state(RB, 0.0, R_BODY, kawaguchi(0.9), -3.0)
    assert b.v_mean == pytest.approx(-a.v_mean, rel=1e-12)
    assert b.period == pytest.approx(a.period, rel=1e-12)
    assert b.phi == pytest.approx(math.pi - a.phi, abs=1e-12)


def test_no_steady_state_when_trapped_or_accelerating():
    e = kawaguchi(0.9)
    assert pitch_map.steady_state(RB, 0.0, R_BODY, e, 0.1, v0=0.05) is None     # trapped
    assert pitch_map.steady_state(RB, 0.0, R_BODY, e, 9.0) is None              # accelerates
    with pytest.raises(ValueError, match="slope"):
        pitch_map.steady_state(RB, 0.0, R_BODY, e, 0.0)


def test_gaps_and_the_scene_entry():
    """A row with gaps (η = 0.4): the fixed point exists and the scene-level entry (a uniform
    sloped scene, event solver) reports it as the run's v̄."""
    cfg = {"surface": {"slope": 3.0, "gap_ratio": 0.4}, "contact": {"damping": 0.9},
           "solver": {"method": "event"}}
    sc = bumpsim.load_scene(cfg)
    ss = pitch_map.steady_state_of_scene(sc)
    direct = pitch_map.steady_state(RB, 0.4 * RB, R_BODY, kawaguchi(0.9), 3.0, v0=0.5)
    assert ss is not None and ss.pitch == pytest.approx(0.12, rel=1e-12)
    assert ss.v_mean == pytest.approx(direct.v_mean, rel=1e-12)
    ds = bumpsim.run(cfg)
    assert ds.attrs["v_bar_fixed_point"] == ss.v_mean
    assert ds.attrs["v_bar"] == ss.v_mean and ds.attrs["regime"] == "steady"
    # not for rows that are not uniform, nor for level lines
    assert pitch_map.steady_state_of_scene(bumpsim.load_scene(
        {"surface": {"kind": "mixed", "count": 80, "slope": 3.0},
         "start": {"disc": 21, "disc_policy": "next_on_envelope"},
         "solver": {"method": "event"}})) is None
    assert pitch_map.steady_state_of_scene(bumpsim.load_scene(
        {"solver": {"method": "event"}})) is None
