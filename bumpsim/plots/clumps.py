"""Clump figures: Figs. 21–23 (A1A2, A1B2, B1B2, C1B2; rotation restricted, then free)."""
from __future__ import annotations

from .common import figure, load, plt, scene_of, split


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


@figure("clumps_geometry", "Fig. 20: clumps A, B, C (equal area) and a clump resting on a B2 "
        "substrate")
def fig_clumps_geometry(inputs):
    """Fig. 20: the moving clumps A, B, C drawn from their exact geometry (area-equivalent
    radius of the runs' body; dashed: the equivalent circle), and B1 placed in a trough of a B2
    substrate as the clump runs start (docs/clumps.md)."""
    import math

    import numpy as np

    from .. import clumps

    radius, base_r = 0.3, 0.05
    for _, ds in load(inputs[:1]):
        radius = float(ds.attrs.get("body_radius", radius))
        base_r = float(ds["base_r"].values[0])
    fig, axes = plt.subplots(1, 4, figsize=(13, 3.6), gridspec_kw={"width_ratios": [1, 1, 1, 2]})
    for ax, kind in zip(axes[:3], "ABC"):
        c = clumps.make_clump(kind, radius)
        clumps.draw(ax, c, color="tab:blue", lw=1.0)
        ax.add_patch(plt.Circle((0, 0), radius, fill=False, ls="--", color="0.5", lw=0.8))
        ax.set_title(f"clump {kind}: {c.n_discs} disc(s)\n"
                     f"I = {c.inertia(2000.0):.2f} kg m² (ρ = 2000)")
        lim = 1.15 * c.bounding_radius
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    ax = axes[3]
    template = clumps.make_clump("B", 1.0)
    base_x = base_r + 2 * base_r * np.arange(8)
    ex, ey, er, _, _ = clumps.base_discs(base_x, np.full(8, base_r), template)
    for x, y, r in zip(ex, ey, er):
        ax.add_patch(plt.Circle((x, y), r, color="0.6"))
    body = clumps.make_clump("B", radius)
    x0 = 0.5 * (base_x[3] + base_x[4])
    y0 = clumps.start_height(body, 0.0, x0, base_x, np.full(8, base_r), template)
    if math.isfinite(y0):
        clumps.draw(ax, body, x0, y0, color="tab:blue", lw=1.0)
    ax.set_xlim(base_x[0] - base_r, base_x[-1] + base_r)
    ax.set_ylim(-base_r, y0 + 1.2 * body.bounding_radius if math.isfinite(y0) else 1.0)
    ax.set_aspect("equal")
    ax.set_title("B1 placed in trough 4 of a B2 substrate")
    ax.set_xlabel("x (m)")
    fig.suptitle("Fig. 20 — clumps of equal area (PFC clump replace)")
    return fig
