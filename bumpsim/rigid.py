"""Rigid-body ("analytical") model of a disc travelling over a row of fixed base discs.

SPEC §3, paper §2.3 (eqs. 4-38, flowchart Fig. 6). Bodies are rigid and frictionless: the centre
of the moving disc (radius ``r``) lives on the *centroid profile*, the upper envelope of the
circles of radius ``R_j = r + r_j`` about the base centres ``(x_j, 0)``. Phases: flight
(parabola), sliding on an arc (energy conserved, contact force ``N = m(g sin φ - v²/R_j) ≥ 0``),
impact (normal velocity ``v_n -> -e_j v_n``, tangential kept, eq. 20), rest (inelastic collapse in
a trough).

Two solvers, both pure functions ``arrays -> Trajectory`` (no scene knowledge):

* :func:`solve_event` -- exact event-driven reference. Flight in closed form, contact times from
  the parabola-circle quartic (isolated by its derivative chain and polished to round-off),
  sliding in closed form (the frictionless arc is a pendulum: times are incomplete elliptic
  integrals, positions Jacobi amplitudes); all event *states* (corner, detachment, turning
  angles) are algebraic, so the event sequence does not depend on any tolerance.
* :func:`solve_paper` -- the paper's own time-stepped algorithm with the typos of SPEC §3 fixed,
  in a numba kernel (its whole ``@njit`` call graph lives in this module, STACK.md).

Angles: ``φ`` (``γ`` in the paper) is the angle of the centre line from +x, anticlockwise
positive (eq. 17). Indices are 0-based inside, 1-based in every reported disc number.
See ``docs/rigid.md`` for the method, the rest rule and the validation tables.
"""
from __future__ import annotations

import math
import time

import numba
import numpy as np
from scipy import special

from . import surfaces
from .trajectory import (COLLISION_FIELDS, IMPACT_FIELDS, OFF_SUBSTRATE, REST, RUNNING,
                         SAMPLE_FIELDS, STATUS_NAMES, T_MAX, UNSTABLE, Trajectory)

HALF_PI = 0.5 * math.pi
#: relative tolerance of "the point lies on circle k": |D² - R²| <= ON_CIRCLE_TOL R²
ON_CIRCLE_TOL = 1e-12


