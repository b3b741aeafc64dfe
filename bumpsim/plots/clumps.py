"""Clump figures: Figs. 21–23 (A1A2, A1B2, B1B2, C1B2; rotation restricted, then free)."""
from __future__ import annotations

from .common import figure, plt, scene_of, split


def clump_label(ds) -> tuple[str, str]:
    """(``'C1B2'``, rotation) of a clump run, from its resolved scene (a plain disc is A)."""
    sc = scene_of(ds)
    body, surf = sc["body"], sc["surface"]
    b = body.get("clump", "A") if body.get("shape") == "clump" else "A"
    s = surf.get("clump") or "A"
    rot = body.get("rotation", "free") if b != "A" or body.get("shape") == "clump" else "restricted"
    return f"{b}1{s}2", rot


def _order(runs):
    key = {"A1A2": 0, "A1B2": 1, "B1B2": 2, "C1B2": 3}
    return sorted(runs, key=lambda r: (key.get(clump_label(r[1])[0], 9), clump_label(r[1])[0]))


def _plot(inputs, var, ylabel, title, rotation, scale=1.0):
    runs, _ = split(inputs)
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    n = 0
    for p, ds in _order(runs):
        label, rot = clump_label(ds)
        if rotation == "restricted" and rot == "free" and label != "A1A2":
            continue
        if rotation == "free" and (rot != "free" or label == "A1A2"):
            continue
        ax.plot(ds["S"], ds[var] * scale, lw=1.1,
                label=f"{label} ({p.stem}; stop {ds.attrs['S_stop']:.3g} m)")
        n += 1
    if not n:
        ax.text(0.5, 0.5, f"no clump runs with rotation {rotation}", transform=ax.transAxes,
                ha="center")
    ax.set_xlabel("distance S (m)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    return fig


@figure("clumps_vx", "Fig. 21: v_x vs S for A1A2, A1B2, B1B2, C1B2 (rotation restricted)")
def fig_clumps_vx(inputs):
    return _plot(inputs, "vx", "horizontal velocity $v_x$ (m/s)",
                 r"Fig. 21 — clumps, rotation restricted ($v_x^0$ = 0.5 m/s, $\beta_n$ = 0.9)",
                 "restricted")


@figure("clumps_ebeta", "Fig. 22: cumulative dashpot dissipation E_beta vs S (rotation "
        "restricted)")
def fig_clumps_ebeta(inputs):
    return _plot(inputs, "E_beta", r"cumulative energy dissipated $E_\beta$ (J)",
                 r"Fig. 22 — clumps, rotation restricted ($v_x^0$ = 0.5 m/s, $\beta_n$ = 0.9)",
                 "restricted")


@figure("clumps_omega", "Fig. 23: angular velocity omega vs S (rotation free, anticlockwise "
        "positive)")
def fig_clumps_omega(inputs):
    return _plot(inputs, "omega", r"angular velocity $\omega$ (rad/s, anticlockwise +)",
                 r"Fig. 23 — clumps, rotation free ($v_x^0$ = 0.5 m/s, $\beta_n$ = 0.9)",
                 "free")
