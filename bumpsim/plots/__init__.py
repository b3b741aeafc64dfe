"""matplotlib figures of the paper's experiments (SPEC §6), drawn from result files.

``make_figure(name, inputs, output)`` draws figure ``name`` (see :data:`FIGURES`) from run files
and/or sweep summaries and writes a PNG. The Agg backend is used, so no display is needed.
"""
from __future__ import annotations

from .common import FIGURES, make_figure
from . import trajectories, sweeps, mixed, clumps, incline, friction  # noqa: F401  (register)

__all__ = ["FIGURES", "make_figure"]
