"""Trajectory figures: Figs. 7, 8, 9 and 10 of the paper (uniform row, v_x and energies vs S)."""
from __future__ import annotations

import numpy as np

from ..experiments.metrics import per_disc_loss
from .common import colours, figure, plt, scene_of, split

LABEL = {"dem": "DEM", "event": "analytical (event)", "paper": "analytical (paper's algorithm)"}
STYLE = {"dem": "-", "event": "--", "paper": ":"}


def _key(ds):
    sc = scene_of(ds)
    return sc["solver"]["method"], float(sc["start"]["vx"]), float(sc["contact"]["damping"])


@figure("validation", "Fig. 7: v_x vs S for v0 = 0.3, 0.5, 1.0 (beta = 0.5), DEM vs analytical")
def fig_validation(inputs):
    runs, _ = split(inputs)
    v0s = sorted({_key(ds)[1] for _, ds in runs})
    col = dict(zip(v0s, colours(len(v0s))))
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for _, ds in sorted(runs, key=lambda r: (_key(r[1])[1], _key(r[1])[0])):
        method, v0, beta = _key(ds)
        ax.plot(ds["S"], ds["vx"], STYLE.get(method, "-"), color=col[v0], lw=1.1,
                label=f"{LABEL.get(method, method)}, $v_x^0$ = {v0:g} m/s "
                      f"(stop {ds.attrs['S_stop']:.3g} m)")
    ax.set_xlabel("distance S (m)")
    ax.set_ylabel("horizontal velocity $v_x$ (m/s)")
    ax.set_title(r"Fig. 7 — validation: r = 0.3 m, $r_j$ = 0.05 m, $\beta_n$ = 0.5")
    ax.legend(ncol=1)
    return fig


@figure("damping", "Fig. 8: v_x vs S for beta = 0.1, 0.9 at v0 = 0.5; full run and first 3 discs")
def fig_damping(inputs):
    runs, _ = split(inputs)
    betas = sorted({_key(ds)[2] for _, ds in runs})
    fig, axes = plt.subplots(len(betas), 2, figsize=(10, 3.4 * len(betas)), squeeze=False)
    letters = iter("abcdefgh")
    for row, beta in enumerate(betas):
        sel = [(p, ds) for p, ds in runs if np.isclose(_key(ds)[2], beta)]
        for col, zoom in enumerate((False, True)):
            ax = axes[row, col]
            for _, ds in sorted(sel, key=lambda r: _key(r[1])[0]):
                method = _key(ds)[0]
                ax.plot(ds["S"], ds["vx"], STYLE.get(method, "-"), lw=1.1,
                        label=f"{LABEL.get(method, method)} (stop {ds.attrs['S_stop']:.3g} m)")
                if zoom and method == "dem" and "impact_x" in ds:
                    xs = ds["impact_x"].values - ds.attrs["x_start"]
                    xs = xs[xs <= 3 * _pitch(ds)]
                    ax.plot(xs, np.zeros_like(xs), "|", ms=14, color="C3",
                            label=f"DEM contact onsets ({len(xs)})")
            if zoom:
                ax.set_xlim(0, 3 * _pitch(sel[0][1]))
            ax.set_xlabel("distance S (m)")
            ax.set_ylabel("$v_x$ (m/s)")
            what = "first 3 base discs" if zoom else "complete travel"
            ax.set_title(f"({next(letters)}) " + r"$\beta_n$" + f" = {beta:g}, {what}")
            ax.legend()
    fig.suptitle(r"Fig. 8 — damping: $v_x^0$ = 0.5 m/s, r = 0.3 m, $r_j$ = 0.05 m", y=1.0)
    return fig


def _pitch(ds):
    bx = ds["base_x"].values
    return float(np.median(np.diff(bx))) if len(bx) > 1 else 0.1


@figure("energy_loss", "Fig. 9: energy lost at each primary collision and per base disc vs S")
def fig_energy_loss(inputs):
    runs, _ = split(inputs)
    runs = sorted(runs, key=lambda r: _key(r[1])[2])
    col = colours(len(runs))
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for c, (_, ds) in zip(col, runs):
        beta = _key(ds)[2]
        s = ds["collision_x"].values - ds.attrs["x_start"]
        ax.plot(s, ds["collision_dE"], "o", ms=3.5, color=c,
                label=r"primary collision, $\beta_n$" + f" = {beta:g}")
        if len(s) > 1:  # eq. 39 booked at the disc where it is lost, ΔE_1 included; the
            # disc the body comes to rest on (it rocks there until E_k is gone) left out
            e_end = float(ds["E_t"].values[-1] - ds["E_beta"].values[-1])
            ax.plot(s[:-1], per_disc_loss(ds["collision_E_m"].values, e_end)[:-1], "-", lw=1.0,
                    color=c)
    ax.plot([], [], "k-", lw=1.0, label=r"per base disc, eq. 39: $E_{m,j}-E_{m,j+1}$, "
                                         r"from $\Delta E_1$ (rest disc left out)")
    ax.set_xlabel("distance S (m)")
    ax.set_ylabel(r"energy loss $\Delta E$ (J)")
    ax.set_title(r"Fig. 9 — energy loss at the primary collision ($v_x^0$ = 0.5 m/s)")
    ax.legend(ncol=2)
    return fig


@figure("energy_budget", "Fig. 10: E_k, E_s, U, E_beta and E_t vs S (v0 = 1.0, beta = 0.9)")
def fig_energy_budget(inputs):
    runs, _ = split(inputs)
    _, ds = runs[0]
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    names = [("E_k", "kinetic $E_k$"), ("E_s", "strain $E_s$"), ("U", "gravity potential U"),
             ("E_beta", r"dashpot $E_\beta$"), ("E_t", "total $E_t$")]
    for name, label in names:
        ax.plot(ds["S"], ds[name], lw=1.2, label=label)
    ax.set_xlabel("distance S (m)")
    ax.set_ylabel("energy (J)")
    method, v0, beta = _key(ds)
    ax.set_title(r"Fig. 10 — energy budget ($v_x^0$" + f" = {v0:g} m/s, " + r"$\beta_n$" +
                 f" = {beta:g}); residual {ds.attrs['energy_residual']:.1e}")
    ax.legend()
    return fig
