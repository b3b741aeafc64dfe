"""Rigid-body model (SPEC §3, paper §2.3): exact event solver and the paper's algorithm.

Geometry of the paper's validation (§3): uniform touching row r̄ = 0.05 m, 200 discs,
x_j = r̄ + 2 r̄ (j - 1); body r = 0.3 m, ρ = 2000 kg/m³, started on the crest of disc 1.
"""
import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from bumpsim.solvers import arc, event as ev, flight, paper as pp, profile
from bumpsim.trajectory import COLLISION_FIELDS, IMPACT_FIELDS, SAMPLE_FIELDS

G = 9.81
RB = 0.05
N_DISCS = 200
BX = RB + 2 * RB * np.arange(N_DISCS)
BR = np.full(N_DISCS, RB)
R_BODY = 0.3
MASS = 2000.0 * math.pi * R_BODY ** 2
REACH = R_BODY + RB
X0, Y0 = BX[0], R_BODY + RB
PHI_C = math.acos(RB / REACH)              # corner angle on the left arc of a trough
Y_C = REACH * math.sin(PHI_C)


def kawaguchi(beta):
    return math.exp(-beta * math.pi / math.sqrt(1.0 - beta * beta))


def event(beta=0.5, v0=0.5, t_max=60.0, mass=MASS, e=None, every=1e-3, **kw):
    e = kawaguchi(beta) if e is None else e
    return ev.solve_event(BX, BR, R_BODY, mass, np.full(N_DISCS, e), X0, Y0, v0, 0.0, G,
                             t_max, every, **kw)


def paper(beta=0.5, v0=0.5, dt=1e-4, t_max=60.0, **kw):
    return pp.solve_paper(BX, BR, R_BODY, MASS, np.full(N_DISCS, kawaguchi(beta)), X0, Y0,
                             v0, 0.0, G, t_max, dt, 1e-3, **kw)


def e_total(tr):
    s = tr.samples
    return s["E_k"] + s["E_s"] + s["U"] + s["E_beta"]


def rest_trough(tr):
    return int(np.searchsorted(BX, tr.samples["x"][-1], side="right"))   # 1-based k


# ---------------------------------------------------------------------------------------------
# building blocks
# ---------------------------------------------------------------------------------------------
def test_profile_of_uniform_row():
    p = profile.CentroidProfile(BX, BR, R_BODY)
    assert p.n_arcs == N_DISCS and len(p.hidden_discs()) == 0
    np.testing.assert_allclose(p.corner_x, BX[:-1] + RB, rtol=0, atol=1e-14)
    np.testing.assert_allclose(p.corner_y, Y_C, rtol=4e-15)
    assert p.trough.all()
    # SPEC §4: uniform collision angle pi - arccos(r̄(1 + 0.5η)/(r + r̄)), here η = 0
    np.testing.assert_allclose(p.phi_hi[1:], math.pi - PHI_C, rtol=1e-14)
    np.testing.assert_allclose(p.phi_lo[:-1], PHI_C, rtol=1e-14)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize("S, phi_a, phi_b", [(1.05, 1.2, 2.0), (1.3, 0.3, 1.7),
                                             (1.0 + 1e-9, 1.0, 2.0), (0.98, 0.5, 1.0)])
def test_arc_time_is_the_quadrature_of_the_pendulum(S, phi_a, phi_b):
    R = REACH
    if S < 1:
        phi_b = math.asin(S)                       # the turning point
    f = lambda p: 1.0 / math.sqrt(2 * G * (S - math.sin(p)) / R)   # noqa: E731
    ref = quad(f, phi_a, phi_b, epsabs=0, epsrel=1e-13, limit=200)[0]
    got = arc.arc_time(phi_a, phi_b, S, R, G, S < 1)
    assert got == pytest.approx(ref, rel=1e-9)


@pytest.mark.parametrize("phi0, phid0", [(math.pi / 2, -1.2), (2.0, -0.5), (1.2, 0.8),
                                         (1.0, -2.0), (1.9, 1.0)])
