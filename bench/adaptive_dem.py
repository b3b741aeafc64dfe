"""Prototype (bench only): bumpsim.dem.run_disc with a stiffness-adaptive time step.

``dt_n = dt_safety · 2π √(m / k_n)``, ``k_n = max(Σ_contacts k_t(δ), 2 k_floor)`` from the
contacts at the start of the step (``k_t`` the tangent stiffness; ``k_floor`` the stiffness of
the stiffest base disc under the body's static weight, so that a step in flight still resolves
the next contact's onset), capped at ``dt_max``. Velocity Verlet with the step size chosen per
step is still second order but no longer symplectic. The argument ``dt`` is the step at
``k = 2 k_floor`` (it fixes dt_safety). A copy of bumpsim/dem.py with these lines changed
(measured by bench/adaptive.py; not part of the package).
"""
from __future__ import annotations

import math

import numba
import numpy as np

from bumpsim.contact import (DASHPOT_NO_TENSION, dashpot_coefficient, dashpot_stiffness,
                             elastic_force, strain_energy)
from bumpsim.trajectory import OFF_SUBSTRATE, REST, RUNNING, T_MAX, UNSTABLE

N_SAMPLE = 13   # t x y vx vy omega theta E_k E_s U E_beta Fx Fy
N_COLL = 8      # t x disc angle vx_before vx_after E_m dE
N_IMPACT = 4    # t x disc vn
MAX_CONTACTS = 8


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


def crest_heights(base_x: np.ndarray, reach: np.ndarray, on_envelope: np.ndarray):
    """Heights of the nearest centroid-profile crests left (``x_j <= x_i``) and right
    (``x_j > x_i``) of each interval i: a body whose mechanical energy is below both cannot leave
    the trough (used by the rest test). ``inf`` where there is no crest on that side."""
    n = len(base_x)
    idx = np.arange(n)
    left_idx = np.maximum.accumulate(np.where(on_envelope, idx, -1))
    right_src = np.where(on_envelope, idx, n)
    right_idx = np.minimum.accumulate(right_src[::-1])[::-1]
    right_idx = np.append(right_idx[1:], n)
    top = np.append(reach, np.inf)
    left_h = np.where(left_idx >= 0, top[np.maximum(left_idx, 0)], np.inf)
    right_h = top[np.minimum(right_idx, n)]
    return left_h, right_h


_JIT = dict(cache=False, error_model="numpy")
_GROW_ROWS = 1024          # initial rows of the growable output buffers
#: a run whose energy ledger E_k + E_s + U + E_β grows by more than this fraction of the
#: exchangeable energy (initial kinetic energy + potential energy down to the profile's lowest
#: point) is stopped as ``unstable``
ENERGY_GROWTH_TOL = 0.01


@numba.njit(**_JIT)
def profile_floor(base_x, reach):
    """A lower bound (m) of the centroid profile's height: the lowest intersection of
    consecutive centroid circles (on ``[x_j, x_{j+1}]`` the envelope is at least that high; 0
    where one circle does not reach over the other's centre line)."""
    y_low = math.inf
    for j in range(base_x.shape[0] - 1):
        d = base_x[j + 1] - base_x[j]
        a = (d * d + reach[j] * reach[j] - reach[j + 1] * reach[j + 1]) / (2.0 * d)
        h2 = reach[j] * reach[j] - a * a
        y = math.sqrt(h2) if h2 > 0.0 and 0.0 <= a <= d else 0.0
        y_low = min(y_low, y)
    if base_x.shape[0] < 2:
        y_low = 0.0
    return y_low


