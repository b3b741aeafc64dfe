"""The tangential contact of the rotating-body kernel (SPEC §9.2, paper Fig. 2; docs/friction.md):
the per-step update of every contact's shear spring from its history, and the closing half
kick with the shear dashpot implicit beside the normal one.

Jitted pieces :mod:`bumpsim.solvers.dem_body` calls when ``contact.friction > 0`` (with μ = 0
the kernel never calls them: the frictionless path is unchanged). The spring law itself is the
stateless sub-model :func:`bumpsim.contact.coulomb_spring` with
:func:`bumpsim.contact.shear_stiffness`; the history (spring force, previous tangential row,
sliding flag per contact, keyed by the pair of discs) lives in the kernel.

Tangential row of a contact: ``J_t = (t_x, t_y, ρ_c·n) = (−n_y, n_x, lt)``, ``ρ_c`` the contact
point (on the body disc's surface) from the centre of mass; slip velocity ``v_t = J_t·u``,
generalised force of a tangential force ``F``: ``F J_tᵀ``.
"""
from __future__ import annotations

import math

import numba

from ..contact import coulomb_spring, shear_stiffness

_JIT = dict(cache=True, error_model="numpy")

#: extra output columns of a run with friction: E_mu, E_shear, rolling_time, sliding_time
N_FRICTION = 4
#: diagnostics of a run with friction: time rolling (in contact, no contact sliding), time
#: sliding, time in flight, max |F_s|/(μ F_n^h) over all steps and contacts, sliding onsets
N_DIAG = 5


@numba.njit(**_JIT)
def shear_springs(nc, ca, cb, cj, n_base, prev_key, n_prev, p_fs, p_nx, p_ny, p_lt, p_sl,
                  nx, ny, lt, ovl, fe, law, shear_coef, shear_damp, friction, dt, vhx, vhy, whz,
                  fs, sl, cs, diag):
    """Update every contact's shear spring over one step (SPEC §9.2, PFC's incremental form).

    A contact found in the previous step's list (same body disc and base disc: its key
    ``a n_base + b`` in ``prev_key``) continues from its spring force ``p_fs``; a new one starts
    unloaded. The slip of the contact point is ``Δs = ½(J_t,n + J_t,n+1)·u_{n+½} Δt`` — the
    half-step velocity and the mid-step tangential row (the midpoint rule: second order; with
    ``J_t,n+1`` alone the ledger closes at first order only). ``k_s`` at the new overlap, the
    Coulomb limit ``μ F_n^h`` on the elastic normal force ``fe``; the shear dashpot coefficient
    ``2 β_s √(m_c k_s)`` (``shear_damp = 2 β_s √m_c`` per base clump) is 0 while sliding.

    Writes ``fs`` (spring force along t, N), ``sl`` (sliding), ``cs`` (N s/m); ``diag[3]``
    keeps the largest ``|F_s|/(μ F_n^h)``, ``diag[4]`` counts sliding onsets. Returns the slip
    work of the step (J, ≥ 0) and the number of sliding contacts.
    """
    de_mu = 0.0
    n_slide = 0
    for k in range(nc):
        key = ca[k] * n_base + cb[k]
        f_old = 0.0
        jtx = -ny[k]
        jty = nx[k]
        jtl = lt[k]
        was_sliding = False
        for q in range(n_prev):
            if prev_key[q] == key:
                f_old = p_fs[q]
                jtx = 0.5 * (jtx - p_ny[q])
                jty = 0.5 * (jty + p_nx[q])
                jtl = 0.5 * (jtl + p_lt[q])
                was_sliding = p_sl[q]
                break
        k_s = shear_stiffness(law, shear_coef[ca[k], cb[k]], ovl[k])
        slip = dt * (jtx * vhx + jty * vhy + jtl * whz)
        f_lim = friction * fe[k]
        fs[k], sl[k], work = coulomb_spring(f_old, k_s, slip, f_lim)
        de_mu += work
        if sl[k]:
            cs[k] = 0.0
            n_slide += 1
            if not was_sliding:
                diag[4] += 1.0
        else:
            cs[k] = shear_damp[cj[k]] * math.sqrt(k_s)
        if f_lim > 0.0:
            diag[3] = max(diag[3], abs(fs[k]) / f_lim)
        elif fs[k] != 0.0:
            diag[3] = math.inf
    return de_mu, n_slide


@numba.njit(**_JIT)
def closing_kick_shear(vhx, vhy, whz, nc, nx, ny, lev, lt, fe, cc, fs, cs, on, mass, inertia,
                       rotate, hdt, gxdt2, gydt2):
    """Closing kick with the shear contact (SPEC §9.2): solve
    ``(M + Δt/2 C) u = M (u_half + g Δt/2) + Δt/2 Σ (F_e J_n + F_s J_t)ᵀ`` with
    ``C = Σ c_n J_nᵀJ_n + c_s J_tᵀJ_t``, ``J_n = (n_x, n_y, L)``, ``J_t = (−n_y, n_x, ρ_c·n)``:
    the normal and shear dashpots implicit together (``c_s = 0`` for a sliding contact; ``on``
    switches a contact's normal part off in ``no_tension``). 3×3 symmetric positive definite
    (Cramer's rule); without ``rotate`` the ω row is dropped (2×2)."""
    a11 = mass
    a22 = mass
    a33 = inertia
    a12 = 0.0
    a13 = 0.0
    a23 = 0.0
    b1 = mass * (vhx + gxdt2)
    b2 = mass * (vhy + gydt2)
    b3 = inertia * whz
    for k in range(nc):
        jx = nx[k]
        jy = ny[k]
        if on[k]:
            hc = hdt * cc[k]
            jl = lev[k]
            a11 += hc * jx * jx
            a12 += hc * jx * jy
            a13 += hc * jx * jl
            a22 += hc * jy * jy
            a23 += hc * jy * jl
            a33 += hc * jl * jl
            hf = hdt * fe[k]
            b1 += hf * jx
            b2 += hf * jy
            b3 += hf * jl
        hs = hdt * cs[k]          # tangential row (t_x, t_y, ρ_c·n) = (−n_y, n_x, lt)
        tl = lt[k]
        a11 += hs * jy * jy
        a12 -= hs * jy * jx
        a13 -= hs * jy * tl
        a22 += hs * jx * jx
        a23 += hs * jx * tl
        a33 += hs * tl * tl
        hf = hdt * fs[k]
        b1 -= hf * jy
        b2 += hf * jx
        b3 += hf * tl
    if not rotate:
        det = a11 * a22 - a12 * a12
        return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det, 0.0
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    det = a11 * c11 + a12 * c12 + a13 * c13
    u1 = (c11 * b1 + c12 * b2 + c13 * b3) / det
    u2 = (c12 * b1 + c22 * b2 + c23 * b3) / det
    u3 = (c13 * b1 + c23 * b2 + c33 * b3) / det
    return u1, u2, u3
