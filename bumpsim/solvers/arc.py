"""Sliding of the rigid disc on an arc in closed form (SPEC §3 ``event``, §9.1): the frictionless
arc is a pendulum whose vertical is the (possibly tilted) gravity. With ``ψ = φ - θ``, the
centre-line angle measured from the tilted horizontal, ``ψ'' = -(g/R) cos ψ``; times are
incomplete elliptic integrals of the first kind and positions Jacobi amplitudes. Both are
implemented here (Carlson's ``R_F``, the arithmetic-geometric mean), since scipy cannot be
called from numba. Angles in rad, lengths in m, times in s. Used by
:mod:`bumpsim.solvers.event_kernel`.
"""
from __future__ import annotations

import math

import numba
import numpy as np

HALF_PI = 0.5 * math.pi
#: machine epsilon (the elliptic functions iterate to it)
_EPS = 2.220446049250313e-16
# event kinds on an arc
ARC_BOUNDARY, ARC_TURN, ARC_DETACH = 0, 1, 2


# ================================================================================================
# Elliptic integral of the first kind and the Jacobi amplitude (parameter m = k², as
# scipy.special.ellipkinc / ellipj)
# ================================================================================================
@numba.njit(cache=True)
def carlson_rf(x, y, z):
    """Carlson's symmetric integral ``R_F(x, y, z) = ½ ∫_0^∞ dt / √((t+x)(t+y)(t+z))``
    (x, y, z >= 0, at most one zero) by the duplication theorem to round-off
    (B. C. Carlson, Numer. Algorithms 10, 13 (1995), algorithm for R_F, with r = machine
    epsilon and the fifth-order series)."""
    a0 = (x + y + z) / 3.0
    q = max(abs(a0 - x), abs(a0 - y), abs(a0 - z)) / (3.0 * _EPS) ** (1.0 / 6.0)
    xn, yn, zn, an = x, y, z, a0
    f = 1.0                       # 4^-n
    for _ in range(100):
        if f * q < abs(an):
            break
        sx, sy, sz = math.sqrt(xn), math.sqrt(yn), math.sqrt(zn)
        lam = sx * sy + sy * sz + sz * sx
        xn = 0.25 * (xn + lam)
        yn = 0.25 * (yn + lam)
        zn = 0.25 * (zn + lam)
        an = 0.25 * (an + lam)
        f *= 0.25
    X = (a0 - x) * f / an
    Y = (a0 - y) * f / an
    Z = -(X + Y)
    E2 = X * Y - Z * Z
    E3 = X * Y * Z
    return (1.0 - E2 / 10.0 + E3 / 14.0 + E2 * E2 / 24.0 - 3.0 * E2 * E3 / 44.0) / math.sqrt(an)


@numba.njit(cache=True)
def ellip_k(m):
    """Complete elliptic integral of the first kind ``K(m)`` (``inf`` at m = 1)."""
    if m == 1.0:
        return np.inf
    return carlson_rf(0.0, 1.0 - m, 1.0)


@numba.njit(cache=True)
def ellip_f(phi, m):
    """Incomplete elliptic integral of the first kind ``F(φ | m) = ∫_0^φ dθ/√(1 - m sin²θ)``,
    m <= 1 (as ``scipy.special.ellipkinc``): ``sin φ R_F(cos²φ, 1 - m sin²φ, 1)`` after reducing
    φ to [-π/2, π/2] by ``F(φ + nπ) = F(φ) + 2nK``. ``inf`` where it diverges (m = 1, |φ| >= π/2)."""
    if m == 0.0:
        return phi
    if not math.isfinite(phi):
        return phi
    n = math.floor(phi / math.pi + 0.5)
    r = phi - n * math.pi
    if m == 1.0:
        if n != 0.0 or abs(r) >= HALF_PI:
            return math.copysign(np.inf, phi)
        return math.asinh(math.tan(r))
    s = math.sin(r)
    c = math.cos(r)
    # 1 - m sin²φ = cos²φ + (1 - m) sin²φ: no cancellation near m = 1, φ = π/2
    f = s * carlson_rf(c * c, c * c + (1.0 - m) * s * s, 1.0)
    if n != 0.0:
        f += 2.0 * n * ellip_k(m)
    return f


@numba.njit(cache=True)
def jacobi_am(u, m):
    """Jacobi amplitude ``am(u | m)`` (0 <= m <= 1; ``sn = sin am``), by the arithmetic-geometric
    mean and its descending recursion (Abramowitz & Stegun 16.4). m = 1: the Gudermannian."""
    if m == 0.0:
        return u
    if not math.isfinite(u):
        return math.nan
    if m >= 1.0:
        return 2.0 * math.atan(math.exp(u)) - HALF_PI
    a = np.empty(16)
    c = np.empty(16)
    a[0] = 1.0
    b = math.sqrt(1.0 - m)
    c[0] = math.sqrt(m)
    n = 0
    while abs(c[n]) > _EPS * a[n] and n < 15:
        an = a[n]
        a[n + 1] = 0.5 * (an + b)
        c[n + 1] = 0.5 * (an - b)
        b = math.sqrt(an * b)
        n += 1
    phi = (2.0 ** n) * a[n] * u
    for j in range(n, 0, -1):
        phi = 0.5 * (math.asin(c[j] / a[j] * math.sin(phi)) + phi)
    return phi


