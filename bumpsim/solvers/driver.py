"""The one Python driver of the two DEM kernels: scene → kernel arrays → kernel → Trajectory.

:func:`simulate_disc` runs the fast frictionless-disc kernel (:mod:`.dem_disc`),
:func:`simulate_clump` the rotating-body kernel (:mod:`.dem_body`; clumps, trough starts). Both
share the start state, gravity vector, energy-guard floor, the buffer → :class:`Trajectory`
conversion and the run attributes (:func:`_trajectory`); only the per-kernel arrays differ
(:func:`disc_arrays`, :func:`clump_arrays`). The kernels themselves know nothing of scenes.
"""
from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..contact import (DASHPOT_CODES, LAW_CODES, STIFFNESS_CODES, hertz_coefficient,
                       shear_coefficient, shear_ratio)
from ..errors import SceneError, TimeStepWarning
from ..trajectory import (DEM_COLLISION_FIELDS, IMPACT_FIELDS, REST, SAMPLE_FIELDS,
                          STATUS_NAMES, TRAPPED, UNSTABLE, Trajectory)
from . import kernels, setup
from .profile import crest_points, profile_floor, reach_ranges

#: impacts recorded per run at most (further ones are counted in ``steps`` but not listed)
MAX_IMPACTS = 100_000
#: damping ratio of the settling phase of a trough start (a preparation step, like PFC's
#: cycling to equilibrium before the experiment; not part of the experiment's ledger)
SETTLE_DAMPING = 0.9
#: simulated time allowed for settling (s)
SETTLE_T_MAX = 5.0


# ------------------------------------------------------------------------------ shared parts
def _modes(scene) -> tuple[int, int, int]:
    c = scene.contact
    return LAW_CODES[c["law"]], STIFFNESS_CODES[c["dashpot_stiffness"]], DASHPOT_CODES[c["dashpot"]]


def _start_state(scene, x0, y0, vx0, vy0) -> tuple[float, float, float, float]:
    """The scene's initial state with optional overrides (head-on impact tests)."""
    return (scene.x0 if x0 is None else float(x0), scene.y0 if y0 is None else float(y0),
            scene.vx0 if vx0 is None else float(vx0), scene.vy0 if vy0 is None else float(vy0))


def _start_interval(base_x, x0) -> int:
    """0-based i with ``x_i <= x0 < x_{i+1}`` (clipped to the row)."""
    # min/max of Python ints: np.clip of the same integers (~5 us a call less)
    return min(max(int(np.searchsorted(base_x, x0, side="right")) - 1, 0), len(base_x) - 1)


def _trajectory(scene, out, wall, dt, dt_stable, max_impacts, extra=None) -> Trajectory:
    """The kernel's output buffers as a :class:`Trajectory` with the attributes every DEM run
    carries (``dt``, ``dt_stable_estimate``, ``impacts_truncated``, ``status_reason``)."""
    samples, n_s, colls, n_c, impacts, n_i, status, steps = out
    attrs = {"dt": dt, "dt_stable_estimate": dt_stable,
             "impacts_truncated": int(n_i >= max_impacts)}
    attrs.update(extra or {})
    attrs["status_reason"] = (setup.unstable_reason(scene, dt, dt_stable)
                              if status == UNSTABLE else "")
    note = setup.time_step_note(scene)
    if note:
        attrs["notes"] = "; ".join([*scene.notes, note])
        warnings.warn(f"{note}: the result is not a resolved DEM solution (lower solver.dt, "
                      "or use solver.dt: auto)", TimeStepWarning, stacklevel=3)

    def columns(buf, n, names):
        # the first n rows of a kernel's (rows, fields) buffer as one contiguous array per
        # field (rows of one (fields, n) copy), transposed in blocks of rows that stay in
        # cache: a column copy per field reads the whole buffer once per field (~3x slower
        # on a 10^5-sample run); the same values
        cols = np.empty((len(names), n), dtype=buf.dtype)
        for i in range(0, n, 4096):
            cols[:, i:i + 4096] = buf[i:min(i + 4096, n), :len(names)].T
        return dict(zip(names, cols))

    return Trajectory(
        samples=columns(samples, n_s, SAMPLE_FIELDS),
        collisions=columns(colls, n_c, DEM_COLLISION_FIELDS),
        impacts=columns(impacts, n_i, IMPACT_FIELDS),
        status=STATUS_NAMES[int(status)], steps=int(steps), wall_seconds=wall,
        extra_attrs=attrs)


