"""The event solver as it was before its event loop was compiled (bumpsim 0.1, ``rigid.py``
at commit 5d4256a): a Python loop per event around jitted root finding, scipy's elliptic
functions. Kept *only* as the oracle of ``tests/test_event_kernel.py``: the compiled kernel
(:mod:`bumpsim.solvers.event_kernel`) must reproduce it to round-off (SPEC §3; issue 11.3).
Not part of the package; do not use it elsewhere.
"""
from __future__ import annotations

import math
import time

import numba
import numpy as np
from scipy import special

from bumpsim.solvers.profile import CentroidProfile
from bumpsim.trajectory import (COLLISION_FIELDS, IMPACT_FIELDS, OFF_SUBSTRATE, REST, RUNNING,
                                STATUS_NAMES, T_MAX, UNSTABLE, Trajectory)

HALF_PI = 0.5 * math.pi
ON_CIRCLE_TOL = 1e-12


@numba.njit(cache=True)
def _peval(a, n, t):
    s = a[n]
    for i in range(n - 1, -1, -1):
        s = s * t + a[i]
    return s


@numba.njit(cache=True)
def _pder(a, n, t):
    s = n * a[n]
    for i in range(n - 1, 0, -1):
        s = s * t + i * a[i]
    return s


@numba.njit(cache=True)
def _refine(a, n, lo, hi, flo):
    """Root of the polynomial ``a`` (ascending, degree n) in ``[lo, hi]`` where it changes sign
    (``flo`` = value at ``lo``): Newton safeguarded by bisection, to round-off."""
    t = 0.5 * (lo + hi)
    for _ in range(300):
        f = _peval(a, n, t)
        if f == 0.0:
            return t
        if (f > 0.0) == (flo > 0.0):
            lo = t
        else:
            hi = t
        d = _pder(a, n, t)
        tn = t - f / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-16 * abs(tn) or hi - lo <= 2e-16 * max(abs(lo), abs(hi)):
            return tn
        t = tn
    return t


@numba.njit(cache=True)
def _first_sign_change(a, n, T):
    """Smallest root in ``(0, T)`` of the polynomial ``a`` (ascending, degree ``n <= 4``) at
    which it changes sign, or ``inf``. The roots are isolated by the derivative chain: the roots
    of ``p^(j)`` split ``(0, T)`` into intervals on which ``p^(j-1)`` is monotone, so each holds
    at most one root, found by a bracketing solver (no missed or spurious roots, grazing double
    roots without a sign change are correctly ignored)."""
    while n > 0 and a[n] == 0.0:
        n -= 1
    if n == 0:
        return np.inf
    # derivative chain D[j] = j-th derivative, degree n - j
    D = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        D[0, i] = a[i]
    for j in range(1, n + 1):
        for i in range(n + 1 - j):
            D[j, i] = (i + 1) * D[j - 1, i + 1]
    brk = np.empty(n + 2)
    nb = 0
    for j in range(n - 1, -1, -1):          # roots of D[j] between the roots of D[j + 1]
        deg = n - j
        coef = D[j, : deg + 1]
        pts = np.empty(nb + 2)
        pts[0] = 0.0
        for i in range(nb):
            pts[i + 1] = brk[i]
        pts[nb + 1] = T
        nn = 0
        f0 = _peval(coef, deg, pts[0])
        for i in range(nb + 1):
            f1 = _peval(coef, deg, pts[i + 1])
            if (f0 < 0.0 < f1) or (f1 < 0.0 < f0):
                brk[nn] = _refine(coef, deg, pts[i], pts[i + 1], f0)
                nn += 1
            f0 = f1
        nb = nn
    return brk[0] if nb > 0 else np.inf