# ================================================================================================
# Geometry: the centroid profile (SPEC §3, §4 "irregular surfaces")
# ================================================================================================
class CentroidProfile:
    """Upper envelope of the circles ``R_j = r + r_j`` about ``(x_j, 0)``, clipped to the
    substrate ``[x_1, x_N]``.

    Because ``R_j² - (x - x_j)² = (R_j² - x_j²) + 2 x_j x - x²`` the envelope is the upper
    envelope of the *lines* ``A_j + 2 x_j x`` (a convex-hull sweep over discs sorted by ``x_j``):
    every disc appears at most once, in order of ``x_j``, and a disc lying wholly below its
    neighbours' envelope (paper §4.6) does not appear at all. Consecutive arcs meet at a *corner*
    (possibly formed by non-adjacent discs); every corner is a concave kink, so reaching one while
    sliding is always an impact on the next arc.

    Attributes (arrays over envelope arcs ``i``, in order of increasing x)
    ----------------------------------------------------------------------
    disc : 0-based base-disc index of arc ``i``
    xl, xr : x-limits of arc ``i`` on the envelope (the substrate ends ``x_1``/``x_N`` at the
        outer arcs)
    phi_hi, phi_lo : the corresponding angles on the circle (left end = larger angle)
    corner_x, corner_y : corner between arc ``i`` and ``i + 1`` (length ``n_arcs - 1``)
    trough : bool per corner: the corner is a local minimum of the profile (a trough bottom,
        ``x_left_disc < corner_x < x_right_disc``)
    """

    def __init__(self, base_x, base_r, body_radius):
        base_x = np.ascontiguousarray(base_x, dtype=np.float64)
        base_r = np.ascontiguousarray(base_r, dtype=np.float64)
        if base_x.ndim != 1 or base_x.shape != base_r.shape or len(base_x) < 1:
            raise ValueError("base_x and base_r must be 1-D arrays of the same length >= 1")
        if np.any(np.diff(base_x) <= 0):
            raise ValueError("base_x must be strictly increasing")
        if np.any(base_r <= 0) or body_radius <= 0:
            raise ValueError("radii must be positive")
        self.base_x, self.base_r, self.body_radius = base_x, base_r, float(body_radius)
        self.reach = body_radius + base_r
        self.x_lo, self.x_hi = float(base_x[0]), float(base_x[-1])
        xs, R = base_x, self.reach
        arcs = surfaces.centroid_arcs(base_x, base_r, self.body_radius)
        self.disc = np.array([a[0] for a in arcs], dtype=np.int64)
        self.xl = np.array([a[1] for a in arcs])
        self.xr = np.array([a[2] for a in arcs])
        d = self.disc
        self.corner_x = self.xr[:-1].copy()
        dxl = self.corner_x - xs[d[:-1]]
        dxr = self.corner_x - xs[d[1:]]
        # the better conditioned of the two circles through the corner
        yl = np.sqrt(np.maximum(R[d[:-1]] ** 2 - dxl ** 2, 0.0))
        yr = np.sqrt(np.maximum(R[d[1:]] ** 2 - dxr ** 2, 0.0))
        self.corner_y = np.where(np.abs(dxl) < np.abs(dxr), yl, yr)
        if np.any(self.corner_y < self.body_radius):
            j = int(np.argmax(self.corner_y < self.body_radius))
            raise ValueError(
                f"the gap between base discs {d[j] + 1} and {d[j + 1] + 1} is so wide that the "
                "body would touch the base line y = 0 (not modelled)")
        self.trough = (xs[d[:-1]] < self.corner_x) & (self.corner_x < xs[d[1:]])
        self.phi_hi = np.arctan2(np.sqrt(np.maximum(R[d] ** 2 - (self.xl - xs[d]) ** 2, 0)),
                                 self.xl - xs[d])
        self.phi_lo = np.arctan2(np.sqrt(np.maximum(R[d] ** 2 - (self.xr - xs[d]) ** 2, 0)),
                                 self.xr - xs[d])
        self.arc_of_disc = np.full(len(xs), -1, dtype=np.int64)
        self.arc_of_disc[d] = np.arange(len(d))

    @property
    def n_arcs(self) -> int:
        return len(self.disc)

    def arc_at(self, x: float) -> int:
        """Envelope arc whose x-interval contains ``x`` (clipped to the first/last arc)."""
        return int(min(np.searchsorted(self.xr, x, side="left"), self.n_arcs - 1))

    def height(self, x):
        """Centroid-profile height ``max_j sqrt(R_j² - (x - x_j)²)`` at ``x`` (array ok)."""
        x = np.asarray(x, dtype=np.float64)
        i = np.minimum(np.searchsorted(self.xr, x, side="left"), self.n_arcs - 1)
        k = self.disc[i]
        return np.sqrt(np.maximum(self.reach[k] ** 2 - (x - self.base_x[k]) ** 2, 0.0))

    def hidden_discs(self) -> np.ndarray:
        """0-based indices of base discs that are not on the envelope (never touched)."""
        return np.flatnonzero(self.arc_of_disc < 0)


# ================================================================================================
# numba helpers for the event solver: earliest contact of a parabola with a set of circles
# ================================================================================================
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
    out = {"t": tg, "x": X, "y": Y, "vx": VX, "vy": VY,
           "omega": np.zeros_like(tg), "theta": np.zeros_like(tg),
           "E_k": 0.5 * m * (VX * VX + VY * VY), "E_s": np.zeros_like(tg),
           "U": m * g * (Y - y_start), "E_beta": EB,
           "contact_force_x": FX, "contact_force_y": FY}
    return out