def _no_crests(n: int) -> np.ndarray:
    """Crest points at infinite height: the crest-energy part of the rest test switched off."""
    out = np.zeros((n, 2))
    out[:, 1] = np.inf
    return out


# ------------------------------------------------------------------------------ disc kernel
def disc_arrays(scene) -> dict:
    """The per-disc arrays :func:`~bumpsim.solvers.dem_disc.run_disc` needs, derived once."""
    reach = scene.body_radius + scene.base_r
    lo, hi = reach_ranges(scene.base_x, reach)
    crest_l, crest_r = crest_points(scene.base_x, reach, *setup.gravity_vector(scene))
    return dict(base_x=scene.base_x, reach=reach, stiffness=setup.stiffness(scene),
                damp=setup.damping_factor(scene),
                max_overlap=0.5 * np.minimum(scene.body_radius, scene.base_r),
                lo=lo, hi=hi, crest_left=crest_l, crest_right=crest_r,
                y_floor=profile_floor(scene.base_x, reach))


def disc_kernel_args(scene, a, dt, x0, y0, vx0, vy0, *, t_max=None, output_every=None,
                     rest_speed=None, max_impacts=MAX_IMPACTS, trap=None) -> tuple:
    """Positional arguments of :func:`~bumpsim.solvers.dem_disc.run_disc` (benchmarks call the
    kernel with them directly); ``trap``: the ``(trap_left, trap_right)`` barriers of
    ``solver.end: trapped`` (:func:`~bumpsim.solvers.equilibrium.trap_barriers`), default
    none (the run ends at rest)."""
    s = scene.solver
    if trap is None:
        off = np.full(len(scene.base_x), -np.inf)
        trap = (off, off)
    gx, gy = setup.gravity_vector(scene)
    return (a["base_x"], a["reach"], a["stiffness"], a["damp"], a["max_overlap"], a["lo"],
            a["hi"], a["crest_left"], a["crest_right"], *_modes(scene), scene.body_mass,
            gx, gy, a["y_floor"], float(x0), float(y0), float(vx0), float(vy0),
            _start_interval(scene.base_x, x0), float(dt),
            float(s["t_max"] if t_max is None else t_max),
            float(s["output_every"] if output_every is None else output_every),
            float(s["rest_speed"] if rest_speed is None else rest_speed),
            float(s["rest_time"]), int(max_impacts), trap[0], trap[1])


def simulate_disc(scene, x0=None, y0=None, vx0=None, vy0=None) -> Trajectory:
    """Run the frictionless-disc kernel on ``scene`` (initial state overridable); with
    ``solver.end: trapped`` the run ends as soon as its rest trough is decided, at that
    trough's static equilibrium (:func:`_end_trapped`)."""
    x0, y0, vx0, vy0 = _start_state(scene, x0, y0, vx0, vy0)
    dt = setup.time_step(scene)
    a = disc_arrays(scene)
    if scene.solver.get("end", "rest") == "trapped":
        return _end_trapped(scene, a, dt, x0, y0, vx0, vy0)
    args = disc_kernel_args(scene, a, dt, x0, y0, vx0, vy0)
    t0 = time.perf_counter()
    out = kernels.run_disc(*args)
    wall = time.perf_counter() - t0
    return _trajectory(scene, out, wall, dt, setup.stable_time_step(scene), MAX_IMPACTS)


#: :data:`.common.ENERGY_GROWTH_TOL` (the same value, tested): :mod:`.common` imports numba
ENERGY_GROWTH_TOL = 0.01


