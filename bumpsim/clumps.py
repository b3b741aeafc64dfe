"""Clumps of discs (paper §4.8, Fig. 20; SPEC §5): geometry and exact mass properties.

Plain numpy, no numba; the DEM kernel for clumps is :mod:`bumpsim.solvers.dem_body`.

Geometry
--------
Clump **A** is one disc. A *ring clump* with ``n`` sub-discs is a primary disc of radius ``R``
with ``n`` equal sub-discs of radius ``ρ`` whose centres lie on the primary's perimeter at the
polar angles ``phase + 2πk/n``. *Neighbours touching*: adjacent sub-disc centres are a chord
``2R sin(π/n)`` apart, and touching means that chord equals ``2ρ``, so

    ρ = R sin(π/n)          (B, n = 8: ρ = 0.38268 R;  C, n = 16: ρ = 0.19509 R).

The two neighbours touch at distance ``R cos(π/n)`` from the centre, i.e. *inside* the primary
disc; between them a small arc of the primary (half-angle ``π/n − 2 arcsin(sin(π/n)/2)``, 0.44°
for B) is part of the outline. Clump **B** is the ring with n = 8, **C** with n = 16. The whole
clump is then scaled by ``s`` so that the area of the union of its discs equals ``π r_eq²``:
``r_eq`` (the scene's ``radius``) is the *area-equivalent radius*, as PFC's ``clump replace``
preserves volume (unit thickness in 2D), so mass and nominal dashpot mass are those of the
disc it replaces.

Mass properties (exact)
-----------------------
Area, centre of mass and polar moment of inertia are those of the **union** of the discs
(overlaps counted once). They are computed exactly from the union's boundary: for every disc
the arcs of its circle not covered by any other disc are found (circle-circle intersection
angles, merged on the circle); the union's boundary is the set of these arcs, each traversed
anticlockwise about its own centre (holes come out with the right orientation automatically).
Green's theorem with forms that vanish along rays from the origin,

    ∫∫ g dA = ∮ g/(k+2) (x dy − y dx)   (g homogeneous of degree k: 1, x, y, x²+y²),

gives closed-form integrals of trigonometric polynomials of degree ≤ 2 on each arc
(:func:`union_moments`). The result is exact up to round-off (~1e-15 relative); the tests check
it against the lens-area formula and against a grid integration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: sub-disc count of the named clumps of Fig. 20
NAMED_SUB_DISCS = {"A": 0, "B": 8, "C": 16}
TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------- union geometry
def _covered_intervals(cx, cy, r, i):
    """Angular intervals (lo, hi) of circle i covered by the other discs; None = fully covered."""
    out = []
    for j in range(len(r)):
        if j == i:
            continue
        dx, dy = cx[j] - cx[i], cy[j] - cy[i]
        d = math.hypot(dx, dy)
        if d >= r[i] + r[j]:
            continue                                   # apart (or touching: zero-width cover)
        if d + r[i] <= r[j]:
            # inside disc j; of two identical discs the later one is the one kept
            if not (d == 0.0 and r[i] == r[j] and j > i):
                return None
            continue
        if d + r[j] <= r[i]:
            continue                                   # j inside i: does not reach the circle
        c = (r[i] * r[i] + d * d - r[j] * r[j]) / (2.0 * r[i] * d)
        alpha = math.acos(min(1.0, max(-1.0, c)))
        phi = math.atan2(dy, dx)
        out.append((phi - alpha, phi + alpha))
    return out


def exposed_arcs(cx, cy, r):
    """Arcs of the union's boundary: list of (disc index, t1, t2) with t1 < t2 (rad), the part
    of circle i between polar angles t1 and t2 (about its own centre) not inside another disc.
    A fully exposed circle is returned as (i, 0, 2π)."""
    cx, cy, r = (np.asarray(a, dtype=float) for a in (cx, cy, r))
    arcs = []
    for i in range(len(r)):
        cov = _covered_intervals(cx, cy, r, i)
        if cov is None:
            continue
        # unwrap onto [0, 2π)
        pieces = []
        for lo, hi in cov:
            if hi - lo >= TWO_PI:
                pieces = [(0.0, TWO_PI)]
                break
            lo_w = lo % TWO_PI
            hi_w = lo_w + (hi - lo)
            if hi_w <= TWO_PI:
                pieces.append((lo_w, hi_w))
            else:
                pieces.append((lo_w, TWO_PI))
                pieces.append((0.0, hi_w - TWO_PI))
        pieces.sort()
        merged = []
        for lo, hi in pieces:
            if merged and lo <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], hi)
            else:
                merged.append([lo, hi])
        if not merged:
            arcs.append((i, 0.0, TWO_PI))
            continue
        # complement in [0, 2π), joining the wrap-around gap into one arc
        gaps = []
        start = 0.0
        for lo, hi in merged:
            if lo > start:
                gaps.append([start, lo])
            start = max(start, hi)
        if start < TWO_PI:
            gaps.append([start, TWO_PI])
        if len(gaps) >= 2 and gaps[0][0] == 0.0 and gaps[-1][1] == TWO_PI:
            gaps[0][0] = gaps[-1][0] - TWO_PI
            gaps.pop()
        arcs.extend((i, lo, hi) for lo, hi in gaps if hi > lo)
    return arcs


def _arc_moments(a, b, r, t1, t2):
    """Green integrals over the arc of the circle centred (a, b), radius r, t1 -> t2:
    contributions to area, ∫∫x, ∫∫y and ∫∫(x²+y²) dA of the enclosed region."""
    dt = t2 - t1
    s1, s2 = math.sin(t1), math.sin(t2)
    c1, c2 = math.cos(t1), math.cos(t2)
    ic = s2 - s1                                  # ∫cos
    is_ = c1 - c2                                 # ∫sin
    icc = 0.5 * dt + 0.25 * (math.sin(2 * t2) - math.sin(2 * t1))
    iss = 0.5 * dt - 0.25 * (math.sin(2 * t2) - math.sin(2 * t1))
    isc = 0.5 * (s2 * s2 - s1 * s1)
    area = 0.5 * r * (r * dt + a * ic + b * is_)
    mx = r / 3.0 * (a * r * dt + a * a * ic + a * b * is_ + r * r * ic + r * a * icc + r * b * isc)
    my = r / 3.0 * (b * r * dt + a * b * ic + b * b * is_ + r * r * is_ + r * a * isc + r * b * iss)
    q = a * a + b * b + r * r
    j0 = 0.25 * r * (q * r * dt + q * a * ic + q * b * is_ + 2 * r * r * (a * ic + b * is_)
                     + 2 * r * a * a * icc + 4 * r * a * b * isc + 2 * r * b * b * iss)
    return area, mx, my, j0


def union_moments(cx, cy, r):
    """Exact area, first moments and polar second moment (about the origin) of the union of
    discs: returns ``(A, ∫∫x dA, ∫∫y dA, ∫∫(x²+y²) dA)`` (unit density, unit thickness)."""
    cx, cy, r = (np.asarray(a, dtype=float) for a in (cx, cy, r))
    tot = np.zeros(4)
    for i, t1, t2 in exposed_arcs(cx, cy, r):
        a, b, ri = cx[i], cy[i], r[i]
        if t1 == 0.0 and t2 == TWO_PI:        # whole circle: exact closed form
            ar = math.pi * ri * ri
            tot += (ar, ar * a, ar * b, ar * (a * a + b * b + 0.5 * ri * ri))
        else:
            tot += _arc_moments(a, b, ri, t1, t2)
    return tuple(float(v) for v in tot)


def lens_area(r1: float, r2: float, d: float) -> float:
    """Area of the intersection of two discs of radii r1, r2 at centre distance d."""
    if d >= r1 + r2:
        return 0.0
    if d <= abs(r1 - r2):
        return math.pi * min(r1, r2) ** 2
    a1 = math.acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1))
    a2 = math.acos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2))
    return (r1 * r1 * (a1 - math.sin(2 * a1) / 2) + r2 * r2 * (a2 - math.sin(2 * a2) / 2))


# --------------------------------------------------------------------------- the clump
@dataclass(frozen=True)
class Clump:
    """A rigid clump of discs, in its body frame at θ = 0, origin at the centre of mass.

    ``x, y, r`` are the disc centres and radii (m); ``area`` the union's area (m², unit
    thickness), ``polar`` = ∫∫|p|² dA about the centre of mass (m⁴): mass = ρ·area, moment of
    inertia I = ρ·polar. Disc 0 is the primary disc.
    """

    name: str
    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    area: float
    polar: float
    equivalent_radius: float

    @property
    def n_discs(self) -> int:
        return len(self.r)

    @property
    def bounding_radius(self) -> float:
        """Radius of the smallest circle about the centre of mass containing every disc."""
        return float(np.max(np.hypot(self.x, self.y) + self.r))

    @property
    def lever(self) -> float:
        """Largest distance of a disc centre from the centre of mass (lever of a contact force)."""
        return float(np.max(np.hypot(self.x, self.y)))

    def mass(self, density: float) -> float:
        return density * self.area

    def inertia(self, density: float) -> float:
        """Moment of inertia about the centre of mass (kg m², unit thickness)."""
        return density * self.polar

    def radius_of_gyration(self) -> float:
        return math.sqrt(self.polar / self.area)

    def rotated(self, theta: float):
        """Disc centres (x, y) relative to the centre of mass after a rotation θ (anticlockwise)."""
        c, s = math.cos(theta), math.sin(theta)
        return c * self.x - s * self.y, s * self.x + c * self.y

    def scaled(self, factor: float) -> "Clump":
        return Clump(self.name, self.x * factor, self.y * factor, self.r * factor,
                     self.area * factor ** 2, self.polar * factor ** 4,
                     self.equivalent_radius * factor)


def from_discs(x, y, r, name: str = "custom", equivalent_radius: float | None = None) -> Clump:
    """A clump from disc centres and radii (any frame): mass properties of the union; the
    result is re-centred on its centre of mass. If ``equivalent_radius`` is given the clump is
    scaled so that its union area is ``π·equivalent_radius²``."""
    x, y, r = (np.asarray(a, dtype=float).copy() for a in (x, y, r))
    if (r <= 0).any():
        raise ValueError("clump disc radii must be > 0")
    area, mx, my, j0 = union_moments(x, y, r)
    gx, gy = mx / area, my / area
    scale = float(np.max(np.hypot(x, y) + r))
    if abs(gx) < 1e-12 * scale:
        gx = 0.0
    if abs(gy) < 1e-12 * scale:
        gy = 0.0
    polar = j0 - area * (gx * gx + gy * gy)
    c = Clump(name, x - gx, y - gy, r, area, polar, math.sqrt(area / math.pi))
    if equivalent_radius is not None:
        c = c.scaled(equivalent_radius / c.equivalent_radius)
    return c


def ring_geometry(n: int, primary_radius: float = 1.0, phase: float = math.pi / 2,
                  sub_radius: float = 1.0):
    """Disc centres and radii of a primary disc with ``n`` equal sub-discs centred on its
    perimeter; sub-disc k at polar angle ``phase + 2πk/n``. Their radius is ``sub_radius`` times
    the touching radius ``R sin(π/n)`` (1: neighbours touch, SPEC §5; < 1: smaller sub-discs
    with the primary's perimeter exposed between them, the clump-geometry probe's readings of
    Fig. 20)."""
    if n < 3:
        raise ValueError(f"sub_discs = {n}: a ring clump needs at least 3 sub-discs")
    if not 0.0 < sub_radius <= 1.0:
        raise ValueError(f"sub_radius = {sub_radius}: must be in (0, 1]")
    rho = sub_radius * primary_radius * math.sin(math.pi / n)
    ang = (phase + TWO_PI * np.arange(n) / n).tolist()
    # math.cos/sin (the C library's), not numpy's SIMD loops, which differ in the last bit
    # between AVX2 and AVX-512 CPUs: the same clump on every machine
    x = np.array([0.0] + [primary_radius * math.cos(a) for a in ang])
    y = np.array([0.0] + [primary_radius * math.sin(a) for a in ang])
    r = np.concatenate(([primary_radius], np.full(n, rho)))
    return x, y, r


def make_clump(kind: str = "A", equivalent_radius: float = 1.0, sub_discs: int | None = None,
               phase: float = math.pi / 2, sub_radius: float = 1.0) -> Clump:
    """Clump ``A`` (one disc), ``B`` (8 sub-discs), ``C`` (16) or ``ring`` (``sub_discs`` = n),
    scaled to the area-equivalent radius ``equivalent_radius`` (m). ``phase`` (rad) is the
    polar angle of the first sub-disc's centre (default π/2: a sub-disc on top);
    ``sub_radius`` the sub-disc radius as a fraction of the touching one (:func:`ring_geometry`).
    """
    if kind == "A" or (kind == "ring" and sub_discs == 0):
        r = float(equivalent_radius)
        return Clump("A", np.zeros(1), np.zeros(1), np.array([r]), math.pi * r * r,
                     0.5 * math.pi * r ** 4, r)
    if kind in ("B", "C"):
        n = NAMED_SUB_DISCS[kind]
        if sub_discs is not None and sub_discs != n:
            raise ValueError(f"clump {kind} has {n} sub-discs, not {sub_discs}")
    elif kind == "ring":
        if sub_discs is None:
            raise ValueError("a ring clump needs sub_discs")
        n = int(sub_discs)
    else:
        raise ValueError(f"unknown clump {kind!r}: A, B, C or ring")
    x, y, r = ring_geometry(n, 1.0, phase, sub_radius)
    name = kind if kind in ("B", "C") else f"ring{n}"
    return from_discs(x, y, r, name=name, equivalent_radius=equivalent_radius)


# --------------------------------------------------------------------------- placement
def contact_height(ox, oy, orad, x, fx, fy, fr):
    """Lowest height of the body's reference point at horizontal position ``x`` such that no
    body disc overlaps a fixed disc (the body lowered vertically until its first contact).

    ``ox, oy, orad``: body disc offsets from the reference point and radii, shape (..., n_a)
    (a leading axis e.g. over orientations); ``fx, fy, fr``: fixed discs, shape (n_b,).
    Returns shape (...), ``-inf`` where no fixed disc is in horizontal reach.
    """
    ox, oy, orad = (np.asarray(a, dtype=float) for a in (ox, oy, orad))
    dx = (x + ox)[..., :, None] - np.asarray(fx)[None, :]
    reach = orad[..., :, None] + np.asarray(fr)[None, :]
    with np.errstate(invalid="ignore"):
        h = np.asarray(fy)[None, :] - oy[..., :, None] + np.sqrt(reach * reach - dx * dx)
    h = np.where(np.abs(dx) < reach, h, -np.inf)
    return h.max(axis=(-2, -1))


# --------------------------------------------------------------------------- drawing
def draw(ax, clump: Clump, x: float = 0.0, y: float = 0.0, theta: float = 0.0, **kw):
    """Draw ``clump`` with its centre of mass at (x, y), rotated by θ, on matplotlib ``ax``."""
    from matplotlib.patches import Circle

    ox, oy = clump.rotated(theta)
    style = dict(fill=False, lw=0.8)
    style.update(kw)
    for k in range(clump.n_discs):
        ax.add_patch(Circle((x + ox[k], y + oy[k]), clump.r[k], **style))
    ax.plot([x], [y], "k+", ms=4)


# --------------------------------------------------------------------------- substrate of clumps
def base_discs(base_x, base_r, template: Clump | None):
    """Flat arrays of the discs of the base clumps: each base disc j (centre (x_j, 0), radius
    r_j) is replaced by ``template`` (a clump of area-equivalent radius 1, or None for plain
    discs) scaled by r_j and centred (centre of mass) on (x_j, 0), as PFC's ``clump replace``.

    Returns ``ex, ey, er`` (absolute centres and radii), ``start`` (N+1: clump j owns discs
    ``start[j]:start[j+1]``) and ``bound`` (N: bounding radius of each clump about its centre).
    """
    base_x = np.asarray(base_x, dtype=float)
    base_r = np.asarray(base_r, dtype=float)
    n = len(base_x)
    if template is None:
        return (base_x.copy(), np.zeros(n), base_r.copy(), np.arange(n + 1, dtype=np.int64),
                base_r.copy())
    s = base_r / template.equivalent_radius
    m = template.n_discs
    ex = (base_x[:, None] + s[:, None] * template.x[None, :]).ravel()
    ey = (s[:, None] * template.y[None, :]).ravel()
    er = (s[:, None] * template.r[None, :]).ravel()
    start = (m * np.arange(n + 1)).astype(np.int64)
    return ex, ey, er, start, s * template.bounding_radius


def start_height(body: Clump, theta: float, x: float, base_x, base_r,
                 template: Clump | None) -> float:
    """Centre-of-mass height of ``body`` (orientation θ) lowered vertically at horizontal
    position ``x`` onto the substrate until its first contact (-inf if nothing is below)."""
    base_x = np.asarray(base_x, dtype=float)
    base_r = np.asarray(base_r, dtype=float)
    scale = base_r / (template.equivalent_radius if template is not None else 1.0)
    bound = scale * (template.bounding_radius if template is not None else 1.0)
    near = np.abs(base_x - x) < body.bounding_radius + bound
    ex, ey, er, _, _ = base_discs(base_x[near], base_r[near], template)
    ox, oy = body.rotated(theta)
    return float(contact_height(ox, oy, body.r, x, ex, ey, er))


# --------------------------------------------------------------------------- rest test
def probe_steps(body: Clump, base_r) -> tuple[float, float]:
    """Probe steps (m, rad) of the kernel's local-minimum rest test: 1 mm (scaled down for
    base discs smaller than 5 cm) and the rotation that moves the farthest disc centre by as
    much."""
    px = 1e-3 * min(1.0, float(np.min(base_r)) / 0.05)
    return px, px / max(body.lever, 1e-12)
