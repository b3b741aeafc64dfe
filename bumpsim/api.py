"""Python API: scene -> solver -> Trajectory -> Dataset (the one-way data flow of the package)."""
from __future__ import annotations

import time

import numpy as np

from . import dem
from .contact import DASHPOT_CODES, LAW_CODES, STIFFNESS_CODES
from .scene import Scene, load_scene
from .trajectory import (COLLISION_FIELDS, IMPACT_FIELDS, SAMPLE_FIELDS, STATUS_NAMES,
                         UNSTABLE, Trajectory)

#: impacts recorded per run at most (further ones are counted in ``steps`` but not listed)
MAX_IMPACTS = 100_000


def dem_arrays(scene: Scene) -> dict:
    """The per-disc arrays the DEM kernel needs, derived once from the scene."""
    reach = scene.body_radius + scene.base_r
    lo, hi = dem.reach_ranges(scene.base_x, reach)
    on_env = scene.on_envelope
    crest_l, crest_r = dem.crest_heights(scene.base_x, reach, on_env)
    return dict(base_x=scene.base_x, reach=reach, stiffness=scene.stiffness(),
                damp=scene.damping_factor(),
                max_overlap=0.5 * np.minimum(scene.body_radius, scene.base_r),
                lo=lo, hi=hi, crest_left=crest_l, crest_right=crest_r)


def unstable_reason(scene: Scene) -> str:
    """A likely cause, in words, of a DEM run that ended ``unstable`` (for the user)."""
    k = scene.stiffness()[scene.start_index]
    weight = scene.body_mass * scene.gravity
    sag = (weight / k) ** (2.0 / 3.0) if scene.contact["law"] == "hertz" else weight / k
    limit = 0.5 * min(scene.body_radius, float(scene.base_r[scene.start_index]))
    if sag > limit:
        key = "contact.shear_modulus" if scene.contact["law"] == "hertz" else "contact.stiffness"
        return (f"contact too soft: the body's weight alone overlaps {sag:.3g} m, more than half "
                f"the smaller radius ({limit:.3g} m); raise {key}")
    if scene.time_step() > scene.stable_time_step():
        return (f"time step {scene.time_step():.3g} s exceeds the estimated stable limit "
                f"{scene.stable_time_step():.3g} s; lower solver.dt")
    return ("the energy ledger grew beyond 1 % of the exchangeable energy, or the state became "
            "non-finite: lower solver.dt (or solver.dt_safety)")


def simulate_dem(scene: Scene, x0=None, y0=None, vx0=None, vy0=None) -> Trajectory:
    """Run the DEM kernel on ``scene`` (initial state overridable, for head-on impact tests)."""
    c, s = scene.contact, scene.solver
    a = dem_arrays(scene)
    x0 = scene.x0 if x0 is None else x0
    y0 = scene.y0 if y0 is None else y0
    vx0 = scene.vx0 if vx0 is None else vx0
    vy0 = scene.vy0 if vy0 is None else vy0
    start = int(np.clip(np.searchsorted(scene.base_x, x0, side="right") - 1, 0,
                        len(scene.base_x) - 1))
    t0 = time.perf_counter()
    out = dem.run_disc(a["base_x"], a["reach"], a["stiffness"], a["damp"], a["max_overlap"],
                       a["lo"], a["hi"], a["crest_left"], a["crest_right"],
                       LAW_CODES[c["law"]], STIFFNESS_CODES[c["dashpot_stiffness"]],
                       DASHPOT_CODES[c["dashpot"]], scene.body_mass, scene.gravity,
                       float(x0), float(y0), float(vx0), float(vy0), start, scene.time_step(),
                       float(s["t_max"]), float(s["output_every"]), float(s["rest_speed"]),
                       float(s["rest_time"]), MAX_IMPACTS)
    wall = time.perf_counter() - t0
    samples, n_s, colls, n_c, impacts, n_i, status, steps = out
    return Trajectory(
        samples={name: samples[:n_s, k].copy() for k, name in enumerate(SAMPLE_FIELDS)},
        collisions={name: colls[:n_c, k].copy() for k, name in enumerate(COLLISION_FIELDS)},
        impacts={name: impacts[:n_i, k].copy() for k, name in enumerate(IMPACT_FIELDS)},
        status=STATUS_NAMES[int(status)], steps=int(steps), wall_seconds=wall,
        extra_attrs={"dt": scene.time_step(), "dt_stable_estimate": scene.stable_time_step(),
                     "impacts_truncated": int(n_i >= MAX_IMPACTS),
                     "status_reason": unstable_reason(scene) if status == UNSTABLE else ""},
    )


def simulate(scene: Scene) -> Trajectory:
    """Run the solver the scene names (``solver.method``) and return its :class:`Trajectory`."""
    method = scene.solver["method"]
    if method == "dem" and scene.uses_clump_kernel:
        from .dem_clump import simulate_clump   # clump body/base or trough start (§4.8)

        return simulate_clump(scene)
    if method == "dem":
        return simulate_dem(scene)
    from . import rigid

    common = dict(base_x=scene.base_x, base_r=scene.base_r, body_radius=scene.body_radius,
                  mass=scene.body_mass, restitution=scene.restitution(), x0=scene.x0,
                  y0=scene.y0, vx0=scene.vx0, vy0=scene.vy0, gravity=scene.gravity,
                  t_max=float(scene.solver["t_max"]))
    if method == "event":
        return rigid.solve_event(output_every=float(scene.solver["output_every"]),
                                 rest_speed=float(scene.solver["rest_speed"]), **common)
    return rigid.solve_paper(dt=float(scene.solver["paper_dt"]),
                             output_every=float(scene.solver["output_every"]), **common)


def run(scene=None, overrides=()):
    """Simulate a scene (a :class:`Scene`, a dict, a YAML path or None for the default) and
    return the result as an :class:`xarray.Dataset` (SPEC §8.2)."""
    from .result import to_dataset

    if not isinstance(scene, Scene):
        scene = load_scene(scene, overrides)
    elif overrides:
        raise ValueError("overrides apply to a scene source, not to a built Scene")
    return to_dataset(scene, simulate(scene))
