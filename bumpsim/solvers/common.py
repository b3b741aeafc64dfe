"""Jitted pieces both DEM kernels (:mod:`~bumpsim.solvers.dem_disc`,
:mod:`~bumpsim.solvers.dem_body`) share: output rows, collision bookkeeping, the closing half
kick of a non-rotating body and the one energy-growth guard (SPEC §2, §7 "numerical
stability").

Small ``@njit`` functions that LLVM inlines into the kernels; they perform the same
floating-point operations in the same order as the inline code they replaced, so results are
bitwise unchanged (``tests/test_golden.py``). The package keys numba's cache on a hash of every
kernel source (``bumpsim/__init__.py``), so editing this module recompiles both kernels.

Gravity is a vector ``(g_x, g_y)`` in the frame of the line of base centres,
``g (sin θ, −cos θ)`` on a slope θ (SPEC §9.1; ``(0, −g)`` on the level line). The kernels take the *weight
coefficients* ``w_x = −m g_x``, ``w_y = −m g_y`` and write the potential energy as
``U = w_x (x − x0) + w_y (y − y0) = −m (g_x (x − x0) + g_y (y − y0))``: at ``g_x = 0`` this
is bitwise ``m g (y − y0)`` (``w_y = m g`` exactly; the x term is a signed zero that adds
nothing), which ``−m (g_x Δx + g_y Δy)`` would not be (a different rounding order).
"""
from __future__ import annotations

import numba
import numpy as np

_JIT = dict(cache=True, error_model="numpy")

N_SAMPLE = 13   # t x y vx vy omega theta E_k E_s U E_beta Fx Fy
N_COLL = 9      # t x disc angle vx_before vx_after E_m dE E_s_max
N_IMPACT = 4    # t x disc vn

#: a run whose energy ledger ``E_k + E_s + U + E_β`` grows by more than this fraction of the
#: exchangeable energy (:func:`growth_limit`) is stopped as ``unstable`` (both DEM kernels)
ENERGY_GROWTH_TOL = 0.01

#: typed constants for the kernels' loop variables (counters, row indices, flags): a global
#: numpy scalar is typed ``int64``/``bool``, a literal ``0``/``-1``/``False`` is typed
#: ``Literal[int](0)``/``Literal[bool](False)`` until a later assignment widens it. Started from a
#: literal, such a variable changes type in every round of numba's type inference that reaches
#: it through a loop's back edge (each round re-resolves every call and operator of the kernel:
#: 5 rounds instead of 2 for the DEM kernels), and a jitted callee it is passed to is compiled
#: for the literal type first (a whole specialization, never used). Same values, same machine
#: code but for constant folding (docs/performance.md §6g.kcompile).
I0 = np.int64(0)
I_1 = np.int64(-1)
NO = np.bool_(False)
YES = np.bool_(True)


@numba.njit(**_JIT)
def growth_limit(e_0, w_y, y0, y_floor):
    """The energy-growth guard's threshold (J): ``ENERGY_GROWTH_TOL`` of the energy the body can
    exchange, its initial ledger ``e_0 = E_k(0) + E_s(0)`` plus the potential energy
    ``w_y (y0 − y_floor)`` down to ``y_floor``, a lower bound of its centre's height
    (:func:`bumpsim.solvers.profile.profile_floor` for a disc; the base line for a clump).
    A ledger ``E_t − e_0`` above it is no integration error any more (docs/performance.md).
    With a slope (``g_x ≠ 0``, SPEC §9.1) the exchangeable energy also grows with the distance
    travelled along the line: :func:`grown` adds that part."""
    return ENERGY_GROWTH_TOL * (e_0 + w_y * max(y0 - y_floor, 0.0))


@numba.njit(**_JIT)
def potential(w_x, w_y, x, y, x0, y0):
    """Gravity potential ``U = w_x (x − x0) + w_y (y − y0)`` (J), ``w = −m g`` (module doc)."""
    return w_x * (x - x0) + w_y * (y - y0)