@numba.njit(cache=True)
def _first_contact(x0, y0, vx, vy, g, cx, R, left, left_zero, T):
    """Earliest entry ``t in [0, T)`` of the parabola ``p(t) = p0 + v t - g t²/2 ŷ`` into one of
    the circles ``(cx[i], 0), R[i]``: the earliest sign change + -> - of the quartic
    ``f(t) = |p(t) - c|² - R²``. Circle ``left`` (the one just left) has its lowest
    ``left_zero`` coefficients zero by construction (1: bounce, ``f(0) = 0``; 2: left with zero
    normal velocity; 3: detachment, ``N = 0``, contact of third order), which are removed
    exactly; any other circle through ``p0`` (a trough corner) has ``f(0) = 0`` removed.
    Returns ``(t, i)``, ``i = -1`` if none."""
    best_t = T
    best = -1
    a = np.empty(5)
    for i in range(len(cx)):
        dx = x0 - cx[i]
        c = np.empty(5)
        c[0] = dx * dx + y0 * y0 - R[i] * R[i]
        c[1] = 2.0 * (dx * vx + y0 * vy)
        c[2] = vx * vx + vy * vy - g * y0
        c[3] = -g * vy
        c[4] = 0.25 * g * g
        nz = 0
        if i == left:
            nz = left_zero
        elif abs(c[0]) <= ON_CIRCLE_TOL * R[i] * R[i]:
            nz = 1
        n = 4 - nz
        for k in range(n + 1):
            a[k] = c[k + nz]
        while n > 0 and a[0] == 0.0:
            for k in range(n):
                a[k] = a[k + 1]
            n -= 1
        if nz > 0 and a[0] < 0.0:     # on the circle and moving into it: immediate contact
            return 0.0, i
        if nz == 0 and c[0] < 0.0:    # start inside a circle (should not happen)
            return 0.0, i
        t = _first_sign_change(a, n, best_t)
        if t < best_t:
            best_t = t
            best = i
    return best_t, best


# ================================================================================================
# Sliding on an arc in closed form (the frictionless arc is a pendulum)
# ================================================================================================
# On circle R the motion obeys φ'' = -(g/R) cos φ with the energy invariant
#   S = sin φ + R φ'²/(2g)   (so v² = 2gR(S - sin φ), N = m g (3 sin φ - 2 S)).
# With k² = (1 + S)/2 and ω0 = sqrt(g/R):
#  S >= 1 (passes the crest):   ω0 k t = F(φ/2 + π/4 | 1/k²)            (monotone in φ)
#  S <  1 (turns at sin φ = S): ω0 t = F(β | k²) from the turning point,
#                               sin²β = (S - sin φ) / (2 k² cos²(φ/2 + π/4))
# (Byrd & Friedman 213.00 / 217.00; checked against quadrature in the tests).


def _arc_F0(phi, S):
    """Elliptic argument ``u`` (F value) of angle ``phi`` and the parameter ``m`` (see above)."""
    k2 = 0.5 * (1.0 + S)
    if S >= 1.0:
        m = 1.0 / k2
        return float(special.ellipkinc(0.5 * phi + 0.25 * math.pi, m)), m
    c = math.cos(0.5 * phi + 0.25 * math.pi)
    s2b = min(max((S - math.sin(phi)) / (2.0 * k2 * c * c), 0.0), 1.0)
    return float(special.ellipkinc(math.asin(math.sqrt(s2b)), k2)), k2


def _arc_time(phi_a, phi_b, S, R, g, to_turn=False):
    """Time to slide from ``phi_a`` to ``phi_b`` on one monotone leg (no turning point inside;
    ``to_turn``: ``phi_b`` is the turning point, where ``β = 0`` exactly)."""
    w0 = math.sqrt(g / R)
    fa, m = _arc_F0(phi_a, S)
    if S >= 1.0:
        fb, _ = _arc_F0(phi_b, S)
        return abs(fb - fa) / (w0 * math.sqrt(0.5 * (1.0 + S)))
    fb = 0.0 if to_turn else _arc_F0(phi_b, S)[0]
    return abs(fb - fa) / w0