def test_arc_closed_form_matches_a_tight_ode_integration(phi0, phid0):
    R = REACH
    S = math.sin(phi0) + R * phid0 ** 2 / (2 * G)
    sig = math.copysign(1.0, phid0)
    kind, phe = arc.arc_next(phi0, sig, S, 0.05, math.pi - 0.05)
    T = arc.arc_time(phi0, phe, S, R, G, kind == arc.ARC_TURN)
    ts = np.linspace(0, T, 41)
    sol = solve_ivp(lambda t, u: [u[1], -G / R * math.cos(u[0])], (0, T), [phi0, phid0],
                    method="DOP853", rtol=1e-13, atol=1e-14, t_eval=ts)
    got = np.array([arc.arc_psi(phi0, S, sig, R, G, t) for t in ts])
    np.testing.assert_allclose(got, sol.y[0], rtol=0, atol=2e-9)
    # the event angle is where the ODE arrives at time T
    assert sol.y[0][-1] == pytest.approx(phe, abs=2e-9)


def test_first_sign_change_of_polynomials():
    rng = np.random.default_rng(7)
    for _ in range(300):
        roots = np.sort(rng.uniform(-1, 3, 4))
        a = np.poly(roots)[::-1].copy()                  # ascending coefficients
        if a[4] < 0:
            a = -a
        T = 2.5
        inside = roots[(roots > 0) & (roots < T)]
        want = inside[0] if len(inside) else np.inf
        got = flight.first_sign_change(a, 4, T)
        if np.isfinite(want):
            assert got == pytest.approx(want, rel=1e-10, abs=1e-12)
        else:
            assert not np.isfinite(got)
    # a grazing double root (no crossing) is not a contact; a tiny root is found
    a = np.poly([0.5, 0.5, 2.0, 3.0])[::-1].copy()
    assert flight.first_sign_change(a, 4, 1.0) == np.inf
    a = np.poly([1e-9, 2.0, 3.0])[::-1].copy()
    assert flight.first_sign_change(a, 3, 1.0) == pytest.approx(1e-9, rel=1e-9)


# ---------------------------------------------------------------------------------------------
# physics invariants of the event solver
# ---------------------------------------------------------------------------------------------
def test_trajectory_is_complete_and_finite():
    tr = event(beta=0.5, v0=0.5)
    for group, names in ((tr.samples, SAMPLE_FIELDS), (tr.collisions, COLLISION_FIELDS),
                         (tr.impacts, IMPACT_FIELDS)):
        for n in names:
            assert np.isfinite(np.asarray(group[n], dtype=float)).all(), n
    s = tr.samples
    assert s["time"][0] == 0 and s["x"][0] == X0 and s["y"][0] == Y0
    assert np.all(np.diff(s["time"]) > 0)
    assert (np.diff(s["E_beta"]) >= 0).all() and (tr.impacts["impact_vn"] > 0).all()
    assert (s["omega"] == 0).all() and (s["E_s"] == 0).all()
    # resting on two arcs: the contact force carries the weight
    assert s["contact_force_y"][-1] == pytest.approx(MASS * G)


@pytest.mark.parametrize("v0", [0.5, 1.0])
def test_elastic_run_conserves_energy(v0):
    tr = event(e=1.0, v0=v0, t_max=4.0)
    assert tr.status == "t_max"
    e_t = e_total(tr)
    e0 = 0.5 * MASS * v0 ** 2
    assert np.max(np.abs(e_t - e_t[0])) / e0 <= 1e-12
    assert tr.samples["E_beta"][-1] <= 1e-12 * e0
    assert len(tr.impacts["impact_t"]) > 10