@numba.njit(**_JIT)
def _contacts(x, y, i, lo, hi, base_x, reach, stiffness, damp, law, stiff_mode, w2_of,
              idx, nx, ny, ovl, fe, cc, es):
    """Find the contacts of a body centred at (x, y) among discs lo[i]..hi[i].

    ``w2_of`` is ``R_max² (1 + 1e-9)`` with ``R_max`` the largest ``reach``: a disc with
    ``dx² >= R_max² (1 + 1e-9) − y²`` cannot touch the body (the 1e-9 keeps the test
    conservative far above round-off, so the contacts found, and their order, are exactly those of
    the full test ``dx² + y² < reach_j²`` on every disc of the range). Fills per-contact arrays
    (index, normal, overlap, elastic force, dashpot coefficient, strain energy) and returns their
    number (capped at MAX_CONTACTS).
    """
    nc = 0
    w2 = w2_of - y * y
    for j in range(lo[i], hi[i] + 1):
        dx = x - base_x[j]
        if dx * dx >= w2:
            continue
        d2 = dx * dx + y * y
        rj = reach[j]
        if d2 < rj * rj and nc < MAX_CONTACTS:
            d = math.sqrt(d2)
            delta = rj - d
            idx[nc] = j
            nx[nc] = dx / d
            ny[nc] = y / d
            ovl[nc] = delta
            k = stiffness[j]
            fe[nc] = elastic_force(law, k, delta)
            cc[nc] = dashpot_coefficient(law, stiff_mode, k, delta, damp[j])
            es[nc] = strain_energy(law, k, delta)
            nc += 1
    return nc


@numba.njit(**_JIT)
def _closing_kick(vhx, vhy, nc, nx, ny, fe, cc, on, h, gdt2):
    """Solve (I + h C) v = v_half + h F_e + g Δt/2 for v, with h = Δt/(2m), over active contacts."""
    axx = 1.0
    axy = 0.0
    ayy = 1.0
    bx = vhx
    by = vhy - gdt2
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
def _grow(a, rows):
    """A copy of ``a`` with ``rows`` rows (>= its own), the new rows zero."""
    b = np.zeros((rows, a.shape[1]))
    b[:a.shape[0]] = a
    return b


@numba.njit(**_JIT)
def _capacity(buf, limit):
    """Rows usable before ``buf`` must grow; ``limit`` rows are never exceeded (no growth due)."""
    if buf.shape[0] >= limit:
        return np.iinfo(np.int64).max
    return buf.shape[0]


