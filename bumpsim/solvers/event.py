"""Exact event-driven rigid-body solver (SPEC §3 ``event``, §9.1 slopes; paper §2.3): the
reference.

Bodies are rigid and frictionless: the centre of the moving disc lives on the centroid profile
(:class:`bumpsim.solvers.profile.CentroidProfile`). Phases: flight (parabola), sliding on an arc
(energy conserved, contact force ``N = m(g sin ψ - v²/R_j) ≥ 0``), impact (normal velocity
``v_n -> -e_j v_n``, tangential kept, eq. 20), rest (inelastic collapse in a trough).

:func:`solve_event` is a pure function ``arrays -> Trajectory`` (no scene knowledge): it builds
the profile's arrays and calls the compiled event loop
(:func:`bumpsim.solvers.event_kernel.event_kernel`; flight and contacts in
:mod:`~bumpsim.solvers.flight`, slides in :mod:`~bumpsim.solvers.arc`). Flight in closed form,
contact times from the parabola-circle quartic (isolated by its derivative chain and polished to
round-off), sliding in closed form (the frictionless arc is a pendulum: times are incomplete
elliptic integrals, positions Jacobi amplitudes); all event *states* (corner, detachment,
turning angles) are algebraic, so the event sequence does not depend on any tolerance.

Angles: ``φ`` (``γ`` in the paper) is the angle of the centre line from +x, anticlockwise
positive (eq. 17); on a slope θ the pendulum angle is ``ψ = φ - θ``. Indices are 0-based
inside, 1-based in every reported disc number. See ``docs/rigid.md`` for the method, the rest
rule and the validation tables.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..trajectory import (COLLISION_FIELDS, IMPACT_FIELDS, OFF_SUBSTRATE, REST, SAMPLE_FIELDS,
                          STATUS_NAMES, T_MAX, Trajectory)
from . import kernels
from .profile import CentroidProfile
from .setup import line_gravity

#: the event kernel's stop codes (:mod:`.event_kernel` ``STOP_*``, the same values: tested),
#: here so that a run through the ahead-of-time module imports neither that module nor numba
STOP_NONE, STOP_EVENT_CAP, STOP_NON_FINITE, STOP_CREST_EQUILIBRIUM, STOP_BELOW_BASE = 0, 1, 2, 3, 4
STOP_NEW_DISC = 5


def tilted_troughs(prof: CentroidProfile, slope_rad: float):
    """Trough flags and basins of the profile's corners on a line inclined by ``slope_rad``
    (SPEC §9.1).

    The potential along the profile is ``U = -m g·p``; on arc ``k`` its maximum (the *tilted
    crest*) is at ``φ = π/2 + θ``, i.e. ``x = x_k - R_k sin θ``. Every corner is a concave kink,
    so it is a trough (a local minimum of U) exactly when it lies between the tilted crests of
    its two arcs; its basin is the x-interval between them. On a steep slope a corner whose
    down-slope arc has its crest beyond the corner is no trough (the body cannot rest there).
    θ = 0 gives the horizontal troughs (``x_left_disc < x_c < x_right_disc``) bitwise. (The
    tilted crests are those of :func:`bumpsim.solvers.profile.crest_points`, the DEM kernels'
    rest test, here per envelope arc.)
    """
    crest = prof.base_x[prof.disc] - prof.reach[prof.disc] * math.sin(slope_rad)
    lo, hi = crest[:-1].copy(), crest[1:].copy()
    trough = (lo < prof.corner_x) & (prof.corner_x < hi)
    return trough, lo, hi


def kernel_arrays(prof: CentroidProfile, restitution, slope_rad: float) -> tuple:
    """The per-arc arrays of :func:`event_kernel` (its first 14 arguments) for ``prof``."""
    e_arr = np.broadcast_to(np.asarray(restitution, dtype=np.float64), prof.base_x.shape)
    trough, basin_lo, basin_hi = tilted_troughs(prof, slope_rad)
    d = prof.disc
    return (prof.base_x[d].copy(), prof.reach[d].copy(), np.ascontiguousarray(e_arr[d]),
            d.copy(), prof.xr.copy(), prof.phi_lo.copy(), prof.phi_hi.copy(),
            prof.corner_x.copy(), prof.corner_y.copy(), trough, basin_lo, basin_hi,
            prof.x_lo, prof.x_hi)


def solve_event(base_x, base_r, body_radius, mass, restitution, x0, y0, vx0, vy0, gravity,
                t_max, output_every, rest_speed=1e-4, *, max_events=1_000_000,
                slope=0.0) -> Trajectory:
    """Exact event-driven rigid-body solution (SPEC §3 ``event``; the reference).

    Parameters
    ----------
    base_x, base_r : base-disc centres ``(x_j, 0)`` (strictly increasing) and radii (m).
    body_radius, mass : moving disc (m, kg). Results other than energies do not depend on mass.
    restitution : float array, normal restitution ``e_j`` of an impact on base disc ``j``.
    x0, y0, vx0, vy0 : initial state. On a circle of the envelope (e.g. the crest of a disc) the
        disc slides if ``N = m(g sin ψ - v²/R) >= 0`` and ``v·n = 0``, else it flies.
    gravity : g (m/s²). t_max : s. output_every : sample spacing (s of simulated time).
    rest_speed : rest rule (m/s): the run ends at rest at a trough's corner when the energy of the
        body above the corner, ``E_k + U - U_c``, is below ``m rest_speed²/2`` (the remainder of
        the inelastic collapse is booked in ``E_beta``). Bounce sequences are cut when the
        outgoing normal speed falls below ``1e-3 rest_speed`` (the disc then slides; the
        dropped normal energy is booked in ``E_beta``).
    max_events : cap against Zeno sequences (status ``unstable``, ``stop_reason`` says why).
    slope : inclination θ of the line in degrees (SPEC §9.1), ``|θ| < 90``: gravity
        ``g (sin θ, -cos θ)`` in the line frame, ``U = m g [(y - y0) cos θ - (x - x0) sin θ]``.
        θ = 0 is bitwise the horizontal line.

    Returns
    -------
    Trajectory (``steps`` = number of events; ``wall_seconds`` = time in the compiled kernel,
    as for the DEM). ``extra_attrs``: ``x_first_turn`` (x of the first turning point while
    sliding, NaN if none), ``t_stop``, ``stop_reason``, ``n_bounce_cuts``.
    """
    prof = CentroidProfile(base_x, base_r, body_radius)
    g = float(gravity)
    if g <= 0:
        raise ValueError("gravity must be positive (along -y)")
    gx, gy = line_gravity(g, slope)
    e_arr = np.broadcast_to(np.asarray(restitution, dtype=np.float64), prof.base_x.shape)
    if np.any(e_arr < 0) or np.any(e_arr > 1):
        raise ValueError("restitution must lie in [0, 1]")
    if not (output_every > 0 and t_max >= 0):
        raise ValueError("output_every must be > 0 and t_max >= 0")
    bx, reach = prof.base_x, prof.reach
    x, y = float(x0), float(y0)
    i0 = prof.arc_at(x)
    k0 = prof.disc[i0]
    d0 = math.hypot(x - bx[k0], y)
    if d0 < reach[k0] * (1.0 - 1e-9):
        raise ValueError("the initial position lies inside the substrate (below the centroid "
                         "profile)")
    if x < prof.x_lo or x > prof.x_hi:
        raise ValueError("the initial position is not above the substrate [x_1, x_N]")
    start_arc = -1
    if d0 <= reach[k0] * (1.0 + 1e-9):
        x, y = bx[k0] + (x - bx[k0]) * reach[k0] / d0, y * reach[k0] / d0   # onto the circle
        start_arc = i0
    arrays = kernel_arrays(prof, e_arr, math.radians(float(slope)))
    wall0 = time.perf_counter()
    (samp, colls, imps, status, events, stop, x_turn, t_stop, n_cuts, _) = kernels.event_kernel(
        *arrays, float(mass), gx, gy, x, y, float(vx0), float(vy0), int(start_arc),
        float(t_max), float(output_every), float(rest_speed), int(max_events),
        0)   # stop_dir 0 (no pitch-map stop) passed, not left to its default: the pitch map's
             # calls have the same argument types, so numba compiles one specialization, not two
    wall = time.perf_counter() - wall0
    status = int(status)
    reason = {STOP_EVENT_CAP: f"event cap ({max_events}) reached",
              STOP_NON_FINITE: "non-finite state",
              STOP_CREST_EQUILIBRIUM: "equilibrium on a crest",
              STOP_BELOW_BASE: "fell below the base line"}.get(int(stop), "")
    if not reason:
        reason = {REST: "rest rule met in a trough", T_MAX: "t_max reached",
                  OFF_SUBSTRATE: "the centre left [x_1, x_N]"}.get(status, "")
    samples = {name: np.ascontiguousarray(samp[:, k]) for k, name in enumerate(SAMPLE_FIELDS)}
    collisions = {name: colls[:, k].copy() for k, name in enumerate(COLLISION_FIELDS)}
    collisions["collision_disc"] = collisions["collision_disc"].astype(np.int64)
    impacts = {name: imps[:, k].copy() for k, name in enumerate(IMPACT_FIELDS)}
    impacts["impact_disc"] = impacts["impact_disc"].astype(np.int64)
    return Trajectory(
        samples=samples, collisions=collisions, impacts=impacts, status=STATUS_NAMES[status],
        steps=int(events), wall_seconds=wall,
        extra_attrs={"x_first_turn": float(x_turn), "n_bounce_cuts": int(n_cuts),
                     "stop_reason": reason, "t_stop": float(t_stop)},
    )