def test_results_do_not_depend_on_the_mass():
    a, b = event(beta=0.5, mass=MASS), event(beta=0.5, mass=7.3 * MASS)
    assert a.status == b.status == "rest"
    np.testing.assert_array_equal(a.samples["x"], b.samples["x"])
    np.testing.assert_array_equal(a.impacts["impact_t"], b.impacts["impact_t"])
    assert rest_trough(a) == rest_trough(b)
    np.testing.assert_allclose(b.samples["E_beta"], 7.3 * a.samples["E_beta"], rtol=1e-12,
                               atol=1e-12 * MASS)


def test_slide_from_crest_reaches_the_corner_with_the_energy_speed():
    v0 = 0.5
    tr = event(beta=0.9, v0=v0, t_max=0.5)
    c = tr.collisions
    assert c["collision_disc"][0] == 2
    v_c = math.sqrt(v0 ** 2 + 2 * G * (Y0 - Y_C))          # energy conservation on arc 1
    assert c["collision_vx_before"][0] == pytest.approx(v_c * math.sin(PHI_C), rel=1e-12)
    assert c["collision_E_m"][0] == pytest.approx(0.5 * MASS * v0 ** 2, rel=1e-12)
    assert c["collision_angle"][0] == pytest.approx(math.pi - PHI_C, rel=1e-13)
    # normal approach speed on arc 2 at the corner: v sin(2 φ_c)
    assert tr.impacts["impact_vn"][0] == pytest.approx(v_c * math.sin(2 * PHI_C), rel=1e-12)
    # arrival time = the pendulum ODE integrated tightly from the crest to the corner angle
    hit = lambda t, u: u[0] - PHI_C                          # noqa: E731
    hit.terminal = True
    sol = solve_ivp(lambda t, u: [u[1], -G / REACH * math.cos(u[0])], (0, 1),
                    [math.pi / 2, -v0 / REACH], method="DOP853", rtol=1e-13, atol=1e-14,
                    events=hit)
    assert c["collision_t"][0] == pytest.approx(sol.t_events[0][0], rel=1e-10)


def test_detachment_where_centripetal_demand_equals_gravity():
    """v0 = 1.84: the disc leaves arc 1 where v²/R = g sin φ, before the corner, and flies."""
    v0 = 1.84
    R = REACH
    sin_d = (v0 ** 2 + 2 * G * R) / (3 * G * R)               # energy + N = 0
    phi_d = math.asin(sin_d)
    assert phi_d > PHI_C                                       # detaches before the corner

    def normal_force(t, u):
        return G * math.sin(u[0]) - R * u[1] ** 2
    normal_force.terminal = True
    sol = solve_ivp(lambda t, u: [u[1], -G / R * math.cos(u[0])], (0, 1),
                    [math.pi / 2, -v0 / R], method="DOP853", rtol=1e-13, atol=1e-14,
                    events=normal_force)
    t_d, (phi_ivp, _) = sol.t_events[0][0], sol.y_events[0][0]
    assert phi_ivp == pytest.approx(phi_d, abs=1e-10)
    # independent flight from the detachment point to the first contact (brute force)
    px, py = X0 + R * math.cos(phi_d), R * math.sin(phi_d)
    v = math.sqrt(G * R * sin_d)
    vx, vy = v * sin_d, -v * math.cos(phi_d)

    def gap(t, k):
        x, y = px + vx * t, py + vy * t - 0.5 * G * t * t
        return math.hypot(x - BX[k], y) - R
    best = (np.inf, -1)
    for k in range(1, 6):
        ts = np.linspace(1e-9, 0.5, 20001)
        gs = np.array([gap(t, k) for t in ts])
        idx = np.flatnonzero((gs[:-1] > 0) & (gs[1:] <= 0))
        if len(idx):
            tk = brentq(gap, ts[idx[0]], ts[idx[0] + 1], args=(k,), xtol=1e-15, rtol=1e-15)
            best = min(best, (tk, k))
    t_f, k = best
    tr = event(beta=0.9, v0=v0, t_max=t_d + t_f + 1e-3)
    imp = tr.impacts
    assert imp["impact_disc"][0] == k + 1
    assert imp["impact_t"][0] == pytest.approx(t_d + t_f, rel=1e-10)
    assert imp["impact_x"][0] == pytest.approx(px + vx * t_f, rel=1e-10)
    # sliding samples before t_d carry N >= 0, flight samples after carry none
    s = tr.samples
    before, after = s["time"] < t_d - 1e-6, (s["time"] > t_d + 1e-6) & (s["time"] < t_d + t_f)
    assert (s["contact_force_y"][before] > 0).all() and (s["contact_force_y"][after] == 0).all()