@numba.njit(**_JIT)
def run_disc(base_x, reach, stiffness, damp, max_overlap, lo, hi, crest_left, crest_right,
             law, stiff_mode, dashpot_mode, mass, gravity,
             x0, y0, vx0, vy0, start_index, dt, t_max, output_every,
             rest_speed, rest_time, max_impacts, k_floor, dt_max):
    """Integrate one frictionless disc over fixed base discs until rest, ``t_max`` or failure.

    Parameters (SI units): ``base_x`` centres (y = 0); ``reach`` = r + r_j; ``stiffness`` K_j or
    k_n; ``damp`` = 2 β √m_c per disc; ``max_overlap`` the overlap per disc beyond which the run
    is declared ``unstable`` (half the smaller radius: the contact model has lost its meaning);
    ``lo``/``hi`` from :func:`reach_ranges` (any wider ranges give the same result, slower);
    crest heights from :func:`crest_heights`; ``law``/``stiff_mode``/``dashpot_mode`` codes of
    :mod:`bumpsim.contact`. A sample is taken every ``output_every`` s (``<= dt``: every step)
    and at the end; ``rest_speed = 0`` disables the rest test (the run goes to ``t_max``).

    Returns
    -------
    samples (>= n_s, 13), n_s, collisions (>= n_c, 8), n_c, impacts (>= n_i, 4), n_i, status,
    steps. Only the first ``n_s``/``n_c``/``n_i`` rows are meaningful (the buffers grow on
    demand); at most ``max_impacts`` impacts are kept.
    """
    n = base_x.shape[0]
    n_out = int(t_max / output_every) + 3
    samples = np.zeros((min(n_out, _GROW_ROWS), N_SAMPLE))
    colls = np.zeros((min(n, _GROW_ROWS) + MAX_CONTACTS, N_COLL))
    impacts = np.zeros((min(max_impacts, _GROW_ROWS), N_IMPACT))
    touched = np.zeros(n, dtype=np.bool_)
    idx = np.zeros(MAX_CONTACTS, dtype=np.int64)
    nx = np.zeros(MAX_CONTACTS)
    ny = np.zeros(MAX_CONTACTS)
    ovl = np.zeros(MAX_CONTACTS)
    fe = np.zeros(MAX_CONTACTS)
    cc = np.zeros(MAX_CONTACTS)
    es = np.zeros(MAX_CONTACTS)
    on = np.ones(MAX_CONTACTS, dtype=np.bool_)
    prev_idx = np.zeros(MAX_CONTACTS + 1, dtype=np.int64)
    safety_2pi = dt * math.sqrt(2.0 * k_floor / mass)    # dt is the step at stiffness 2 k_floor
    h = 0.5 * dt / mass
    gdt2 = 0.5 * gravity * dt
    no_tension = dashpot_mode == DASHPOT_NO_TENSION
    r_max = 0.0
    for j in range(n):
        r_max = max(r_max, reach[j])
    w2_of = r_max * r_max * (1.0 + 1e-9)
    out_tol = 1e-12 * output_every
    rest_speed2 = rest_speed * rest_speed * (1.0 + 1e-12)   # prefilter; exact test follows

    x = x0
    y = y0
    vx = vx0
    vy = vy0
    i = start_index
    # contact state at the start
    nc = _contacts(x, y, i, lo, hi, base_x, reach, stiffness, damp, law, stiff_mode, w2_of,
                   idx, nx, ny, ovl, fe, cc, es)
    fx = 0.0
    fy = 0.0
    power = 0.0
    e_s = 0.0
    start_bad = False
    for k in range(nc):
        vn = -(vx * nx[k] + vy * ny[k])
        f = fe[k] + cc[k] * vn
        if no_tension and f < 0.0:
            f = 0.0
        fx += f * nx[k]
        fy += f * ny[k]
        power += (f - fe[k]) * vn
        e_s += es[k]
        touched[idx[k]] = True
        if ovl[k] > max_overlap[idx[k]]:
            start_bad = True
    # contacts of the previous step (ascending j); the body starts resting on its start disc,
    # which is not a collision (nor an impact), so it counts as a contact already there
    n_prev = nc
    for k in range(nc):
        prev_idx[k] = idx[k]
    if 0 <= start_index < n:
        touched[start_index] = True
        listed = False
        for k in range(nc):
            if idx[k] == start_index:
                listed = True
        if not listed:
            prev_idx[n_prev] = start_index
            n_prev += 1
    e_beta = 0.0
    e_k0 = 0.5 * mass * (vx * vx + vy * vy)
    # growth guard: the energy the body can exchange is its kinetic energy plus the potential
    # energy down to the lowest point of the centroid profile; a ledger that grows by more than
    # ENERGY_GROWTH_TOL of that is not integration error any more (see docs/performance.md)
    e_avail = e_k0 + mass * gravity * max(y0 - profile_floor(base_x, reach), 0.0)
    growth_limit = ENERGY_GROWTH_TOL * e_avail
    t = 0.0
    steps = 0
    n_s = 0
    n_c = 0
    n_i = 0
    next_out = 0.0
    out_thr = next_out - out_tol
    slow_since = -1.0
    status = RUNNING
    if start_bad or not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(power)):
        # a start deep inside a base disc (e.g. on its centre: 0/0 normal): nothing to integrate
        status = UNSTABLE
        fx = 0.0
        fy = 0.0
        power = 0.0
        out_thr = -math.inf
    # pending primary collision (its "after" values are taken when the impulsive phase ends)
    pend = -1          # row in colls
    pend_disc = -1
    pend_seen_out = False
    max_steps = 1 << 62
    done = False

    while not done:
        # grow the buffers here, outside the time loop, so that inside it they are invariant
        cap_s = _capacity(samples, n_out)
        if n_s >= cap_s:
            samples = _grow(samples, min(n_out, 2 * samples.shape[0]))
            cap_s = _capacity(samples, n_out)
        if n_c + MAX_CONTACTS > colls.shape[0]:
            colls = _grow(colls, 2 * colls.shape[0])
        cap_c = colls.shape[0] - MAX_CONTACTS
        cap_i = _capacity(impacts, max_impacts)
        if n_i + MAX_CONTACTS > cap_i:
            impacts = _grow(impacts, min(max_impacts, 2 * impacts.shape[0]))
            cap_i = _capacity(impacts, max_impacts)
        while True:
            # room for one sample and MAX_CONTACTS collisions and impacts in this pass
            if n_s >= cap_s or n_c > cap_c or n_i + MAX_CONTACTS > cap_i:
                break
            # ---- output (decimated)
            if t >= out_thr:
                if n_s < n_out:
                    samples[n_s, 0] = t
                    samples[n_s, 1] = x
                    samples[n_s, 2] = y
                    samples[n_s, 3] = vx
                    samples[n_s, 4] = vy
                    samples[n_s, 7] = 0.5 * mass * (vx * vx + vy * vy)
                    samples[n_s, 8] = e_s
                    samples[n_s, 9] = mass * gravity * (y - y0)
                    samples[n_s, 10] = e_beta
                    samples[n_s, 11] = fx
                    samples[n_s, 12] = fy
                    n_s += 1
                next_out += output_every
                out_thr = next_out - out_tol
            if status != RUNNING:
                done = True
                break
            if t >= t_max:
                status = T_MAX
                out_thr = -math.inf       # force a final sample
                continue

            # ---- opening half kick and drift (the state before it is kept: if the step
            # ends non-finite, the run ends on this last finite state, so no NaN is reported)
            p_x = x
            p_y = y
            p_vx = vx
            p_vy = vy
            p_fx = fx
            p_fy = fy
            p_es = e_s
            p_t = t
            # adaptive step from the contacts at x_n: dt = safety 2π √(m / k), k = Σ k_t
            k_sum = 0.0
            for k in range(nc):
                k_sum += dashpot_stiffness(law, 0, stiffness[idx[k]], ovl[k])
            k_sum = max(k_sum, 2.0 * k_floor)
            dt = min(safety_2pi * math.sqrt(mass / k_sum), dt_max)
            h = 0.5 * dt / mass
            gdt2 = 0.5 * gravity * dt
            vhx = vx + h * fx
            vhy = vy + h * fy - gdt2
            vx_old = vx
            x += dt * vhx
            y += dt * vhy
            t += dt
            steps += 1
            # ---- pointer update
            while i + 1 < n and x >= base_x[i + 1]:
                i += 1
            while i > 0 and x < base_x[i]:
                i -= 1
            if x < base_x[0] or x > base_x[n - 1]:
                status = OFF_SUBSTRATE
            # ---- forces at the new position, implicit dashpot
            nc = _contacts(x, y, i, lo, hi, base_x, reach, stiffness, damp, law, stiff_mode,
                           w2_of, idx, nx, ny, ovl, fe, cc, es)
            vx, vy = _closing_kick(vhx, vhy, nc, nx, ny, fe, cc, on, h, gdt2)
            if no_tension:
                for _it in range(3):
                    changed = False
                    for k in range(nc):
                        if on[k]:
                            vn = -(vx * nx[k] + vy * ny[k])
                            if fe[k] + cc[k] * vn < 0.0:
                                on[k] = False
                                changed = True
                    if not changed:
                        break
                    vx, vy = _closing_kick(vhx, vhy, nc, nx, ny, fe, cc, on, h, gdt2)
            fx = 0.0
            fy = 0.0
            power_new = 0.0
            e_s = 0.0
            bad = False
            for k in range(nc):
                vn = -(vx * nx[k] + vy * ny[k])
                if on[k]:
                    f = fe[k] + cc[k] * vn
                else:
                    f = 0.0
                    on[k] = True          # every contact starts the next step switched on
                fx += f * nx[k]
                fy += f * ny[k]
                power_new += (f - fe[k]) * vn
                e_s += es[k]
                if ovl[k] > max_overlap[idx[k]]:
                    bad = True
            if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(vx)
                    and math.isfinite(vy) and math.isfinite(fx) and math.isfinite(fy)
                    and math.isfinite(power_new)):
                # overflow or 0/0 (e.g. a body centre on a base centre): end unstable, on the
                # last finite state (the step is undone)
                x = p_x
                y = p_y
                vx = p_vx
                vy = p_vy
                fx = p_fx
                fy = p_fy
                e_s = p_es
                t = p_t
                steps -= 1
                status = UNSTABLE
                out_thr = -math.inf
                continue
            e_beta += 0.5 * dt * (power + power_new)
            power = power_new

            # ---- contact bookkeeping (only when the contact list changed): impacts, primary
            # collisions
            same = nc == n_prev
            if same:
                for k in range(nc):
                    if idx[k] != prev_idx[k]:
                        same = False
                        break
            if not same:
                for k in range(nc):
                    j = idx[k]
                    new = True
                    for q in range(n_prev):
                        if prev_idx[q] == j:
                            new = False
                            break
                    if not new:
                        continue
                    vn = -(vx * nx[k] + vy * ny[k])
                    if n_i < max_impacts:
                        impacts[n_i, 0] = t
                        impacts[n_i, 1] = x
                        impacts[n_i, 2] = j + 1
                        impacts[n_i, 3] = vn
                        n_i += 1
                    if not touched[j]:
                        touched[j] = True
                        if pend >= 0:      # close the previous one where it stands
                            colls[pend, 5] = vx
                            colls[pend, 7] = e_beta - colls[pend, 7]
                        colls[n_c, 0] = t
                        colls[n_c, 1] = x
                        colls[n_c, 2] = j + 1
                        colls[n_c, 3] = math.atan2(y, x - base_x[j])
                        colls[n_c, 4] = vx_old
                        colls[n_c, 6] = (0.5 * mass * (vx * vx + vy * vy) + e_s
                                         + mass * gravity * (y - y0))
                        colls[n_c, 7] = e_beta   # E_beta at onset; the difference later
                        pend = n_c
                        pend_disc = j
                        pend_seen_out = False
                        n_c += 1
                for k in range(nc):
                    prev_idx[k] = idx[k]
                n_prev = nc
            # end of the pending impact's impulsive phase: restitution over (δ̇ back to >= 0)
            # or contact lost
            if pend >= 0:
                found = False
                for k in range(nc):
                    if idx[k] == pend_disc:
                        found = True
                        vn = -(vx * nx[k] + vy * ny[k])
                        if vn < 0.0:
                            pend_seen_out = True
                        elif pend_seen_out:
                            colls[pend, 5] = vx
                            colls[pend, 7] = e_beta - colls[pend, 7]
                            pend = -1
                if pend >= 0 and not found:
                    colls[pend, 5] = vx
                    colls[pend, 7] = e_beta - colls[pend, 7]
                    pend = -1

            # ---- health and rest
            v2 = vx * vx + vy * vy
            e_k = 0.5 * mass * v2
            e_m = e_k + e_s + mass * gravity * (y - y0)
            if bad or (e_m + e_beta - e_k0) > growth_limit:
                status = UNSTABLE
            elif status == RUNNING:
                # at rest in a trough the body leans on two discs; on a single frictionless
                # contact it can only balance on a crest (an unstable equilibrium): not rest
                if v2 < rest_speed2 and math.sqrt(v2) < rest_speed and nc >= 2:
                    u_left = mass * gravity * (crest_left[i] - y0)
                    u_right = mass * gravity * (crest_right[i] - y0)
                    if e_m < u_left and e_m < u_right:
                        if slow_since < 0.0:
                            slow_since = t
                        elif t - slow_since >= rest_time:
                            status = REST
                    else:
                        slow_since = -1.0
                else:
                    slow_since = -1.0
            if status != RUNNING:
                out_thr = -math.inf       # always keep the final state

    if pend >= 0:
        colls[pend, 5] = vx
        colls[pend, 7] = e_beta - colls[pend, 7]
    return samples, n_s, colls, n_c, impacts, n_i, status, steps