# ================================================================================================
# solve_paper: the paper's time-stepped algorithm (§2.3.1-2.3.4, eqs. 4-38, Fig. 6)
# ================================================================================================
_FLY, _SLIDE = 0, 1


@numba.njit(cache=True)
def _paper_arc_at(x, i, env_xr):
    """Current base disc by the §2.3.3 switch rule ("if x^t > x_j + r_j, disc j+1 becomes the
    current disc"), generalised to the envelope corners (both directions, any row)."""
    n = len(env_xr)
    while i < n - 1 and x > env_xr[i]:
        i += 1
    while i > 0 and x < env_xr[i - 1]:
        i -= 1
    return i


@numba.njit(cache=True)
def _paper_slide(x, y, w, cx, R, g, tau):
    """One sliding update over ``tau`` (eqs. 29-38). ``w`` is the paper's ω, positive
    clockwise (§2.3.3: θ clockwise, γ anticlockwise). Returns x, y, vx, vy, ω, turned."""
    gam = math.atan2(y, x - cx)                       # eq. 17
    wd = g * math.cos(gam) / R                        # eq. 30
    th = w * tau + 0.5 * wd * tau * tau               # eq. 31 (second term uses ω̇, SPEC §3)
    gn = gam - th                                     # eq. 32
    xn = x + R * (math.cos(gn) - math.cos(gam))       # eq. 33
    yn = y + R * (math.sin(gn) - math.sin(gam))       # eq. 34
    rad = w * w - 2.0 * g * (yn - y) / (R * R)        # eq. 35
    s = 1.0 if w > 0.0 else -1.0
    if w == 0.0:
        s = 1.0 if wd > 0.0 else -1.0
    # turning point: eq. 35 has no real root, or ω (whose sign eq. 35 keeps) would change sign
    # within the step (ω + ω̇τ), where eq. 31 already moves the disc backwards
    turned = rad <= 0.0 or (w != 0.0 and (w + wd * tau) * w <= 0.0)
    if turned:
        wn = 0.0                                      # ω -> 0: v_x = 0 ends the flowchart
    else:
        wn = s * math.sqrt(rad)
    vs = -wn * R            # eq. 36 (v_s along t = (-sin γ, cos γ), anticlockwise; ω clockwise)
    vxn = -vs * math.sin(gn)                          # eqs. 37-38 as v = v_s t (SPEC §3 fix of
    vyn = vs * math.cos(gn)                           # the same mix-up as eqs. 18-19)
    return xn, yn, vxn, vyn, wn, turned


