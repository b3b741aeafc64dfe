"""Exceptions shared across the layers (no imports: every module may raise them)."""
from __future__ import annotations


class SceneError(ValueError):
    """A scene that cannot run: the message names the offending key and value."""


class TimeStepWarning(UserWarning):
    """An explicit ``solver.dt`` above the estimated stable limit of the DEM integration: the run
    is done and written (with the note in its ``notes`` attribute), but its numbers are not a
    resolved DEM solution (the CLI prints it as ``bumpsim: warning: …`` on stderr)."""
