"""The early end of a trapped run (``solver.end: trapped``, docs/performance.md §4b): the
energy barriers of the disc kernel's trap test, and the static equilibrium of the trough the
body is trapped in (numpy; called once per run from :func:`bumpsim.solvers.driver.simulate_disc`).

Why a trapped body can be stopped (frictionless disc on a level row of fixed discs, SPEC §2):

1. *Its mechanical energy can only fall.* ``E_m = E_k + E_s + U`` changes only by the dashpot
   power, which is ≥ 0 (``full``: ``c δ̇²``; ``no_tension``: a contact is switched off only while
   its total force would pull, where ``−F_e δ̇ > 0``). In the kernel the dissipated energy ``E_β``
   only grows, and the ledger ``E_m + E_β`` may not exceed ``e_0 + e_limit`` (the energy-growth
   guard of :func:`bumpsim.solvers.common.growth_limit`, else the run ends ``unstable``), so after
   a step with ``E_β`` the body's ``E_m`` can never again exceed ``e_0 + e_limit − E_β``: the
   integration error is bounded by the guard, not assumed small.
2. *The barrier.* To leave the trough over the crest of disc j the centre must cross the
   vertical line ``x = x_j`` through that disc's top (a crest of the profile,
   :func:`bumpsim.solvers.profile.crest_points`). On that line ``V = U + E_s`` (the potential of
   gravity and the contact springs) is at least ``U(crest) − D_j`` with the *squash depth*
   ``D_j = max_δ (W δ − E_s,j(δ))`` (:func:`barrier_drop`; W = m g): the body can press into the
   crest disc, which the rigid crest height ignores (``D = (3/5) W δ*`` for Hertz, ``½ W δ*``
   linear, ``δ*`` the static overlap under the weight; 0.1 J on the validation scene, where a
   trough is ~20 J deep). Other contacts only add ``E_s ≥ 0``.
3. *Time steps.* The discrete centre could jump over the line within a step only if ``V``
   changed by more than ``Δt |∇V| |v|`` in that step; :func:`trap_barriers` subtracts that
   (with ``|∇V| ≤ 4 W`` and ``|v|`` from all the energy the body can exchange).

So once ``e_0 + e_limit − E_β`` is below both barriers the rest trough is decided. The rest
*position* is then the static equilibrium there (gravity + the contact springs; the dashpots
vanish at rest): a local minimum of ``V`` found by damped Newton (:func:`minimize`). A trough
can hold more than one minimum of ``V`` (a small base disc in a gap reaching within ``δ*`` of the
profile): :func:`trough_minima` starts Newton from every pairwise contact corner near the
profile in the trough (every stable equilibrium leans on at least two discs, one either side:
on one frictionless contact the only equilibrium is on the crest) and from the body's state;
if the minima that the bound ``e_0 + e_limit − E_β`` can reach are not exactly one, the driver
integrates on instead (the run then ends by the ordinary rest test).

Refused elsewhere (:func:`bumpsim.scene` raises a SceneError naming ``solver.end``): friction
(the incremental shear spring can return energy it never stored, and the body spins), clumps
and trough starts (the rotating-body kernel has no crest test for clumps), slopes (the argument
holds along the tilted vertical, but the crest lines are not the interval bounds any more and
it is not measured), the rigid solvers (no time steps to save).
"""
from __future__ import annotations

import math

import numpy as np

from ..contact import LAW_HERTZ

#: m: two Newton minima closer than this are the same equilibrium
SAME_POINT = 1e-8
#: a pairwise contact corner deeper than this many static overlaps below the profile cannot be
#: a rest position (the springs would carry many times the weight)
CORNER_DEPTH = 20.0


def static_overlap(law: int, stiffness, weight: float):
    """Overlap ``δ*`` (m) at which one contact carries ``weight`` (N): ``(W/K)^{2/3}`` (Hertz) or
    ``W/k_n`` (linear); elementwise."""
    stiffness = np.asarray(stiffness, dtype=np.float64)
    if law == LAW_HERTZ:
        return (weight / stiffness) ** (2.0 / 3.0)
    return weight / stiffness


def barrier_drop(law: int, stiffness, weight: float):
    """``D = max_δ (W δ − E_s(δ))`` (J): how far below ``U(crest)`` the potential ``V`` dips on the
    vertical through a crest disc's centre, the body pressing into it (module doc, 2);
    ``(3/5) W δ*`` (Hertz ``E_s = (2/5) K δ^{5/2}``) or ``½ W δ*`` (linear). Elementwise."""
    d = static_overlap(law, stiffness, weight)
    return (0.6 if law == LAW_HERTZ else 0.5) * weight * d