def growth_limit(e_0, w_y, y0, y_floor):
    """:func:`.common.growth_limit` run as Python (its ``py_func``: the same expression, the
    same bits, tested), without importing numba (:mod:`.common` does: ~0.25 s of a process whose
    kernels are ahead-of-time modules)."""
    return ENERGY_GROWTH_TOL * (e_0 + w_y * max(y0 - y_floor, 0.0))


def _end_trapped(scene, a, dt, x0, y0, vx0, vy0) -> Trajectory:
    """``solver.end: trapped`` (docs/performance.md §4b, :mod:`.equilibrium`): the kernel stops
    once the body can never leave its trough; if the reachable part of that trough holds exactly
    one minimum of ``V = U + E_s``, the run ends ``rest`` at it (Newton), its last sample
    replaced by the equilibrium (``v = 0``, at the time the trough was decided) and the energy
    still above it, ``E_m(t_trapped) − V_eq``, booked as dissipated (the ledger keeps the
    integration error it had at ``t_trapped``). Otherwise that trough's trap test is switched
    off and the run integrated again from the start (the same steps, bitwise, up to there) to
    its ordinary end. A base disc of the trough the body has not touched yet but could still
    reach (:func:`~.equilibrium.touch_energy`) would give a primary collision after
    ``t_trapped``: the run is then integrated again with that trough's barrier lowered below it
    (``trap_waits`` counts these)."""
    from . import equilibrium as eq

    a = dict(a, y_floor=eq.guard_floor(scene, a))
    off = np.zeros(len(scene.base_x), dtype=bool)
    cap = np.full(len(scene.base_x), np.inf)     # lowered barriers: discs not touched yet
    jump = eq.step_margin(scene, a, dt, y0, vx0, vy0)
    # discs touched at the start (the start disc, and any overlapping it)
    start_touched = set(np.flatnonzero(np.hypot(x0 - scene.base_x, y0) < a["reach"]).tolist())
    start_touched.add(_start_interval(scene.base_x, x0))
    wall = 0.0
    masked = 0
    waits = 0
    while True:
        trap = eq.trap_barriers(scene, a, dt, x0, y0, vx0, vy0, off)
        trap = (np.minimum(trap[0], cap), np.minimum(trap[1], cap))
        args = disc_kernel_args(scene, a, dt, x0, y0, vx0, vy0, trap=trap)
        t0 = time.perf_counter()
        out = kernels.run_disc(*args)
        wall += time.perf_counter() - t0
        samples, n_s, colls, n_c, impacts, n_i, status, steps = out
        extra = {"end": "trapped", "rest_by": "", "t_trapped": np.nan, "E_m_trapped": np.nan,
                 "E_beta_trapped": np.nan, "E_rocking": np.nan, "x_trapped": np.nan,
                 "y_trapped": np.nan, "trough_minima": 0,
                 "troughs_integrated": masked, "trap_waits": waits}
        if int(status) != TRAPPED:
            if int(status) == REST:
                extra["rest_by"] = "rest_test"
            break
        last = samples[n_s - 1]
        t, x, y, e_k, e_s, u, e_beta = (float(last[k]) for k in (0, 1, 2, 7, 8, 9, 10))
        e_0 = float(samples[0, 7] + samples[0, 8])
        e_bound = e_0 + float(growth_limit(e_0, scene.body_mass * scene.gravity, y0,
                                           a["y_floor"])) - e_beta
        i = _start_interval(scene.base_x, x)
        # a disc of this trough not touched yet that the body can still reach would be a
        # primary collision after t_trapped: wait (integrate again) until it is out of reach
        touched = start_touched | set((colls[:n_c, 2].astype(np.int64) - 1).tolist())
        _, _, js = eq.trough_discs(a, i)
        reach_e = [eq.touch_energy(scene, a, i, int(j), y0, e_bound + jump) - jump
                   for j in js if int(j) not in touched]
        reach_e = [e for e in reach_e if e_bound >= e]
        if reach_e:
            cap[eq.trough_intervals(a, i)] = min(reach_e)
            waits += 1
            continue
        minima, undecided = eq.trough_minima(scene, a, i, e_bound, x, y, y0)
        extra["trough_minima"] = len(minima)
        if len(minima) != 1 or undecided:
            off |= eq.trough_intervals(a, i)
            masked += 1
            continue
        mx, my, v_eq, es_eq = minima[0]
        e_m = e_k + e_s + u
        # the equilibrium replaces the last sample: no motion, the springs carry the weight
        w_y = scene.body_mass * scene.gravity
        # (in place: the buffer is this kernel call's own, and the Trajectory copies it)
        samples[n_s - 1] = (t, mx, my, 0.0, 0.0, 0.0, 0.0, 0.0, es_eq, v_eq - es_eq,
                            e_beta + (e_m - v_eq), 0.0, w_y)
        out = (samples, n_s, colls, n_c, impacts, n_i, REST, steps)
        extra.update(rest_by="equilibrium", t_trapped=t, E_m_trapped=e_m,
                     E_beta_trapped=e_beta, E_rocking=e_m - v_eq, x_trapped=x, y_trapped=y)
        break
    return _trajectory(scene, out, wall, dt, setup.stable_time_step(scene), MAX_IMPACTS, extra)


