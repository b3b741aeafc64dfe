"""Compiled kernel of the exact event-driven rigid-body solver (SPEC §3 ``event``, §9.1 slopes;
paper §2.3). The whole event loop runs in numba: no Python per event.

A rigid frictionless disc moves over fixed base discs; its centre lives on the *centroid
profile*, the upper envelope of the circles ``R_j = r + r_j`` about ``(x_j, 0)`` (the profile's
arcs, corners and trough flags are built outside and passed in as arrays over envelope arcs). Gravity is a vector ``(g_x, g_y)`` in the line frame:
``g (sin θ, -cos θ)`` on a line inclined by θ (SPEC §9.1; θ = 0 is the paper's horizontal line,
and every expression below reduces to the horizontal one *bitwise* when ``g_x = 0``).

Phases (SPEC §3):

* **flight**: the parabola ``p(t) = p0 + v t + g t²/2`` in closed form; the next contact is the
  earliest sign change (+ -> -) of the quartic ``|p(t) - c_k|² - R_k²`` over the envelope
  circles the flight can reach, isolated by its derivative chain and polished to round-off
  (:mod:`bumpsim.solvers.flight`);
* **slide** on arc ``k``: with ``ψ = φ - θ`` (the centre-line angle measured from the tilted
  horizontal) the motion is the pendulum ``ψ'' = -(g/R) cos ψ``, invariant
  ``S = sin ψ + R ψ'²/(2g)``, ``v² = 2gR(S - sin ψ)``, normal force ``N = mg(3 sin ψ - 2S)``.
  Event angles are algebraic (turning point ``sin ψ = S``, detachment ``sin ψ = 2S/3``, the
  arc's ends); times are incomplete elliptic integrals of the first kind and positions Jacobi
  amplitudes (:mod:`bumpsim.solvers.arc`, which implements them: scipy cannot be called from
  numba);
* **impact** on disc ``k`` (eq. 20): ``v_n -> -e_k v_n``, ``v_t`` kept; a bounce sequence whose
  outgoing normal speed falls below ``1e-3 rest_speed`` is cut (the disc slides);
* **rest**: after an impact or a turning point, the energy above the trough corner whose basin
  holds the body, ``E_k + U - U_corner``, below ``m rest_speed²/2`` ends the run at the corner
  (the rest of the inelastic collapse is booked in ``E_beta``). A trough is a local minimum of
  the potential ``U = -m g·(p - p0)`` along the profile, its basin runs between the tilted crests
  of its two arcs (computed outside and passed in).

Angles in radians, lengths in m, times in s, energies in J. Indices are 0-based inside; disc
numbers in the records are 1-based. See ``docs/rigid.md``.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..trajectory import OFF_SUBSTRATE, REST, RUNNING, T_MAX, UNSTABLE
from .arc import ARC_DETACH, ARC_TURN, arc_next, arc_psi, arc_samples, arc_time
from .common import I0, I_1, NO, YES, grow
from .flight import first_contact, hypot, reach_box

# motion modes
FLY, SLIDE = 0, 1
# stop reasons beyond the status (the wrapper turns them into words)
STOP_NONE, STOP_EVENT_CAP, STOP_NON_FINITE, STOP_CREST_EQUILIBRIUM, STOP_BELOW_BASE = 0, 1, 2, 3, 4
#: the run stopped at the first touch of a new disc on the ``stop_dir`` side (pitch map)
STOP_NEW_DISC = 5
# columns of the segment table: t0, t1, kind (FLY/SLIDE), then
#   flight: x, y, vx, vy, E_beta;   arc: arc index, ψ0, S, sig, E_beta
_SEG_COLS = 8


# ================================================================================================
# The event loop
# ================================================================================================
@numba.njit(cache=True)
def _contact_mode(cx, R, th, g, x, y, vx, vy):
    """After a contact on a circle with zero normal velocity: SLIDE if ``N >= 0``
    (``g sin ψ R >= v²``), else FLY (leaving with zero normal velocity: 2 zero coefficients)."""
    phi = math.atan2(y, x - cx)
    v2 = vx * vx + vy * vy
    if g * math.sin(phi - th) * R - v2 >= 0.0:
        return SLIDE, 0
    return FLY, 2


@numba.njit(cache=True)
def _search_left(a, v):
    """``np.searchsorted(a, v, side="left")`` of a sorted float array and a float, the same
    bisection and comparison as numba's (NaN sorted last: ``m < v or (v is NaN and m is not)``)
    written out: numba's generic version compiles its complex and datetime branches too
    (~0.7 s of CPU per side and caller, docs/performance.md §6g.kcompile)."""
    lo = I0
    hi = a.shape[0]
    while lo < hi:
        mid = lo + ((hi - lo) >> 1)
        m = a[mid]
        if m < v or (v != v and m == m):
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True)
def _search_right(a, v):
    """``np.searchsorted(a, v, side="right")`` (as :func:`_search_left`; numba's comparison:
    ``v is NaN or m <= v``)."""
    lo = I0
    hi = a.shape[0]
    while lo < hi:
        mid = lo + ((hi - lo) >> 1)
        if v != v or a[mid] <= v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True)
def _arc_at(env_xr, x):
    """Envelope arc whose x-interval contains ``x`` (clipped to the first/last arc)."""
    n = env_xr.shape[0]
    i = _search_left(env_xr, x)
    return min(i, n - 1)


@numba.njit(cache=True)
def _rest_check(env_xr, trough, basin_lo, basin_hi, corner_x, corner_y, g, cth, sth, rest_speed,
                x, y, vx, vy):
    """Index of the trough corner the body is at rest in, or -1 (the rest rule): the corner's
    basin (between the tilted crests of its two arcs) holds x and the energy above the corner,
    ``½v² + g[(y - y_c) cos θ - (x - x_c) sin θ]`` per unit mass, is below ``½ rest_speed²``."""
    n_arcs = env_xr.shape[0]
    i = _arc_at(env_xr, x)
    for c in (i - 1, i):
        if 0 <= c < n_arcs - 1 and trough[c] and basin_lo[c] <= x <= basin_hi[c]:
            e_rel = 0.5 * (vx * vx + vy * vy) + g * (
                (y - corner_y[c]) * cth - (x - corner_x[c]) * sth)
            if e_rel < 0.5 * rest_speed * rest_speed:
                return c
    return -1


@numba.njit(cache=True)
def _exit_time(x, vx, gx, x_lo, x_hi):
    """First time the flight's x leaves [x_lo, x_hi] and the side (+1 right, -1 left, 0 never)."""
    if gx == 0.0:
        if vx > 0:
            return (x_hi - x) / vx, 1
        if vx < 0:
            return (x_lo - x) / vx, -1
        return np.inf, 0
    best, side = np.inf, 0
    a = 0.5 * gx
    for s in (1, -1):
        c = x - (x_hi if s > 0 else x_lo)
        disc = vx * vx - 4.0 * a * c
        if disc < 0.0:
            continue
        q = -0.5 * (vx + math.copysign(math.sqrt(disc), vx))
        r1 = q / a
        r2 = c / q if q != 0.0 else r1
        if r1 > r2:
            r1, r2 = r2, r1
        for r in (r1, r2):
            if r >= 0.0 and s * (vx + gx * r) >= 0.0:
                if r < best:
                    best, side = r, s
                break
    return best, side


