"""Substrate generators and surface statistics (paper §4.4, §4.6; SPEC §1, §4).

A substrate is a row of fixed base discs with radii ``r_j`` and gaps ``gap_j`` between disc j and
j+1; centres are ``(x_j, 0)`` with ``x_1 = r_1`` and ``x_{j+1} = x_j + r_j + gap_j + r_{j+1}``
(eq. 5 for touching discs). Everything here is plain numpy.
"""
from __future__ import annotations

import functools
import math

import numpy as np


def _by_row(fn):
    """Remember ``fn(base_x, base_r, *scalars)`` per row (the bytes of the two float64 arrays
    and the scalars): a batch runs many cases on one row (the incline's slopes, conventions,
    solvers), and these Python loops over every disc cost ms per call on a long row. ``fn`` is
    a pure function of its arguments and returns immutable values: the same result, bitwise."""
    @functools.lru_cache(maxsize=32)
    def cached(x_bytes, r_bytes, *scalars):
        return fn(np.frombuffer(x_bytes), np.frombuffer(r_bytes), *scalars)

    @functools.wraps(fn)
    def wrapper(base_x, base_r, *scalars):
        x = np.ascontiguousarray(base_x, dtype=np.float64)
        r = np.ascontiguousarray(base_r, dtype=np.float64)
        return cached(x.tobytes(), r.tobytes(), *(float(v) for v in scalars))

    wrapper.uncached = fn
    return wrapper


def centres(radii: np.ndarray, gaps: np.ndarray) -> np.ndarray:
    """Centre abscissae ``x_j`` (m) of base discs with ``radii`` (N) and ``gaps`` (N-1), SPEC §1."""
    radii = np.asarray(radii, dtype=np.float64)
    gaps = np.asarray(gaps, dtype=np.float64)
    steps = radii[:-1] + gaps + radii[1:]
    return radii[0] + np.concatenate(([0.0], np.cumsum(steps)))


