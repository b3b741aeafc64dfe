"""The paper's own time-stepped rigid-body algorithm (SPEC §3 ``paper``; paper §2.3, eqs. 4-38,
flowchart Fig. 6) with the typos of SPEC §3 fixed, in a numba kernel (its whole ``@njit`` call
graph lives in this module, STACK.md; the jitted functions are made on first access, so that a
run through the kernel's ahead-of-time module, :mod:`.kernels`, never imports numba). It exists so that the paper's method, and its error
against :mod:`bumpsim.solvers.event`, can be reproduced and measured (docs/rigid.md).
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..trajectory import (COLLISION_FIELDS, IMPACT_FIELDS, OFF_SUBSTRATE, REST, RUNNING,
                          SAMPLE_FIELDS, STATUS_NAMES, T_MAX, UNSTABLE, Trajectory)
from . import kernels
from .profile import CentroidProfile
from .setup import line_gravity

# ================================================================================================
# solve_paper: the paper's time-stepped algorithm (§2.3.1-2.3.4, eqs. 4-38, Fig. 6)
# ================================================================================================
_FLY, _SLIDE = 0, 1

#: typed constants for the kernel's loop variables and its callee's start index, as
#: ``common.I0`` etc. for the DEM kernels (a literal ``0``/``-1``/``False`` is typed as a
#: ``Literal`` until a later assignment widens it: one more round of numba's type inference,
#: and ``_paper_arc_at`` compiled for ``Literal[int](0)`` too; docs/performance.md §6i.cold).
#: Not imported from :mod:`.common`, which imports numba
_I0 = np.int64(0)
_I_1 = np.int64(-1)

#: the kernel and its callees: plain functions here, made ``@numba.njit(cache=True)``
#: dispatchers on first access (PEP 562 ``__getattr__`` at the end of the module; numba's
#: import costs ~0.25 s of a process that runs the ahead-of-time module instead)
_JITTED: dict = {}


def _jitted(fn):
    _JITTED[fn.__name__] = fn
    return fn


@_jitted
def _paper_arc_at(x, i, env_xr):
    """Current base disc by the §2.3.3 switch rule ("if x^t > x_j + r_j, disc j+1 becomes the
    current disc"), generalised to the envelope corners (both directions, any row)."""
    n = len(env_xr)
    while i < n - 1 and x > env_xr[i]:
        i += 1
    while i > 0 and x < env_xr[i - 1]:
        i -= 1
    return i


@_jitted
def _paper_slide(x, y, w, cx, R, g, slope, cth, sth, tau):
    """One sliding update over ``tau`` (eqs. 29-38). ``w`` is the paper's ω, positive
    clockwise (§2.3.3: θ clockwise, γ anticlockwise). On a line inclined by ``slope`` (rad,
    ``cth``/``sth`` its cosine and sine; SPEC §9.1) gravity's tangential part is
    ``g cos(γ - θ)`` and the energy of eq. 35 counts the along-slope drop too; θ = 0 is the
    paper's horizontal line bitwise. Returns x, y, vx, vy, ω, turned."""
    gam = math.atan2(y, x - cx)                       # eq. 17
    wd = g * math.cos(gam - slope) / R                # eq. 30 (tilted vertical)
    th = w * tau + 0.5 * wd * tau * tau               # eq. 31 (second term uses ω̇, SPEC §3)
    gn = gam - th                                     # eq. 32
    xn = x + R * (math.cos(gn) - math.cos(gam))       # eq. 33
    yn = y + R * (math.sin(gn) - math.sin(gam))       # eq. 34
    rad = w * w - 2.0 * g * ((yn - y) * cth - (xn - x) * sth) / (R * R)   # eq. 35
    s = 1.0 if w > 0.0 else -1.0
    if w == 0.0:
        s = 1.0 if wd > 0.0 else -1.0
    # turning point: eq. 35 has no real root, or ω (whose sign eq. 35 keeps) would change sign
    # within the step (ω + ω̇τ), where eq. 31 already moves the disc backwards
    turned = rad <= 0.0 or (w != 0.0 and (w + wd * tau) * w <= 0.0)
    if turned:
        wn = 0.0                                      # ω -> 0: v_x = 0 ends the flowchart
    else:
        wn = s * math.sqrt(rad)
    vs = -wn * R            # eq. 36 (v_s along t = (-sin γ, cos γ), anticlockwise; ω clockwise)
    vxn = -vs * math.sin(gn)                          # eqs. 37-38 as v = v_s t (SPEC §3 fix of
    vyn = vs * math.cos(gn)                           # the same mix-up as eqs. 18-19)
    return xn, yn, vxn, vyn, wn, turned


@_jitted
def _paper_kernel(env_cx, env_R, env_xr, env_e, env_disc, x_lo, x_hi, mass, gx, gy, x0, y0, vx0,
                  vy0, t_max, dt, every, max_imp, rebound_gravity):
    g = math.hypot(gx, gy)                            # gravity (gx, gy) in the line frame
    slope = math.atan2(gx, -gy)                       # θ (SPEC §9.1); 0 when gx = 0
    cth = -gy / g
    sth = gx / g
    n_env = len(env_cx)
    n_samp = int(t_max / every) + 3
    # np.empty (docs/performance.md §6i.cold): the rows up to ns are written whole (the
    # columns this algorithm has no value for as 0.0), the others never read or touched
    samp = np.empty((n_samp, 13))
    ns = _I0
    colls = np.zeros((n_env + 1, 8))
    nc = _I0
    imps = np.empty((max_imp, 4))                     # rows up to ni written whole
    ni = _I0
    n_imp_total = _I0
    touched = np.zeros(n_env, dtype=np.bool_)
    status = RUNNING
    x, y, vx, vy = x0, y0, vx0, vy0
    i = _paper_arc_at(x, _I0, env_xr)
    D = math.hypot(x - env_cx[i], y)                  # eq. 4
    R = env_R[i]
    w = 0.0
    i_s = _I_1
    if abs(D - R) <= 1e-9 * R:                       # D = R: sliding (eq. 29 at departure)
        mode = _SLIDE
        i_s = i
        touched[i] = True
        gam = math.atan2(y, x - env_cx[i])
        x, y = env_cx[i] + R * math.cos(gam), R * math.sin(gam)
        w = -(-vx * math.sin(gam) + vy * math.cos(gam)) / R
    elif D > R:
        mode = _FLY
    else:
        mode = _FLY
        status = UNSTABLE
    x_start, y_start = x, y
    Eb = 0.0
    n_steps = int(math.ceil(t_max / dt - 1e-9))
    step = _I0
    t = 0.0
    next_sample = 0.0
    last_coll = _I_1
    while True:
        # ---- output (decimated) -----------------------------------------------------------
        if t >= next_sample - 1e-12 * every or status != RUNNING:
            if ns < n_samp:
                fx = 0.0
                fy = 0.0
                if mode == _SLIDE:
                    gam = math.atan2(y, x - env_cx[i_s])
                    nf = mass * (g * math.sin(gam - slope) - (vx * vx + vy * vy) / env_R[i_s])
                    fx = nf * math.cos(gam)
                    fy = nf * math.sin(gam)
                samp[ns, 0] = t
                samp[ns, 1] = x
                samp[ns, 2] = y
                samp[ns, 3] = vx
                samp[ns, 4] = vy
                samp[ns, 5] = 0.0
                samp[ns, 6] = 0.0
                samp[ns, 7] = 0.5 * mass * (vx * vx + vy * vy)
                samp[ns, 8] = 0.0
                samp[ns, 9] = mass * g * ((y - y_start) * cth - (x - x_start) * sth)
                samp[ns, 10] = Eb
                samp[ns, 11] = fx
                samp[ns, 12] = fy
                ns += 1
            next_sample = (math.floor(t / every + 1e-9) + 1.0) * every
        if status != RUNNING:
            break
        if step >= n_steps:
            status = T_MAX
            continue
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(vx)
                and math.isfinite(vy)):
            status = UNSTABLE
            continue
        step += 1
        t_new = step * dt
        h = t_new - t
        # ---- tentative update of the current motion ---------------------------------------
        turned = False
        if mode == _SLIDE:
            xn, yn, vxn, vyn, wn, turned = _paper_slide(x, y, w, env_cx[i_s], env_R[i_s], g,
                                                        slope, cth, sth, h)
        else:
            vxn = vx + gx * h                         # eq. 7 (+ the along-slope gravity)
            vyn = vy + gy * h                         # eq. 8 (sign fixed, SPEC §3)
            xn = x + 0.5 * (vxn + vx) * h             # eq. 9 (exact trapezoid, as eq. 10)
            yn = y + 0.5 * (vyn + vy) * h             # eq. 10
            wn = 0.0
        if xn < x_lo or xn > x_hi:
            x, y, vx, vy, t = xn, yn, vxn, vyn, t_new
            status = OFF_SUBSTRATE
            continue
        j = _paper_arc_at(xn, i, env_xr)              # contact check with the next disc
        Dn = math.hypot(xn - env_cx[j], yn)           # eq. 4 at t + Δt
        Rj = env_R[j]
        if mode == _SLIDE and j == i_s:               # D = R: still sliding on disc j
            x, y, vx, vy, w, t, i = xn, yn, vxn, vyn, wn, t_new, j
            if turned:
                status = REST
            continue
        if Dn > Rj:                                   # D > R: flying (bouncing)
            x, y, vx, vy, t, i = xn, yn, vxn, vyn, t_new, j
            mode = _FLY
            continue
        # ---- D < R: a collision within the step (eqs. 11-28), from the state at t ----------
        cxj = env_cx[j]
        ddx = x - cxj
        a = vx * vx + vy * vy
        b = 2.0 * (ddx * vx + y * vy)
        c = ddx * ddx + y * y - Rj * Rj
        disc = b * b - 4.0 * a * c
        if a == 0.0:
            tau = 0.0
        elif disc >= 0.0:                             # eqs. 11-13: the root nearest x^t
            q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
            r1 = q / a
            r2 = c / q if q != 0.0 else r1
            tau = r1 if abs(r1) <= abs(r2) else r2
        else:                                         # line misses the circle: closest point
            tau = -b / (2.0 * a)
        dt0 = min(abs(tau), h)                        # eq. 14
        xc = x + vx * tau
        yc = y + vy * tau
        if disc < 0.0 or a == 0.0:                    # put the contact point on the circle
            gg = math.atan2(yc, xc - cxj)
            xc, yc = cxj + Rj * math.cos(gg), Rj * math.sin(gg)
        vxc = vx                                      # eq. 15
        if gx != 0.0:                                 # ... from energy along the slope too
            vxc = (1.0 if vx > 0.0 else -1.0) * math.sqrt(max(vx * vx + 2.0 * gx * (xc - x),
                                                              0.0))
        rad = vy * vy + 2.0 * gy * (yc - y)           # eq. 16 (sign of g as in eq. 8)
        vyc = (1.0 if vy > 0.0 else -1.0) * math.sqrt(max(rad, 0.0))
        gam = math.atan2(yc, xc - cxj)                # eq. 17
        cg, sg = math.cos(gam), math.sin(gam)
        vn = vxc * cg + vyc * sg                      # eq. 19 fixed: v_n = v·n
        vs = -vxc * sg + vyc * cg                     # eq. 18 fixed: v_s = v·t
        tc = t + dt0
        if vn < 0.0:
            e = env_e[j]
            vnr = -e * vn                             # eqs. 20-22
            dE = 0.5 * mass * (vn * vn - vnr * vnr)
            Eb += dE
            n_imp_total += 1
            if ni < max_imp:
                imps[ni, 0] = tc
                imps[ni, 1] = xc
                imps[ni, 2] = env_disc[j] + 1
                imps[ni, 3] = -vn
                ni += 1
            last_coll = -1
            if not touched[j]:
                touched[j] = True
                colls[nc, 0] = tc
                colls[nc, 1] = xc
                colls[nc, 2] = env_disc[j] + 1
                colls[nc, 3] = gam
                colls[nc, 4] = vxc
                colls[nc, 5] = -vs * sg + vnr * cg
                colls[nc, 6] = 0.5 * mass * (vxc * vxc + vyc * vyc) + mass * g * (
                    (yc - y_start) * cth - (xc - x_start) * sth)
                colls[nc, 7] = dE
                last_coll = nc
                nc += 1
        else:
            vnr = vn
        vx1 = -vs * sg + vnr * cg                     # eq. 23 fixed: v = v_s t + v_n n
        vy1 = vs * cg + vnr * sg                      # eq. 24 fixed
        tau2 = h - dt0
        vx2 = vx1 + gx * tau2                         # eq. 25 (+ the along-slope gravity)
        vy2 = vy1 + gy * tau2                         # eq. 26 (sign of g as in eq. 8)
        if rebound_gravity:
            x2 = xc + 0.5 * (vx1 + vx2) * tau2        # eq. 27 with gravity (as eq. 10)
            y2 = yc + 0.5 * (vy1 + vy2) * tau2        # eq. 28 with gravity (as eq. 10)
        else:
            x2 = xc + vx1 * tau2                      # eq. 27 as printed
            y2 = yc + vy1 * tau2                      # eq. 28 as printed
        j2 = _paper_arc_at(x2, j, env_xr)
        if math.hypot(x2 - env_cx[j2], y2) > env_R[j2]:   # D > R: the next bounce
            x, y, vx, vy, t, i = x2, y2, vx2, vy2, t_new, j2
            mode = _FLY
            continue
        # D <= R: the remaining bounces are skipped and the disc slides (eqs. 29-38)
        if vnr > 0.0:
            dEs = 0.5 * mass * vnr * vnr
            Eb += dEs
            if last_coll >= 0:
                colls[last_coll, 7] += dEs
                colls[last_coll, 5] = -vs * sg
        w = -vs / Rj                                  # eq. 29 (ω clockwise positive)
        mode = _SLIDE
        i_s = j
        xs, ys, vxs, vys, ws, turned = _paper_slide(xc, yc, w, cxj, Rj, g, slope, cth, sth,
                                                    tau2)
        x, y, vx, vy, w, t, i = xs, ys, vxs, vys, ws, t_new, j
        if turned:
            status = REST
    return samp[:ns], colls[:nc], imps[:ni], status, step, n_imp_total


