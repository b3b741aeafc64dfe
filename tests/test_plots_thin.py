"""Line thinning before plotting (bumpsim.plots.common.thin_indices / thin_lines)."""
import numpy as np
import pytest

from bumpsim.plots.common import plt, save, thin_indices, thin_lines


def _envelope(u, v, columns):
    """Per column (floor(u * columns)) of the finite points: (min v, max v, min u, max u)."""
    ok = np.isfinite(u) & np.isfinite(v)
    col = np.floor(u[ok] * columns)
    out = {}
    for c in np.unique(col):
        m = col == c
        out[c] = (v[ok][m].min(), v[ok][m].max(), u[ok][m].min(), u[ok][m].max())
    return out


def _noisy_line(n, seed=0):
    rng = np.random.default_rng(seed)
    u = np.linspace(0.0, 1.0, n)
    v = 0.5 + 0.3 * np.sin(40 * u) + 0.05 * rng.standard_normal(n)
    return u, v


@pytest.mark.parametrize("columns", [50, 333, 1000])
def test_thinned_line_keeps_each_columns_envelope(columns):
    u, v = _noisy_line(40_000)
    keep = thin_indices(u, v, columns)
    assert len(keep) < len(u) / 6
    assert np.all(np.diff(keep) > 0), "order kept, no point twice"
    assert keep[0] == 0 and keep[-1] == len(u) - 1
    assert _envelope(u[keep], v[keep], columns) == _envelope(u, v, columns)


def test_line_that_turns_back_keeps_its_envelope_and_turns():
    t = np.linspace(0.0, 3.0, 30_000)
    u = 0.5 + 0.4 * np.sin(2 * np.pi * t)  # goes back and forth across the axes 3 times
    v = t + 0.01 * np.cos(300 * t)
    keep = thin_indices(u, v, 200)
    assert len(keep) < len(u) / 5
    assert _envelope(u[keep], v[keep], 200) == _envelope(u, v, 200)
    # each pass keeps its own points: the thinned line's v still rises through all three passes
    turns = np.flatnonzero(np.diff(np.sign(np.diff(u[keep]))) != 0)
    assert len(turns) >= 6


def test_nan_gaps_are_kept():
    u, v = _noisy_line(20_000)
    v[5000:5003] = np.nan
    u[12000] = np.nan
    keep = thin_indices(u, v, 100)
    gaps = np.flatnonzero(~(np.isfinite(u) & np.isfinite(v)))
    assert set(gaps) <= set(keep)
    # the points either side of a gap are kept too (each side's run ends/starts there)
    assert {4999, 5003, 11999, 12001} <= set(keep)
    assert _envelope(u[keep], v[keep], 100) == _envelope(u, v, 100)


def test_short_lines_and_marker_lines_are_untouched(tmp_path):
    fig, ax = plt.subplots(figsize=(4, 3))  # 600 px wide at 150 dpi: lines above 1200 points thin
    u, v = _noisy_line(50_000)
    long_line, = ax.plot(u, v, lw=1)
    short_line, = ax.plot(u[:1200], v[:1200] + 1)
    dots, = ax.plot(u, v - 1, ".", ms=1)
    steps, = ax.plot(u, v + 2, drawstyle="steps-post")
    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    thin_lines(fig)
    assert len(long_line.get_xdata()) < 50_000 / 6
    assert len(short_line.get_xdata()) == 1200
    assert len(dots.get_xdata()) == 50_000 and len(steps.get_xdata()) == 50_000
    assert ax.get_xlim() == xlim and ax.get_ylim() == ylim
    assert np.array_equal(v, _noisy_line(50_000)[1]), "the plotted data are not modified"
    save(fig, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 0


def test_thinned_figure_draws_the_same_pixels(tmp_path):
    """Same figure drawn with and without thinning: the PNGs agree except for antialiasing."""
    from PIL import Image

    u, v = _noisy_line(45_000, seed=3)

    def draw(path, thin):
        fig, ax = plt.subplots(figsize=(7.5, 4.2))
        ax.plot(u * 3.0, v, lw=1.1, label="run")
        ax.plot(u * 3.0, 0.8 * v, lw=1.0, ls="--", label="dashed")
        ax.legend(loc="best")
        if thin:
            thin_lines(fig)
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
        return np.asarray(Image.open(path).convert("L"), dtype=int)

    a, b = draw(tmp_path / "a.png", False), draw(tmp_path / "b.png", True)
    assert a.shape == b.shape
    diff = np.abs(a - b)
    assert (diff > 64).mean() < 0.002, "more than 0.2 % of the pixels differ by > 1/4 grey"
    assert (a < 128).sum() == pytest.approx((b < 128).sum(), rel=0.02), "same ink"


def test_save_draws_the_figure_once(tmp_path, monkeypatch):
    """plots.save lays the figure out once and draws it once: tight_layout leaves a placeholder
    layout engine, for which savefig would draw the whole figure once more before rendering it;
    the PNG is the one of a figure saved with that extra draw."""
    from matplotlib.figure import Figure

    def figure():
        fig, ax = plt.subplots(figsize=(4, 3))
        ax.plot([0, 1, 2], [1, 0, 1], "o-", label="a")
        ax.set_title(r"$\beta_n$ = 0.5")
        ax.legend()
        return fig

    draws = []
    real = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, r: (draws.append(1), real(self, r))[1])
    save(figure(), tmp_path / "once.png")
    assert len(draws) == 1
    fig = figure()
    fig.tight_layout()
    fig.savefig(tmp_path / "twice.png", format="png", pil_kwargs={"compress_level": 1})
    plt.close(fig)
    assert len(draws) == 3
    from PIL import Image

    a, b = (np.asarray(Image.open(tmp_path / f)) for f in ("once.png", "twice.png"))
    assert a.shape == b.shape and np.array_equal(a, b)