# ------------------------------------------------------------------------------ body kernel
def body_shape(scene):
    """The moving body as a :class:`bumpsim.clumps.Clump` (clump A for a plain disc)."""
    from ..clumps import make_clump

    return (scene.body_clump if scene.body_clump is not None
            else make_clump("A", scene.body_radius))


def rotates(scene) -> bool:
    """Is the rotation integrated? Frictionless: only for ``rotation: free`` and a body whose
    discs are not all centred on its centre of mass (a single disc can take no torque: no
    rotation work). With friction (SPEC §9.2): a disc always, a clump under ``rotation: free``."""
    if scene.friction > 0.0:
        return scene.body_clump is None or scene.rotation == "free"
    return scene.rotation == "free" and body_shape(scene).lever > 0.0


def rotation_mass_factor(scene) -> float:
    """The factor ``≤ 1`` by which the rotating-body kernel shortens ``dt: auto`` (and the
    stable estimate): ``√(m_eff/m)`` of the stiffest rotating normal contact,
    ``1/m_eff = 1/m + L²/I`` with L the largest lever (1 when the rotation is not integrated),
    and with friction also the shear contact's ``√(m_t/(m κ))``: ``1/m_t = 1/m + ρ²/I`` (ρ the
    body's bounding radius when it spins, else 0), ``κ = k_s/k_n = 2(1−ν)/(2−ν)`` — a rolling
    disc's tangential oscillation is 1/0.636 faster than its normal one (docs/friction.md)."""
    body = body_shape(scene)
    m = scene.body_mass
    inertia = body.inertia(float(scene.config["body"]["density"]))
    spin = rotates(scene)
    normal = math.sqrt(1.0 / (1.0 + m * body.lever ** 2 / inertia)) if spin else 1.0
    if scene.friction == 0.0:
        return normal
    rho = body.bounding_radius if spin else 0.0
    kappa = shear_ratio(float(scene.contact["poisson"]))
    return min(normal, math.sqrt(1.0 / ((1.0 + m * rho ** 2 / inertia) * kappa)))