def guard_floor(scene, a: dict) -> float:
    """The energy-growth guard's floor under ``solver.end: trapped``: the lowest corner of the
    centroid profile (:class:`~bumpsim.solvers.profile.CentroidProfile`) less the largest
    static overlap, never below the default floor ``a["y_floor"]``
    (:func:`~bumpsim.solvers.profile.profile_floor`). On a row whose consecutive centroid
    circles do not all meet between their centres (mixed rows with gaps) ``profile_floor`` is
    0, which makes the 1 % guard ~19 J instead of ~1-2.5 J of exchangeable energy; the trap test
    leans on the guard (module doc, 1), so this is the floor it is given."""
    low = _lowest_corner(scene.base_x, scene.base_r, scene.body_radius)
    law = LAW_HERTZ if scene.contact["law"] == "hertz" else 1
    sink = float(np.max(static_overlap(law, a["stiffness"], scene.body_mass * scene.gravity)))
    return max(float(a["y_floor"]), low - sink)


#: (row bytes, body radius) -> lowest corner of the centroid profile: a sweep runs many cases
#: on one row (~0.8 ms a profile)
_LOWEST: dict = {}


def _lowest_corner(base_x, base_r, body_radius) -> float:
    """The lowest corner of the :class:`~bumpsim.solvers.profile.CentroidProfile` of a row
    (its end heights when it has no corner), remembered per row."""
    from .profile import CentroidProfile

    key = (np.asarray(base_x, dtype=np.float64).tobytes(),
           np.asarray(base_r, dtype=np.float64).tobytes(), float(body_radius))
    if key not in _LOWEST:
        if len(_LOWEST) > 64:
            _LOWEST.clear()
        prof = CentroidProfile(base_x, base_r, body_radius)
        heights = prof.corner_y if len(prof.corner_y) else prof.height(prof.base_x[[0, -1]])
        _LOWEST[key] = float(np.min(heights))
    return _LOWEST[key]


def step_margin(scene, a: dict, dt: float, y0: float, vx0: float, vy0: float) -> float:
    """``Δt · 4W · v_cap`` (J): the most ``V`` can change within one step (module doc, 3), with
    ``v_cap`` the speed of all the energy the body could ever turn into motion (initial kinetic
    energy and the fall to the guard's floor, 2 % over)."""
    m = scene.body_mass
    w = m * scene.gravity
    e_cap = 1.02 * (0.5 * m * (vx0 * vx0 + vy0 * vy0) + w * max(y0 - a["y_floor"], 0.0))
    return dt * 4.0 * w * math.sqrt(2.0 * e_cap / m)


def trap_barriers(scene, a: dict, dt: float, x0: float, y0: float, vx0: float, vy0: float,
                  off=None):
    """The kernel's ``trap_left``/``trap_right`` (:func:`bumpsim.solvers.dem_disc.run_disc`):
    per interval the barrier of its left/right crest in the kernel's ``U`` (relative to
    ``(x0, y0)``), ``w_y (y_c − y0) − D_j − Δt · 4W · v_cap`` (module doc); ``-inf`` where a side
    has no crest (the body could leave over the row's end) and on the intervals ``off`` (bool,
    troughs with several minima)."""
    m, g = scene.body_mass, scene.gravity
    w = m * g
    base_x, stiff = a["base_x"], a["stiffness"]
    law = LAW_HERTZ if scene.contact["law"] == "hertz" else 1
    drop = barrier_drop(law, stiff, w)
    jump = step_margin(scene, a, dt, y0, vx0, vy0)
    out = []
    for crest in (a["crest_left"], a["crest_right"]):
        cx, cy = crest[:, 0], crest[:, 1]
        ok = np.isfinite(cy)
        j = np.clip(np.searchsorted(base_x, cx), 0, len(base_x) - 1)
        b = np.where(ok, w * (np.where(ok, cy, 0.0) - y0) - drop[j] - jump, -np.inf)
        if off is not None:
            b[off] = -np.inf
        out.append(np.ascontiguousarray(b))
    return out[0], out[1]


def trough_intervals(a: dict, i: int) -> np.ndarray:
    """Bool over intervals: those with the same left and right crest as interval ``i`` (one
    trough)."""
    cl, cr = a["crest_left"], a["crest_right"]
    return (cl[:, 0] == cl[i, 0]) & (cl[:, 1] == cl[i, 1]) & (cr[:, 0] == cr[i, 0]) & (
        cr[:, 1] == cr[i, 1])