def test_a_flight_reversed_in_time_retraces_itself():
    x0, y0, vx0, vy0 = BX[3] + 0.02, 0.5, 0.7, 0.4
    fwd = ev.solve_event(BX, BR, R_BODY, MASS, np.full(N_DISCS, 0.5), x0, y0, vx0, vy0, G,
                            2.0, 1e-3)
    t1, x1, k = fwd.impacts["impact_t"][0], fwd.impacts["impact_x"][0], \
        fwd.impacts["impact_disc"][0] - 1
    y1 = math.sqrt(REACH ** 2 - (x1 - BX[k]) ** 2)
    back = ev.solve_event(BX, BR, R_BODY, MASS, np.full(N_DISCS, 0.5), x1, y1, -vx0,
                             -(vy0 - G * t1), G, t1, 1e-3)
    assert back.status == "t_max" and len(back.impacts["impact_t"]) == 0
    s = back.samples
    assert s["time"][-1] == t1
    np.testing.assert_allclose([s["x"][-1], s["y"][-1], s["vx"][-1], s["vy"][-1]],
                               [x0, y0, -vx0, -vy0], rtol=1e-12, atol=1e-13)


def test_start_at_rest_on_a_crest_stays_and_left_start_leaves():
    tr = event(v0=0.0, t_max=2.0)
    assert tr.status == "t_max" and np.allclose(tr.samples["x"], X0, rtol=0, atol=1e-15)
    tr = event(v0=-0.3, t_max=2.0)
    assert tr.status == "off_substrate"
    short = ev.solve_event(BX[:6], BR[:6], R_BODY, MASS, np.full(6, 0.5), X0, Y0, 3.5, 0.0,
                              G, 5.0, 1e-3)
    assert short.status == "off_substrate" and short.samples["x"][-1] == BX[5]


def test_event_cap_gives_a_clear_status():
    tr = event(beta=0.1, max_events=50)
    assert tr.status == "unstable" and "event cap" in tr.extra_attrs["stop_reason"]


# ---------------------------------------------------------------------------------------------
# paper validation (Figs. 7-8): v0 = 0.5, rest in the trough between discs 19 and 20
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("beta", [0.1, 0.5, 0.9])
def test_validation_rest_trough_matches_the_paper(beta):
    tr = event(beta=beta, v0=0.5)
    assert tr.status == "rest"
    x_end = tr.samples["x"][-1]
    assert BX[18] <= x_end < BX[19]                        # between base discs 19 and 20
    assert rest_trough(tr) == 19
    assert x_end - X0 == pytest.approx(1.85, abs=1e-12)    # the corner x_19 + r̄
    np.testing.assert_array_equal(tr.collisions["collision_disc"], np.arange(2, 21))
    # the first turning point lies on the up-slope of disc 20
    assert BX[18] + RB < tr.extra_attrs["x_first_turn"] < BX[19]
    e_t = e_total(tr)
    assert np.max(np.abs(e_t - e_t[0])) <= 1e-12 * 0.5 * MASS * 0.25