def _arc_phi(phi0, S, sig, R, g, tau):
    """Angle after sliding a time ``tau`` (array) from ``phi0`` in direction ``sig`` (sign of
    φ'), on a monotone leg. Vectorised over numpy arrays of equal length."""
    phi0, S, sig, R, tau = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=np.float64))
                                                 for v in (phi0, S, sig, R, tau)))
    out = np.empty_like(tau)
    w0 = np.sqrt(g / R)
    k2 = 0.5 * (1.0 + S)
    a = S >= 1.0
    if a.any():
        m = 1.0 / k2[a]
        u = special.ellipkinc(0.5 * phi0[a] + 0.25 * np.pi, m) + sig[a] * w0[a] * np.sqrt(
            k2[a]) * tau[a]
        with np.errstate(invalid="ignore"):
            amp = special.ellipj(u, m)[3]
        # the separatrix (S = 1) started exactly at the crest is an equilibrium
        amp = np.where(np.isfinite(u), amp, 0.5 * phi0[a] + 0.25 * np.pi)
        out[a] = 2.0 * amp - HALF_PI
    b = ~a
    if b.any():
        m = k2[b]
        p0, Sb = phi0[b], S[b]
        c0 = np.cos(0.5 * p0 + 0.25 * np.pi)
        s2b = np.clip((Sb - np.sin(p0)) / (2.0 * m * c0 * c0), 0.0, 1.0)
        F0 = special.ellipkinc(np.arcsin(np.sqrt(s2b)), m)
        side = np.where(p0 < HALF_PI, 1.0, -1.0)     # right (+) or left (-) of the crest
        approaching = side * sig[b] > 0.0
        u = np.where(approaching, F0 - w0[b] * tau[b], F0 + w0[b] * tau[b])
        u = np.maximum(u, 0.0)
        sn = special.ellipj(u, m)[0]
        c2 = 0.5 * (1.0 - Sb) / (1.0 - m * sn * sn)
        c = side * np.sqrt(np.minimum(c2, 0.5))
        out[b] = 2.0 * np.arccos(c) - HALF_PI
    return np.where(tau == 0.0, phi0, out)           # the start state exactly


# event kinds on an arc
_BOUNDARY, _TURN, _DETACH = 0, 1, 2


def _arc_next(phi, sig, S, phi_lo, phi_hi):
    """Next event on an arc: (kind, angle). Mirrored so that the motion is 'ψ decreasing':
    turning point where sin φ = S (S < 1, ascending), detachment where N = 0, i.e.
    sin φ = 2S/3 (descending; v²/R = g sin φ), else the arc's end (corner or substrate end)."""
    if sig < 0:
        psi, b = phi, phi_lo
    else:
        psi, b = math.pi - phi, math.pi - phi_hi

    def back(p):
        return p if sig < 0 else math.pi - p

    if psi > HALF_PI:                      # ascending towards the crest
        if S <= 1.0:
            psi_t = math.pi - math.asin(min(S, 1.0))
            if b >= psi_t:
                return _BOUNDARY, back(b)
            return _TURN, back(psi_t)
        if b >= HALF_PI:
            return _BOUNDARY, back(b)
    sd = 2.0 * S / 3.0
    if sd < 1.0:
        psi_d = math.asin(sd)
        if psi_d > b:
            return _DETACH, back(min(psi_d, psi))
    elif b < psi:                          # N < 0 already (round-off): leave now
        return _DETACH, phi
    return _BOUNDARY, back(b)


