"""The per-run Python of a batch written for speed (docs/performance.md §6i.batchpy) gives the
bits of the code it replaced: each function against its former implementation, kept here as
the reference, on random rows (uniform, mixed with and without gaps, hidden discs)."""
import math

import numpy as np
import pytest

from bumpsim import surfaces
from bumpsim.solvers import equilibrium, profile


# ------------------------------------------------------------------ the former implementations
def ref_profile_pieces(base_x, base_r):
    hull = []
    xs = np.asarray(base_x, dtype=np.float64).tolist()
    rs = np.asarray(base_r, dtype=np.float64).tolist()

    def cross(a, b):
        return 0.5 * (xs[a] + xs[b]) + 0.5 * (rs[a] - rs[b]) * (rs[a] + rs[b]) / (xs[b] - xs[a])

    for j in range(len(xs)):
        while len(hull) >= 2 and cross(hull[-2], j) <= cross(hull[-2], hull[-1]):
            hull.pop()
        hull.append(j)
    pieces = []
    for k, j in enumerate(hull):
        a = -np.inf if k == 0 else cross(hull[k - 1], j)
        b = np.inf if k == len(hull) - 1 else cross(j, hull[k + 1])
        a = max(a, xs[j] - rs[j])
        b = min(b, xs[j] + rs[j])
        if b > a:
            pieces.append((j, float(a), float(b)))
    return pieces


def ref_statistics(base_x, base_r):
    lo, hi = float(base_x[0]), float(base_x[-1])
    xs, rs = base_x.tolist(), base_r.tolist()
    s1 = s2 = 0.0
    for j, a, b in ref_profile_pieces(base_x, base_r):
        a, b = max(a, lo), min(b, hi)
        if b <= a:
            continue
        r = rs[j]
        ua, ub = a - xs[j], b - xs[j]
        ua = -r if ua < -r * (1 - 1e-9) else ua
        ub = r if ub > r * (1 - 1e-9) else ub

        def f1(u):
            w = math.sqrt(max(r * r - u * u, 0.0))
            return 0.5 * (u * w + r * r * math.asin(max(-1.0, min(1.0, u / r))))

        s1 += f1(ub) - f1(ua)
        s2 += r * r * (ub - ua) - (ub ** 3 - ua ** 3) / 3.0
    length = hi - lo
    mean = s1 / length
    return mean, s2 / length - mean * mean


def ref_tops_on_envelope(base_x, base_r, body_radius):
    reach = body_radius + base_r
    n = len(base_x)
    on = np.ones(n, dtype=bool)
    span = 2.0 * reach.max()
    lo = np.searchsorted(base_x, base_x - span, side="left")
    hi = np.searchsorted(base_x, base_x + span, side="right")
    for k in range(int((hi - lo).max(initial=0))):
        j = lo + k
        ok = (j < hi) & (j != np.arange(n))
        jj = np.minimum(j, n - 1)
        on &= ~(ok & ((base_x - base_x[jj]) ** 2 + reach ** 2 < reach[jj] ** 2 * (1 - 1e-14)))
    return on


def ref_crest_on(base_x, reach, gx, gy):
    """The cover flags of profile.crest_points' loop (the part that was vectorised)."""
    n = len(base_x)
    g = math.hypot(gx, gy)
    ux, uy = (gx / g, gy / g) if g > 0 else (0.0, -1.0)
    px, py = base_x - reach * ux, -(reach * uy)
    on = (px >= base_x[0]) & (px <= base_x[-1])
    span = 2.0 * reach.max()
    lo = np.searchsorted(base_x, px - span, side="left")
    hi = np.searchsorted(base_x, px + span, side="right")
    for k in range(int((hi - lo).max(initial=0))):
        j = lo + k
        ok = (j < hi) & (j != np.arange(n))
        jj = np.minimum(j, n - 1)
        on &= ~(ok & ((px - base_x[jj]) ** 2 + py ** 2 < reach[jj] ** 2 * (1 - 1e-14)))
    return px, py, on


def ref_minimize(pot, x, y, max_iter=200, x_range=(-math.inf, math.inf)):
    """equilibrium.minimize on the arrays of Potential.gradient_hessian."""
    v, _ = pot.energy(x, y)
    scale = pot.w
    for it in range(max_iter):
        g, h, _ = pot.gradient_hessian(x, y)
        det = h[0, 0] * h[1, 1] - h[0, 1] * h[1, 0]
        if h[0, 0] > 0 and det > 0:
            s0 = -(h[1, 1] * g[0] - h[0, 1] * g[1]) / det
            s1 = -(h[0, 0] * g[1] - h[1, 0] * g[0]) / det
            n = math.hypot(s0, s1)
            if n < 1e-9:
                x, y = x + s0, y + s1
                if n < 1e-13:
                    break
                continue
        else:
            lam, vec = np.linalg.eigh(h)
            lam = np.maximum(np.abs(lam), scale / 0.1)
            st = -(vec @ ((vec.T @ g) / lam))
            s0, s1 = float(st[0]), float(st[1])
        slope = g[0] * s0 + g[1] * s1
        t = 1.0
        for _ in range(40):
            xn, yn = x + t * s0, y + t * s1
            vn, _ = pot.energy(xn, yn)
            if vn <= v + 1e-4 * t * slope:
                break
            t *= 0.5
        else:
            break
        x, y, v = xn, yn, vn
        if not x_range[0] < x < x_range[1]:
            return x, y, v, pot.energy(x, y)[1], False, it + 1
    converged = False
    for _ in range(30):
        g, h, _ = pot.gradient_hessian(x, y)
        det = h[0, 0] * h[1, 1] - h[0, 1] * h[1, 0]
        if not (h[0, 0] > 0 and det > 0):
            break
        s0 = -(h[1, 1] * g[0] - h[0, 1] * g[1]) / det
        s1 = -(h[0, 0] * g[1] - h[1, 0] * g[0]) / det
        n = math.hypot(s0, s1)
        if n > 1e-6:
            break
        x, y = x + s0, y + s1
        if n < 1e-13:
            converged = True
            break
    v, es = pot.energy(x, y)
    return x, y, v, es, converged, it + 1