@numba.njit(cache=True)
def event_kernel(env_cx, env_R, env_e, env_disc, env_xr, phi_lo, phi_hi, corner_x, corner_y,
                 trough, basin_lo, basin_hi, x_lo, x_hi, mass, gx, gy, x0, y0, vx0, vy0,
                 start_arc, t_max, every, rest_speed, max_events, stop_dir=0):
    """The exact event loop (SPEC §3 ``event``, §9.1) over envelope arcs ``i`` (circle centre
    ``(env_cx[i], 0)``, radius ``env_R[i]`` (m), restitution ``env_e[i]``, base disc
    ``env_disc[i]`` (0-based), right x-limit ``env_xr[i]``, angle limits ``phi_lo/phi_hi``;
    corners ``i`` between arcs ``i`` and ``i+1`` with ``trough`` flags and basins
    ``[basin_lo, basin_hi]``). Gravity ``(gx, gy)`` (m/s², gy < 0). ``start_arc``: the arc the
    start point lies on (already snapped onto it), or -1 for a free start. ``stop_dir`` = ±1:
    stop (status ``t_max``, stop ``STOP_NEW_DISC``) just *before* the first impact on an arc
    beyond ``start_arc`` on that side, the final state being the one at the touch (the pitch
    map of :mod:`bumpsim.solvers.pitch_map`); 0: run normally.

    Returns ``(samples (n, 13), collisions (nc, 8), impacts (ni, 4), status, events, stop,
    x_first_turn, t_stop, n_bounce_cuts, stop_arc)`` (``stop_arc``: the arc of the touch that
    stopped a ``stop_dir`` run, else -1); the sample columns are
    :data:`bumpsim.trajectory.SAMPLE_FIELDS`.
    """
    n_arcs = env_cx.shape[0]
    m = mass
    g = hypot(gx, gy)
    gn = -gy                                     # gravity component towards the line
    th = math.atan2(gx, -gy)                     # slope θ (0 for gx = 0)
    cth = -gy / g
    sth = gx / g
    u_eps = max(1e-3 * rest_speed, 1e-12)
    R_max = 0.0
    for i in range(n_arcs):
        R_max = max(R_max, env_R[i])
    work = np.zeros((9, 7))

    segs = np.zeros((256, _SEG_COLS))
    ns = I0
    imps = np.zeros((64, 4))
    ni = I0
    colls = np.zeros((n_arcs + 1, 8))
    nc = I0
    touched = np.zeros(n_arcs, dtype=np.bool_)
    E_beta = 0.0
    x_first_turn = math.nan
    n_cuts = I0
    stop = np.int64(STOP_NONE)

    t = 0.0
    x, y, vx, vy = x0, y0, vx0, vy0
    x_start, y_start = x0, y0
    status = np.int64(RUNNING)     # int64 from the start (common.I0)
    events = I0
    mode, mode_arc, left_zero = FLY, -1, 0

    # ---- initial contact state ---------------------------------------------------------------
    pending_impact = I_1
    if start_arc >= 0:
        i0 = start_arc
        touched[i0] = True
        phi = math.atan2(y, x - env_cx[i0])
        vn = vx * math.cos(phi) + vy * math.sin(phi)
        vscale = hypot(vx, vy)
        if abs(vn) <= 1e-12 * vscale:
            vx, vy = vx - vn * math.cos(phi), vy - vn * math.sin(phi)
            mode, left_zero = _contact_mode(env_cx[i0], env_R[i0], th, g, x, y, vx, vy)
            mode_arc = i0
        elif vn > 0:
            mode, mode_arc, left_zero = FLY, i0, 1
        else:
            pending_impact = i0
            events += 1
    rest_corner = I_1
    stop_arc = I_1
    x_init, y_init, vx_init, vy_init = x, y, vx, vy
    first = YES
    while True:
        # ---- an impact (the start's or an event's), then the rest rule ------------------------
        if pending_impact >= 0:
            i = pending_impact
            if stop_dir != 0 and (i - start_arc) * stop_dir > 0 and not touched[i]:
                status, stop, stop_arc = T_MAX, STOP_NEW_DISC, i
                break
            pending_impact = I_1
            cx = env_cx[i]
            nx, ny = x - cx, y
            nn = hypot(nx, ny)
            nx, ny = nx / nn, ny / nn
            vn = vx * nx + vy * ny
            if vn >= 0.0:          # grazing touch, no normal approach: no impact
                if vn <= 1e-12 * hypot(vx, vy):
                    mode, left_zero = _contact_mode(cx, env_R[i], th, g, x, y, vx, vy)
                    vx, vy = vx - vn * nx, vy - vn * ny
                else:
                    mode, left_zero = FLY, 1
                mode_arc = i
            else:
                e = env_e[i]
                e_before = 0.5 * m * (vx * vx + vy * vy) + m * g * (
                    (y - y_start) * cth - (x - x_start) * sth)
                vxa, vya = vx - (1.0 + e) * vn * nx, vy - (1.0 + e) * vn * ny
                dE = 0.5 * m * vn * vn * (1.0 - e * e)
                u = -e * vn
                if u <= u_eps:     # bounce sequence collapsed: drop the normal velocity, slide
                    vxa, vya = vxa - u * nx, vya - u * ny
                    dE += 0.5 * m * u * u
                    u = 0.0
                    if e > 0:
                        n_cuts += 1
                E_beta += dE
                if ni == imps.shape[0]:
                    imps = grow(imps, 2 * ni, YES)
                imps[ni, 0] = t
                imps[ni, 1] = x
                imps[ni, 2] = env_disc[i] + 1
                imps[ni, 3] = -vn
                ni += 1
                if not touched[i]:
                    touched[i] = True
                    colls[nc, 0] = t
                    colls[nc, 1] = x
                    colls[nc, 2] = env_disc[i] + 1
                    colls[nc, 3] = math.atan2(y, x - cx)
                    colls[nc, 4] = vx
                    colls[nc, 5] = vxa
                    colls[nc, 6] = e_before
                    colls[nc, 7] = dE
                    nc += 1
                vx, vy = vxa, vya
                mode_arc = i
                if u == 0.0:
                    mode, left_zero = _contact_mode(cx, env_R[i], th, g, x, y, vx, vy)
                else:
                    mode, left_zero = FLY, 1
            if not first:
                c = _rest_check(env_xr, trough, basin_lo, basin_hi, corner_x, corner_y, g, cth,
                                sth, rest_speed, x, y, vx, vy)
                if c >= 0:
                    status, rest_corner = REST, c
        if first:
            first = NO
            x_init, y_init = x, y
            vx_init, vy_init = vx, vy
        if status != RUNNING:
            break
        # ---- the next event ---------------------------------------------------------------
        if events >= max_events:
            status, stop = UNSTABLE, STOP_EVENT_CAP
            break
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(vx)
                and math.isfinite(vy)):
            status, stop = UNSTABLE, STOP_NON_FINITE
            break
        events += 1
        if ns == segs.shape[0]:
            segs = grow(segs, 2 * ns, YES)
        if mode == SLIDE:
            i = mode_arc
            cx, R = env_cx[i], env_R[i]
            phi = math.atan2(y, x - cx)
            sphi, cphi = math.sin(phi), math.cos(phi)
            phid = (-vx * sphi + vy * cphi) / R
            psi = phi - th
            spsi, cpsi = math.sin(psi), math.cos(psi)
            S = spsi + R * phid * phid / (2.0 * g)
            if phid == 0.0 and abs(cpsi) < 1e-15 and S >= 1.0:
                # at rest on a crest: an (unstable) equilibrium, stays until t_max
                segs[ns, 0], segs[ns, 1], segs[ns, 2] = t, t_max, SLIDE
                segs[ns, 3], segs[ns, 4], segs[ns, 5] = i, psi, 1.0
                segs[ns, 6], segs[ns, 7] = -1.0, E_beta
                ns += 1
                t, status, stop = t_max, T_MAX, STOP_CREST_EQUILIBRIUM
                break
            if phid != 0.0:
                sig = math.copysign(1.0, phid)
            else:
                sig = -math.copysign(1.0, cpsi)
            kind, pse = arc_next(psi, sig, S, phi_lo[i] - th, phi_hi[i] - th)
            dt_e = arc_time(psi, pse, S, R, g, kind == ARC_TURN)
            segs[ns, 0], segs[ns, 2] = t, SLIDE
            segs[ns, 3], segs[ns, 4], segs[ns, 5] = i, psi, S
            segs[ns, 6], segs[ns, 7] = sig, E_beta
            if t + dt_e >= t_max:
                segs[ns, 1] = t_max
                pse = arc_psi(psi, S, sig, R, g, t_max - t)
                t, kind = t_max, -1
            else:
                segs[ns, 1] = t + dt_e
                t += dt_e
            ns += 1
            phe = pse + th
            sp, cp = math.sin(phe), math.cos(phe)
            if kind == ARC_TURN:
                v = 0.0
            else:
                v = math.sqrt(max(2.0 * g * R * (S - math.sin(pse)), 0.0))
            x, y = cx + R * cp, R * sp
            vx, vy = -sig * v * sp, sig * v * cp
            if kind == -1:
                status = T_MAX
            elif kind == ARC_TURN:
                if math.isnan(x_first_turn):
                    x_first_turn = x
                c = _rest_check(env_xr, trough, basin_lo, basin_hi, corner_x, corner_y, g, cth,
                                sth, rest_speed, x, y, vx, vy)
                if c >= 0:
                    status, rest_corner = REST, c
            elif kind == ARC_DETACH:
                mode, mode_arc, left_zero = FLY, i, 3
            else:  # the arc's end: a trough corner (impact on the next arc) or the substrate end
                j = i - 1 if sig > 0 else i + 1
                if j < 0 or j >= n_arcs:
                    status = OFF_SUBSTRATE
                else:
                    pending_impact = j
        else:  # flight (closed form); next contact = earliest root of the quartics
            t_floor = (vy + math.sqrt(vy * vy + 2.0 * gn * max(y, 0.0))) / gn
            t_exit, exit_side = _exit_time(x, vx, gx, x_lo, x_hi)
            t_left = t_max - t
            T = min(t_floor, t_exit, t_left)
            xa, xb, _ = reach_box(x, y, vx, vy, gx, gy, T)
            # candidate circles: every envelope circle that can reach the flight's x-range
            # (centres are sorted; the first entry into the union is always on the envelope)
            lo = _search_left(env_cx, xa - R_max)
            hi = _search_right(env_cx, xb + R_max)
            left = mode_arc if lo <= mode_arc < hi else -1
            th_c, ih = first_contact(x, y, vx, vy, gx, gy, env_cx, env_R, lo, hi, left,
                                     left_zero, T, work)
            dt_e = th_c if ih >= 0 else T
            segs[ns, 0], segs[ns, 1], segs[ns, 2] = t, t + dt_e, FLY
            segs[ns, 3], segs[ns, 4], segs[ns, 5] = x, y, vx
            segs[ns, 6], segs[ns, 7] = vy, E_beta
            ns += 1
            x, y = x + vx * dt_e + 0.5 * gx * dt_e * dt_e, y + vy * dt_e + 0.5 * gy * dt_e * dt_e
            vx = vx + gx * dt_e
            vy = vy + gy * dt_e
            t += dt_e
            if ih >= 0:
                dx, dy = x - env_cx[ih], y
                dd = hypot(dx, dy)
                x, y = env_cx[ih] + env_R[ih] * dx / dd, env_R[ih] * dy / dd  # onto the circle
                pending_impact = ih
            elif T == t_left:
                t, status = t_max, T_MAX
            elif T == t_exit:
                x = x_hi if exit_side > 0 else x_lo
                status = OFF_SUBSTRATE
            else:
                status, stop = UNSTABLE, STOP_BELOW_BASE
        if status != RUNNING:
            break

    # ---- the end state -------------------------------------------------------------------------
    fx = 0.0
    fy = 0.0
    if status == REST:                       # resting on the two arcs of the trough
        xc, yc = corner_x[rest_corner], corner_y[rest_corner]
        E_beta += 0.5 * m * (vx * vx + vy * vy) + m * g * ((y - yc) * cth - (x - xc) * sth)
        x, y, vx, vy = xc, yc, 0.0, 0.0
        fx = m * g * (0.0 - sth)
        fy = m * g * cth
    elif mode == SLIDE and status == T_MAX and ns > 0:
        cx = env_cx[mode_arc]
        phi = math.atan2(y, x - cx)
        nf = max(m * (g * math.sin(phi - th) - (vx * vx + vy * vy) / env_R[mode_arc]), 0.0)
        fx, fy = nf * math.cos(phi), nf * math.sin(phi)
    samples = _samples(segs[:ns], env_cx, env_R, m, g, gx, gy, cth, sth, x_start, y_start,
                       every, t, x, y, vx, vy, E_beta, fx, fy, x_init, y_init, vx_init, vy_init)
    return (samples, colls[:nc].copy(), imps[:ni].copy(), status, events, stop, x_first_turn, t,
            n_cuts, stop_arc)


