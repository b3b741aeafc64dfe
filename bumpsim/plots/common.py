"""Shared plotting helpers: the figure registry, the Agg backend, input loading, line thinning,
saving."""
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


def figure(name: str, description: str, needs: str = "runs"):
    """Register a figure function under ``name``, drawn from run files (``needs="runs"``:
    ``bumpsim run`` outputs) or from summaries (``"summary"``: ``bumpsim batch`` /
    ``summarize`` outputs, :func:`summary_figure`); :func:`make_figure` checks the inputs are
    of that kind."""
    def deco(fn):
        FIGURES[name] = (fn, description, needs)
        return fn
    return deco


def summary_figure(name: str, description: str):
    """:func:`figure` of a figure drawn from summaries."""
    return figure(name, description, needs="summary")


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


def thin_indices(u, v, columns: int) -> np.ndarray:
    """Indices (increasing) of the points of the polyline ``(u, v)`` to keep so that it draws
    the same at ``columns`` columns per unit of ``u`` (min-max decimation, order kept).

    The polyline is cut into runs of consecutive points that fall in one column
    (``floor(u * columns)``); of each run the first and last points and those with the least
    and greatest ``u`` and ``v`` are kept, in their original order. So within every run (and so
    every column) the thinned line spans the same ``u`` and ``v`` ranges and joins the next run
    by the same segment as the original; lines that turn back (``u`` not monotonic) are cut
    where they leave a column. A point with a non-finite coordinate (a NaN gap) is a run of its
    own: every one is kept."""
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    n = len(u)
    if n <= 2:
        return np.arange(n)
    finite = np.isfinite(u) & np.isfinite(v)
    col = np.floor(np.where(finite, u, 0.0) * columns)
    start = np.ones(n, dtype=bool)
    start[1:] = (col[1:] != col[:-1]) | ~finite[1:] | ~finite[:-1]
    run = np.cumsum(start) - 1
    first = np.flatnonzero(start)
    last = np.append(first[1:], n) - 1
    keep = [first, last]
    for w in (u, v):
        order = np.lexsort((np.where(finite, w, 0.0), run))  # by run, then by value
        keep += [order[first], order[last]]
    return np.unique(np.concatenate(keep))


def thin_lines(fig) -> None:
    """Thin every plain line of ``fig`` with many points before it is drawn
    (:func:`thin_indices` on the axes fraction, one column per pixel of the figure's width: at
    most one pixel of any axes whatever the layout). The PNG cannot show more than that; legend
    placement (``loc="best"`` tests every vertex) and path transforms cost per point. Only the
    lines' own copies are replaced (never the data they were drawn from); lines with markers, a
    drawstyle (steps), a transform other than the data's, or at most ``2 * columns`` points are
    left as they are; the data limits (set when the line was added) are unchanged."""
    columns = int(np.ceil(fig.get_figwidth() * fig.dpi))
    for ax in fig.axes:
        ax.get_xlim(), ax.get_ylim()  # autoscale now: the limits the figure will be drawn with
        to_axes = ax.transData + ax.transAxes.inverted()
        for line in ax.get_lines():
            if (line.get_marker() not in (None, "None", "none", "", " ")
                    or line.get_drawstyle() != "default" or line.get_transform() is not ax.transData):
                continue
            xy = line.get_xydata()
            if len(xy) <= 2 * columns:
                continue
            with np.errstate(invalid="ignore", divide="ignore"):
                uv = to_axes.transform(xy)
            keep = thin_indices(uv[:, 0], uv[:, 1], columns)
            line.set_data(xy[keep, 0], xy[keep, 1])


def save(fig, output) -> Path:
    """Thin the figure's long lines (:func:`thin_lines`), lay it out (``tight_layout``: labels,
    titles and the suptitle inside the figure with a small pad), save it as a PNG atomically
    (:func:`bumpsim.result.atomic_output`) and close it. One layout pass and one draw: no
    layout engine is left on the figure (savefig would draw it once more first), and no
    ``bbox_inches="tight"`` (which draws the figure twice and makes the PNG's size depend on its
    contents; bench/gather.py)."""
    from ..result import atomic_output

    try:
        thin_lines(fig)
        fig.tight_layout()
        # tight_layout leaves a placeholder layout engine on the figure, and savefig draws a
        # figure that has one once more (without rendering) before the real draw: ~30 % of
        # savefig's CPU. Without the engine (figure.autolayout is off) the figure is drawn once;
        # the layout is already done, the PNG the same
        fig.set_layout_engine(None)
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
    fn, _, needs = FIGURES[name]
    runs, sums = split(inputs)
    if needs == "runs" and sums:
        raise ValueError(f"figure {name!r} is drawn from run files (bumpsim run), not from "
                         f"summaries: {sums[0][0]}")
    if needs == "summary" and not sums:
        raise ValueError(f"figure {name!r} is drawn from a summary (bumpsim batch or "
                         f"summarize), not from run files: {runs[0][0]}")
    return save(fn(list(inputs)), output)


def colours(n):
    cmap = plt.get_cmap("viridis")
    return [cmap(x) for x in np.linspace(0.0, 0.85, max(n, 1))]