# ------------------------------------------------------------------------------------ rows
def rows(n_rows, seed):
    rng = np.random.default_rng(seed)
    for i in range(n_rows):
        count = int(rng.integers(1, 160))
        sd = [0.0, 0.004, 0.015][i % 3]
        r = np.abs(rng.normal(0.04, sd, count)) + 0.006
        g = np.abs(rng.normal(0.02, 0.02, count - 1)) * (i % 2)   # touching or with gaps
        yield surfaces.centres(r, g), r, float(rng.choice([0.01, 0.05, 0.1, 0.3]))


def bits(obj):
    return repr(obj)        # repr of floats is exact (and tells -0.0 from 0.0)


def test_profile_pieces_and_arcs_are_the_former_bits():
    for x, r, body in rows(600, 1):
        for radii in (r, r + body):
            assert bits(surfaces.profile_pieces(x, radii)) == bits(ref_profile_pieces(x, radii))
        lo, hi = float(x[0]), float(x[-1])
        arcs = [(j, max(a, lo), min(b, hi)) for j, a, b in ref_profile_pieces(x, body + r)]
        arcs = [(j, a, b) for j, a, b in arcs if b > a or len(x) == 1]
        assert bits(surfaces.centroid_arcs(x, r, body)) == bits(arcs)


def test_centroid_arcs_cache_hands_out_copies():
    x, r, body = next(rows(1, 2))
    arcs = surfaces.centroid_arcs(x, r, body)
    arcs.clear()
    assert surfaces.centroid_arcs(x, r, body) == list(surfaces._centroid_arcs(x, r, body))
    assert surfaces.centroid_arcs(x, r, body)


def test_statistics_are_the_former_bits():
    for x, r, _ in rows(600, 3):
        if len(x) > 1:
            assert bits(surfaces.statistics.uncached(x, r)) == bits(ref_statistics(x, r))


def test_envelope_tops_and_crests_are_the_former_flags():
    rng = np.random.default_rng(4)
    for x, r, body in rows(400, 4):
        assert np.array_equal(surfaces.tops_on_envelope(x, r, body),
                              ref_tops_on_envelope(x, r, body))
        theta = float(rng.choice([0.0, 0.01, -0.1, 0.4]))
        gx, gy = 9.81 * math.sin(theta), -9.81 * math.cos(theta)
        left, right = profile.crest_points(x, body + r, gx, gy)
        px, py, on = ref_crest_on(x, body + r, gx, gy)
        n = len(x)
        idx = np.arange(n)
        lft = np.maximum.accumulate(np.where(on, idx, -1))
        rgt = np.append(np.minimum.accumulate(np.where(on, idx, n)[::-1])[::-1][1:], n)
        xs, ys = np.append(px, 0.0), np.append(py, np.inf)
        lft = np.where(lft >= 0, lft, n)
        assert np.stack([xs[lft], ys[lft]], axis=1).tobytes() == left.tobytes()
        assert np.stack([xs[rgt], ys[rgt]], axis=1).tobytes() == right.tobytes()


def test_centroid_profile_angles_on_first_use_are_the_eager_ones():
    for x, r, body in rows(50, 5):
        try:
            prof = profile.CentroidProfile(x, r, body)
        except ValueError:
            continue
        d, R = prof.disc, prof.reach
        for attr, ends in (("phi_hi", prof.xl), ("phi_lo", prof.xr)):
            hx = ends - x[d]
            hy = np.sqrt(np.maximum(R[d] ** 2 - hx ** 2, 0))
            want = np.array([math.atan2(a, b) for a, b in zip(hy.tolist(), hx.tolist())])
            assert getattr(prof, attr).tobytes() == want.tobytes()


@pytest.mark.parametrize("hertz", [True, False])
def test_minimize_on_floats_is_the_array_minimize(hertz):
    from bumpsim.contact import LAW_HERTZ

    law = LAW_HERTZ if hertz else 1      # as equilibrium picks it
    rng = np.random.default_rng(6)
    non_convex = 0
    for m in (1, 2, 3, 5, 9):
        for _ in range(30):
            cx = np.sort(rng.uniform(-0.1, 0.1, m))
            pot = equilibrium.Potential(law, cx, rng.uniform(0.06, 0.1, m),
                                        rng.uniform(1e5, 1e8, m), 9.81, 0.07)
            x, y = float(rng.uniform(-0.1, 0.1)), float(rng.uniform(0.02, 0.11))
            g, h, _ = pot.gradient_hessian(x, y)
            non_convex += not (h[0, 0] > 0 and h[0, 0] * h[1, 1] - h[0, 1] ** 2 > 0)
            got = equilibrium.minimize(pot, x, y, x_range=(-0.1, 0.1))
            want = ref_minimize(pot, x, y, x_range=(-0.1, 0.1))
            assert bits([float(v) for v in got]) == bits([float(v) for v in want])
    assert non_convex > 0          # the eigen-decomposition branch was taken too
