"""DEM kernel: a frictionless disc on a row of fixed discs (paper §2.2, SPEC §2).

Arrays in, arrays out; no scene objects, no I/O. The whole njit call graph lives here and in
:mod:`bumpsim.contact` (whose stateless laws are inlined); the package keys numba's cache on
the hash of all kernel sources (see ``bumpsim/__init__.py``).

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
a step costs the same for 10² or 10⁶ base discs.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from .contact import (DASHPOT_NO_TENSION, dashpot_coefficient, elastic_force, strain_energy)
from .trajectory import OFF_SUBSTRATE, REST, RUNNING, T_MAX, UNSTABLE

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


@numba.njit(cache=True)
def _contacts(x, y, i, lo, hi, base_x, reach, stiffness, damp, law, stiff_mode,
              idx, nx, ny, ovl, fe, cc):
    """Find the contacts of a body centred at (x, y) among discs lo[i]..hi[i].

    Fills per-contact arrays (index, normal, overlap, elastic force, dashpot coefficient) and
    returns their number (capped at MAX_CONTACTS).
    """
    nc = 0
    for j in range(lo[i], hi[i] + 1):
        dx = x - base_x[j]
        if dx > reach[j] or dx < -reach[j]:
            continue
        d2 = dx * dx + y * y
        if d2 < reach[j] * reach[j] and nc < MAX_CONTACTS:
            d = math.sqrt(d2)
            delta = reach[j] - d
            idx[nc] = j
            nx[nc] = dx / d
            ny[nc] = y / d
            ovl[nc] = delta
            fe[nc] = elastic_force(law, stiffness[j], delta)
            cc[nc] = dashpot_coefficient(law, stiff_mode, stiffness[j], delta, damp[j])
            nc += 1
    return nc


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def run_disc(base_x, reach, stiffness, damp, max_overlap, lo, hi, crest_left, crest_right,
             law, stiff_mode, dashpot_mode, mass, gravity,
             x0, y0, vx0, vy0, start_index, dt, t_max, output_every,
             rest_speed, rest_time, max_impacts):
    """Integrate one frictionless disc over fixed base discs until rest, ``t_max`` or failure.

    Parameters (SI units): ``base_x`` centres (y = 0); ``reach`` = r + r_j; ``stiffness`` K_j or
    k_n; ``damp`` = 2 β √m_c per disc; ``max_overlap`` the overlap per disc beyond which the run
    is declared ``unstable`` (half the smaller radius: the contact model has lost its meaning); ``lo``/``hi`` from :func:`reach_ranges`; crest heights
    from :func:`crest_heights`; ``law``/``stiff_mode``/``dashpot_mode`` codes of
    :mod:`bumpsim.contact`.

    Returns
    -------
    samples (n_s, 13), n_s, collisions (N, 8), n_c, impacts (max_impacts, 4), n_i, status, steps
    """
    n = base_x.shape[0]
    n_out = int(t_max / output_every) + 3
    samples = np.zeros((n_out, N_SAMPLE))
    colls = np.zeros((n, N_COLL))
    impacts = np.zeros((max_impacts, N_IMPACT))
    touched = np.zeros(n, dtype=np.bool_)
    in_contact = np.zeros(n, dtype=np.bool_)
    idx = np.zeros(MAX_CONTACTS, dtype=np.int64)
    nx = np.zeros(MAX_CONTACTS)
    ny = np.zeros(MAX_CONTACTS)
    ovl = np.zeros(MAX_CONTACTS)
    fe = np.zeros(MAX_CONTACTS)
    cc = np.zeros(MAX_CONTACTS)
    on = np.ones(MAX_CONTACTS, dtype=np.bool_)
    prev_idx = np.zeros(MAX_CONTACTS, dtype=np.int64)
    h = 0.5 * dt / mass
    gdt2 = 0.5 * gravity * dt
    no_tension = dashpot_mode == DASHPOT_NO_TENSION

    x = x0
    y = y0
    vx = vx0
    vy = vy0
    i = start_index
    # contact state at the start
    nc = _contacts(x, y, i, lo, hi, base_x, reach, stiffness, damp, law, stiff_mode,
                   idx, nx, ny, ovl, fe, cc)
    fx = 0.0
    fy = 0.0
    power = 0.0
    e_s = 0.0
    for k in range(nc):
        vn = -(vx * nx[k] + vy * ny[k])
        f = fe[k] + cc[k] * vn
        if no_tension and f < 0.0:
            f = 0.0
        fx += f * nx[k]
        fy += f * ny[k]
        power += (f - fe[k]) * vn
        e_s += strain_energy(law, stiffness[idx[k]], ovl[k])
        in_contact[idx[k]] = True
        touched[idx[k]] = True
    n_prev = nc
    for k in range(nc):
        prev_idx[k] = idx[k]
    # the body starts resting on its start disc: that is not a collision (nor an impact)
    if 0 <= start_index < n:
        touched[start_index] = True
        if not in_contact[start_index]:
            in_contact[start_index] = True
            prev_idx[n_prev] = start_index
            n_prev += 1
    e_beta = 0.0
    e_k0 = 0.5 * mass * (vx * vx + vy * vy)
    e_ref = e_k0 + mass * gravity * y0     # energy above the base line, for the growth guard
    t = 0.0
    steps = 0
    n_s = 0
    n_c = 0
    n_i = 0
    next_out = 0.0
    slow_since = -1.0
    status = RUNNING
    # pending primary collision (its "after" values are taken when the impulsive phase ends)
    pend = -1          # row in colls
    pend_disc = -1
    pend_seen_out = False
    max_steps = int(math.ceil(t_max / dt))

    while True:
        # ---- output (decimated)
        if t >= next_out - 1e-12 * output_every:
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
        if status != RUNNING:
            break
        if steps >= max_steps:
            status = T_MAX
            next_out = t       # force a final sample
            continue

        # ---- opening half kick and drift
        vhx = vx + h * fx
        vhy = vy + h * fy - gdt2
        x_old_vx = vx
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
                       idx, nx, ny, ovl, fe, cc)
        for k in range(nc):
            on[k] = True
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
            f = fe[k] + cc[k] * vn if on[k] else 0.0
            fx += f * nx[k]
            fy += f * ny[k]
            power_new += (f - fe[k]) * vn
            e_s += strain_energy(law, stiffness[idx[k]], ovl[k])
            if ovl[k] > max_overlap[idx[k]]:
                bad = True
        e_beta += 0.5 * dt * (power + power_new)
        power = power_new

        # ---- contact bookkeeping: impacts, primary collisions
        for k in range(nc):
            j = idx[k]
            if not in_contact[j]:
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
                    colls[n_c, 4] = x_old_vx
                    colls[n_c, 6] = 0.5 * mass * (vx * vx + vy * vy) + e_s + mass * gravity * (y - y0)
                    colls[n_c, 7] = e_beta   # E_beta at onset; replaced by the difference later
                    pend = n_c
                    pend_disc = j
                    pend_seen_out = False
                    n_c += 1
        # end of the pending impact's impulsive phase: restitution over (δ̇ back to >= 0) or
        # contact lost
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
        for k in range(n_prev):
            in_contact[prev_idx[k]] = False
        for k in range(nc):
            in_contact[idx[k]] = True
            prev_idx[k] = idx[k]
        n_prev = nc

        # ---- health and rest
        e_k = 0.5 * mass * (vx * vx + vy * vy)
        e_m = e_k + e_s + mass * gravity * (y - y0)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(vx)
                and math.isfinite(vy)) or bad or (e_m + e_beta - e_k0) > 0.05 * e_ref:
            status = UNSTABLE
        elif status == RUNNING:
            speed = math.sqrt(vx * vx + vy * vy)
            if speed < rest_speed and nc > 0:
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
            next_out = t       # always keep the final state

    if pend >= 0:
        colls[pend, 5] = vx
        colls[pend, 7] = e_beta - colls[pend, 7]
    return samples, n_s, colls, n_c, impacts, n_i, status, steps
