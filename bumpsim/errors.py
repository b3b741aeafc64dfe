"""Exceptions shared across the layers (no imports: every module may raise them)."""
from __future__ import annotations


class SceneError(ValueError):
    """A scene that cannot run: the message names the offending key and value."""
