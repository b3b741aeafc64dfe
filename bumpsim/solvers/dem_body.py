"""The rotating-body DEM kernel: a moving clump (translation + rotation) over fixed base
clumps (paper §4.8, SPEC §2, §5), and every body with Coulomb friction (SPEC §9.2: a disc is
the one-disc clump A; the shear contact's pieces are in :mod:`bumpsim.solvers.shear`).

Arrays in, arrays out; no scene objects, no I/O. The contact laws are the inlined stateless
ones of :mod:`bumpsim.contact` (the package keys numba's cache on a hash of all its sources,
so the cross-module call graph is safe).

State: centre of mass ``(x, y)``, angle ``θ`` (anticlockwise positive), generalised velocity
``u = (v_x, v_y, ω)``, mass matrix ``M = diag(m, m, I)``. Each contact is a pair (body disc a,
base disc b) with unit normal ``n`` from b's centre to a's centre, overlap ``δ = r_a + r_b − D``,
lever ``L = r_a × n`` (``r_a`` = a's centre relative to the centre of mass), Jacobian row
``J = (n_x, n_y, L)``: overlap rate ``δ̇ = −J·u``, generalised force of a normal force f:
``f Jᵀ`` (the torque about the centre of mass is ``f L``).

Integrator: exactly the scheme of :mod:`bumpsim.solvers.dem_disc`, extended by the rotational
degree of freedom (planar rotation has no gyroscopic term, so θ is just one more coordinate):

    u_{n+½} = u_n + Δt/2 M⁻¹ Q_n − g Δt/2 ŷ;  (x, y, θ)_{n+1} = (x, y, θ)_n + Δt u_{n+½}
    (M + Δt/2 C) u_{n+1} = M (u_{n+½} − g Δt/2 ŷ) + Δt/2 Σ F_e,k J_kᵀ,   C = Σ c_k J_kᵀ J_k

The dashpot ``F_d = c δ̇ = −c J·u`` is linear in u, so the closing half kick is implicit in it:
a 3×3 symmetric positive-definite solve (Cramer's rule). The damping matrix ``C`` couples
translation and rotation through the levers. ``no_tension`` switches contacts off and repeats
the solve as the disc kernel does. Dissipation is accumulated with the trapezoidal rule
``E_β += Δt/2 (P_n + P_{n+1})``, ``P = Σ c_k δ̇_k²``, consistent with the scheme to second order,
so ``E_k + E_s + U + E_β`` with ``E_k = ½ m v² + ½ I ω²`` closes to O(Δt²). With ``rotate =
False`` (rotation restricted) the ω row is dropped: the solve is the disc kernel's 2×2 one
(:func:`bumpsim.solvers.common.closing_kick`), θ stays, and no torque is evaluated (a clump A
body then reproduces the disc kernel step for step).

Contact search: the base clumps are sorted by x; a pointer ``i`` with ``x_i <= x < x_{i+1}``
moves incrementally and only the clumps ``lo[i]..hi[i]`` whose bounding circle can reach the
body's bounding circle (:func:`bumpsim.solvers.profile.reach_ranges`) are looked at, so a
step costs the same for any number of base clumps. A candidate clump is culled unless the two bounding circles
overlap; then each body disc is culled against the base clump's bounding circle, and only the
surviving body discs are tested against that clump's discs.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..contact import DASHPOT_NO_TENSION, dashpot_coefficient, elastic_force, strain_energy
from ..trajectory import OFF_SUBSTRATE, REST, RUNNING, T_MAX, UNSTABLE
from .common import (I0, I_1, NO, YES, ENERGY_GROWTH_TOL, N_COLL, N_IMPACT, N_SAMPLE, below_crests,
                     close_collision, closing_kick, contact_buffers, gravity_terms, growth_limit, grown, move_pointer, open_collision, peak_strain,
                     potential, record_impact, rest_clock, write_sample)
from .shear import N_DIAG, N_FRICTION, closing_kick_shear, shear_springs

MAX_CONTACTS = 64
#: numba options of every function here: ``error_model='numpy'`` (no Python division checks: a
#: 0/0 gives NaN, which the health check turns into ``unstable``) lets LLVM inline the contact
#: search into the time loop — 10x faster than the default, bitwise the same numbers
_JIT = dict(cache=True, error_model="numpy")


@numba.njit(**_JIT)
def _contacts(x, y, ox, oy, orad, i, lo, hi, cx, creach, cbound, cstart, ex, ey, er,
              stiff, damp, law, stiff_mode, tol, creach_max,
              cj, ca, cb, nx, ny, lev, lt, ovl, fe, cc, kk):
    """Contacts of the body (centre of mass (x, y), rotated disc offsets ox, oy, radii orad)
    with the base clumps lo[i]..hi[i]. ``tol`` > 0 also accepts pairs up to that relative gap
    (zero-overlap pairs, used once at the start). Per contact: base clump, body disc, base
    disc, normal, normal lever ``L = o_a × n``, tangential lever ``ρ_c·n = o_a·n − r_a`` (the
    contact point on the body disc's surface, SPEC §9.2), overlap, elastic force, dashpot
    coefficient, stiffness. Returns the count, or -1 on overflow. ``creach_max`` = the largest
    ``creach``: a body higher than it (flight) passes no clump's test, and none is looked at."""
    nc = I0
    na = ox.shape[0]
    j_end = hi[i] + 1
    r_top = creach_max * (1.0 + tol)
    if y * y >= r_top * r_top:
        j_end = lo[i]
    for j in range(lo[i], j_end):
        dxj = x - cx[j]
        rj = creach[j] * (1.0 + tol)
        if dxj > rj or dxj < -rj:
            continue
        if dxj * dxj + y * y >= rj * rj:
            continue
        bj = cbound[j]
        for a in range(na):
            px = x + ox[a]
            py = y + oy[a]
            qa = (orad[a] + bj) * (1.0 + tol)
            ddx = px - cx[j]
            if ddx * ddx + py * py >= qa * qa:
                continue
            for b in range(cstart[j], cstart[j + 1]):
                dx = px - ex[b]
                dy = py - ey[b]
                rr = orad[a] + er[b]
                lim = rr * (1.0 + tol)
                d2 = dx * dx + dy * dy
                if d2 < lim * lim:
                    if nc >= MAX_CONTACTS:
                        return -1
                    d = math.sqrt(d2)
                    delta = rr - d
                    if delta < 0.0:
                        delta = 0.0
                    cj[nc] = j
                    ca[nc] = a
                    cb[nc] = b
                    nx[nc] = dx / d
                    ny[nc] = dy / d
                    lev[nc] = ox[a] * dy / d - oy[a] * dx / d
                    lt[nc] = (ox[a] * dx + oy[a] * dy) / d - orad[a]
                    ovl[nc] = delta
                    k = stiff[a, b]
                    kk[nc] = k
                    fe[nc] = elastic_force(law, k, delta)
                    cc[nc] = dashpot_coefficient(law, stiff_mode, k, delta, damp[j])
                    nc += 1
    return nc


@numba.njit(**_JIT)
def _height(x, th, i, lo, hi, cx, creach, cbound, cstart, ex, ey, er, bx, by, brad):
    """Rigid contact height: the lowest centre-of-mass height of the body at horizontal
    position x and angle th with no overlap (the body lowered vertically onto the substrate);
    base clumps lo[i-1]..hi[i+1] are considered. -inf if nothing is below."""
    n = cx.shape[0]
    ct = math.cos(th)
    st = math.sin(th)
    best = -np.inf
    for j in range(lo[max(i - 1, 0)], hi[min(i + 1, n - 1)] + 1):
        if abs(x - cx[j]) > creach[j]:
            continue
        for a in range(bx.shape[0]):
            oxa = ct * bx[a] - st * by[a]
            oya = st * bx[a] + ct * by[a]
            px = x + oxa
            if abs(px - cx[j]) > brad[a] + cbound[j]:
                continue
            for b in range(cstart[j], cstart[j + 1]):
                dx = px - ex[b]
                rr = brad[a] + er[b]
                if abs(dx) < rr:
                    hh = ey[b] - oya + math.sqrt(rr * rr - dx * dx)
                    if hh > best:
                        best = hh
    return best


@numba.njit(**_JIT)
def _at_local_min(x, th, rotate, probe_x, probe_th, tilt, i, lo, hi, cx, creach, cbound,
                  cstart, ex, ey, er, bx, by, brad):
    """Is (x, th) a local minimum of the potential of the rigidly resting body (probes
    ±probe_x, ±probe_th and the diagonals)? A slow body there is trapped in a potential well.
    The potential over ``w_y`` is the rigid contact height plus ``tilt · x``, ``tilt = w_x/w_y
    = −tan θ`` on a slope (SPEC §9.1); on the level line ``tilt · Δx`` is a signed zero and the
    comparison is the contact height's alone."""
    h0 = _height(x, th, i, lo, hi, cx, creach, cbound, cstart, ex, ey, er, bx, by, brad)
    for sx in (-1.0, 0.0, 1.0):
        for sth in (-1.0, 0.0, 1.0):
            if sx == 0.0 and sth == 0.0:
                continue
            if sth != 0.0 and not rotate:
                continue
            hh = _height(x + sx * probe_x, th + sth * probe_th, i, lo, hi, cx, creach, cbound,
                         cstart, ex, ey, er, bx, by, brad)
            if hh + tilt * (sx * probe_x) < h0:
                return False
    return True


@numba.njit(inline="always", **_JIT)
def _kick3(vhx, vhy, whz, nc, nx, ny, lev, fe, cc, on, mass, inertia, hdt, gxdt2, gydt2):
    """Closing kick with rotation: solve (M + Δt/2 C) u = M (u_half − g Δt/2 ŷ) + Δt/2 Σ F_e Jᵀ
    for u = (v_x, v_y, ω) (3×3 symmetric positive definite, Cramer's rule)."""
    a11 = mass
    a22 = mass
    a33 = inertia
    a12 = 0.0
    a13 = 0.0
    a23 = 0.0
    b1 = mass * (vhx + gxdt2)
    b2 = mass * (vhy + gydt2)
    b3 = inertia * whz
    for k in range(nc):
        if on[k]:
            hc = hdt * cc[k]
            jx = nx[k]
            jy = ny[k]
            jl = lev[k]
            a11 += hc * jx * jx
            a12 += hc * jx * jy
            a13 += hc * jx * jl
            a22 += hc * jy * jy
            a23 += hc * jy * jl
            a33 += hc * jl * jl
            hf = hdt * fe[k]
            b1 += hf * jx
            b2 += hf * jy
            b3 += hf * jl
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    det = a11 * c11 + a12 * c12 + a13 * c13
    u1 = (c11 * b1 + c12 * b2 + c13 * b3) / det
    u2 = (c12 * b1 + c22 * b2 + c23 * b3) / det
    u3 = (c13 * b1 + c23 * b2 + c33 * b3) / det
    return u1, u2, u3


@numba.njit(**_JIT)
def run_clump(cx, creach, cbound, cstart, ex, ey, er, stiff, damp, lo, hi,
              crest_left, crest_right, bx, by, brad,
              law, stiff_mode, dashpot_mode, friction, shear_coef, shear_damp,
              mass, inertia, rotate, gx, gy, y_floor,
              x0, y0, th0, vx0, vy0, w0, touched0, dt, t_max, output_every,
              rest_speed, rest_time, max_impacts, local_min_test, probe_x, probe_th):
    """Integrate one clump over fixed base clumps until rest, ``t_max`` or failure.

    Parameters (SI units)
    ---------------------
    cx : base clump centres (y = 0), sorted; ``creach`` = body bounding radius + clump bounding
        radius; ``cbound`` = clump bounding radius; ``cstart`` (N+1) = first disc of each clump
        in the flat base-disc arrays ``ex, ey, er`` (absolute centres, radii);
    stiff : (n_body_discs, n_base_discs) Hertz K or linear k_n of each pair; ``damp`` = 2 β √m_c
        per base clump; ``lo``/``hi`` from :func:`bumpsim.solvers.profile.reach_ranges` with
        ``creach``;
    crest_left/right : ``(n, 2)``, per interval the ``(x, y)`` of the nearest crests either side
        (:func:`bumpsim.solvers.profile.crest_points`; rest test of a disc on discs, as the disc
        kernel; ``y = inf`` switches it off);
    bx, by, brad : body disc offsets from the centre of mass at θ = 0, and radii;
    rotate : False = rotation restricted (ω ≡ 0, θ = th0);
    gx, gy : gravity (m/s²) in the line frame, ``g (sin θ, −cos θ)`` on a slope θ (SPEC §9.1);
        the potential energy is ``U = −m (g_x (x − x0) + g_y (y − y0))``, bitwise
        ``m g (y − y0)`` at ``g_x = 0`` (:mod:`bumpsim.solvers.common`);
    y_floor : lower bound of the centre of mass's height, for the energy-growth guard
        (:func:`bumpsim.solvers.common.growth_limit`, shared with the disc kernel);
    touched0 : base clumps (0-based) that count as already touched at the start;
    local_min_test : rest also needs (x, θ) to be a local minimum of the rigid contact height
        (:func:`_at_local_min`, probe steps ``probe_x`` m and ``probe_th`` rad);
    friction : Coulomb μ (SPEC §9.2); 0 skips the shear contact entirely (the frictionless
        kernel, bitwise); shear_coef : (n_body_discs, n_base_discs) coefficient of the shear
        stiffness of each pair (:func:`bumpsim.contact.shear_stiffness`); shear_damp :
        ``2 β_s √m_c`` per base clump.

    Shear contact (docs/friction.md): per pair (a, b) the spring force F_s (along
    ``t = (−n_y, n_x)``) and the previous tangential row ``J_t`` are kept from onset to
    separation; the slip increment is ``Δs = ½(J_t,n + J_t,n+1)·u_{n+½} Δt`` (half-step
    velocity, mid-step row: second order), the trial force ``F_s − k_s Δs`` is capped at
    ``μ F_n^h`` (:func:`bumpsim.contact.coulomb_spring`), the shear dashpot (off while sliding)
    is implicit in the closing kick with the normal one (:func:`_kick_friction`). Ledger:
    ``E_mu`` (slip work), the shear dashpot in ``E_β``, ``E_shear`` = the work the scheme's
    spring forces take from the body (trapezoidal over the two half kicks) minus the slip work.

    Returns
    -------
    samples (n_s, 13), n_s, collisions (N, 8), n_c, impacts (max_impacts, 4), n_i, status, steps,
    friction samples (n_s, N_FRICTION: E_mu, E_shear, rolling_time, sliding_time), diagnostics
    (N_DIAG; zero without friction)
    """
    n = cx.shape[0]
    na = bx.shape[0]
    n_out = int(t_max / output_every) + 3
    # np.empty (docs/performance.md §6i.cold): rows up to n_s (n_i) are written whole before
    # anything reads them, the others are never read nor their pages touched (no memset of
    # n_out and max_impacts rows per run)
    samples = np.empty((n_out, N_SAMPLE))
    fsamples = np.empty((n_out if friction > 0.0 else 0, N_FRICTION))
    diag = np.zeros(N_DIAG)
    colls = np.zeros((n, N_COLL))
    impacts = np.empty((max_impacts, N_IMPACT))
    touched = np.zeros(n, dtype=np.bool_)
    for k in range(touched0.shape[0]):
        touched[touched0[k]] = True
    cj = np.zeros(MAX_CONTACTS, dtype=np.int64)
    ca = np.zeros(MAX_CONTACTS, dtype=np.int64)
    cb = np.zeros(MAX_CONTACTS, dtype=np.int64)
    nx, ny, ovl, fe, cc, on = contact_buffers(np.int64(MAX_CONTACTS))  # int64 (common.I0)
    lev = np.zeros(MAX_CONTACTS)
    lt = np.zeros(MAX_CONTACTS)
    kk = np.zeros(MAX_CONTACTS)
    prev_key = np.zeros(MAX_CONTACTS, dtype=np.int64)
    # shear contact: this step's spring force, shear dashpot coefficient and sliding flag per
    # contact, and the history of the previous step's contacts (same order as prev_key)
    fric = friction > 0.0
    fs = np.zeros(MAX_CONTACTS)
    cs = np.zeros(MAX_CONTACTS)
    sl = np.zeros(MAX_CONTACTS, dtype=np.bool_)
    p_fs = np.zeros(MAX_CONTACTS)
    p_nx = np.zeros(MAX_CONTACTS)
    p_ny = np.zeros(MAX_CONTACTS)
    p_lt = np.zeros(MAX_CONTACTS)
    p_sl = np.zeros(MAX_CONTACTS, dtype=np.bool_)
    n_base = ex.shape[0]
    ox = np.zeros(na)
    oy = np.zeros(na)
    h = 0.5 * dt / mass
    hdt = 0.5 * dt
    hi_ = 0.5 * dt / inertia
    gxdt2, gydt2, w_x, w_y = gravity_terms(mass, gx, gy, dt)   # U = w_x Δx + w_y Δy
    no_tension = dashpot_mode == DASHPOT_NO_TENSION
    creach_max = 0.0
    for j in range(n):
        creach_max = max(creach_max, creach[j])
    lever_max = 0.0
    for a in range(na):
        lever_max = max(lever_max, math.sqrt(bx[a] * bx[a] + by[a] * by[a]) + brad[a])

    x = x0
    y = y0
    th = th0
    vx = vx0
    vy = vy0
    w = w0 if rotate else 0.0
    ct = math.cos(th)
    st = math.sin(th)
    for a in range(na):
        ox[a] = ct * bx[a] - st * by[a]
        oy[a] = st * bx[a] + ct * by[a]
    i = I0
    while i + 1 < n and x >= cx[i + 1]:
        i += 1
    # pairs touching (within round-off) at the start are not impacts
    n_prev = _contacts(x, y, ox, oy, brad, i, lo, hi, cx, creach, cbound, cstart, ex, ey, er,
                       stiff, damp, law, stiff_mode, 1e-9, creach_max, cj, ca, cb, nx, ny, lev,
                       lt, ovl, fe, cc, kk)
    if n_prev < 0:
        n_prev = I0
    for k in range(n_prev):
        prev_key[k] = ca[k] * n_base + cb[k]
        touched[cj[k]] = True
        p_nx[k] = nx[k]       # the shear springs start unloaded (p_fs = 0)
        p_ny[k] = ny[k]
        p_lt[k] = lt[k]
    nc = _contacts(x, y, ox, oy, brad, i, lo, hi, cx, creach, cbound, cstart, ex, ey, er,
                   stiff, damp, law, stiff_mode, 0.0, creach_max, cj, ca, cb, nx, ny, lev, lt,
                   ovl, fe, cc, kk)
    if nc < 0:
        nc = I0
    fx = 0.0
    fy = 0.0
    tq = 0.0
    power = 0.0
    e_s = 0.0
    for k in range(nc):
        vn = -(vx * nx[k] + vy * ny[k] + w * lev[k])
        f = fe[k] + cc[k] * vn
        if no_tension and f < 0.0:
            f = 0.0
        fx += f * nx[k]
        fy += f * ny[k]
        tq += f * lev[k]
        power += (f - fe[k]) * vn
        e_s += strain_energy(law, kk[k], ovl[k])
    e_beta = 0.0
    e_mu = 0.0            # slip work at the Coulomb limit
    e_sh = 0.0            # work done on the shear springs
    t_roll = 0.0          # time in contact with no contact sliding, time with one sliding
    t_slide = 0.0
    n_slide = I0
    qsx = 0.0             # generalised shear spring force of the last evaluation (zero at t = 0)
    qsy = 0.0
    qst = 0.0
    e_0 = 0.5 * mass * (vx * vx + vy * vy) + 0.5 * inertia * w * w + e_s   # ledger, U = 0
    e_limit = growth_limit(e_0, w_y, y0, y_floor)
    slope_tol = ENERGY_GROWTH_TOL * abs(w_x)   # the guard grows along a slope (0 when level)
    t = 0.0
    steps = I0
    n_s = I0
    n_c = I0
    n_i = I0
    next_out = 0.0
    slow_since = -1.0
    status = RUNNING
    pend = I_1
    pend_clump = I_1
    pend_seen_out = NO
    max_steps = int(math.ceil(t_max / dt))

    while True:
        # ---- output (decimated)
        if t >= next_out - 1e-12 * output_every:
            if n_s < n_out:
                write_sample(samples, n_s, t, x, y, vx, vy, w, th,
                             0.5 * mass * (vx * vx + vy * vy) + 0.5 * inertia * w * w, e_s,
                             potential(w_x, w_y, x, y, x0, y0), e_beta, fx, fy)
                if fric:
                    fsamples[n_s, 0] = e_mu
                    fsamples[n_s, 1] = e_sh
                    fsamples[n_s, 2] = t_roll
                    fsamples[n_s, 3] = t_slide
                n_s += 1
            next_out += output_every
        if status != RUNNING:
            break
        if steps >= max_steps:
            status = T_MAX
            next_out = t
            continue

        # ---- opening half kick and drift
        vhx = vx + h * fx + gxdt2
        vhy = vy + h * fy + gydt2
        x_old_vx = vx
        x += dt * vhx
        y += dt * vhy
        whz = 0.0
        if rotate:
            whz = w + hi_ * tq
            th += dt * whz
            ct = math.cos(th)
            st = math.sin(th)
            for a in range(na):
                ox[a] = ct * bx[a] - st * by[a]
                oy[a] = st * bx[a] + ct * by[a]
        t += dt
        steps += 1
        # ---- pointer update
        i = move_pointer(x, i, cx)
        if x < cx[0] or x > cx[n - 1]:
            status = OFF_SUBSTRATE
        # ---- forces at the new position, implicit dashpot
        nc = _contacts(x, y, ox, oy, brad, i, lo, hi, cx, creach, cbound, cstart, ex, ey, er,
                       stiff, damp, law, stiff_mode, 0.0, creach_max, cj, ca, cb, nx, ny, lev,
                       lt, ovl, fe, cc, kk)
        overflow = nc < 0
        if overflow:
            nc = I0
        for k in range(nc):
            on[k] = True
        de_mu = 0.0
        if fric:
            # shear springs (SPEC §9.2) from the pairs' history, then the closing kick with both
            # dashpots implicit (bumpsim.solvers.shear)
            de_mu, n_slide = shear_springs(nc, ca, cb, cj, n_base, prev_key, n_prev, p_fs,
                                           p_nx, p_ny, p_lt, p_sl, nx, ny, lt, ovl, fe, law,
                                           shear_coef, shear_damp, friction, dt, vhx, vhy,
                                           whz, fs, sl, cs, diag)
        # one call site per kick (inlined); no_tension repeats the kick at most 3 times
        n_kick = I0
        while True:
            if fric:
                vx, vy, w = closing_kick_shear(vhx, vhy, whz, nc, nx, ny, lev, lt, fe, cc, fs,
                                               cs, on, mass, inertia, rotate, hdt, gxdt2,
                                               gydt2)
            elif rotate:
                vx, vy, w = _kick3(vhx, vhy, whz, nc, nx, ny, lev, fe, cc, on, mass, inertia,
                                   hdt, gxdt2, gydt2)
            else:
                vx, vy = closing_kick(vhx, vhy, nc, nx, ny, fe, cc, on, h, gxdt2, gydt2)
            if not no_tension or n_kick == 3:
                break
            n_kick += 1
            changed = NO
            for k in range(nc):
                if on[k]:
                    vn = -(vx * nx[k] + vy * ny[k] + w * lev[k])
                    if fe[k] + cc[k] * vn < 0.0:
                        on[k] = False
                        changed = YES
            if not changed:
                break
        fx = 0.0
        fy = 0.0
        tq = 0.0
        power_new = 0.0
        e_s = 0.0
        bad = overflow
        qsx_new = 0.0
        qsy_new = 0.0
        qst_new = 0.0
        for k in range(nc):
            vn = -(vx * nx[k] + vy * ny[k] + w * lev[k])
            f = fe[k] + cc[k] * vn if on[k] else 0.0
            fx += f * nx[k]
            fy += f * ny[k]
            if rotate:
                tq += f * lev[k]
            power_new += (f - fe[k]) * vn
            e_s += strain_energy(law, kk[k], ovl[k])
            if ovl[k] > 0.5 * min(brad[ca[k]], er[cb[k]]):
                bad = YES
            if fric:
                vt = -vx * ny[k] + vy * nx[k] + w * lt[k]
                ft = fs[k] - cs[k] * vt        # spring + shear dashpot, along t
                fx -= ft * ny[k]
                fy += ft * nx[k]
                qsx_new -= fs[k] * ny[k]
                qsy_new += fs[k] * nx[k]
                if rotate:
                    tq += ft * lt[k]
                    qst_new += fs[k] * lt[k]
                power_new += cs[k] * vt * vt
        e_beta += 0.5 * dt * (power + power_new)
        power = power_new
        if fric:
            # the work the body does on the shear springs in this step, as the scheme applies
            # their forces (the old ones in the opening, the new ones in the closing half kick):
            # the slip work goes to E_mu, the rest into the springs
            w_body = hdt * (vhx * (qsx + qsx_new) + vhy * (qsy + qsy_new)
                            + whz * (qst + qst_new))
            e_mu += de_mu
            e_sh += -w_body - de_mu
            qsx = qsx_new
            qsy = qsy_new
            qst = qst_new
            if n_slide > 0:
                t_slide += dt
            elif nc > 0:
                t_roll += dt

        # ---- contact bookkeeping: impacts (pair onsets), primary collisions (new clumps)
        for k in range(nc):
            key = ca[k] * n_base + cb[k]
            seen = NO
            for q in range(n_prev):
                if prev_key[q] == key:
                    seen = YES
                    break
            if seen:
                continue
            j = cj[k]
            if n_i < max_impacts:
                record_impact(impacts, n_i, t, x, j + 1, -(vx * nx[k] + vy * ny[k] + w * lev[k]))
                n_i += 1
            if not touched[j]:
                touched[j] = True
                if pend >= 0:
                    close_collision(colls, pend, vx, e_beta + e_mu)
                open_collision(colls, n_c, t, x, j + 1, math.atan2(y, x - cx[j]), x_old_vx,
                               0.5 * mass * (vx * vx + vy * vy) + 0.5 * inertia * w * w
                               + e_s + e_sh + potential(w_x, w_y, x, y, x0, y0), e_beta + e_mu)
                pend = n_c
                pend_clump = j
                pend_seen_out = NO
                n_c += 1
        peak_strain(colls, n_c, e_s)
        # end of the pending impact's impulsive phase (its deepest pair with that clump)
        if pend >= 0:
            kbest = I_1
            for k in range(nc):
                if cj[k] == pend_clump and (kbest < 0 or ovl[k] > ovl[kbest]):
                    kbest = k
            if kbest >= 0:
                vn = -(vx * nx[kbest] + vy * ny[kbest] + w * lev[kbest])
                if vn < 0.0:
                    pend_seen_out = YES
                elif pend_seen_out:
                    close_collision(colls, pend, vx, e_beta + e_mu)
                    pend = I_1
            else:
                close_collision(colls, pend, vx, e_beta + e_mu)
                pend = I_1
        for k in range(nc):
            prev_key[k] = ca[k] * n_base + cb[k]
            if fric:
                p_fs[k] = fs[k]
                p_nx[k] = nx[k]
                p_ny[k] = ny[k]
                p_lt[k] = lt[k]
                p_sl[k] = sl[k]
        n_prev = nc

        # ---- health and rest
        e_k = 0.5 * mass * (vx * vx + vy * vy) + 0.5 * inertia * w * w
        e_m = e_k + e_s + e_sh + potential(w_x, w_y, x, y, x0, y0)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(vx)
                and math.isfinite(vy) and math.isfinite(w)) or bad \
                or grown(e_m, e_beta + e_mu, e_0, e_limit, slope_tol, x, x0):
            status = UNSTABLE
        elif status == RUNNING:
            speed = math.sqrt(vx * vx + vy * vy + (w * lever_max) ** 2)
            # a disc on discs rests only leaning on two contacts (as dem_disc: one frictionless
            # contact is a crest balance); a clump's resting state is judged by the local-minimum
            # test instead
            if speed < rest_speed and (nc >= 2 or (local_min_test and nc > 0)):
                trapped = below_crests(e_m, w_x, w_y, crest_left, crest_right, i, x0, y0)
                if trapped and local_min_test:
                    trapped = _at_local_min(x, th, rotate, probe_x, probe_th, w_x / w_y, i, lo,
                                            hi, cx, creach, cbound, cstart, ex, ey, er, bx, by,
                                            brad)
            else:
                trapped = NO
            slow_since, at_rest = rest_clock(trapped, t, slow_since, rest_time)
            if at_rest:
                status = REST
        if status != RUNNING:
            next_out = t

    if pend >= 0:
        close_collision(colls, pend, vx, e_beta + e_mu)
    if fric:
        diag[0] = t_roll
        diag[1] = t_slide
        diag[2] = t - t_roll - t_slide
    return samples, n_s, colls, n_c, impacts, n_i, status, steps, fsamples, diag