@numba.njit(inline="always", **_JIT)
def closing_kick(vhx, vhy, nc, nx, ny, fe, cc, on, h, gxdt2, gydt2):
    """Closing half kick of a non-rotating body, implicit in the dashpot: solve
    ``(I + h C) v = v_half + h F_e + g Δt/2`` for v, ``h = Δt/(2m)``, ``C = Σ c_k n_k n_kᵀ``
    over the active contacts (``gxdt2, gydt2`` = ``g Δt/2``); a 2×2 solve. Without contacts
    it is ``(1·b_x − 0·b_y)/1``: the same numbers without the division (flight steps)."""
    bx = vhx + gxdt2
    by = vhy + gydt2
    if nc == 0:
        return bx - 0.0 * by, by - 0.0 * bx
    axx = 1.0
    axy = 0.0
    ayy = 1.0
    for k in range(nc):
        if on[k]:
            hc = h * cc[k]
            axx += hc * nx[k] * nx[k]
            axy += hc * nx[k] * ny[k]
            ayy += hc * ny[k] * ny[k]
            bx += h * fe[k] * nx[k]
            by += h * fe[k] * ny[k]
    det = axx * ayy - axy * axy
    return (ayy * bx - axy * by) / det, (axx * by - axy * bx) / det


@numba.njit(**_JIT)
def write_sample(samples, n_s, t, x, y, vx, vy, w, th, e_k, e_s, u, e_beta, fx, fy):
    """Fill output row ``n_s`` (:data:`bumpsim.trajectory.SAMPLE_FIELDS` order)."""
    samples[n_s, 0] = t
    samples[n_s, 1] = x
    samples[n_s, 2] = y
    samples[n_s, 3] = vx
    samples[n_s, 4] = vy
    samples[n_s, 5] = w
    samples[n_s, 6] = th
    samples[n_s, 7] = e_k
    samples[n_s, 8] = e_s
    samples[n_s, 9] = u
    samples[n_s, 10] = e_beta
    samples[n_s, 11] = fx
    samples[n_s, 12] = fy


@numba.njit(**_JIT)
def record_impact(impacts, n_i, t, x, disc, vn):
    """Impact row ``n_i``: time, x, 1-based base index, normal approach speed."""
    impacts[n_i, 0] = t
    impacts[n_i, 1] = x
    impacts[n_i, 2] = disc
    impacts[n_i, 3] = vn


@numba.njit(**_JIT)
def open_collision(colls, n_c, t, x, disc, angle, vx_before, e_m, e_beta):
    """Primary-collision row ``n_c`` at its first contact (eq. 44's angle, ``E_m``); column 7
    holds ``E_β`` at onset until :func:`close_collision` turns it into the dissipated energy."""
    colls[n_c, 0] = t
    colls[n_c, 1] = x
    colls[n_c, 2] = disc
    colls[n_c, 3] = angle
    colls[n_c, 4] = vx_before
    colls[n_c, 6] = e_m
    colls[n_c, 7] = e_beta


@numba.njit(**_JIT)
def peak_strain(colls, n_c, e_s):
    """Column 8 of the latest primary collision: the largest strain energy ``E_s`` of any step
    from its first contact until the next primary collision (called every step, so it does not
    depend on the output interval; issue 14.3, Fig. 10)."""
    if n_c > 0 and e_s > colls[n_c - 1, 8]:
        colls[n_c - 1, 8] = e_s


@numba.njit(**_JIT)
def close_collision(colls, pend, vx, e_beta):
    """End of primary collision ``pend``'s impulsive phase: ``v_x`` after, ``ΔE = ΔE_β``."""
    colls[pend, 5] = vx
    colls[pend, 7] = e_beta - colls[pend, 7]