# ---------------------------------------------------------------------------------------------
# the paper's algorithm
# ---------------------------------------------------------------------------------------------
def test_paper_algorithm_converges_to_the_event_solution():
    """The paper's flowchart ends at v_x = 0, i.e. at the first turning point; its S_stop is
    compared with the event solver's first turning point (a continuous quantity; the trough
    corner itself is discrete)."""
    ref = event(beta=0.5, v0=0.5).extra_attrs["x_first_turn"]
    errs = {}
    for dt in (1e-3, 1e-4, 1e-5):
        tr = paper(beta=0.5, dt=dt)
        assert tr.status == "rest"
        errs[dt] = abs(tr.samples["x"][-1] - ref)
    assert errs[1e-3] > errs[1e-4] > errs[1e-5]
    assert errs[1e-5] < 3e-4
    order = math.log10(errs[1e-4] / errs[1e-5])
    assert 0.7 < order < 1.5, (errs, order)                # first order
    fine = paper(beta=0.5, dt=1e-5)
    assert rest_trough(fine) == 19
    np.testing.assert_array_equal(fine.collisions["collision_disc"], np.arange(2, 21))


@pytest.mark.parametrize("beta", [0.5, 0.9])
def test_paper_algorithm_at_its_dt_stops_between_discs_19_and_20(beta):
    tr = paper(beta=beta, dt=1e-4)
    assert tr.status == "rest" and rest_trough(tr) == 19
    e_t = e_total(tr)
    assert np.max(np.abs(e_t - e_t[0])) / (0.5 * MASS * 0.25) < 1e-6
    assert tr.samples["vx"][-1] == 0.0


# ---------------------------------------------------------------------------------------------
# irregular rows: a small disc wholly below its neighbours' envelope (§4.6)
# ---------------------------------------------------------------------------------------------
def mixed_row(seed=3, n=80):
    rng = np.random.default_rng(seed)
    r = np.clip(rng.normal(0.04, 0.01, n), 0.006, None)
    gap = np.clip(rng.normal(0.02, 0.0065, n - 1), 0.0, None)
    r[30], gap[29], gap[30] = 0.008, 0.0, 0.0        # a tiny disc between two larger ones
    r[29], r[31] = 0.05, 0.05
    x = np.empty(n)
    x[0] = r[0]
    for j in range(1, n):
        x[j] = x[j - 1] + r[j - 1] + gap[j - 1] + r[j]
    return x, r


def test_irregular_row_never_touches_a_hidden_disc_and_terminates():
    x, r = mixed_row()
    prof = profile.CentroidProfile(x, r, R_BODY)
    hidden = prof.hidden_discs()
    assert 30 in hidden
    a = int(np.flatnonzero(prof.disc == 29)[0])
    assert prof.disc[a + 1] == 31                     # corner formed by non-adjacent discs
    start = 20
    assert prof.arc_of_disc[start] >= 0
    e = np.full(len(x), kawaguchi(0.9))
    for v0 in (0.5, 1.0, 2.0):
        tr = ev.solve_event(x, r, R_BODY, MASS, e, x[start], R_BODY + r[start], v0, 0.0, G,
                               60.0, 2e-4)
        assert tr.status in ("rest", "off_substrate"), tr.extra_attrs
        touched = set(tr.impacts["impact_disc"] - 1)
        assert not touched & set(hidden)
        e_t = e_total(tr)
        assert np.max(np.abs(e_t - e_t[0])) <= 1e-11 * 0.5 * MASS * v0 ** 2
        assert np.isfinite(tr.samples["x"]).all()
        s = tr.samples                                # never below the centroid profile
        assert (s["y"] >= prof.height(s["x"]) - 1e-12).all()
        tp = pp.solve_paper(x, r, R_BODY, MASS, e, x[start], R_BODY + r[start], v0, 0.0,
                               G, 60.0, 1e-4, 1e-3)
        assert tp.status in ("rest", "off_substrate")
        assert not set(tp.impacts["impact_disc"] - 1) & set(hidden)


def test_profile_rejects_a_gap_the_body_falls_through():
    with pytest.raises(ValueError, match="base line"):
        profile.CentroidProfile(np.array([0.05, 0.8]), np.array([0.05, 0.05]), R_BODY)
