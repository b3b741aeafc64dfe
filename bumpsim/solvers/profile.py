"""The centroid profile: the geometry every solver of a disc on discs shares (SPEC §3, §4).

The moving disc's centre (radius ``r``) stays on or above the upper envelope of the circles of
radius ``R_j = r + r_j`` about the base centres ``(x_j, 0)``. The rigid solvers
(:mod:`bumpsim.solvers.event`, :mod:`bumpsim.solvers.paper`) move *on* it
(:class:`CentroidProfile`); the DEM kernels use it to limit the contact search
(:func:`reach_ranges`), for their rest test (:func:`crest_points`) and for the energy-growth
guard's exchangeable energy (:func:`profile_floor`).
"""
from __future__ import annotations

import functools
import math

import numpy as np

from .. import surfaces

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
        self.arc_of_disc = np.full(len(xs), -1, dtype=np.int64)
        self.arc_of_disc[d] = np.arange(len(d))

    # the angle limits on first use (the rigid solvers'; the guard floor of a trapped DEM run
    # needs only the corners): the same values as computed in __init__ before
    @functools.cached_property
    def phi_hi(self) -> np.ndarray:
        return self._angles(self.xl)

    @functools.cached_property
    def phi_lo(self) -> np.ndarray:
        return self._angles(self.xr)

    def _angles(self, x_end) -> np.ndarray:
        # math.atan2 (the C library's, correctly rounded on x86-64 glibc), not np.arctan2:
        # numpy dispatches its float64 arctan2 to SVML on AVX-512 CPUs, whose last bit differs
        # from the AVX2 path, and the slides' angle limits would then depend on the machine
        # (seen: 1e-12 m on a mixed row, Intel Xeon vs AMD EPYC)
        d, R = self.disc, self.reach
        hx = x_end - self.base_x[d]
        hy = np.sqrt(np.maximum(R[d] ** 2 - hx ** 2, 0))
        return np.array([math.atan2(a, b) for a, b in zip(hy.tolist(), hx.tolist())])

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
# The DEM kernels' view of the profile: search ranges, crests, floor
# ================================================================================================
def reach_ranges(base_x: np.ndarray, reach: np.ndarray):
    """For each interval ``[x_i, x_{i+1})`` the index range ``lo[i]..hi[i]`` (inclusive) of base
    discs whose centroid circle ``R_j`` can reach a body centre in that interval.

    Conservative: ``lo[i]`` is the first j whose running max of ``x_j + R_j`` reaches ``x_i``,
    ``hi[i]`` the last j whose running min (from the right) of ``x_j - R_j`` is below ``x_{i+1}``.
    """
    n = len(base_x)
    right = np.maximum.accumulate(base_x + reach)
    left = np.minimum.accumulate((base_x - reach)[::-1])[::-1]
    upper = np.append(base_x[1:], np.inf)
    lo = np.searchsorted(right, base_x, side="left")
    hi = np.searchsorted(left, upper, side="left") - 1
    return np.clip(lo, 0, n - 1).astype(np.int64), np.clip(hi, 0, n - 1).astype(np.int64)


def crest_points(base_x: np.ndarray, reach: np.ndarray, gx: float, gy: float):
    """The nearest crests of the centroid profile left and right of each interval
    ``[x_i, x_{i+1})`` in the potential of gravity ``(g_x, g_y)`` (SPEC §9.1): a body whose
    mechanical energy is below the potential at both cannot leave its trough (the DEM kernels'
    rest test).

    A crest is a local maximum of ``U = −m g·r`` along the profile. The corners of the profile
    are concave kinks, never maxima, so every crest lies inside an arc: on circle j (radius
    ``R_j``) at the point farthest against gravity, ``(x_j, 0) − R_j ĝ = (x_j − R_j sin θ,
    R_j cos θ)``, and only if it lies on the row ``[x_1, x_N]`` and no other circle covers it
    (on a slope steeper than ``asin(pitch/(2R))`` the crests, and with them the troughs,
    vanish). Left of interval i is the nearest crest of a disc ``j <= i``, right the nearest of
    a disc ``j >= i + 1``; where a side has none the crest is at height ``inf`` (the body can
    leave only over the row's end, which ends the run). On the level line (``g_x = 0``) the points are exactly the circle tops
    ``(x_j, R_j)`` and the cover test is :func:`bumpsim.surfaces.tops_on_envelope`'s.

    Returns ``(left, right)``: arrays ``(n, 2)`` of crest ``(x, y)`` (m) per interval.
    """
    base_x = np.asarray(base_x, dtype=np.float64)
    reach = np.asarray(reach, dtype=np.float64)
    n = len(base_x)
    g = math.hypot(gx, gy)
    # unit vector along gravity: (0, -1) when level (and without gravity, where U = 0 anyway)
    ux, uy = (gx / g, gy / g) if g > 0 else (0.0, -1.0)
    px = base_x - reach * ux
    py = -(reach * uy)
    on = (px >= base_x[0]) & (px <= base_x[-1])      # the profile is clipped to the row
    span = 2.0 * reach.max()
    lo = np.searchsorted(base_x, px - span, side="left")
    hi = np.searchsorted(base_x, px + span, side="right")
    idx = np.arange(n)
    # the cover test of every circle k near each point at once, as a (point, k) array:
    # elementwise the operations of a loop over k (the same booleans), ~3x cheaper
    j = lo[:, None] + np.arange(int((hi - lo).max(initial=0)))[None, :]
    ok = (j < hi[:, None]) & (j != idx[:, None])
    jj = np.minimum(j, n - 1)
    on &= ~(ok & ((px[:, None] - base_x[jj]) ** 2 + (py ** 2)[:, None]
                  < reach[jj] ** 2 * (1 - 1e-14))).any(axis=1)
    left = np.maximum.accumulate(np.where(on, idx, -1))
    right = np.minimum.accumulate(np.where(on, idx, n)[::-1])[::-1]
    right = np.append(right[1:], n)
    xs = np.append(px, 0.0)
    ys = np.append(py, np.inf)
    left = np.where(left >= 0, left, n)
    return (np.ascontiguousarray(np.stack([xs[left], ys[left]], axis=1)),
            np.ascontiguousarray(np.stack([xs[right], ys[right]], axis=1)))


def profile_floor(base_x, reach) -> float:
    """A lower bound (m) of the centroid profile's height: the lowest intersection of
    consecutive centroid circles (on ``[x_j, x_{j+1}]`` the envelope is at least that high; 0
    where one circle does not reach over the other's centre line).

    numpy, not a jitted loop: called once per run from Python, where a separately cached numba
    function costs a cache load per process (~20 ms) for microseconds of work (issue 11); the
    element-wise operations are those of the loop, so the value is the same to the bit."""
    base_x = np.asarray(base_x, dtype=np.float64)
    reach = np.asarray(reach, dtype=np.float64)
    if base_x.shape[0] < 2:
        return 0.0
    d = base_x[1:] - base_x[:-1]
    r0, r1 = reach[:-1], reach[1:]
    a = (d * d + r0 * r0 - r1 * r1) / (2.0 * d)
    h2 = r0 * r0 - a * a
    ok = (h2 > 0.0) & (a >= 0.0) & (a <= d)
    y = np.where(ok, np.sqrt(np.where(ok, h2, 0.0)), 0.0)
    return float(y.min())
