"""Shared plotting helpers: the figure registry, the Agg backend, input loading, saving."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: name -> (function(inputs, fig_kwargs) -> Figure, one-line description)
FIGURES: dict = {}

#: the PNGs' resolution. The figure's own dpi is the same: text extents are cached per dpi,
#: so :func:`save`'s ``tight_layout`` and ``savefig`` measure every label once
DPI = 150
#: zlib level of the PNGs: 1 encodes ~2x faster than Pillow's default 6, files ~5 % larger
PNG_COMPRESS_LEVEL = 1

plt.rcParams.update({
    "figure.dpi": DPI, "savefig.dpi": DPI, "font.size": 10, "axes.grid": True,
    "grid.alpha": 0.3, "axes.titlesize": 10, "legend.fontsize": 8, "legend.framealpha": 0.85,
})


def figure(name: str, description: str):
    """Register a figure function under ``name``."""
    def deco(fn):
        FIGURES[name] = (fn, description)
        return fn
    return deco


def load(paths):
    """Open result/summary files fully into memory: list of ``(path, Dataset)``. A process
    that draws several figures from the same files (``bumpsim figure a,b,c``, the workflow's
    gather jobs) reads each file once (:func:`bumpsim.result.open_shared`: cached by path,
    modification time and size); figure functions must not modify the Datasets."""
    from ..result import open_shared

    out = []
    for p in paths:
        if not Path(p).is_file():
            raise ValueError(f"{p}: no such file")
        out.append((Path(p), open_shared(p)))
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
    """Lay the figure out (``tight_layout``: labels, titles and the suptitle inside the figure
    with a small pad), save it as a PNG atomically (:func:`bumpsim.result.atomic_output`) and
    close it. One layout pass and one draw: ``bbox_inches="tight"`` would draw the figure twice
    and make the PNG's size depend on its contents (~25 % more CPU per figure,
    bench/gather.py)."""
    from ..result import atomic_output

    try:
        fig.tight_layout()
        with atomic_output(output) as tmp:
            fig.savefig(tmp, format="png", pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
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