@numba.njit(cache=True)
def _samples(segs, env_cx, env_R, m, g, gx, gy, cth, sth, x_start, y_start, every,
             tf, xf, yf, vxf, vyf, ebf, fxf, fyf, xi, yi, vxi, vyi):
    """Samples every ``every`` s of the piecewise closed-form solution on the grid ``k·every <
    tf`` (a grid time belongs to the last segment starting at or before it), plus the final
    state at ``tf``; the first sample is the start state exactly. Columns: SAMPLE_FIELDS."""
    n = int(math.ceil(tf / every)) if tf > 0 else 0
    if n <= 0:
        n = 1                                  # the grid is [0]
    nseg = segs.shape[0]
    last = n + 1 if ((n - 1) * every < tf or n == 1) else n
    out = np.zeros((last, 13))
    for k in range(n):
        out[k, 0] = k * every
    k = 0
    if nseg == 0:                              # nothing happened: the final state throughout
        k = n
        for kk in range(n):
            out[kk, 1], out[kk, 2], out[kk, 3], out[kk, 4] = xf, yf, vxf, vyf
            out[kk, 10], out[kk, 11], out[kk, 12] = ebf, fxf, fyf
    for j in range(nseg):
        t0 = segs[j, 0]
        k_a = k
        if j + 1 < nseg:
            t_next = segs[j + 1, 0]
            while k < n and k * every < t_next:
                k += 1
        else:
            k = n
        if k == k_a:
            continue
        for kk in range(k_a, k):
            out[kk, 10] = segs[j, 7]
        if segs[j, 2] == FLY:
            px, py, pvx, pvy = segs[j, 3], segs[j, 4], segs[j, 5], segs[j, 6]
            for kk in range(k_a, k):
                tau = kk * every - t0
                out[kk, 1] = px + pvx * tau + 0.5 * gx * tau * tau
                out[kk, 2] = py + pvy * tau + 0.5 * gy * tau * tau
                out[kk, 3] = pvx + gx * tau
                out[kk, 4] = pvy + gy * tau
        else:
            i = int(segs[j, 3])
            arc_samples(out, k_a, k, every, t0, env_cx[i], env_R[i], segs[j, 4], segs[j, 5],
                         segs[j, 6], g, m, cth, sth)
    if nseg > 0:
        out[0, 1], out[0, 2], out[0, 3], out[0, 4] = xi, yi, vxi, vyi
    kf = last - 1
    out[kf, 0] = tf
    out[kf, 1], out[kf, 2], out[kf, 3], out[kf, 4] = xf, yf, vxf, vyf
    out[kf, 10], out[kf, 11], out[kf, 12] = ebf, fxf, fyf
    for k in range(last):
        VXk, VYk = out[k, 3], out[k, 4]
        out[k, 7] = 0.5 * m * (VXk * VXk + VYk * VYk)
        out[k, 9] = m * g * ((out[k, 2] - y_start) * cth - (out[k, 1] - x_start) * sth)
    return out