# ================================================================================================
# solve_event
# ================================================================================================
def solve_event(base_x, base_r, body_radius, mass, restitution, x0, y0, vx0, vy0, gravity,
                t_max, output_every, rest_speed=1e-4, *, max_events=1_000_000) -> Trajectory:
    """Exact event-driven rigid-body solution (SPEC §3 ``event``; the reference).

    Parameters
    ----------
    base_x, base_r : base-disc centres ``(x_j, 0)`` (strictly increasing) and radii (m).
    body_radius, mass : moving disc (m, kg). Results other than energies do not depend on mass.
    restitution : float array, normal restitution ``e_j`` of an impact on base disc ``j``.
    x0, y0, vx0, vy0 : initial state. On a circle of the envelope (e.g. the crest of a disc) the
        disc slides if ``N = m(g sin φ - v²/R) >= 0`` and ``v·n = 0``, else it flies.
    gravity : g (m/s², along -y). t_max : s. output_every : sample spacing (s of simulated time).
    rest_speed : rest rule (m/s): the run ends at rest at a trough's corner when the energy of the
        body above the corner, ``E_k + m g (y - y_c)``, is below ``m rest_speed²/2`` (the
        remainder of the inelastic collapse is booked in ``E_beta``). Bounce sequences are cut
        when the outgoing normal speed falls below ``1e-3 rest_speed`` (the disc then slides;
        the dropped normal energy is booked in ``E_beta``).
    max_events : cap against Zeno sequences (status ``unstable``, ``stop_reason`` says why).

    Returns
    -------
    Trajectory (``steps`` = number of events). ``extra_attrs``: ``x_first_turn`` (x of the first
    turning point while sliding, NaN if none), ``t_stop``, ``stop_reason``, ``n_bounce_cuts``.
    """
    wall0 = time.perf_counter()
    prof = CentroidProfile(base_x, base_r, body_radius)
    g = float(gravity)
    if g <= 0:
        raise ValueError("gravity must be positive (along -y)")
    e_arr = np.broadcast_to(np.asarray(restitution, dtype=np.float64), prof.base_x.shape)
    if np.any(e_arr < 0) or np.any(e_arr > 1):
        raise ValueError("restitution must lie in [0, 1]")
    m = float(mass)
    bx, reach = prof.base_x, prof.reach
    env_cx = bx[prof.disc]
    env_R = reach[prof.disc]
    R_max = float(env_R.max())
    u_eps = max(1e-3 * float(rest_speed), 1e-12)
    y_start = float(y0)

    # --- bookkeeping ------------------------------------------------------------------------
    segs_f = []   # flight: (t0, t1, x, y, vx, vy, E_beta)
    segs_a = []   # arc:    (t0, t1, disc, phi0, S, sig, E_beta)
    impacts = {n: [] for n in IMPACT_FIELDS}
    colls = {n: [] for n in COLLISION_FIELDS}
    touched = np.zeros(len(bx), dtype=bool)
    E_beta = 0.0
    info = {"x_first_turn": math.nan, "n_bounce_cuts": 0, "stop_reason": ""}

    t = 0.0
    x, y, vx, vy = float(x0), float(y0), float(vx0), float(vy0)
    status = RUNNING
    events = 0

    def ek(vx_, vy_):
        return 0.5 * m * (vx_ * vx_ + vy_ * vy_)

    def contact_mode(i, x_, y_, vx_, vy_):
        """After a contact on arc i with zero normal velocity: ('slide', i) or ('fly', ...)."""
        k = prof.disc[i]
        phi = math.atan2(y_, x_ - bx[k])
        v2 = vx_ * vx_ + vy_ * vy_
        if g * math.sin(phi) * reach[k] - v2 >= 0.0:
            return ("slide", i)
        return ("fly", i, 2)

    def rest_check(x_, y_, vx_, vy_):
        """Index of the trough corner the body is at rest in, or -1 (rest rule, see docstring)."""
        i = prof.arc_at(x_)
        for c in (i - 1, i):
            if (0 <= c < prof.n_arcs - 1 and prof.trough[c]
                    and bx[prof.disc[c]] <= x_ <= bx[prof.disc[c + 1]]):   # in its basin
                e_rel = 0.5 * (vx_ * vx_ + vy_ * vy_) + g * (y_ - prof.corner_y[c])
                if e_rel < 0.5 * rest_speed * rest_speed:
                    return c
        return -1

    def impact(k, i_arc, x_, y_, vx_, vy_):
        """Impact on base disc k (0-based) at a point of its circle (eq. 20)."""
        nonlocal E_beta
        nx, ny = x_ - bx[k], y_
        nn = math.hypot(nx, ny)
        nx, ny = nx / nn, ny / nn
        vn = vx_ * nx + vy_ * ny
        if vn >= 0.0:          # grazing touch, no normal approach: no impact
            if vn <= 1e-12 * math.hypot(vx_, vy_):
                return vx_ - vn * nx, vy_ - vn * ny, contact_mode(i_arc, x_, y_, vx_, vy_)
            return vx_, vy_, ("fly", i_arc, 1)
        e = float(e_arr[k])
        e_before = ek(vx_, vy_) + m * g * (y_ - y_start)
        vxa, vya = vx_ - (1.0 + e) * vn * nx, vy_ - (1.0 + e) * vn * ny
        dE = 0.5 * m * vn * vn * (1.0 - e * e)
        u = -e * vn
        if u <= u_eps:         # bounce sequence collapsed: drop the normal velocity, slide
            vxa, vya = vxa - u * nx, vya - u * ny
            dE += 0.5 * m * u * u
            u = 0.0
            if e > 0:
                info["n_bounce_cuts"] += 1
        E_beta += dE
        impacts["impact_t"].append(t)
        impacts["impact_x"].append(x_)
        impacts["impact_disc"].append(k + 1)
        impacts["impact_vn"].append(-vn)
        if not touched[k]:
            touched[k] = True
            colls["collision_t"].append(t)
            colls["collision_x"].append(x_)
            colls["collision_disc"].append(k + 1)
            colls["collision_angle"].append(math.atan2(y_, x_ - bx[k]))
            colls["collision_vx_before"].append(vx_)
            colls["collision_vx_after"].append(vxa)
            colls["collision_E_m"].append(e_before)
            colls["collision_dE"].append(dE)
        if u == 0.0:
            return vxa, vya, contact_mode(i_arc, x_, y_, vxa, vya)
        return vxa, vya, ("fly", i_arc, 1)

    # --- initial contact state ----------------------------------------------------------------
    i0 = prof.arc_at(x)
    k0 = prof.disc[i0]
    d0 = math.hypot(x - bx[k0], y)
    if d0 < reach[k0] * (1.0 - 1e-9):
        raise ValueError("the initial position lies inside the substrate (below the centroid "
                         "profile)")
    if x < prof.x_lo or x > prof.x_hi:
        raise ValueError("the initial position is not above the substrate [x_1, x_N]")
    if d0 <= reach[k0] * (1.0 + 1e-9):
        touched[k0] = True
        phi = math.atan2(y, x - bx[k0])
        x, y = bx[k0] + (x - bx[k0]) * reach[k0] / d0, y * reach[k0] / d0   # onto the circle
        y_start = y
        vn = vx * math.cos(phi) + vy * math.sin(phi)
        vscale = math.hypot(vx, vy)
        if abs(vn) <= 1e-12 * vscale:
            vx, vy = vx - vn * math.cos(phi), vy - vn * math.sin(phi)
            mode = contact_mode(i0, x, y, vx, vy)
        elif vn > 0:
            mode = ("fly", i0, 1)
        else:
            vx, vy, mode = impact(k0, i0, x, y, vx, vy)
            events += 1
    else:
        mode = ("fly", -1, 0)
    initial = (x, y, vx, vy)

    def go_rest(c, x_, y_, vx_, vy_):
        """Rest at trough corner c: what is left above the rest point is dissipated by the
        remaining (infinitely many, geometrically shrinking) impacts."""
        nonlocal E_beta
        xc, yc = float(prof.corner_x[c]), float(prof.corner_y[c])
        E_beta += ek(vx_, vy_) + m * g * (y_ - yc)
        return xc, yc, 0.0, 0.0

    def settle(x_, y_, vx_, vy_):
        c = rest_check(x_, y_, vx_, vy_)
        if c >= 0:
            return (REST,) + go_rest(c, x_, y_, vx_, vy_)
        return (RUNNING, x_, y_, vx_, vy_)

    # --- event loop ---------------------------------------------------------------------------
    while status == RUNNING:
        if events >= max_events:
            status, info["stop_reason"] = UNSTABLE, f"event cap ({max_events}) reached"
            break
        if not all(map(math.isfinite, (x, y, vx, vy))):
            status, info["stop_reason"] = UNSTABLE, "non-finite state"
            break
        events += 1
        if mode[0] == "slide":
            i = mode[1]
            k = prof.disc[i]
            cx, R = bx[k], reach[k]
            phi = math.atan2(y, x - cx)
            sphi, cphi = math.sin(phi), math.cos(phi)
            phid = (-vx * sphi + vy * cphi) / R
            S = sphi + R * phid * phid / (2.0 * g)
            if phid == 0.0 and abs(cphi) < 1e-15 and S >= 1.0:
                # at rest on a crest: an (unstable) equilibrium, stays until t_max
                segs_a.append((t, t_max, k, phi, 1.0, -1.0, E_beta))
                t, status = t_max, T_MAX
                info["stop_reason"] = "equilibrium on a crest"
                break
            sig = math.copysign(1.0, phid) if phid != 0.0 else -math.copysign(1.0, cphi)
            kind, phe = _arc_next(phi, sig, S, prof.phi_lo[i], prof.phi_hi[i])
            dt_e = _arc_time(phi, phe, S, R, g, to_turn=(kind == _TURN))
            if t + dt_e >= t_max:
                segs_a.append((t, t_max, k, phi, S, sig, E_beta))
                phe = float(_arc_phi(phi, S, sig, R, g, t_max - t)[0])
                t, kind = t_max, -1
            else:
                segs_a.append((t, t + dt_e, k, phi, S, sig, E_beta))
                t += dt_e
            sp, cp = math.sin(phe), math.cos(phe)
            v = 0.0 if kind == _TURN else math.sqrt(max(2.0 * g * R * (S - sp), 0.0))
            x, y = cx + R * cp, R * sp
            vx, vy = -sig * v * sp, sig * v * cp
            if kind == -1:
                status = T_MAX
            elif kind == _TURN:
                if math.isnan(info["x_first_turn"]):
                    info["x_first_turn"] = x
                status, x, y, vx, vy = settle(x, y, vx, vy)
            elif kind == _DETACH:
                mode = ("fly", i, 3)
            else:  # the arc's end: a trough corner (impact on the next arc) or the substrate end
                j = i - 1 if sig > 0 else i + 1
                if j < 0 or j >= prof.n_arcs:
                    status = OFF_SUBSTRATE
                else:
                    vx, vy, mode = impact(prof.disc[j], j, x, y, vx, vy)
                    status, x, y, vx, vy = settle(x, y, vx, vy)
        else:  # flight (closed form); next contact = earliest root of the quartics
            _, left_arc, left_zero = mode
            t_floor = (vy + math.sqrt(vy * vy + 2.0 * g * max(y, 0.0))) / g
            if vx > 0:
                t_exit = (prof.x_hi - x) / vx
            elif vx < 0:
                t_exit = (prof.x_lo - x) / vx
            else:
                t_exit = math.inf
            t_left = t_max - t
            T = min(t_floor, t_exit, t_left)
            xa, xb = (x, x + vx * T) if vx >= 0 else (x + vx * T, x)
            # candidate circles: every envelope circle that can reach the flight's x-range
            # (centres are sorted; the first entry into the union is always on the envelope)
            lo = int(np.searchsorted(env_cx, xa - R_max, side="left"))
            hi = int(np.searchsorted(env_cx, xb + R_max, side="right"))
            left = left_arc - lo if lo <= left_arc < hi else -1
            th, ih = _first_contact(x, y, vx, vy, g, env_cx[lo:hi], env_R[lo:hi], left,
                                    left_zero, T)
            dt_e = th if ih >= 0 else T
            segs_f.append((t, t + dt_e, x, y, vx, vy, E_beta))
            x, y = x + vx * dt_e, y + vy * dt_e - 0.5 * g * dt_e * dt_e
            vy = vy - g * dt_e
            t += dt_e
            if ih >= 0:
                i = lo + ih
                k = prof.disc[i]
                dx, dy = x - bx[k], y
                dd = math.hypot(dx, dy)
                x, y = bx[k] + reach[k] * dx / dd, reach[k] * dy / dd   # snap onto the circle
                vx, vy, mode = impact(k, i, x, y, vx, vy)
                status, x, y, vx, vy = settle(x, y, vx, vy)
            elif T == t_left:
                t, status = t_max, T_MAX
            elif T == t_exit:
                x = prof.x_hi if vx > 0 else prof.x_lo
                status = OFF_SUBSTRATE
            else:
                status, info["stop_reason"] = UNSTABLE, "fell below the base line"

    if not info["stop_reason"]:
        info["stop_reason"] = {REST: "rest rule met in a trough", T_MAX: "t_max reached",
                               OFF_SUBSTRATE: "the centre left [x_1, x_N]"}.get(status, "")
    info["t_stop"] = t
    fx = fy = 0.0
    if status == REST:                       # resting on the two arcs of the trough
        fy = m * g
    elif mode[0] == "slide" and status == T_MAX and segs_a:
        k = prof.disc[mode[1]]
        phi = math.atan2(y, x - bx[k])
        nf = max(m * (g * math.sin(phi) - (vx * vx + vy * vy) / reach[k]), 0.0)
        fx, fy = nf * math.cos(phi), nf * math.sin(phi)
    samples = _event_samples(prof, g, m, y_start, segs_f, segs_a, t, float(output_every),
                             (t, x, y, vx, vy, E_beta, fx, fy), initial)
    return Trajectory(
        samples=samples,
        collisions={n: np.asarray(v, dtype=np.int64 if n == "collision_disc" else np.float64)
                    for n, v in colls.items()},
        impacts={n: np.asarray(v, dtype=np.int64 if n == "impact_disc" else np.float64)
                 for n, v in impacts.items()},
        status=STATUS_NAMES[status], steps=events, wall_seconds=time.perf_counter() - wall0,
        extra_attrs=dict(info),
    )