# ================================================================================================
# Sliding on an arc in closed form: the frictionless arc is a pendulum (angle ψ = φ - θ)
# ================================================================================================
# ψ'' = -(g/R) cos ψ with the energy invariant S = sin ψ + R ψ'²/(2g). With k² = (1 + S)/2 and
# ω0 = sqrt(g/R) (Byrd & Friedman 213.00 / 217.00; checked against quadrature in the tests):
#  S >= 1 (passes the crest):   ω0 k t = F(ψ/2 + π/4 | 1/k²)            (monotone in ψ)
#  S <  1 (turns at sin ψ = S): ω0 t = F(β | k²) from the turning point,
#                               sin²β = (S - sin ψ) / (2 k² cos²(ψ/2 + π/4))
@numba.njit(cache=True)
def arc_F0(psi, S):
    """Elliptic argument (the F value) of angle ``psi`` on the pendulum of invariant ``S``."""
    k2 = 0.5 * (1.0 + S)
    if S >= 1.0:
        return ellip_f(0.5 * psi + 0.25 * math.pi, 1.0 / k2)
    c = math.cos(0.5 * psi + 0.25 * math.pi)
    s2b = min(max((S - math.sin(psi)) / (2.0 * k2 * c * c), 0.0), 1.0)
    return ellip_f(math.asin(math.sqrt(s2b)), k2)


@numba.njit(cache=True)
def arc_time(psi_a, psi_b, S, R, g, to_turn):
    """Time (s) to slide from ``psi_a`` to ``psi_b`` on one monotone leg (no turning point
    inside; ``to_turn``: ``psi_b`` is the turning point, where ``β = 0`` exactly)."""
    w0 = math.sqrt(g / R)
    fa = arc_F0(psi_a, S)
    if S >= 1.0:
        fb = arc_F0(psi_b, S)
        return abs(fb - fa) / (w0 * math.sqrt(0.5 * (1.0 + S)))
    fb = 0.0 if to_turn else arc_F0(psi_b, S)
    return abs(fb - fa) / w0


@numba.njit(cache=True)
def arc_psi(psi0, S, sig, R, g, tau):
    """Angle after sliding a time ``tau`` from ``psi0`` in direction ``sig`` (sign of ψ') on a
    monotone leg (the inverse of :func:`arc_time`, via the Jacobi amplitude)."""
    if tau == 0.0:
        return psi0                                  # the start state exactly
    w0 = math.sqrt(g / R)
    k2 = 0.5 * (1.0 + S)
    if S >= 1.0:
        m = 1.0 / k2
        u = ellip_f(0.5 * psi0 + 0.25 * math.pi, m) + sig * w0 * math.sqrt(k2) * tau
        if math.isfinite(u):
            amp = jacobi_am(u, m)
        else:      # the separatrix (S = 1) started exactly at the crest is an equilibrium
            amp = 0.5 * psi0 + 0.25 * math.pi
        return 2.0 * amp - HALF_PI
    m = k2
    c0 = math.cos(0.5 * psi0 + 0.25 * math.pi)
    s2b = min(max((S - math.sin(psi0)) / (2.0 * m * c0 * c0), 0.0), 1.0)
    F0 = ellip_f(math.asin(math.sqrt(s2b)), m)
    side = 1.0 if psi0 < HALF_PI else -1.0           # right (+) or left (-) of the crest
    if side * sig > 0.0:                             # approaching the turning point
        u = F0 - w0 * tau
    else:
        u = F0 + w0 * tau
    u = max(u, 0.0)
    sn = math.sin(jacobi_am(u, m))
    c2 = 0.5 * (1.0 - S) / (1.0 - m * sn * sn)
    c = side * math.sqrt(min(c2, 0.5))
    return 2.0 * math.acos(c) - HALF_PI


@numba.njit(cache=True)
def arc_next(psi_now, sig, S, psi_lo, psi_hi):
    """Next event on an arc: (kind, angle). Mirrored so that the motion is 'ψ decreasing':
    turning point where sin ψ = S (S < 1, ascending), detachment where N = 0, i.e.
    sin ψ = 2S/3 (descending; v²/R = g sin ψ), else the arc's end (corner or substrate end)."""
    mirror = sig >= 0
    if mirror:
        p, b = math.pi - psi_now, math.pi - psi_hi
    else:
        p, b = psi_now, psi_lo
    if p > HALF_PI:                      # ascending towards the crest
        if S <= 1.0:
            p_t = math.pi - math.asin(min(S, 1.0))
            if b >= p_t:
                return ARC_BOUNDARY, (math.pi - b if mirror else b)
            return ARC_TURN, (math.pi - p_t if mirror else p_t)
        if b >= HALF_PI:
            return ARC_BOUNDARY, (math.pi - b if mirror else b)
    sd = 2.0 * S / 3.0
    if sd < 1.0:
        p_d = math.asin(sd)
        if p_d > b:
            q = min(p_d, p)
            return ARC_DETACH, (math.pi - q if mirror else q)
    elif b < p:                          # N < 0 already (round-off): leave now
        return ARC_DETACH, psi_now
    return ARC_BOUNDARY, (math.pi - b if mirror else b)


