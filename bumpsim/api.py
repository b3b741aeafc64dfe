"""Python API: scene -> solver -> Trajectory -> Dataset (the one-way data flow of the package).

:func:`simulate` picks the solver a scene names (``solver.method``, and for ``dem`` the disc or
the rotating-body kernel) from :mod:`bumpsim.solvers`; :func:`run` adds the Dataset
(:func:`bumpsim.result.to_dataset`).
"""
from __future__ import annotations

from .scene import Scene, load_scene
from .solvers import simulate
from .trajectory import Trajectory

__all__ = ["run", "simulate", "Trajectory"]


def run(scene=None, overrides=()):
    """Simulate a scene (a :class:`Scene`, a dict, a YAML path or None for the default) and
    return the result as an :class:`xarray.Dataset` (SPEC §8.2)."""
    from .result import to_dataset

    if not isinstance(scene, Scene):
        scene = load_scene(scene, overrides)
    elif overrides:
        raise ValueError("overrides apply to a scene source, not to a built Scene")
    return to_dataset(scene, simulate(scene))