def solve_paper(base_x, base_r, body_radius, mass, restitution, x0, y0, vx0, vy0, gravity,
                t_max, dt, output_every, *, rebound_gravity=True,
                max_impacts=200_000, slope=0.0) -> Trajectory:
    """The paper's own time-stepped rigid-body algorithm (paper §2.3, eqs. 4-38, Fig. 6; SPEC §3
    ``paper``), with the typos fixed as SPEC §3 lists and the choices below.

    Per step Δt: *flight* by eqs. 7-10 (eq. 8: ``v_y <- v_y - gΔt``); contact criterion
    ``D_j`` vs ``r + r_j`` (eq. 4) on the current base disc, switched to the next disc when ``x``
    passes the corner (§2.3.3; generalised to the envelope, both directions). If ``D < R`` at the
    step's end, the collision instant comes from the straight line through the state at ``t``
    (eqs. 11-14, the root nearest ``x^t``), ``v_y`` from eq. 16, the impact from eqs. 17-24 with
    ``n = (cos γ, sin γ)``, ``t = (-sin γ, cos γ)``, ``v_n = v·n``, ``v_s = v·t``,
    ``v = v_s t - e v_n n``, and the rebound over ``Δt - Δt0`` from eqs. 25-28; if the disc is
    then again at/inside the circle, the remaining bounces are skipped (their normal energy booked
    in ``E_beta``) and the disc *slides* from the impact point (eqs. 29-38: ω from eq. 29, ω̇ from
    eq. 30, θ from eq. 31 with ω̇ in its second term, position eqs. 32-34, |ω| from energy eq. 35,
    ``v = v_s t``). The run ends (status ``rest``) when ``v_x`` becomes 0 -- the flowchart's exit --
    i.e. at the first turning point while sliding (eq. 35's radicand <= 0).

    Choices where the printed text is silent or inconsistent (docs/rigid.md):
    * the sign of g in eqs. 16 and 26 follows the eq. 8 fix (g > 0 along -y);
    * ω (eqs. 29-36) is clockwise positive as §2.3.3 defines θ, so with SPEC's anticlockwise
      ``t`` ``ω = -v_s/R``; eqs. 37-38 are read as ``v = v_s t`` (the eq. 18-19 mix-up);
    * ``rebound_gravity=True``: eq. 28 includes gravity like eq. 10; as printed (False) the
      straight rebound line always leaves a convex circle, so the "skip the remaining bounces,
      slide" branch of §2.3.2 could never be taken;
    * no detachment test exists in the paper (sliding keeps ``D = R``); kept that way.

    ``slope`` (degrees, ``|θ| < 90``; SPEC §9.1): the same equations under the line-frame gravity
    ``g (sin θ, -cos θ)``: eqs. 7-10 and 25-28 gain the along-slope term (eqs. 9 and 27 as the
    exact trapezoid, like eqs. 10 and 28), eq. 15 takes ``v_x`` from energy like eq. 16 does
    ``v_y``, eq. 30 uses ``cos(γ - θ)`` and eq. 35 the tilted potential. θ = 0 is bitwise the
    horizontal algorithm.

    Returns a :class:`Trajectory` (``steps`` = time steps; ``extra_attrs``: ``dt``,
    ``impacts_total``, ``impacts_truncated``, ``x_first_turn``).
    """
    wall0 = time.perf_counter()
    prof = CentroidProfile(base_x, base_r, body_radius)
    e_arr = np.broadcast_to(np.asarray(restitution, dtype=np.float64), prof.base_x.shape)
    if not (dt > 0 and output_every > 0 and t_max >= 0):
        raise ValueError("dt, output_every must be > 0 and t_max >= 0")
    gx, gy = line_gravity(float(gravity), slope)
    d = prof.disc
    samp, colls, imps, status, steps, n_imp = kernels.paper_kernel(
        prof.base_x[d].copy(), prof.reach[d].copy(), prof.xr.copy(),
        np.ascontiguousarray(e_arr[d]), d.copy(), prof.x_lo, prof.x_hi, float(mass), gx, gy,
        float(x0), float(y0), float(vx0), float(vy0), float(t_max), float(dt),
        float(output_every), int(max_impacts), bool(rebound_gravity))
    samples = {name: np.ascontiguousarray(samp[:, k]) for k, name in enumerate(SAMPLE_FIELDS)}
    collisions = {name: colls[:, k].copy() for k, name in enumerate(COLLISION_FIELDS)}
    collisions["collision_disc"] = collisions["collision_disc"].astype(np.int64)
    impacts = {name: imps[:, k].copy() for k, name in enumerate(IMPACT_FIELDS)}
    impacts["impact_disc"] = impacts["impact_disc"].astype(np.int64)
    st = int(status)
    return Trajectory(
        samples=samples, collisions=collisions, impacts=impacts, status=STATUS_NAMES[st],
        steps=int(steps), wall_seconds=time.perf_counter() - wall0,
        extra_attrs={"dt": float(dt), "impacts_total": int(n_imp),
                     "impacts_truncated": int(n_imp > max_impacts),
                     "x_first_turn": float(samples["x"][-1]) if st == REST else math.nan,
                     "rebound_gravity": int(bool(rebound_gravity))},
    )


# the jitted functions' names resolve through __getattr__ (the plain functions leave the
# namespace; the dispatchers take their place on first access, all at once: the kernel calls
# the other two, which numba looks up in this namespace when it compiles it)
for _name in _JITTED:
    del globals()[_name]


def __getattr__(name):
    if name not in _JITTED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import numba

    namespace = globals()
    for fn_name, fn in _JITTED.items():
        if fn_name not in namespace:
            namespace[fn_name] = numba.njit(cache=True)(fn)
    return namespace[name]
