"""Mixed-surface figures: Figs. 16–19 (250 seeded surfaces), per gap reading."""
from __future__ import annotations

import numpy as np

from .common import summary_figure, plt, split

READ_LABEL = {"absolute": "gap N(20, 6.5) mm", "percent": "gap coefficient N(20, 6.5) %"}


def _mixed(inputs):
    _, sums = split(inputs)
    if not sums:
        raise ValueError("mixed figures need the mixed summary")
    ds = sums[0][1]
    readings = sorted(set(ds["gap_reading"].values.astype(str)))
    return ds, readings


def _sel(ds, reading):
    return ds.isel(run=np.nonzero(ds["gap_reading"].values.astype(str) == reading)[0])


def _flat(ds, name, size_name):
    vals, n = ds[name].values, ds[size_name].values
    width = vals.shape[1]
    out = [vals[i, :min(int(k), width)] for i, k in enumerate(n)]
    return np.concatenate(out) if out else np.array([])


@summary_figure("mixed_radii", "Fig. 16: histogram of base disc radii of the mixed surfaces")
def fig_radii(inputs):
    ds, readings = _mixed(inputs)
    sub = _sel(ds, readings[0])  # radii are drawn first: identical for every gap reading
    r = _flat(sub, "base_r", "row_size_base_disc") * 1e3
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.hist(r, bins=40, density=True, alpha=0.7, label=f"{len(r)} discs, {sub.sizes['run']} "
            "surfaces")
    x = np.linspace(0, r.max(), 300)
    ax.plot(x, np.exp(-0.5 * ((x - 40) / 10) ** 2) / (10 * np.sqrt(2 * np.pi)), "k-",
            label="N(40, 10) mm")
    ax.set_xlabel("base disc radius $r_j$ (mm)")
    ax.set_ylabel("probability density (1/mm)")
    ax.set_title(f"Fig. 16 — radii (mean {r.mean():.1f} mm, sd {r.std():.1f} mm; "
                 "radii ≤ 5 mm redrawn)")
    ax.legend()
    return fig


@summary_figure("mixed_gaps", "Fig. 17: histogram of gaps of the mixed surfaces (each gap reading)")
def fig_gaps(inputs):
    ds, readings = _mixed(inputs)
    fig, axes = plt.subplots(1, len(readings), figsize=(5.5 * len(readings), 4), squeeze=False)
    for ax, reading in zip(axes[0], readings):
        g = _flat(_sel(ds, reading), "base_gap", "row_size_base_disc") * 1e3
        g = g[np.isfinite(g)]
        ax.hist(g, bins=40, density=True, alpha=0.7, color="C1", label=f"{len(g)} gaps")
        ax.set_xlabel("gap between base discs (mm)")
        ax.set_ylabel("probability density (1/mm)")
        ax.set_title(f"Fig. 17 — {READ_LABEL.get(reading, reading)}\n(mean {g.mean():.2f} mm, "
                     f"sd {g.std():.2f} mm; gaps < 0 redrawn)")
        ax.legend()
    return fig


@summary_figure("mixed_energy", "Fig. 18: energy dissipated at (and up to) the 15th primary collision "
        "vs mean collision angle")
def fig_energy(inputs):
    ds, readings = _mixed(inputs)
    k = int(ds.attrs.get("collision_index", 15))
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.4))
    for c, reading in zip(("C0", "C3", "C2"), readings):
        sub = _sel(ds, reading)
        ang = np.degrees(sub["mean_collision_angle"].values)
        n_c = sub["row_size_collision"].values
        per = np.nansum(sub["collision_dE"].values, axis=1) / np.where(n_c > 0, n_c, np.nan)
        for ax, y in zip(axes, (sub["dE_k"].values, sub["E_dissipated_k"].values, per)):
            ok = np.isfinite(y) & np.isfinite(ang)
            lab = f"{READ_LABEL.get(reading, reading)}: {int(ok.sum())} of {sub.sizes['run']}"
            ax.plot(ang[ok], y[ok], "o", ms=3.5, color=c, alpha=0.6, label=lab)
            if ok.sum() >= 3:
                p = np.polyfit(ang[ok], y[ok], 1)
                xx = np.linspace(ang[ok].min(), ang[ok].max(), 10)
                ax.plot(xx, np.polyval(p, xx), "-", color=c, lw=1)
    axes[0].set_ylabel(f"energy dissipated at primary collision {k} (J)")
    axes[1].set_ylabel(f"cumulative energy dissipated to collision {k} (J)")
    axes[2].set_ylabel("mean energy dissipated per primary collision (J)")
    for ax, t in zip(axes, (f"runs with a {k}th primary collision",
                            f"runs with a {k}th primary collision", "all runs (not in the paper)")):
        ax.set_xlabel(r"mean collision angle $\bar\gamma^c$ (°)")
        ax.legend(title=t)
    fig.suptitle(f"Fig. 18 — dissipation at the {k}th collision vs mean collision angle "
                 r"($v_x^0$ = 0.5 m/s)")
    return fig


@summary_figure("mixed_lr", "Fig. 19: probability of the normalised distance L_r = S_gamma_max/S_stop")
def fig_lr(inputs):
    ds, readings = _mixed(inputs)
    fig, ax = plt.subplots(figsize=(7.5, 4.3))
    width = 0.8 / len(readings)
    edges = np.round(np.arange(0.0, 1.0001, 0.1), 10)
    for i, reading in enumerate(readings):
        sub = _sel(ds, reading)
        lr = sub["L_r"].values
        at = sub["rests_at_gamma_max"].values == 1
        ok = np.isfinite(lr)
        n = int(ok.sum())
        other = lr[ok & ~at]
        counts = np.histogram(other[(other >= 0) & (other < 1)], bins=edges)[0]
        probs = np.concatenate(([np.sum(other < 0)], counts, [np.sum(at & ok)],
                                [np.sum(other >= 1)])) / max(n, 1)
        pos = np.arange(len(probs)) + (i - (len(readings) - 1) / 2) * width
        ge1 = float(np.sum(sub["rests_by_gamma_max"].values[ok] == 1)) / max(n, 1)
        ax.bar(pos, probs, width=width,
               label=f"{READ_LABEL.get(reading, reading)} (n = {n}): L_r = 1 {probs[-2]:.0%}, "
                     f"L_r ≥ 1 {ge1:.0%}")
    tenths = [f"{a:.1f}–{b:.1f}" for a, b in zip(edges[:-1], edges[1:])]
    labels = (["< 0\n(other side\nof start)"] + tenths
              + ["1 (rest at\nγ max)", "> 1\n(thrown\nback)"])
    ax.set_xticks(np.arange(len(labels)))
    ax.set_xticklabels(labels, rotation=0, fontsize=7)
    ax.axhline(0.65, color="k", ls=":", lw=1, label="paper: ~65 % at L_r = 1")
    ax.text(0.01, 0.93, "L_r = 1: rest in the trough of the largest collision angle (5 mm);\n"
            "L_r ≥ 1: rest there or short of it (= bins '1' + '> 1')",
            transform=ax.transAxes, va="top", fontsize=7)
    ax.set_xlabel(r"normalised distance $L_r = S_{\gamma,max}/S_{stop}$ (eq. 45)")
    ax.set_ylabel("probability")
    ax.set_title(f"Fig. 19 — L_r over {ds.sizes['run'] // max(len(readings), 1)} mixed surfaces "
                 "per reading")
    ax.legend()
    return fig