def _np_sum(values: list) -> float:
    """``float(np.sum(values))`` of a list of floats, in numpy's order (a reduction from 0.0
    over numpy's pairwise sum: sequential below 8 terms, 8 partial sums up to 128, halves
    above), bitwise (tests/test_trapped.py against np.sum); ~20x cheaper than ``np.sum`` on the
    few contacts of :class:`Potential`."""
    n = len(values)
    if n < 8:            # _pairwise's first branch, without the call (a few contacts)
        r = 0.0
        for v in values:
            r += v
        return 0.0 + r
    return 0.0 + _pairwise(values, 0, n)


def _pairwise(a, lo, n):
    if n < 8:
        r = 0.0
        for i in range(lo, lo + n):
            r += a[i]
        return r
    if n <= 128:
        r = a[lo:lo + 8]
        i = 8
        while i < n - n % 8:
            for j in range(8):
                r[j] += a[lo + i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        while i < n:
            res += a[lo + i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise(a, lo, n2) + _pairwise(a, lo + n2, n - n2)


class Potential:
    """``V(x, y) = w_y (y − y0) + Σ_j E_s(R_j − |p − c_j|)`` over the base discs ``js`` (level
    line, w = m g; the kernel's ``U`` plus the strain energy), with its gradient and Hessian.

    On Python floats (a Newton solve evaluates it ~25 times on a handful of contacts: numpy's
    per-call cost was ~2.5 s of the workflow's trapped runs): the same IEEE operations in the
    same order as the numpy expressions they replace (elementwise products and quotients,
    correctly rounded square roots, :func:`_np_sum` for ``np.sum``), so the same bits."""

    def __init__(self, law, base_x, reach, stiffness, weight, y0):
        self.law, self.w, self.y0 = law, weight, y0
        self._discs = list(zip(np.asarray(base_x, dtype=np.float64).tolist(),
                               np.asarray(reach, dtype=np.float64).tolist(),
                               np.asarray(stiffness, dtype=np.float64).tolist()))

    def _contacts(self, x, y):
        """``(dx, d, R − d, k)`` of every disc the body overlaps (``d < R``)."""
        yy = y * y
        out = []
        for cx, r, k in self._discs:
            dx = x - cx
            d = math.sqrt(dx * dx + yy)
            if d < r:
                out.append((dx, d, r - d, k))
        return out

    def energy(self, x, y):
        """``(V, E_s)`` (J)."""
        # the terms of _contacts' discs in one pass (the same values in the same order)
        yy = y * y
        sqrt = math.sqrt
        terms = []
        if self.law == LAW_HERTZ:
            for cx, r, k in self._discs:
                dx = x - cx
                d = sqrt(dx * dx + yy)
                if d < r:
                    dl = r - d
                    terms.append(0.4 * k * dl * dl * sqrt(dl))
        else:
            for cx, r, k in self._discs:
                dx = x - cx
                d = sqrt(dx * dx + yy)
                if d < r:
                    dl = r - d
                    terms.append(0.5 * k * dl * dl)
        es = _np_sum(terms)
        return self.w * (y - self.y0) + es, es

    def gradient_hessian(self, x, y):
        """``∇V = (0, w) − Σ F_j n_j`` and ``H = Σ F'_j n nᵀ − F_j/d_j (I − n nᵀ)``."""
        g0, g1, hxx, hxy, hyy, n = self._gradient_hessian(x, y)
        return np.array([g0, g1]), np.array([[hxx, hxy], [hxy, hyy]]), n

    def _gradient_hessian(self, x, y):
        """:meth:`gradient_hessian` as Python floats ``(g_x, g_y, H_xx, H_xy, H_yy, n)`` (the
        arrays' elements: the same values)."""
        hertz = self.law == LAW_HERTZ
        gx, gy, hxx, hxy, hyy = [], [], [], [], []
        for dx, d, dl, k in self._contacts(x, y):
            if hertz:
                sq = math.sqrt(dl)
                f, fp = k * dl * sq, 1.5 * k * sq
            else:
                f, fp = k * dl, k
            nx, ny = dx / d, y / d
            gx.append(f * nx)
            gy.append(f * ny)
            t = f / d
            hxx.append(fp * nx * nx - t * (1.0 - nx * nx))
            hxy.append((fp + t) * nx * ny)
            hyy.append(fp * ny * ny - t * (1.0 - ny * ny))
        return (-_np_sum(gx), self.w - _np_sum(gy), _np_sum(hxx), _np_sum(hxy),
                _np_sum(hyy), len(gx))


def minimize(pot: Potential, x, y, max_iter=200, x_range=(-math.inf, math.inf)):
    """A local minimum of ``pot`` from ``(x, y)``: Newton steps where the Hessian is positive
    definite (full steps once below 1e-9 m), Newton on the eigenvalues' moduli otherwise, with a
    backtracking line search on ``V``; ends when a Newton step is below 1e-13 m or no descent
    is found; then plain Newton steps to a step below 1e-13 m. Stops where ``x`` leaves
    ``x_range``. Returns ``(x, y, V, E_s, converged to a strict local minimum, iterations)``.

    The gradient and Hessian as Python floats (:meth:`Potential._gradient_hessian`), arrays
    only for the eigen-decomposition: the same operations on the same values as on the
    elements of :meth:`Potential.gradient_hessian`'s arrays (a float64 array element and a
    Python float are the same IEEE double), so the same bits (tests/test_batchpy.py)."""
    v, _ = pot.energy(x, y)
    scale = pot.w
    gh = pot._gradient_hessian
    for it in range(max_iter):
        g0, g1, h00, h01, h11, _ = gh(x, y)
        det = h00 * h11 - h01 * h01
        if h00 > 0 and det > 0:
            s0 = -(h11 * g0 - h01 * g1) / det
            s1 = -(h00 * g1 - h01 * g0) / det
            n = math.hypot(s0, s1)
            if n < 1e-9:
                # quadratic convergence, below what V's round-off (~1e-14 J) can confirm by a
                # line search: take the step
                x, y = x + s0, y + s1
                if n < 1e-13:
                    break
                continue
        else:
            # not convex here (one contact: stiff along its normal, falling along the arc):
            # Newton on |eigenvalues|, floored at W / 10 cm, so the step slides down the arc
            g = np.array([g0, g1])
            lam, vec = np.linalg.eigh(np.array([[h00, h01], [h01, h11]]))
            lam = np.maximum(np.abs(lam), scale / 0.1)
            st = -(vec @ ((vec.T @ g) / lam))
            s0, s1 = float(st[0]), float(st[1])
        slope = g0 * s0 + g1 * s1
        t = 1.0
        for _ in range(40):
            xn, yn = x + t * s0, y + t * s1
            vn, _ = pot.energy(xn, yn)
            if vn <= v + 1e-4 * t * slope:
                break
            t *= 0.5
        else:
            break          # no descent at round-off level: converged
        x, y, v = xn, yn, vn
        if not x_range[0] < x < x_range[1]:
            return x, y, v, pot.energy(x, y)[1], False, it + 1
    # polish: plain Newton steps while the Hessian is positive definite (a line search ended at
    # round-off, or the iterations ran out, short of the quadratic regime)
    converged = False
    for _ in range(30):
        g0, g1, h00, h01, h11, _ = gh(x, y)
        det = h00 * h11 - h01 * h01
        if not (h00 > 0 and det > 0):
            break
        s0 = -(h11 * g0 - h01 * g1) / det
        s1 = -(h00 * g1 - h01 * g0) / det
        n = math.hypot(s0, s1)
        if n > 1e-6:
            break       # not near a minimum: leave it unconverged
        x, y = x + s0, y + s1
        if n < 1e-13:
            converged = True
            break
    v, es = pot.energy(x, y)
    return x, y, v, es, converged, it + 1


def trough_discs(a: dict, i: int):
    """``(x_left, x_right, js)``: the vertical lines of the crests of interval ``i`` and the base
    discs that can reach the trough between them."""
    base_x = a["base_x"]
    xl, xr = float(a["crest_left"][i, 0]), float(a["crest_right"][i, 0])
    jl = int(np.searchsorted(base_x, xl))
    jr = int(np.searchsorted(base_x, xr))
    return xl, xr, np.arange(a["lo"][jl], a["hi"][max(jr - 1, jl)] + 1)


def touch_energy(scene, a: dict, i: int, j: int, y0: float, e_bound: float = math.inf,
                 n: int = 361) -> float:
    """The least ``V`` (J) at which the body in the trough of interval ``i`` can first touch base
    disc ``j``: the minimum over the arc of its centroid circle inside the trough of the
    potential of gravity and the *other* discs' springs (at first contact disc j carries
    nothing). Below it a disc the body has not touched yet stays untouched, so no primary
    collision can follow. A grid of ``n`` angles over the arc, refined by golden section around
    its least point unless that point's neighbourhood is above ``e_bound`` (out of reach: then
    the grid value is returned, which is above ``e_bound`` too)."""
    base_x, reach, stiff = a["base_x"], a["reach"], a["stiffness"]
    xl, xr, js = trough_discs(a, i)
    js = js[js != j]
    law = LAW_HERTZ if scene.contact["law"] == "hertz" else 1
    w = scene.body_mass * scene.gravity
    cx, rj = float(base_x[j]), float(reach[j])
    bx, br, bk = base_x[js], reach[js], stiff[js]

    def v(phi):
        px, py = cx + rj * np.cos(phi), rj * np.sin(phi)
        d = np.hypot(px[:, None] - bx[None, :], py[:, None])
        dl = np.maximum(br[None, :] - d, 0.0)    # np.clip(., 0.0, None) is this ufunc
        es = 0.4 * bk * dl * dl * np.sqrt(dl) if law == LAW_HERTZ else 0.5 * bk * dl * dl
        return w * (py - y0) + es.sum(axis=1)

    # the arc of circle j between the two crest lines (above the base line)
    c_hi = min(1.0, (xr - cx) / rj)
    c_lo = max(-1.0, (xl - cx) / rj)
    if c_lo >= c_hi:
        return math.inf
    phi = np.linspace(math.acos(c_hi), math.acos(c_lo), n)
    vals = v(phi)
    k = int(np.argmin(vals))
    lo, hi = phi[max(k - 1, 0)], phi[min(k + 1, n - 1)]
    near = vals[max(k - 1, 0):k + 2]
    if vals[k] - (near.max() - vals[k]) > e_bound:
        return float(vals[k])            # out of reach by more than the grid's resolution
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = hi - g * (hi - lo), lo + g * (hi - lo)
    vc, vd = v(np.array([c, d]))
    for _ in range(50):
        if vc < vd:
            hi, d, vd = d, c, vc
            c = hi - g * (hi - lo)
            vc = v(np.array([c]))[0]
        else:
            lo, c, vc = c, d, vd
            d = lo + g * (hi - lo)
            vd = v(np.array([d]))[0]
    return float(min(vals[k], vc, vd))


def trough_minima(scene, a: dict, i: int, e_bound: float, x_body: float, y_body: float,
                  y0: float):
    """The local minima of ``V`` in the trough of interval ``i`` (between the vertical lines of
    its left and right crests) whose energy is below ``e_bound``: Newton from every pairwise
    contact corner of the discs that reach the trough lying less than ``CORNER_DEPTH`` static
    overlaps below the profile, and from the body's position ``(x_body, y_body)``. Returns a
    list of ``(x, y, V, E_s)`` (distinct to :data:`SAME_POINT`), sorted by x (``V`` relative to
    the start height ``y0`` like the kernel's ``U``), and the number of starts that did not
    converge to a strict minimum below ``e_bound`` (then nothing is decided)."""
    base_x, reach, stiff = a["base_x"], a["reach"], a["stiffness"]
    xl, xr, js = trough_discs(a, i)
    law = LAW_HERTZ if scene.contact["law"] == "hertz" else 1
    w = scene.body_mass * scene.gravity
    pot = Potential(law, base_x[js], reach[js], stiff[js], w, y0)
    depth = CORNER_DEPTH * float(np.max(static_overlap(law, stiff[js], w)))
    # upper intersections of every pair of centroid circles (the body touching both rigidly)
    p, q = np.triu_indices(len(js), 1)
    xp, xq, rp, rq = base_x[js][p], base_x[js][q], reach[js][p], reach[js][q]
    xc = 0.5 * (xp + xq) + (rp * rp - rq * rq) / (2.0 * (xq - xp))
    yc2 = rp * rp - (xc - xp) ** 2
    ok = (yc2 > 0) & (xc > xl) & (xc < xr)
    xc, yc = xc[ok], np.sqrt(yc2[ok])
    env = np.max(np.sqrt(np.maximum(reach[js][None, :] ** 2
                                    - (xc[:, None] - base_x[js][None, :]) ** 2, 0.0)), axis=1,
                 initial=0.0)
    near = env - yc < depth
    d0 = float(np.min(static_overlap(law, stiff[js], w)))
    starts = [(float(x), float(y) - d0) for x, y in zip(xc[near], yc[near])]
    starts.append((float(x_body), float(y_body)))
    found = []
    undecided = 0
    for x, y in starts:
        mx, my, v, es, strict, _ = minimize(pot, x, y, x_range=(xl, xr))
        if v >= e_bound or not xl < mx < xr:
            continue           # out of the body's reach, or another trough's
        if not strict:
            undecided += 1
            continue
        if all(math.hypot(mx - f[0], my - f[1]) > SAME_POINT for f in found):
            found.append((mx, my, v, es))
    return sorted(found), undecided