def clump_arrays(scene) -> dict:
    """The flat arrays :func:`~bumpsim.solvers.dem_body.run_clump` needs, derived once."""
    from ..clumps import base_discs, probe_steps

    body = body_shape(scene)
    tmpl = scene.base_clump
    ex, ey, er, cstart, cbound = base_discs(scene.base_x, scene.base_r, tmpl)
    creach = body.bounding_radius + cbound
    lo, hi = reach_ranges(scene.base_x, creach)
    c = scene.contact
    if c["law"] == "hertz":
        stiff = hertz_coefficient(c["shear_modulus"], c["poisson"], body.r[:, None],
                                  er[None, :])
    else:
        stiff = np.full((body.n_discs, len(er)), float(c["stiffness"]))
    disc_on_discs = body.n_discs == 1 and tmpl is None
    if disc_on_discs:
        # a disc on discs: the disc kernel's rest test (energy below the crests on both sides)
        # and its energy floor
        reach = body.r[0] + scene.base_r
        crest_l, crest_r = crest_points(scene.base_x, reach, *setup.gravity_vector(scene))
        # the centre can sink below the rigid profile by the overlap: without that margin a
        # trough start (placed at the profile's floor) has no exchangeable energy, and the
        # guard trips on the round-off of the settling ledger
        y_floor = profile_floor(scene.base_x, reach) - 0.5 * min(body.r[0],
                                                                 float(scene.base_r.min()))
    else:
        # clumps: the rest test is "slow, in contact and at a local minimum of the rigid
        # contact height" (docs/clumps.md), the crest-energy test is off; the energy floor is
        # the base line (a clump's centre of mass stays above the line of base centres)
        crest_l = crest_r = _no_crests(len(scene.base_x))
        y_floor = 0.0
    probe_x, probe_th = probe_steps(body, scene.base_r)
    shear = shear_coefficient(c["law"], c["shear_modulus"], c["poisson"], body.r[:, None],
                              er[None, :], c["stiffness"])
    return dict(cx=np.ascontiguousarray(scene.base_x, dtype=float), creach=creach,
                cbound=cbound, cstart=cstart, ex=ex, ey=ey, er=er,
                stiff=np.ascontiguousarray(stiff), damp=setup.damping_factor(scene), lo=lo,
                hi=hi, crest_left=crest_l, crest_right=crest_r,
                bx=body.x.copy(), by=body.y.copy(), brad=body.r.copy(),
                inertia=body.inertia(float(scene.config["body"]["density"])),
                free=rotates(scene), local_min=not disc_on_discs, y_floor=y_floor,
                probe_x=probe_x, probe_th=probe_th, friction=scene.friction,
                shear_coef=np.ascontiguousarray(shear, dtype=float),
                shear_damp=setup.shear_damping_factor(scene))


def clump_kernel_args(a, scene, damp, x0, y0, th0, vx0, vy0, w0, touched0, dt, t_max,
                      output_every, max_impacts, settling=False) -> tuple:
    """Positional arguments of :func:`~bumpsim.solvers.dem_body.run_clump` (benchmarks call
    the kernel with them directly); ``settling``: the frictionless settling phase of a trough
    start (no crest test, no local-minimum test)."""
    s = scene.solver
    gx, gy = setup.gravity_vector(scene)
    # settling: at rest = slow for rest_time (an unstable symmetric equilibrium is accepted)
    crest_l = _no_crests(len(a["cx"])) if settling else a["crest_left"]
    crest_r = _no_crests(len(a["cx"])) if settling else a["crest_right"]
    return (a["cx"], a["creach"], a["cbound"], a["cstart"], a["ex"], a["ey"], a["er"],
            a["stiff"], damp, a["lo"], a["hi"], crest_l, crest_r,
            a["bx"], a["by"], a["brad"], *_modes(scene),
            0.0 if settling else a["friction"], a["shear_coef"], a["shear_damp"],
            scene.body_mass, a["inertia"], a["free"], gx, gy, a["y_floor"],
            float(x0), float(y0), float(th0), float(vx0), float(vy0), float(w0),
            np.asarray(touched0, dtype=np.int64), float(dt), float(t_max),
            float(output_every), float(s["rest_speed"]), float(s["rest_time"]),
            int(max_impacts), a["local_min"] and not settling, a["probe_x"], a["probe_th"])


def _run_clump(*args, **kw):
    return kernels.run_clump(*clump_kernel_args(*args, **kw))


#: Trajectory sample arrays of a run with friction (columns of the kernel's friction samples)
FRICTION_FIELDS = ("E_mu", "E_shear", "rolling_time", "sliding_time")


