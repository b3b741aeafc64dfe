"""Flight of the rigid disc in closed form and its next contact (SPEC §3 ``event``, §9.1):
the parabola ``p(t) = p0 + v t + g t²/2`` under the gravity vector ``g = (g_x, g_y)`` of the
line frame, and the earliest sign change + -> - of the quartic ``|p(t) - c_k|² - R_k²`` over the
envelope circles, isolated by its derivative chain and polished to round-off. Plain floats and
arrays (numba); used by :mod:`bumpsim.solvers.event_kernel`. Lengths in m, times in s.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .common import I_1

#: relative tolerance of "the point lies on circle k": |D² - R²| <= ON_CIRCLE_TOL R²
ON_CIRCLE_TOL = 1e-12


@numba.njit(cache=True)
def _two_prod(a, b):
    """``a b = p + e`` exactly (Dekker's product with Veltkamp's split; no fma needed)."""
    p = a * b
    c = 134217729.0 * a                    # 2^27 + 1
    ah = c - (c - a)
    al = a - ah
    c = 134217729.0 * b
    bh = c - (c - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@numba.njit(cache=True)
def hypot(x, y):
    """``sqrt(x² + y²)`` correctly rounded in all but rare halfway cases: the square root of the
    scaled sum, corrected once with the exact residual (C. F. Borges, "An improved algorithm for
    hypot(a, b)", 2019). It agrees with Python's ``math.hypot`` (which numba's libm ``hypot``
    does not, by an ulp in ~1 % of cases), so the compiled event loop reproduces the event
    states of the Python one bitwise."""
    x = abs(x)
    y = abs(y)
    if x < y:
        x, y = y, x
    if x == 0.0 or not (math.isfinite(x) and math.isfinite(y)):
        return math.hypot(x, y)
    sc = math.ldexp(1.0, -math.frexp(x)[1])
    xs = x * sc
    ys = y * sc
    h = math.sqrt(xs * xs + ys * ys)
    p1, e1 = _two_prod(xs, xs)
    p2, e2 = _two_prod(ys, ys)
    p3, e3 = _two_prod(-h, h)
    h = h + (((p1 + p3) + p2) + (e1 + e2 + e3)) / (2.0 * h)
    return h / sc


@numba.njit(cache=True)
def peval(a, n, t):
    """Value at ``t`` of the polynomial ``a`` (ascending coefficients, degree ``n``; Horner)."""
    s = a[n]
    for i in range(n - 1, -1, -1):
        s = s * t + a[i]
    return s


@numba.njit(cache=True)
def pder(a, n, t):
    """Derivative at ``t`` of the polynomial ``a`` (ascending, degree ``n``)."""
    s = n * a[n]
    for i in range(n - 1, 0, -1):
        s = s * t + i * a[i]
    return s


@numba.njit(cache=True)
def refine_root(a, n, lo, hi, flo):
    """Root of the polynomial ``a`` (ascending, degree n) in ``[lo, hi]`` where it changes sign
    (``flo`` = value at ``lo``): Newton safeguarded by bisection, to round-off."""
    t = 0.5 * (lo + hi)
    for _ in range(300):
        f = peval(a, n, t)
        if f == 0.0:
            return t
        if (f > 0.0) == (flo > 0.0):
            lo = t
        else:
            hi = t
        d = pder(a, n, t)
        tn = t - f / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-16 * abs(tn) or hi - lo <= 2e-16 * max(abs(lo), abs(hi)):
            return tn
        t = tn
    return t


@numba.njit(cache=True)
def _first_sign_change_ws(a, n, T, D, brk, pts):
    """:func:`first_sign_change` with caller-provided work arrays (``D`` (5, 5), ``brk`` (6),
    ``pts`` (7)), so the flight loop allocates nothing."""
    while n > 0 and a[n] == 0.0:
        n -= 1
    if n == 0:
        return np.inf
    # derivative chain D[j] = j-th derivative, degree n - j
    for i in range(n + 1):
        D[0, i] = a[i]
    for j in range(1, n + 1):
        for i in range(n + 1 - j):
            D[j, i] = (i + 1) * D[j - 1, i + 1]
    nb = 0
    for j in range(n - 1, -1, -1):          # roots of D[j] between the roots of D[j + 1]
        deg = n - j
        coef = D[j, : deg + 1]
        pts[0] = 0.0
        for i in range(nb):
            pts[i + 1] = brk[i]
        pts[nb + 1] = T
        nn = 0
        f0 = peval(coef, deg, pts[0])
        for i in range(nb + 1):
            f1 = peval(coef, deg, pts[i + 1])
            if (f0 < 0.0 < f1) or (f1 < 0.0 < f0):
                brk[nn] = refine_root(coef, deg, pts[i], pts[i + 1], f0)
                nn += 1
            f0 = f1
        nb = nn
    return brk[0] if nb > 0 else np.inf


@numba.njit(cache=True)
def first_sign_change(a, n, T):
    """Smallest root in ``(0, T)`` of the polynomial ``a`` (ascending, degree ``n <= 4``) at
    which it changes sign, or ``inf``. The roots are isolated by the derivative chain: the roots
    of ``p^(j)`` split ``(0, T)`` into intervals on which ``p^(j-1)`` is monotone, so each holds
    at most one root, found by a bracketing solver (no missed or spurious roots; grazing double
    roots without a sign change are ignored)."""
    return _first_sign_change_ws(a, n, T, np.zeros((5, 5)), np.empty(6), np.empty(7))


@numba.njit(cache=True)
def _box(x0, y0, vx, vy, gx, gy, ta, tb):
    """x-range and lowest height (clipped at 0) of the parabola over ``[ta, tb]`` (gy < 0: y is
    concave, so its minimum is at an end)."""
    xa = x0 + vx * ta + 0.5 * gx * ta * ta
    xb = x0 + vx * tb + 0.5 * gx * tb * tb
    if xa > xb:
        xa, xb = xb, xa
    if gx != 0.0:
        tv = -vx / gx
        if ta < tv < tb:
            xv = x0 + vx * tv + 0.5 * gx * tv * tv
            xa, xb = min(xa, xv), max(xb, xv)
    ya = y0 + vy * ta + 0.5 * gy * ta * ta
    yb = y0 + vy * tb + 0.5 * gy * tb * tb
    return xa, xb, max(min(ya, yb), 0.0)


@numba.njit(cache=True)
def reach_box(x0, y0, vx, vy, gx, gy, T):
    """x-range and lowest height of the parabola over ``[0, T]``."""
    return _box(x0, y0, vx, vy, gx, gy, 0.0, T)


#: pieces of the flight for the clearance test of :func:`_clear_of`
_CLEAR_PIECES = 8


@numba.njit(cache=True)
def _clear_of(x0, y0, vx, vy, gx, gy, cxi, Ri, T):
    """True if the parabola provably stays outside the circle ``(cxi, 0), Ri`` over ``[0, T]``
    (by a relative margin of 1e-9 in the squared distance, far above round-off): on each of
    :data:`_CLEAR_PIECES` pieces, the distance to the centre is at least that of the piece's
    bounding box. A flight that stays clear cannot enter the circle, so its quartic has no
    sign change there."""
    r2 = Ri * Ri * (1.0 + 1e-9)
    h = T / _CLEAR_PIECES
    for p in range(_CLEAR_PIECES):
        xa, xb, ymin = _box(x0, y0, vx, vy, gx, gy, p * h, T if p == _CLEAR_PIECES - 1
                            else (p + 1) * h)
        dxm = max(xa - cxi, cxi - xb, 0.0)
        if dxm * dxm + ymin * ymin <= r2:
            return False
    return True


@numba.njit(cache=True)
def first_contact(x0, y0, vx, vy, gx, gy, cx, R, lo, hi, left, left_zero, T, work):
    """Earliest entry ``t in [0, T)`` of the parabola ``p(t) = p0 + v t + g t²/2`` into one of
    the circles ``(cx[i], 0), R[i]``, ``lo <= i < hi``: the earliest sign change + -> - of the
    quartic ``f(t) = |p(t) - c|² - R²``. Circle ``left`` (the one just left) has its lowest
    ``left_zero`` coefficients zero by construction (1: bounce, ``f(0) = 0``; 2: left with zero
    normal velocity; 3: detachment, ``N = 0``, contact of third order), which are removed
    exactly; any other circle through ``p0`` (a trough corner) has ``f(0) = 0`` removed.

    Circles are scanned by index; a circle that the flight keeps clear of over ``[0, t_best]``
    (:func:`_clear_of`) cannot be entered before the earliest contact found so far and is
    skipped without a root search (the search would return none: the result is unchanged).
    ``work``: scratch array of shape (9, 7) (rows 0-4 derivative chain, 5 the quartic, 6 the
    reduced polynomial, 7-8 brackets). Returns ``(t, i)``, ``i = -1`` if none."""
    best_t = T
    best = I_1
    c = work[5]
    a = work[6]
    D = work[:5, :5]
    brk = work[7, :6]
    pts = work[8, :7]
    vv = vx * vx + vy * vy
    c3 = gx * vx + gy * vy
    c4 = 0.25 * (gx * gx + gy * gy)
    xa, xb, ymin = reach_box(x0, y0, vx, vy, gx, gy, best_t)
    for i in range(lo, hi):
        dx = x0 - cx[i]
        if i != left:                 # provably out of reach before best_t: skip
            dxm = max(xa - cx[i], cx[i] - xb, 0.0)
            if dxm * dxm + ymin * ymin > R[i] * R[i] * (1.0 + 1e-9):
                continue
            if _clear_of(x0, y0, vx, vy, gx, gy, cx[i], R[i], best_t):
                continue
        c[0] = dx * dx + y0 * y0 - R[i] * R[i]
        c[1] = 2.0 * (dx * vx + y0 * vy)
        c[2] = vv + (gx * dx + gy * y0)
        c[3] = c3
        c[4] = c4
        c0 = c[0]
        nz = 0
        if i == left:
            nz = left_zero
        elif abs(c0) <= ON_CIRCLE_TOL * R[i] * R[i]:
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
        if nz == 0 and c0 < 0.0:      # start inside a circle (should not happen)
            return 0.0, i
        t = _first_sign_change_ws(a, n, best_t, D, brk, pts)
        if t < best_t:
            best_t = t
            best = i
            xa, xb, ymin = reach_box(x0, y0, vx, vy, gx, gy, best_t)
    return best_t, best