@numba.njit(cache=True)
def _paper_kernel(env_cx, env_R, env_xr, env_e, env_disc, x_lo, x_hi, mass, g, x0, y0, vx0, vy0,
                  t_max, dt, every, max_imp, rebound_gravity):
    n_env = len(env_cx)
    n_samp = int(t_max / every) + 3
    samp = np.zeros((n_samp, 13))
    ns = 0
    colls = np.zeros((n_env + 1, 8))
    nc = 0
    imps = np.zeros((max_imp, 4))
    ni = 0
    n_imp_total = 0
    touched = np.zeros(n_env, dtype=np.bool_)
    status = RUNNING
    x, y, vx, vy = x0, y0, vx0, vy0
    i = _paper_arc_at(x, 0, env_xr)
    D = math.hypot(x - env_cx[i], y)                  # eq. 4
    R = env_R[i]
    w = 0.0
    i_s = -1
    if abs(D - R) <= 1e-9 * R:                       # D = R: sliding (eq. 29 at departure)
        mode = _SLIDE
        i_s = i
        touched[i] = True
        gam = math.atan2(y, x - env_cx[i])
        x, y = env_cx[i] + R * math.cos(gam), R * math.sin(gam)
        w = -(-vx * math.sin(gam) + vy * math.cos(gam)) / R
    elif D > R:
        mode = _FLY
    else:
        mode = _FLY
        status = UNSTABLE
    y_start = y
    Eb = 0.0
    n_steps = int(math.ceil(t_max / dt - 1e-9))
    step = 0
    t = 0.0
    next_sample = 0.0
    last_coll = -1
    while True:
        # ---- output (decimated) -----------------------------------------------------------
        if t >= next_sample - 1e-12 * every or status != RUNNING:
            if ns < n_samp:
                fx = 0.0
                fy = 0.0
                if mode == _SLIDE:
                    gam = math.atan2(y, x - env_cx[i_s])
                    nf = mass * (g * math.sin(gam) - (vx * vx + vy * vy) / env_R[i_s])
                    fx = nf * math.cos(gam)
                    fy = nf * math.sin(gam)
                samp[ns, 0] = t
                samp[ns, 1] = x
                samp[ns, 2] = y
                samp[ns, 3] = vx
                samp[ns, 4] = vy
                samp[ns, 7] = 0.5 * mass * (vx * vx + vy * vy)
                samp[ns, 9] = mass * g * (y - y_start)
                samp[ns, 10] = Eb
                samp[ns, 11] = fx
                samp[ns, 12] = fy
                ns += 1
            next_sample = (math.floor(t / every + 1e-9) + 1.0) * every
        if status != RUNNING:
            break
        if step >= n_steps:
            status = T_MAX
            continue
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(vx)
                and math.isfinite(vy)):
            status = UNSTABLE
            continue
        step += 1
        t_new = step * dt
        h = t_new - t
        # ---- tentative update of the current motion ---------------------------------------
        turned = False
        if mode == _SLIDE:
            xn, yn, vxn, vyn, wn, turned = _paper_slide(x, y, w, env_cx[i_s], env_R[i_s], g, h)
        else:
            vxn = vx                                  # eq. 7
            vyn = vy - g * h                          # eq. 8 (sign fixed, SPEC §3)
            xn = x + vx * h                           # eq. 9
            yn = y + 0.5 * (vyn + vy) * h             # eq. 10
            wn = 0.0
        if xn < x_lo or xn > x_hi:
            x, y, vx, vy, t = xn, yn, vxn, vyn, t_new
            status = OFF_SUBSTRATE
            continue
        j = _paper_arc_at(xn, i, env_xr)              # contact check with the next disc
        Dn = math.hypot(xn - env_cx[j], yn)           # eq. 4 at t + Δt
        Rj = env_R[j]
        if mode == _SLIDE and j == i_s:               # D = R: still sliding on disc j
            x, y, vx, vy, w, t, i = xn, yn, vxn, vyn, wn, t_new, j
            if turned:
                status = REST
            continue
        if Dn > Rj:                                   # D > R: flying (bouncing)
            x, y, vx, vy, t, i = xn, yn, vxn, vyn, t_new, j
            mode = _FLY
            continue
        # ---- D < R: a collision within the step (eqs. 11-28), from the state at t ----------
        cxj = env_cx[j]
        ddx = x - cxj
        a = vx * vx + vy * vy
        b = 2.0 * (ddx * vx + y * vy)
        c = ddx * ddx + y * y - Rj * Rj
        disc = b * b - 4.0 * a * c
        if a == 0.0:
            tau = 0.0
        elif disc >= 0.0:                             # eqs. 11-13: the root nearest x^t
            q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
            r1 = q / a
            r2 = c / q if q != 0.0 else r1
            tau = r1 if abs(r1) <= abs(r2) else r2
        else:                                         # line misses the circle: closest point
            tau = -b / (2.0 * a)
        dt0 = min(abs(tau), h)                        # eq. 14
        xc = x + vx * tau
        yc = y + vy * tau
        if disc < 0.0 or a == 0.0:                    # put the contact point on the circle
            gg = math.atan2(yc, xc - cxj)
            xc, yc = cxj + Rj * math.cos(gg), Rj * math.sin(gg)
        vxc = vx                                      # eq. 15
        rad = vy * vy - 2.0 * g * (yc - y)            # eq. 16 (sign of g as in eq. 8)
        vyc = (1.0 if vy > 0.0 else -1.0) * math.sqrt(max(rad, 0.0))
        gam = math.atan2(yc, xc - cxj)                # eq. 17
        cg, sg = math.cos(gam), math.sin(gam)
        vn = vxc * cg + vyc * sg                      # eq. 19 fixed: v_n = v·n
        vs = -vxc * sg + vyc * cg                     # eq. 18 fixed: v_s = v·t
        tc = t + dt0
        if vn < 0.0:
            e = env_e[j]
            vnr = -e * vn                             # eqs. 20-22
            dE = 0.5 * mass * (vn * vn - vnr * vnr)
            Eb += dE
            n_imp_total += 1
            if ni < max_imp:
                imps[ni, 0] = tc
                imps[ni, 1] = xc
                imps[ni, 2] = env_disc[j] + 1
                imps[ni, 3] = -vn
                ni += 1
            last_coll = -1
            if not touched[j]:
                touched[j] = True
                colls[nc, 0] = tc
                colls[nc, 1] = xc
                colls[nc, 2] = env_disc[j] + 1
                colls[nc, 3] = gam
                colls[nc, 4] = vxc
                colls[nc, 5] = -vs * sg + vnr * cg
                colls[nc, 6] = 0.5 * mass * (vxc * vxc + vyc * vyc) + mass * g * (yc - y_start)
                colls[nc, 7] = dE
                last_coll = nc
                nc += 1
        else:
            vnr = vn
        vx1 = -vs * sg + vnr * cg                     # eq. 23 fixed: v = v_s t + v_n n
        vy1 = vs * cg + vnr * sg                      # eq. 24 fixed
        tau2 = h - dt0
        vx2 = vx1                                     # eq. 25
        vy2 = vy1 - g * tau2                          # eq. 26 (sign of g as in eq. 8)
        x2 = xc + vx1 * tau2                          # eq. 27
        if rebound_gravity:
            y2 = yc + 0.5 * (vy1 + vy2) * tau2        # eq. 28 with gravity (as eq. 10)
        else:
            y2 = yc + vy1 * tau2                      # eq. 28 as printed
        j2 = _paper_arc_at(x2, j, env_xr)
        if math.hypot(x2 - env_cx[j2], y2) > env_R[j2]:   # D > R: the next bounce
            x, y, vx, vy, t, i = x2, y2, vx2, vy2, t_new, j2
            mode = _FLY
            continue
        # D <= R: the remaining bounces are skipped and the disc slides (eqs. 29-38)
        if vnr > 0.0:
            dEs = 0.5 * mass * vnr * vnr
            Eb += dEs
            if last_coll >= 0:
                colls[last_coll, 7] += dEs
                colls[last_coll, 5] = -vs * sg
        w = -vs / Rj                                  # eq. 29 (ω clockwise positive)
        mode = _SLIDE
        i_s = j
        xs, ys, vxs, vys, ws, turned = _paper_slide(xc, yc, w, cxj, Rj, g, tau2)
        x, y, vx, vy, w, t, i = xs, ys, vxs, vys, ws, t_new, j
        if turned:
            status = REST
    return samp[:ns], colls[:nc], imps[:ni], status, step, n_imp_total