@numba.njit(**_JIT)
def grow(a, rows, zero):
    """A copy of ``a`` with ``rows`` rows (>= its own), the new rows zero if ``zero``, else
    unset (``np.empty``: for a buffer whose rows are written whole before they are read, the
    disc kernel's samples; the pages of rows never reached are never touched) (the one
    growable buffer of every kernel: both DEM kernels and the event kernel). An explicit copy,
    not ``b[:a.shape[0]] = a``: numba 0.68 compiles slice assignment with its broadcasting
    checks and their error-message string code, ~3.5 s of CPU per cold build
    (docs/performance.md §6d); same values."""
    if zero:
        b = np.zeros((rows, a.shape[1]))
    else:
        b = np.empty((rows, a.shape[1]))
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            b[i, j] = a[i, j]
    return b


_NO_LIMIT = np.int64(np.iinfo(np.int64).max)   # a constant: no np.iinfo overload to compile


@numba.njit(**_JIT)
def capacity(buf, limit):
    """Rows usable before ``buf`` must grow; ``limit`` rows are never exceeded (no growth due)."""
    if buf.shape[0] >= limit:
        return _NO_LIMIT
    return buf.shape[0]


@numba.njit(**_JIT)
def contact_buffers(m):
    """Per-contact scratch arrays for ``m`` contacts: normal ``n_x``, ``n_y``, overlap, elastic
    force, dashpot coefficient (zeros) and the active flag (True; filled by a loop: the
    kernels' ``np.zeros(n, dtype=np.bool_)`` is compiled anyway, ``np.ones`` would be one more
    overload to compile)."""
    on = np.zeros(m, dtype=np.bool_)
    for k in range(m):
        on[k] = True
    return np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), on


@numba.njit(**_JIT)
def move_pointer(x, i, base_x):
    """The interval pointer moved incrementally to ``x_i <= x < x_{i+1}`` (clipped to the row):
    the contact search looks only near it, so a step costs the same for any row length."""
    n = base_x.shape[0]
    while i + 1 < n and x >= base_x[i + 1]:
        i += 1
    while i > 0 and x < base_x[i]:
        i -= 1
    return i


@numba.njit(**_JIT)
def below_crests(e_m, w_x, w_y, crest_left, crest_right, i, x0, y0):
    """Is the mechanical energy ``e_m`` below the potential energy of both neighbouring crests
    (the body cannot leave its trough)? ``crest_left/right[i]`` = the crests' ``(x, y)``
    (:func:`bumpsim.solvers.profile.crest_points`), their energy :func:`potential` — on the
    level line bitwise the ``w_y (y_crest − y0)`` of the heights alone (module doc)."""
    return (e_m < potential(w_x, w_y, crest_left[i, 0], crest_left[i, 1], x0, y0)
            and e_m < potential(w_x, w_y, crest_right[i, 0], crest_right[i, 1], x0, y0))


@numba.njit(**_JIT)
def grown(e_m, e_beta, e_0, e_limit, slope_tol, x, x0):
    """Has the ledger ``E_t − e_0`` grown beyond the guard's threshold? On a slope the energy
    the body can exchange grows with the distance travelled along the line, so the threshold
    :func:`growth_limit` gains ``slope_tol |x − x0|`` (``slope_tol = ENERGY_GROWTH_TOL |w_x|``,
    exactly 0 on the level line: the threshold is then bitwise unchanged)."""
    return (e_m + e_beta - e_0) > e_limit + slope_tol * abs(x - x0)


@numba.njit(**_JIT)
def rest_clock(trapped, t, slow_since, rest_time):
    """The rest timer: ``(slow_since, at_rest)`` after a step at time ``t``; a run is at rest
    when it has been slow and trapped for ``rest_time`` (``slow_since = -1``: not slow)."""
    if trapped:
        if slow_since < 0.0:
            return t, False
        return slow_since, t - slow_since >= rest_time
    return -1.0, False


@numba.njit(**_JIT)
def gravity_terms(mass, gx, gy, dt):
    """``(g_x Δt/2, g_y Δt/2, w_x, w_y)``: the half-kick velocity increments of gravity and the
    weight coefficients ``w = −m g`` of ``U = w_x (x − x0) + w_y (y − y0)`` (module doc)."""
    return 0.5 * gx * dt, 0.5 * gy * dt, -(mass * gx), -(mass * gy)