def simulate_clump(scene, x0=None, y0=None, vx0=None, vy0=None, omega0=None, theta0=None,
                   settle=None, max_impacts=MAX_IMPACTS) -> Trajectory:
    """Run the rotating-body kernel on ``scene`` (the initial state is overridable for tests).

    A trough start with ``start.settle`` (default) first lets the body come to rest from its
    placement (zero velocity, damping ratio :data:`SETTLE_DAMPING`, otherwise the scene's
    contact law); the run proper starts from that state with ``v0`` and a fresh ledger
    (``E_β = 0``, ``U`` referred to the settled height). The start actually used is returned
    in ``extra_attrs`` (``x_start``, ``y_start``, ``theta_start``). The settling is
    frictionless: the run proper starts from an equilibrium with unloaded shear springs.

    With friction (SPEC §9.2) the samples also hold :data:`FRICTION_FIELDS` and the attributes
    the run's rolling, sliding and flight times, sliding onsets and the largest
    ``|F_s|/(μ F_n^h)`` (docs/friction.md).
    """
    s = scene.solver
    omega0 = scene.omega0 if omega0 is None else float(omega0)
    a = clump_arrays(scene)
    mass_factor = rotation_mass_factor(scene)
    dt = setup.time_step(scene, mass_factor)
    x0, y0, vx0, vy0 = _start_state(scene, x0, y0, vx0, vy0)
    theta0 = scene.theta0 if theta0 is None else float(theta0)
    if settle is None:
        settle = scene.start_trough > 0 and scene.config["start"].get("settle", True)
    if scene.start_trough > 0:
        touched0 = [scene.start_trough - 1, scene.start_trough]
    else:
        touched0 = [_start_interval(scene.base_x, x0)]
    t0 = time.perf_counter()
    settle_steps = 0
    if settle:
        damp_s = setup.damping_factor(scene, SETTLE_DAMPING)
        out = _run_clump(a, scene, damp_s, x0, y0, theta0, 0.0, 0.0, 0.0, touched0, dt,
                         SETTLE_T_MAX, SETTLE_T_MAX, 1, settling=True)
        samples, n_s, *_rest, status, settle_steps, _fs, _diag = out
        if STATUS_NAMES.get(int(status)) != "rest":
            raise SceneError(
                f"start.trough = {scene.start_trough}: the body did not settle at rest within "
                f"{SETTLE_T_MAX} s (status {STATUS_NAMES.get(int(status), status)})")
        x0, y0, theta0 = (float(v) for v in samples[n_s - 1, [1, 2, 6]])
    out = _run_clump(a, scene, a["damp"], x0, y0, theta0, vx0, vy0, omega0, touched0, dt,
                     s["t_max"], s["output_every"], max_impacts)
    wall = time.perf_counter() - t0
    body = body_shape(scene)
    out, (fsamples, diag) = out[:8], out[8:]
    traj = _trajectory(
        scene, out, wall, dt, setup.stable_time_step(scene, mass_factor), max_impacts,
        {"kernel": "dem_clump", "rotation": scene.rotation,
         "rotation_integrated": int(a["free"]),
         "body_clump": body.name, "body_inertia": a["inertia"],
         "base_clump": scene.base_clump.name if scene.base_clump is not None else "A",
         "x_start": x0, "y_start": y0, "theta_start": theta0,
         "start_trough": scene.start_trough, "settle_steps": int(settle_steps)})
    if scene.friction > 0.0:
        n_s = int(out[1])
        traj.samples.update({name: fsamples[:n_s, k].copy()
                             for k, name in enumerate(FRICTION_FIELDS)})
        traj.extra_attrs.update({
            "friction": scene.friction, "shear_damping": float(scene.contact["shear_damping"]),
            "time_rolling": float(diag[0]), "time_sliding": float(diag[1]),
            "time_flight": float(diag[2]), "coulomb_ratio_max": float(diag[3]),
            "slide_onsets": int(diag[4])})
    return traj
