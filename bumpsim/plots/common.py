"""Shared plotting helpers: the figure registry, the Agg backend, input loading, saving."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: name -> (function(inputs, fig_kwargs) -> Figure, one-line description)
FIGURES: dict = {}

plt.rcParams.update({
    "figure.dpi": 110, "savefig.dpi": 150, "font.size": 10, "axes.grid": True,
    "grid.alpha": 0.3, "axes.titlesize": 10, "legend.fontsize": 8, "legend.framealpha": 0.85,
})


def figure(name: str, description: str):
    """Register a figure function under ``name``."""
    def deco(fn):
        FIGURES[name] = (fn, description)
        return fn
    return deco


#: (resolved path, mtime, size) -> Dataset: the files read so far in this process
_LOADED: dict = {}


def load(paths):
    """Open result/summary files fully into memory: list of ``(path, Dataset)``. A process
    that draws several figures from the same files (``bumpsim figure a,b,c``, the workflow's
    gather jobs) reads each file once: the Datasets are cached by path, modification time and
    size (a rewritten file is read again), and figure functions must not modify them."""
    from ..result import open_result

    out = []
    for p in paths:
        if not Path(p).is_file():
            raise ValueError(f"{p}: no such file")
        st = Path(p).stat()
        key = (str(Path(p).resolve()), st.st_mtime_ns, st.st_size)
        if key not in _LOADED:
            _LOADED[key] = open_result(p)
        out.append((Path(p), _LOADED[key]))
    return out


def split(paths):
    """Split inputs into run results and summaries (attribute ``bumpsim_summary``)."""
    runs, sums = [], []
    for p, ds in load(paths):
        (sums if ds.attrs.get("bumpsim_summary") else runs).append((p, ds))
    return runs, sums


#: resolved-scene YAML -> parsed scene: figure code asks a run's scene many times (sort keys,
#: labels), and parsing it costs ~1 ms each
_SCENES: dict = {}


def scene_of(ds) -> dict:
    """The run's resolved scene (its ``scene`` attribute parsed; read-only: shared)."""
    from ..scene import yaml_load

    text = ds.attrs["scene"]
    if text not in _SCENES:
        _SCENES[text] = yaml_load(text)
    return _SCENES[text]


def save(fig, output) -> Path:
    """Save a PNG atomically (:func:`bumpsim.result.atomic_output`) and close the figure."""
    from ..result import atomic_output

    try:
        with atomic_output(output) as tmp:
            fig.savefig(tmp, format="png", bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(output)


def make_figure(name: str, inputs, output) -> Path:
    if name not in FIGURES:
        raise ValueError(f"figure {name!r}: unknown; known: {', '.join(sorted(FIGURES))}")
    if not inputs:
        raise ValueError(f"figure {name!r}: no input files")
    fn, _ = FIGURES[name]
    return save(fn(list(inputs)), output)


def colours(n):
    cmap = plt.get_cmap("viridis")
    return [cmap(x) for x in np.linspace(0.0, 0.85, max(n, 1))]
