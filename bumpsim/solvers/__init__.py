"""The solvers: each takes what it needs from a scene and returns a
:class:`bumpsim.trajectory.Trajectory` (SPEC §2, §3; docs/architecture.md).

=====================  =========================================================================
module                 owns
=====================  =========================================================================
``setup``              physics derived from a scene: stiffness, damping, time steps, restitution,
                       gravity vector, the words of an ``unstable`` status
``profile``            the centroid profile (rigid solvers) and the DEM kernels' view of it:
                       search ranges, crest heights, profile floor
``common``             jitted pieces both DEM kernels share: output rows, collision bookkeeping,
                       the 2×2 closing kick, the one energy-growth guard
``dem_disc``           the frictionless disc DEM kernel (the fast path)
``dem_body``           the rotating-body DEM kernel (clumps; friction, spin, slopes go here)
``driver``             the one Python driver of both DEM kernels (scene → arrays → Trajectory)
``equilibrium``        ``solver.end: trapped``: the trap test's barriers and the trough's static
                       equilibrium (numpy, once per run)
``event``              the exact event-driven rigid solver (the reference): profile arrays in,
                       the compiled event loop, ``Trajectory`` out
``event_kernel``       the compiled event loop (flights, slides, impacts, rest, samples)
``flight``             parabola contacts: the quartic's first sign change, correctly rounded hypot
``arc``                slides in closed form: the pendulum, elliptic F and Jacobi amplitude
``pitch_map``          steady motion on a uniform slope as the fixed point of the pitch map
``paper``              the paper's time-stepped rigid algorithm
=====================  =========================================================================

:func:`simulate` dispatches on ``solver.method`` (and for ``dem`` on the body).
"""
from __future__ import annotations

from ..trajectory import Trajectory


def simulate(scene) -> Trajectory:
    """Run the solver the scene names (``solver.method``) and return its :class:`Trajectory`."""
    from . import setup

    method = scene.solver["method"]
    if method == "dem":
        from .driver import simulate_clump, simulate_disc

        # clump body/base or trough start (§4.8): the rotating-body kernel
        return simulate_clump(scene) if scene.uses_clump_kernel else simulate_disc(scene)
    common = dict(base_x=scene.base_x, base_r=scene.base_r, body_radius=scene.body_radius,
                  mass=scene.body_mass, restitution=setup.restitution(scene), x0=scene.x0,
                  y0=scene.y0, vx0=scene.vx0, vy0=scene.vy0, gravity=scene.gravity,
                  t_max=float(scene.solver["t_max"]), slope=scene.slope)
    if method == "event":
        from .event import solve_event

        traj = solve_event(output_every=float(scene.solver["output_every"]),
                           rest_speed=float(scene.solver["rest_speed"]), **common)
        if scene.slope != 0:
            traj.extra_attrs.update(_fixed_point_attrs(scene, traj))
        return traj
    from .paper import solve_paper

    return solve_paper(dt=float(scene.solver["paper_dt"]),
                       output_every=float(scene.solver["output_every"]), **common)


def _fixed_point_attrs(scene, traj) -> dict:
    """The steady orbit of the pitch map (:func:`bumpsim.solvers.pitch_map.steady_state_of_scene`,
    issue 12.2) of a sloped event run on a uniform row, as run attributes: ``v_bar_fixed_point``
    (m/s; the sharpest v̄ there is, which :func:`bumpsim.result.regime_attrs` prefers to the
    window mean), ``pitch_period`` (s), ``pitch_multiplier`` and ``pitch_stable``. NaN (and
    ``pitch_stable`` 0) when the row is not uniform, the run came to rest, or there is no
    fixed point."""
    from .pitch_map import steady_state_of_scene

    ss = None if traj.status == "rest" else steady_state_of_scene(scene)
    if ss is None:
        return {"v_bar_fixed_point": float("nan"), "pitch_period": float("nan"),
                "pitch_multiplier": float("nan"), "pitch_stable": 0}
    return {"v_bar_fixed_point": ss.v_mean, "pitch_period": ss.period,
            "pitch_multiplier": ss.multiplier, "pitch_stable": int(ss.stable)}