def solve_paper(base_x, base_r, body_radius, mass, restitution, x0, y0, vx0, vy0, gravity,
                t_max, dt, output_every, *, rebound_gravity=True,
                max_impacts=200_000) -> Trajectory:
    """The paper's own time-stepped rigid-body algorithm (paper §2.3, eqs. 4-38, Fig. 6; SPEC §3
    ``paper``), with the typos fixed as SPEC §3 lists and the choices below.

    Per step Δt: *flight* by eqs. 7-10 (eq. 8: ``v_y <- v_y - gΔt``); contact criterion
    ``D_j`` vs ``r + r_j`` (eq. 4) on the current base disc, switched to the next disc when ``x``
    passes the corner (§2.3.3; generalised to the envelope, both directions). If ``D < R`` at the
    step's end, the collision instant comes from the straight line through the state at ``t``
    (eqs. 11-14, the root nearest ``x^t``), ``v_y`` from eq. 16, the impact from eqs. 17-24 with
    ``n = (cos γ, sin γ)``, ``t = (-sin γ, cos γ)``, ``v_n = v·n``, ``v_s = v·t``,
    ``v = v_s t - e v_n n``, and the rebound over ``Δt - Δt0`` from eqs. 25-28; if the disc is
    then again at/inside the circle, the remaining bounces are skipped (their normal energy booked
    in ``E_beta``) and the disc *slides* from the impact point (eqs. 29-38: ω from eq. 29, ω̇ from
    eq. 30, θ from eq. 31 with ω̇ in its second term, position eqs. 32-34, |ω| from energy eq. 35,
    ``v = v_s t``). The run ends (status ``rest``) when ``v_x`` becomes 0 -- the flowchart's exit --
    i.e. at the first turning point while sliding (eq. 35's radicand <= 0).

    Choices where the printed text is silent or inconsistent (docs/rigid.md):
    * the sign of g in eqs. 16 and 26 follows the eq. 8 fix (g > 0 along -y);
    * ω (eqs. 29-36) is clockwise positive as §2.3.3 defines θ, so with SPEC's anticlockwise
      ``t`` ``ω = -v_s/R``; eqs. 37-38 are read as ``v = v_s t`` (the eq. 18-19 mix-up);
    * ``rebound_gravity=True``: eq. 28 includes gravity like eq. 10; as printed (False) the
      straight rebound line always leaves a convex circle, so the "skip the remaining bounces,
      slide" branch of §2.3.2 could never be taken;
    * no detachment test exists in the paper (sliding keeps ``D = R``); kept that way.

    Returns a :class:`Trajectory` (``steps`` = time steps; ``extra_attrs``: ``dt``,
    ``impacts_total``, ``impacts_truncated``, ``x_first_turn``).
    """
    wall0 = time.perf_counter()
    prof = CentroidProfile(base_x, base_r, body_radius)
    e_arr = np.broadcast_to(np.asarray(restitution, dtype=np.float64), prof.base_x.shape)
    if not (dt > 0 and output_every > 0 and t_max >= 0):
        raise ValueError("dt, output_every must be > 0 and t_max >= 0")
    d = prof.disc
    samp, colls, imps, status, steps, n_imp = _paper_kernel(
        prof.base_x[d].copy(), prof.reach[d].copy(), prof.xr.copy(),
        np.ascontiguousarray(e_arr[d]), d.copy(), prof.x_lo, prof.x_hi, float(mass),
        float(gravity), float(x0), float(y0), float(vx0), float(vy0), float(t_max), float(dt),
        float(output_every), int(max_impacts), bool(rebound_gravity))
    samples = {name: np.ascontiguousarray(samp[:, k]) for k, name in enumerate(SAMPLE_FIELDS)}
    collisions = {name: colls[:, k].copy() for k, name in enumerate(COLLISION_FIELDS)}
    collisions["collision_disc"] = collisions["collision_disc"].astype(np.int64)
    impacts = {name: imps[:, k].copy() for k, name in enumerate(IMPACT_FIELDS)}
    impacts["impact_disc"] = impacts["impact_disc"].astype(np.int64)
    st = int(status)
    return Trajectory(
        samples=samples, collisions=collisions, impacts=impacts, status=STATUS_NAMES[st],
        steps=int(steps), wall_seconds=time.perf_counter() - wall0,
        extra_attrs={"dt": float(dt), "impacts_total": int(n_imp),
                     "impacts_truncated": int(n_imp > max_impacts),
                     "x_first_turn": float(samples["x"][-1]) if st == REST else math.nan,
                     "rebound_gravity": int(bool(rebound_gravity))},
    )
