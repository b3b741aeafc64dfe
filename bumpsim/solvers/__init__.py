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
``event``              the exact event-driven rigid solver (the reference): profile arrays in,
                       the compiled event loop, ``Trajectory`` out
``event_kernel``       the compiled event loop (flights, slides, impacts, rest, samples)
``flight``             parabola contacts: the quartic's first sign change, correctly rounded hypot
``arc``                slides in closed form: the pendulum, elliptic F and Jacobi amplitude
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

        return solve_event(output_every=float(scene.solver["output_every"]),
                           rest_speed=float(scene.solver["rest_speed"]), **common)
    from .paper import solve_paper

    return solve_paper(dt=float(scene.solver["paper_dt"]),
                       output_every=float(scene.solver["output_every"]), **common)
