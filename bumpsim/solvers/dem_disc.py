"""DEM kernel, the fast path: a frictionless disc on a row of fixed discs (paper §2.2, SPEC §2).

Arrays in, arrays out; no scene objects, no I/O. The whole njit call graph lives here, in
:mod:`bumpsim.contact` (whose stateless laws are inlined) and in :mod:`bumpsim.solvers.common`;
the package keys numba's cache on the hash of all kernel sources (see ``bumpsim/__init__.py``).

Integrator: velocity Verlet (PFC's scheme) with the dashpot made implicit in the closing half
kick. The dashpot force is linear in velocity, ``F_d = -C v`` with ``C = Σ_j c_j n_j n_jᵀ``, so the
closing half kick ``v_{n+1} = v_{n+½} + Δt/(2m) (F_e(x_{n+1}) - C(x_{n+1}) v_{n+1}) + g Δt/2``
is a 2×2 linear solve; this keeps the scheme second order and unconditionally stable in the
damping. In ``no_tension`` mode a contact whose total force would be tensile is switched off for
that evaluation and the solve repeated. Dissipation is accumulated by the trapezoidal rule,
``E_β += Δt/2 (P_n + P_{n+1})``, ``P = Σ_j F_{d,j} δ̇_j``, consistent with the scheme to second
order, so the ledger ``E_k + E_s + U + E_β`` closes to O(Δt²) (eqs. 1, 40, 41).

Contact search: the base discs are sorted; a pointer ``i`` with ``x_i <= x < x_{i+1}`` is moved
incrementally and only the discs ``lo[i]..hi[i]`` that can reach that interval are tested, so
a step costs the same for 10² or 10⁶ base discs. Within that range one comparison,
``dx² >= R_max² − y²``, rejects the discs the body cannot reach at its current height.

Performance notes (docs/performance.md, bench/bench_core.py). The time loop is latency bound: one
step is a chain of dependent square roots and a division (overlap → δ^{1/2} → dashpot
stiffness → 2×2 solve → velocity → next position), so what pays is keeping everything else off
that chain and its branches predictable. For every run that ends normally the numbers are
bitwise identical to the first version of this kernel (same floating-point operations in the
same order); the changes are:

- the cheap height test above instead of testing every disc of ``lo[i]..hi[i]``;
- the strain energy computed with the contact (one pass over the contacts, not two);
- contact onsets detected by comparing with the previous step's (sorted, ≤ 8) contact list, and
  only when the list changed, instead of clearing and setting an N-long flag array every step;
- output, collision and impact buffers that grow on demand (allocated outside the time loop,
  which runs as an inner loop between growths), so neither ``t_max/output_every`` nor the number
  of base discs sets the memory or the start-up cost of a run;
- ``error_model='numpy'`` (no Python division-by-zero checks; a zero determinant or distance
  gives inf/NaN, which the health check turns into ``status = unstable``);
- the closing kick inlined from one call site (an out-of-line call sat on the step's critical
  path), no division in a contact-free kick, no contact search above every disc's reach
  (docs/performance.md §1b: a contact step is bound by its chain of square roots and the kick's
  division; the rest of the step runs in its shadow).

End of a run (docs/performance.md §4): ``rest`` when the body leans on at least two discs, is
slower than ``rest_speed`` for ``rest_time`` and has less mechanical energy than the potential at
both neighbouring crests of the (tilted, SPEC §9.1) potential (on a single frictionless contact
it can only balance on a crest, an unstable equilibrium); ``unstable`` when an overlap exceeds
``max_overlap``, when the ledger
``E_k + E_s + U + E_β`` grows by more than ``ENERGY_GROWTH_TOL`` of the exchangeable energy
(:func:`bumpsim.solvers.common.growth_limit` and, on a slope, the distance travelled:
:func:`~bumpsim.solvers.common.grown`; the one guard of both DEM kernels), or when a step ends
non-finite (that step is undone, so no NaN is reported); ``off_substrate`` beyond the first or
last base centre; ``t_max``.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from ..contact import DASHPOT_NO_TENSION, dashpot_coefficient, elastic_force, strain_energy
from ..trajectory import OFF_SUBSTRATE, REST, RUNNING, T_MAX, TRAPPED, UNSTABLE
from .common import (I0, I_1, NO, YES, ENERGY_GROWTH_TOL, N_COLL, N_IMPACT, N_SAMPLE, below_crests, capacity,
                     close_collision, closing_kick, contact_buffers, gravity_terms, grow,
                     growth_limit, grown, move_pointer, open_collision, peak_strain, potential, record_impact, rest_clock,
                     write_sample)

MAX_CONTACTS = 8


_JIT = dict(cache=True, error_model="numpy")
_GROW_ROWS = 1024          # initial rows of the growable output buffers
#: the sample buffer doubles up to this many rows (6.8 MB: small buffers come from malloc's
#: heap, whose pages the runs of a batch reuse), then takes at once every sample the run can
#: still take (``n_out``) up to :data:`_SAMPLE_ROWS` (2^21 rows, 218 MB of address space;
#: doubling again beyond). Its rows are ``np.empty`` (``grow(..., NO)``): every row up to
#: ``n_s`` is written whole (``write_sample``) before anything reads it, the rest is never
#: read, and the pages of rows a run does not reach are never touched. A dense work_precision
#: run of 1.2 M samples zeroed and copied ~4 M rows of doubling buffers (110 k page faults);
#: now ~1.3 M rows (docs/performance.md §6i.cold). The same values in the rows returned
_DOUBLE_ROWS = 1 << 16
_SAMPLE_ROWS = 1 << 21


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
    nc = I0
    w2 = w2_of - y * y
    j_end = hi[i] + 1
    if w2 <= 0.0:             # above every disc's reach (flight): no disc passes the test
        j_end = lo[i]
    for j in range(lo[i], j_end):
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
def run_disc(base_x, reach, stiffness, damp, max_overlap, lo, hi, crest_left, crest_right,
             law, stiff_mode, dashpot_mode, mass, gx, gy, y_floor,
             x0, y0, vx0, vy0, start_index, dt, t_max, output_every,
             rest_speed, rest_time, max_impacts, trap_left, trap_right):
    """Integrate one frictionless disc over fixed base discs until rest, ``t_max`` or failure.

    Parameters (SI units): ``base_x`` centres (y = 0); ``reach`` = r + r_j; ``stiffness`` K_j or
    k_n; ``damp`` = 2 β √m_c per disc; ``max_overlap`` the overlap per disc beyond which the run
    is declared ``unstable`` (half the smaller radius: the contact model has lost its meaning);
    ``lo``/``hi`` from :func:`bumpsim.solvers.profile.reach_ranges` (any wider ranges give the
    same result, slower); ``crest_left``/``crest_right`` ``(n, 2)``: the ``(x, y)`` of the
    nearest crests either side of each interval (:func:`bumpsim.solvers.profile.crest_points`);
    ``law``/``stiff_mode``/``dashpot_mode`` codes of :mod:`bumpsim.contact`. ``gx, gy`` =
    gravity (m/s²) in the line frame, ``g (sin θ, −cos θ)`` on a slope θ (SPEC §9.1); the
    potential energy is ``U = −m (g_x (x − x0) + g_y (y − y0))``, bitwise
    ``m g (y − y0)`` at ``g_x = 0`` (:mod:`bumpsim.solvers.common`); ``y_floor`` a lower bound of
    the centre's height for the energy-growth guard (:func:`~bumpsim.solvers.common.growth_limit`,
    :func:`~bumpsim.solvers.profile.profile_floor`). A sample is taken every ``output_every`` s
    (``<= dt``: every step) and at the end; ``rest_speed = 0`` disables the rest test (the run
    goes to ``t_max``).

    ``trap_left``/``trap_right`` ``(n,)``: per interval, the energy barriers (J, minus the
    margins of :func:`bumpsim.solvers.equilibrium.trap_barriers`) of the crests either side; the
    run ends with the internal status ``TRAPPED`` at the first step with no collision pending
    where ``e_0 + e_limit − E_β`` (the most mechanical energy the body can ever have again: the
    ledger may not grow beyond the guard, dissipation only accumulates) is below both, i.e.
    the body can never leave its trough (``solver.end: trapped``, docs/performance.md §4b).
    ``-inf`` everywhere (``solver.end: rest``) never ends a run: the trajectory is bitwise that
    of the kernel without the test.

    Returns
    -------
    samples (>= n_s, 13), n_s, collisions (>= n_c, 8), n_c, impacts (>= n_i, 4), n_i, status,
    steps. Only the first ``n_s``/``n_c``/``n_i`` rows are meaningful (the buffers grow on
    demand); at most ``max_impacts`` impacts are kept.
    """
    n = base_x.shape[0]
    n_out = int(t_max / output_every) + 3
    samples = np.empty((min(n_out, _GROW_ROWS), N_SAMPLE))
    colls = np.zeros((min(n, _GROW_ROWS) + MAX_CONTACTS, N_COLL))
    impacts = np.zeros((min(max_impacts, _GROW_ROWS), N_IMPACT))
    touched = np.zeros(n, dtype=np.bool_)
    idx = np.zeros(MAX_CONTACTS, dtype=np.int64)
    nx, ny, ovl, fe, cc, on = contact_buffers(np.int64(MAX_CONTACTS))  # int64 (common.I0)
    es = np.zeros(MAX_CONTACTS)
    prev_idx = np.zeros(MAX_CONTACTS + 1, dtype=np.int64)
    h = 0.5 * dt / mass
    gxdt2, gydt2, w_x, w_y = gravity_terms(mass, gx, gy, dt)   # U = w_x Δx + w_y Δy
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
    start_bad = NO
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
            start_bad = YES
    # contacts of the previous step (ascending j); the body starts resting on its start disc,
    # which is not a collision (nor an impact), so it counts as a contact already there
    n_prev = nc
    for k in range(nc):
        prev_idx[k] = idx[k]
    if 0 <= start_index < n:
        touched[start_index] = True
        listed = NO
        for k in range(nc):
            if idx[k] == start_index:
                listed = YES
        if not listed:
            prev_idx[n_prev] = start_index
            n_prev += 1
    e_beta = 0.0
    e_0 = 0.5 * mass * (vx * vx + vy * vy) + e_s     # the ledger at the start (U = 0)
    e_limit = growth_limit(e_0, w_y, y0, y_floor)
    e_trap = e_0 + e_limit      # E_m can never exceed e_trap − E_β again (trap test)
    slope_tol = ENERGY_GROWTH_TOL * abs(w_x)   # the guard grows along a slope (0 when level)
    t = 0.0
    steps = I0
    n_s = I0
    n_c = I0
    n_i = I0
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
    pend = I_1          # row in colls
    pend_disc = I_1
    pend_seen_out = NO
    max_steps = int(math.ceil(t_max / dt))
    done = NO

    while not done:
        # grow the buffers here, outside the time loop, so that inside it they are invariant
        cap_s = capacity(samples, n_out)
        if n_s >= cap_s:
            rows = 2 * samples.shape[0]
            if rows > _DOUBLE_ROWS:
                rows = max(rows, _SAMPLE_ROWS)
            samples = grow(samples, min(n_out, rows), NO)
            cap_s = capacity(samples, n_out)
        if n_c + MAX_CONTACTS > colls.shape[0]:
            colls = grow(colls, 2 * colls.shape[0], YES)
        cap_c = colls.shape[0] - MAX_CONTACTS
        cap_i = capacity(impacts, max_impacts)
        if n_i + MAX_CONTACTS > cap_i:
            impacts = grow(impacts, min(max_impacts, 2 * impacts.shape[0]), YES)
            cap_i = capacity(impacts, max_impacts)
        while True:
            # room for one sample and MAX_CONTACTS collisions and impacts in this pass
            if n_s >= cap_s or n_c > cap_c or n_i + MAX_CONTACTS > cap_i:
                break
            # ---- output (decimated)
            if t >= out_thr:
                if n_s < n_out:
                    write_sample(samples, n_s, t, x, y, vx, vy, 0.0, 0.0,
                                 0.5 * mass * (vx * vx + vy * vy), e_s,
                                 potential(w_x, w_y, x, y, x0, y0), e_beta, fx, fy)
                    n_s += 1
                next_out += output_every
                out_thr = next_out - out_tol
            if status != RUNNING:
                done = YES
                break
            if steps >= max_steps:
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
            vhx = vx + h * fx + gxdt2
            vhy = vy + h * fy + gydt2
            vx_old = vx
            x += dt * vhx
            y += dt * vhy
            t += dt
            steps += 1
            # ---- pointer update
            i = move_pointer(x, i, base_x)
            if x < base_x[0] or x > base_x[n - 1]:
                status = OFF_SUBSTRATE
            # ---- forces at the new position, implicit dashpot
            nc = _contacts(x, y, i, lo, hi, base_x, reach, stiffness, damp, law, stiff_mode,
                           w2_of, idx, nx, ny, ovl, fe, cc, es)
            # one call site of the (inlined) kick; no_tension repeats it at most 3 times
            n_kick = I0
            while True:
                vx, vy = closing_kick(vhx, vhy, nc, nx, ny, fe, cc, on, h, gxdt2, gydt2)
                if not no_tension or n_kick == 3:
                    break
                n_kick += 1
                changed = NO
                for k in range(nc):
                    if on[k]:
                        vn = -(vx * nx[k] + vy * ny[k])
                        if fe[k] + cc[k] * vn < 0.0:
                            on[k] = False
                            changed = YES
                if not changed:
                    break
            fx = 0.0
            fy = 0.0
            power_new = 0.0
            e_s = 0.0
            bad = NO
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
                    bad = YES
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
                        record_impact(impacts, n_i, t, x, j + 1, vn)
                        n_i += 1
                    if not touched[j]:
                        touched[j] = True
                        if pend >= 0:      # close the previous one where it stands
                            close_collision(colls, pend, vx, e_beta)
                        open_collision(colls, n_c, t, x, j + 1, math.atan2(y, x - base_x[j]),
                                       vx_old, 0.5 * mass * (vx * vx + vy * vy) + e_s
                                       + potential(w_x, w_y, x, y, x0, y0), e_beta)
                        pend = n_c
                        pend_disc = j
                        pend_seen_out = NO
                        n_c += 1
                for k in range(nc):
                    prev_idx[k] = idx[k]
                n_prev = nc
            peak_strain(colls, n_c, e_s)
            # end of the pending impact's impulsive phase: restitution over (δ̇ back to >= 0)
            # or contact lost
            if pend >= 0:
                found = NO
                for k in range(nc):
                    if idx[k] == pend_disc:
                        found = YES
                        vn = -(vx * nx[k] + vy * ny[k])
                        if vn < 0.0:
                            pend_seen_out = YES
                        elif pend_seen_out:
                            close_collision(colls, pend, vx, e_beta)
                            pend = I_1
                if pend >= 0 and not found:
                    close_collision(colls, pend, vx, e_beta)
                    pend = I_1

            # ---- health and rest
            v2 = vx * vx + vy * vy
            e_k = 0.5 * mass * v2
            e_m = e_k + e_s + potential(w_x, w_y, x, y, x0, y0)
            if bad or grown(e_m, e_beta, e_0, e_limit, slope_tol, x, x0):
                status = UNSTABLE
            elif status == RUNNING:
                # at rest in a trough the body leans on two discs; on a single frictionless
                # contact it can only balance on a crest (an unstable equilibrium): not rest
                slow = v2 < rest_speed2 and math.sqrt(v2) < rest_speed and nc >= 2
                trapped = slow and below_crests(e_m, w_x, w_y, crest_left, crest_right, i, x0, y0)
                slow_since, at_rest = rest_clock(trapped, t, slow_since, rest_time)
                if at_rest:
                    status = REST
                elif (pend < 0 and e_trap - e_beta < trap_left[i]
                      and e_trap - e_beta < trap_right[i]):
                    status = TRAPPED
            if status != RUNNING:
                out_thr = -math.inf       # always keep the final state

    if pend >= 0:
        close_collision(colls, pend, vx, e_beta)
    return samples, n_s, colls, n_c, impacts, n_i, status, steps