def uniform(radius: float, gap_ratio: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Equal discs of radius ``r̄`` spaced by ``η r̄`` (paper §4.4, Fig. 11)."""
    return np.full(count, float(radius)), np.full(count - 1, float(gap_ratio) * radius)


def mixed_generator(seed: int, sample: int) -> np.random.Generator:
    """The random stream of mixed-surface ``sample`` under ``seed``.

    Stream ``sample`` is child ``sample`` of ``SeedSequence(seed)`` (what
    ``SeedSequence(seed).spawn(n)[sample]`` gives), so every sample is independent and its
    numbers do not depend on how many samples are drawn, on the machine, or on the order of runs.
    """
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(sample,))))


def _truncated_normal(rng: np.random.Generator, mean: float, sd: float, count: int,
                      accept) -> np.ndarray:
    """Draw ``count`` normal variates, resampling each rejected draw until ``accept`` holds."""
    out = rng.normal(mean, sd, count)
    bad = ~accept(out)
    tries = 0
    while bad.any():
        out[bad] = rng.normal(mean, sd, int(bad.sum()))
        bad = ~accept(out)
        tries += 1
        if tries > 10_000:
            raise ValueError(f"N({mean}, {sd}) almost never gives an acceptable value")
    return out


def mixed(radius_mean: float, radius_sd: float, gap_mean: float, gap_sd: float, count: int,
          seed: int, sample: int = 0, radius_min: float = 0.005,
          gap_reading: str = "absolute") -> tuple[np.ndarray, np.ndarray]:
    """Random mixed surface (paper §4.6, Figs. 15–17): radii ~ N(mean, sd), gaps independent.

    Non-physical draws are resampled (radius ≤ ``radius_min`` — 5 mm by default — or gap < 0):
    the radii are drawn first (all ``count``), then the gaps, each rejected value redrawn from the
    same stream. ``gap_reading``:

    - ``absolute`` (default): the gap distribution is in metres (``N(20 mm, 6.5 mm)``);
    - ``percent``: ``gap_mean``/``gap_sd`` are read as a gap coefficient η in percent and the
      gap is ``η/100 · radius_mean`` (the other reading of the paper's "N(20, 6.5)").
    """
    rng = mixed_generator(seed, sample)
    radii = _truncated_normal(rng, radius_mean, radius_sd, count, lambda r: r > radius_min)
    gaps = _truncated_normal(rng, gap_mean, gap_sd, count - 1, lambda g: g >= 0.0)
    if gap_reading == "percent":
        gaps = gaps / 100.0 * radius_mean
    elif gap_reading != "absolute":
        raise ValueError(f"gap_reading = {gap_reading!r}: expected 'absolute' or 'percent'")
    return radii, gaps


def profile_height(x: np.ndarray, base_x: np.ndarray, base_r: np.ndarray) -> np.ndarray:
    """Surface profile ``h(x) = max_j √(r_j² − (x − x_j)²)`` (0 in the gaps), SPEC §4."""
    x = np.asarray(x, dtype=np.float64)
    h = np.zeros_like(x)
    # discs are sorted by centre: only the neighbours of x can reach it
    rmax = base_r.max()
    lo = np.searchsorted(base_x, x - rmax, side="left")
    hi = np.searchsorted(base_x, x + rmax, side="right")
    for k in range(int((hi - lo).max(initial=0)) + 1):
        j = np.minimum(lo + k, len(base_x) - 1)
        ok = (lo + k) < hi
        d2 = base_r[j] ** 2 - (x - base_x[j]) ** 2
        h = np.where(ok & (d2 > 0), np.maximum(h, np.sqrt(np.clip(d2, 0, None))), h)
    return h


def profile_pieces(base_x: np.ndarray, base_r: np.ndarray) -> list[tuple[int, float, float]]:
    """Exact decomposition of the profile ``h(x)`` into arcs: ``(j, a, b)`` = disc j is the
    highest on ``[a, b]`` and ``h > 0`` there.

    For discs centred on one line, ``h_j(x)² + x² = 2 x_j x + r_j² − x_j²`` is linear in x, so
    the highest disc at x is given by the upper envelope of these lines (a 1-D power diagram),
    found in O(N) since the slopes ``2 x_j`` are sorted.
    """
    # Python floats: the same IEEE double arithmetic as numpy scalars (bitwise the same
    # pieces), ~5x faster in this loop
    xs = np.asarray(base_x, dtype=np.float64).tolist()
    rs = np.asarray(base_r, dtype=np.float64).tolist()

    # x where line a meets line b (x_b > x_a), in a cancellation-free form:
    #   0.5 * (xs[a] + xs[b]) + 0.5 * (rs[a] - rs[b]) * (rs[a] + rs[b]) / (xs[b] - xs[a])
    # inlined below (the same operations in the same order, so the same bits); ``cut[k]`` is
    # the crossing of ``hull[k - 1]`` and ``hull[k]``, computed when ``hull[k]`` was pushed
    # (hull[k - 1] stays below it while it is on the hull), so each crossing is computed once
    hull: list[int] = []
    cut: list[float] = []
    for j in range(len(xs)):
        xj, rj = xs[j], rs[j]
        while len(hull) >= 2:
            a = hull[-2]
            xa, ra = xs[a], rs[a]
            c = 0.5 * (xa + xj) + 0.5 * (ra - rj) * (ra + rj) / (xj - xa)
            if c <= cut[-1]:
                hull.pop()
                cut.pop()
            else:
                break
        if hull:
            a = hull[-1]
            xa, ra = xs[a], rs[a]
            cut.append(0.5 * (xa + xj) + 0.5 * (ra - rj) * (ra + rj) / (xj - xa))
        else:
            cut.append(-math.inf)
        hull.append(j)
    pieces = []
    last = len(hull) - 1
    for k, j in enumerate(hull):
        a = -math.inf if k == 0 else cut[k]
        b = math.inf if k == last else cut[k + 1]
        lo, hi = xs[j] - rs[j], xs[j] + rs[j]
        a = lo if lo > a else a          # max(a, lo), min(b, hi) as Python's max/min pick
        b = hi if hi < b else b
        if b > a:
            pieces.append((j, a, b))
    return pieces


@_by_row
def statistics(base_x: np.ndarray, base_r: np.ndarray) -> tuple[float, float]:
    """Mean height ``ȳ`` (m) and variance ``Var(y)`` (m²) of the profile ``h(x)`` over the row.

    SPEC §4 replacement of eqs. 42–43 (which as printed integrate ``y dy``): the averages of
    ``h`` and ``(h − ȳ)²`` over ``x ∈ [x_1, x_N]`` (crest to crest), integrated exactly arc by
    arc (:func:`profile_pieces`). For a uniform row this equals one half period and
    ``ȳ = π r̄ / (4 (1 + η/2))``.
    """
    lo, hi = float(base_x[0]), float(base_x[-1])
    xs = np.asarray(base_x, dtype=np.float64).tolist()
    rs = np.asarray(base_r, dtype=np.float64).tolist()
    s1 = 0.0
    s2 = 0.0
    sqrt, asin = math.sqrt, math.asin
    # max(p, q) and min(p, q) of two floats written out as the builtins decide them
    # (``q if q > p else p``, ``q if q < p else p``: the same value for every input, NaN and
    # signed zeros included), ~3x cheaper in this loop over every piece of the row
    for j, a, b in profile_pieces(base_x, base_r):
        a = lo if lo > a else a
        b = hi if hi < b else b
        if b <= a:
            continue
        r = rs[j]
        ua, ub = a - xs[j], b - xs[j]
        # snap ends that round-off put a hair inside the disc's edge, where √(r² − u²) has an
        # infinite slope (the snap changes the integral by O((1e-9 r)^{3/2}))
        ua = -r if ua < -r * (1 - 1e-9) else ua
        ub = r if ub > r * (1 - 1e-9) else ub

        # f1(u) = ∫ √(r² − u²) du = ½ (u √(r² − u²) + r² asin(u/r)), at ub and ua:
        # 0.5 * (u * sqrt(max(r*r - u*u, 0.0)) + r*r * asin(max(-1.0, min(1.0, u / r))))
        rr = r * r
        q = rr - ub * ub
        w = sqrt(0.0 if 0.0 > q else q)
        q = ub / r
        q = q if q < 1.0 else 1.0
        f_b = 0.5 * (ub * w + rr * asin(q if q > -1.0 else -1.0))
        q = rr - ua * ua
        w = sqrt(0.0 if 0.0 > q else q)
        q = ua / r
        q = q if q < 1.0 else 1.0
        f_a = 0.5 * (ua * w + rr * asin(q if q > -1.0 else -1.0))
        s1 += f_b - f_a
        s2 += r * r * (ub - ua) - (ub ** 3 - ua ** 3) / 3.0
    length = hi - lo
    mean = s1 / length
    return mean, s2 / length - mean * mean


def uniform_collision_angle(body_radius: float, radius: float, gap_ratio: float) -> float:
    """Geometric collision angle on a uniform row (SPEC §4, eq. 44):
    ``γ^c = π − arccos(r̄(1 + η/2)/(r + r̄))`` (rad)."""
    return float(np.pi - np.arccos(radius * (1.0 + 0.5 * gap_ratio) / (body_radius + radius)))


def tops_on_envelope(base_x: np.ndarray, base_r: np.ndarray, body_radius: float) -> np.ndarray:
    """Boolean per disc: is the top of disc j's centroid circle on the centroid profile?

    The centroid profile is the upper envelope of circles of radius ``R_j = r + r_j`` about the
    base centres (paper §2.3.1). Disc j's top ``(x_j, R_j)`` is on it unless another circle k
    covers that point, ``(x_j − x_k)² + R_j² < R_k²``. Only neighbours within ``2 max R`` matter.
    """
    reach = body_radius + base_r
    n = len(base_x)
    on = np.ones(n, dtype=bool)
    span = 2.0 * reach.max()
    lo = np.searchsorted(base_x, base_x - span, side="left")
    hi = np.searchsorted(base_x, base_x + span, side="right")
    # all neighbours k at once, as a (disc, k) array: elementwise the operations of a loop
    # over k (the same booleans), ~3x cheaper than one numpy pass per k on a mixed row
    j = lo[:, None] + np.arange(int((hi - lo).max(initial=0)))[None, :]
    ok = (j < hi[:, None]) & (j != np.arange(n)[:, None])
    jj = np.minimum(j, n - 1)
    covered = ok & ((base_x[:, None] - base_x[jj]) ** 2 + (reach ** 2)[:, None]
                    < reach[jj] ** 2 * (1 - 1e-14))
    on &= ~covered.any(axis=1)
    return on


def centroid_arcs(base_x: np.ndarray, base_r: np.ndarray, body_radius: float
                  ) -> list[tuple[int, float, float]]:
    """Arcs of the centroid profile (paper §2.3.1, Fig. 4): the upper envelope of the circles
    ``R_j = r + r_j`` about the base centres, as ``(j, a, b)`` = circle j is highest on
    ``[a, b]``, clipped to the substrate ``[x_1, x_N]``. Consecutive arcs meet at a corner
    (``b`` of one = ``a`` of the next), possibly formed by non-adjacent discs; a disc wholly
    below its neighbours' envelope has no arc. Where consecutive arcs do not meet, the circles
    leave a hole the body would fall through."""
    return list(_centroid_arcs(base_x, base_r, body_radius))


@_by_row
def _centroid_arcs(base_x: np.ndarray, base_r: np.ndarray, body_radius: float):
    """:func:`centroid_arcs` as a tuple, remembered per row: a run needs the arcs of its row
    twice (:func:`uncovered_span` when the scene is made, ``CentroidProfile`` for the guard
    floor of ``solver.end: trapped``), and every mixed run has a row of its own."""
    lo, hi = float(base_x[0]), float(base_x[-1])
    arcs = []
    for j, a, b in profile_pieces(base_x, body_radius + np.asarray(base_r, dtype=np.float64)):
        a, b = max(a, lo), min(b, hi)
        if b > a or len(base_x) == 1:
            arcs.append((j, a, b))
    return tuple(arcs)


@_by_row
def uncovered_span(base_x: np.ndarray, base_r: np.ndarray, body_radius: float):
    """0-based disc j after which consecutive centroid arcs fail to meet, or None.

    The body can bridge the row only if the centroid circles ``R_j = r + r_j`` leave no hole
    between ``x_1`` and ``x_N``; otherwise it would fall through a gap. Circles that meet on
    the base line (a corner at height ``y <= 1e-7 R_j``: zero within the round-off of
    ``√(R² − d²)``, ~√ε R) are a hole too: their normals there are horizontal and cannot hold
    the body up (``surface.gap_ratio = 12`` under a 0.3 m body on 0.05 m discs: 2 R_j apart).
    """
    arcs = centroid_arcs(base_x, base_r, body_radius)
    for (j, _a, b), (_k, a2, _b2) in zip(arcs[:-1], arcs[1:]):
        if a2 - b > 1e-12 * max(1.0, abs(b)):
            return j
        reach = body_radius + float(base_r[j])
        if reach * reach - (b - float(base_x[j])) ** 2 <= (1e-7 * reach) ** 2:
            return j
    return None


def read_profile_csv(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Read a measured profile: CSV with header ``radius,gap`` (m); ``gap`` is the gap to the
    next disc, empty (or absent) on the last row (a value there is an error: a disc missing?).
    Raises ``ValueError`` naming the row."""
    import csv

    radii, gaps = [], []
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        if reader.fieldnames is None or "radius" not in reader.fieldnames:
            raise ValueError(f"{path}: expected a header with columns 'radius' and 'gap'")
        rows = list(reader)
    for i, row in enumerate(rows, start=2):
        last = i - 2 == len(rows) - 1
        g = (row.get("gap") or "").strip()
        if last and g:          # a gap after the last disc: a row missing, or a stray value
            raise ValueError(f"{path}, line {i}: the last disc has a gap ({g}) but no next "
                             "disc: leave its gap empty, or add the next disc")
        try:
            radii.append(float(row["radius"]))
            if not last:
                gaps.append(float(g))
        except (TypeError, ValueError):
            raise ValueError(f"{path}, line {i}: cannot read radius/gap from {row}") from None
    if len(radii) < 2:
        raise ValueError(f"{path}: a profile needs at least 2 discs, found {len(radii)}")
    return np.array(radii), np.array(gaps)