def _event_samples(prof, g, m, y_start, segs_f, segs_a, t_end, every, final, initial):
    """Decimated samples every ``every`` s of the piecewise closed-form solution, plus the
    initial and the final state. Arcs are evaluated with the Jacobi amplitude (vectorised)."""
    tg = np.arange(0.0, t_end, every) if t_end > 0 else np.zeros(0)
    if len(tg) == 0 or tg[0] != 0.0:
        tg = np.concatenate([[0.0], tg])
    n = len(tg)
    X, Y, VX, VY, EB = (np.zeros(n) for _ in range(5))
    FX, FY = np.zeros(n), np.zeros(n)
    filled = np.zeros(n, dtype=bool)
    kinds = [(0, s) for s in segs_f] + [(1, s) for s in segs_a]
    if kinds:
        kinds.sort(key=lambda ks: (ks[1][0], ks[1][1]))
        t0s = np.array([s[0] for _, s in kinds])
        idx = np.searchsorted(t0s, tg, side="right") - 1
        ok = idx >= 0
        fl = np.array([kd == 0 for kd, _ in kinds])
        # flights
        sel = ok & fl[np.maximum(idx, 0)]
        if sel.any():
            P = np.array([[s[2], s[3], s[4], s[5], s[6]] if kd == 0 else [0] * 5
                          for kd, s in kinds])[idx[sel]]
            tau = tg[sel] - t0s[idx[sel]]
            X[sel] = P[:, 0] + P[:, 2] * tau
            Y[sel] = P[:, 1] + P[:, 3] * tau - 0.5 * g * tau * tau
            VX[sel] = P[:, 2]
            VY[sel] = P[:, 3] - g * tau
            EB[sel] = P[:, 4]
            filled |= sel
        sel = ok & ~fl[np.maximum(idx, 0)]
        if sel.any():
            P = np.array([[s[2], s[3], s[4], s[5], s[6]] if kd == 1 else [0] * 5
                          for kd, s in kinds])[idx[sel]]
            k = P[:, 0].astype(np.int64)
            R = prof.reach[k]
            tau = tg[sel] - t0s[idx[sel]]
            phi = _arc_phi(P[:, 1], P[:, 2], P[:, 3], R, g, tau)
            sp, cp = np.sin(phi), np.cos(phi)
            v = np.sqrt(np.maximum(2.0 * g * R * (P[:, 2] - sp), 0.0))
            X[sel] = prof.base_x[k] + R * cp
            Y[sel] = R * sp
            VX[sel] = -P[:, 3] * v * sp
            VY[sel] = P[:, 3] * v * cp
            EB[sel] = P[:, 4]
            N = np.maximum(m * g * (3.0 * sp - 2.0 * P[:, 2]), 0.0)
            FX[sel], FY[sel] = N * cp, N * sp
            filled |= sel
    if filled[0]:                            # the start state exactly (not re-evaluated)
        X[0], Y[0], VX[0], VY[0] = initial
    tf, xf, yf, vxf, vyf, ebf, fxf, fyf = final
    rest = ~filled
    X[rest], Y[rest], VX[rest], VY[rest], EB[rest] = xf, yf, vxf, vyf, ebf
    FX[rest], FY[rest] = fxf, fyf
    if tg[-1] < tf or n == 1:
        tg = np.append(tg, tf)
        X, Y, VX, VY, EB, FX, FY = (np.append(a, b) for a, b in zip(
            (X, Y, VX, VY, EB, FX, FY), (xf, yf, vxf, vyf, ebf, fxf, fyf)))
    else:                                    # the last grid time is the final time
        X[-1], Y[-1], VX[-1], VY[-1], EB[-1], FX[-1], FY[-1] = xf, yf, vxf, vyf, ebf, fxf, fyf
    out = {"time": tg, "x": X, "y": Y, "vx": VX, "vy": VY,
           "omega": np.zeros_like(tg), "theta": np.zeros_like(tg),
           "E_k": 0.5 * m * (VX * VX + VY * VY), "E_s": np.zeros_like(tg),
           "U": m * g * (Y - y_start), "E_beta": EB,
           "contact_force_x": FX, "contact_force_y": FY}
    return out