#: grid samples per arc segment between fresh evaluations of the Jacobi functions (the rest are
#: stepped by the addition theorem; the accumulated round-off stays ~1e-15)
_RESEED = 16


@numba.njit(cache=True)
def _sn_cn_dn(u, m):
    """Jacobi ``sn, cn, dn`` of ``u`` (parameter m), from the amplitude;
    ``dn² = cn² + (1 - m) sn²`` avoids the cancellation of ``1 - m sn²`` near m = 1."""
    a = jacobi_am(u, m)
    sn, cn = math.sin(a), math.cos(a)
    return sn, cn, math.sqrt(cn * cn + (1.0 - m) * sn * sn)


@numba.njit(cache=True)
def arc_samples(out, k_a, k_b, every, t0, cx, R, psi0, S, sig, g, m_body, cth, sth):
    """Grid samples ``k_a <= k < k_b`` (times ``k·every``) of the slide that starts at ``t0`` at
    angle ``psi0`` (invariant S, direction sig): columns x, y, vx, vy, contact force. The
    elliptic argument is linear in time (:func:`arc_psi`), so consecutive samples are stepped
    by the addition theorem of sn, cn, dn (A&S 16.17), freshly evaluated every
    :data:`_RESEED` samples."""
    w0 = math.sqrt(g / R)
    k2 = 0.5 * (1.0 + S)
    rot = S >= 1.0                             # passes the crest: ψ = 2 am(u) - π/2
    if rot:
        m = 1.0 / k2
        u0 = ellip_f(0.5 * psi0 + 0.25 * math.pi, m)
        rate = sig * w0 * math.sqrt(k2)
        side = 1.0
    else:                                      # turns: sin ψ from sn(u), u = F(β)
        m = k2
        c0 = math.cos(0.5 * psi0 + 0.25 * math.pi)
        s2b = min(max((S - math.sin(psi0)) / (2.0 * m * c0 * c0), 0.0), 1.0)
        u0 = ellip_f(math.asin(math.sqrt(s2b)), m)
        side = 1.0 if psi0 < HALF_PI else -1.0   # right (+) or left (-) of the crest
        rate = -w0 if side * sig > 0.0 else w0   # approaching the turning point: u falls
    frozen = not math.isfinite(u0)   # the separatrix started exactly at the crest: equilibrium
    hs, hc, hd = _sn_cn_dn(abs(rate) * every, m)
    if rate < 0.0:
        hs = -hs
    sn = cn = dn = 0.0
    since = _RESEED                            # samples since the last fresh evaluation
    for k in range(k_a, k_b):
        tau = k * every - t0
        if frozen or tau == 0.0:
            sp, cpsi = math.sin(psi0), math.cos(psi0)
        else:
            if since >= _RESEED:
                u = u0 + rate * tau
                if not rot:
                    u = max(u, 0.0)
                sn, cn, dn = _sn_cn_dn(u, m)
                since = 1
            else:                              # u -> u + rate·every
                since += 1
                den = 1.0 - m * sn * sn * hs * hs
                sn, cn, dn = ((sn * hc * hd + hs * cn * dn) / den,
                              (cn * hc - sn * dn * hs * hd) / den,
                              (dn * hd - m * sn * cn * hs * hc) / den)
            if rot:
                sp = sn * sn - cn * cn         # sin(2 am - π/2)
                cpsi = 2.0 * sn * cn
            else:
                c2 = min(0.5 * (1.0 - S) / (cn * cn + (1.0 - m) * sn * sn), 0.5)
                sp = 1.0 - 2.0 * c2            # ψ = 2 acos(c) - π/2, c = side √c2
                cpsi = 2.0 * side * math.sqrt(c2 * (1.0 - c2))
        sphi = sp * cth + cpsi * sth
        cphi = cpsi * cth - sp * sth
        v = math.sqrt(max(2.0 * g * R * (S - sp), 0.0))
        N = max(m_body * g * (3.0 * sp - 2.0 * S), 0.0)
        out[k, 1] = cx + R * cphi
        out[k, 2] = R * sphi
        out[k, 3] = -sig * v * sphi
        out[k, 4] = sig * v * cphi
        out[k, 11] = N * cphi
        out[k, 12] = N * sphi


