"""Incline figures (SPEC §9, issue 12.3; docs/incline.md): regime bands and v̄(θ), the friction
law, the θ × R/r phase diagram, trapping distances, random spacing. Drawn from the incline
summary (its ``batch`` coordinate names the part) and, for the horizontal law, the validation
and damping summaries."""
from __future__ import annotations

import math

import numpy as np

from ..experiments import incline as inc
from .common import summary_figure, plt, split

REGIME_COLOURS = {"trapped": "#3b6fb6", "steady": "#3a9d5d", "accelerating": "#d1495b",
                  "undetermined": "#b0b0b0"}


def _parts(inputs):
    _, sums = split(inputs)
    if not sums:
        raise ValueError("incline figures need the incline summary")
    incl = [ds for _, ds in sums if "batch" in ds.coords
            and any(str(b).startswith(("vbar", "phase")) for b in ds["batch"].values)]
    if not incl:
        raise ValueError("incline figures: no incline summary (batches vbar, phase, ...) among "
                         "the inputs")
    horiz = [ds for _, ds in sums if ds is not incl[0]]
    return incl[0], horiz


def _legend_regimes(ax, loc="upper left"):
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=c, label=k) for k, c in REGIME_COLOURS.items()],
              loc=loc, fontsize=7, title="regime")


@summary_figure("incline_regimes", "Incline: regime bands and v-bar vs slope (DEM both conventions, "
                           "event)")
def fig_regimes(inputs):
    summ, _ = _parts(inputs)
    rows = inc.vbar_table(summ)
    series = inc.series_names(rows)
    fig, (ax, axb) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1.2]})
    markers = "osD^v<>"
    for k, name in enumerate(series):
        sel = [r for r in rows if r["series"] == name]
        th = np.array([r["slope"] for r in sel])
        v = np.array([r["v_bar"] for r in sel])
        err = np.array([r["v_bar_error"] for r in sel])
        reg = [r["regime"] for r in sel]
        st = np.array([g == "steady" for g in reg])
        ax.errorbar(th[st], v[st], yerr=err[st], fmt=markers[k % 7] + "-", ms=5, lw=0.9,
                    capsize=2, label=name)
        tr = np.array([g == "trapped" for g in reg])
        ax.plot(th[tr], np.zeros(tr.sum()), markers[k % 7], mfc="none", ms=6,
                color=ax.lines[-1].get_color())
        for i, g in enumerate(reg):
            c = REGIME_COLOURS[g]
            lo = th[i] - (th[i] - th[i - 1]) / 2 if i else th[i] - 0.1
            hi = th[i] + (th[i + 1] - th[i]) / 2 if i + 1 < len(th) else th[i] + 0.1
            axb.barh(k, hi - lo, left=lo, color=c, height=0.8, edgecolor="none")
    ax.set_ylabel(r"mean velocity $\bar v$ (m/s), pitch-synchronous")
    beta = float(np.median(summ["beta"].values))
    ax.set_title(r"Regimes on the inclined validation row ($r$ = 0.3 m on touching "
                 r"$r_j$ = 0.05 m, $\beta$ = " f"{beta:g})\n"
                 r"open markers at $\bar v$ = 0: trapped; accelerating runs have no $\bar v$")
    ax.legend(fontsize=7, loc="upper left")
    axb.set_yticks(range(len(series)))
    axb.set_yticklabels(series, fontsize=7)
    axb.set_xlabel(r"slope $\theta$ (°)")
    axb.grid(False)
    _legend_regimes(axb, loc="lower right")
    return fig


@summary_figure("incline_friction", "Incline: friction law mu_eff = tan(theta) vs v-bar (log-log) "
                            "beside the horizontal runs' law")
def fig_friction(inputs):
    summ, horiz = _parts(inputs)
    law = inc.friction_law(summ, horiz)
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    names = list(dict.fromkeys([*law["slope"], *law["horizontal"]]))
    colour = dict(zip(names, plt.get_cmap("tab10").colors))
    vmin, vmax, mus = math.inf, 0.0, []
    for name, d in law["horizontal"].items():
        if not len(d["v"]):
            continue
        ax.plot(d["v"], d["mu"], ".", ms=2.5, alpha=0.35, color=colour[name],
                label=f"{name}: level runs per pitch, n = {d['fit']['n']:.2f} ± "
                      f"{d['fit']['n_err']:.2f}")
        vv = np.geomspace(d["fit"]["v_min"], d["fit"]["v_max"], 50)
        ax.plot(vv, inc.law_at(d["fit"], vv), "--", lw=0.9, color=colour[name])
    for name, d in law["slope"].items():
        v, mu = d["v"], d["mu"]
        if not len(v):
            continue
        ax.errorbar(v, mu, xerr=d["v_err"], fmt="o", ms=6, capsize=2, color=colour[name],
                    mec="k", mew=0.5, label=f"{name}: steady slope runs, tan θ at v̄, n = "
                                            f"{d['fit']['n']:.2f} ± {d['fit']['n_err']:.2f}")
        vv = np.geomspace(v.min(), v.max(), 50)
        ax.plot(vv, inc.law_at(d["fit"], vv), "-", lw=1.2, color=colour[name])
        vmin, vmax = min(vmin, v.min()), max(vmax, v.max())
        mus.append(mu)
    if vmax > 0:
        v0 = math.sqrt(vmin * vmax)
        mu0 = float(np.median(np.concatenate(mus)))
        vv = np.geomspace(vmin, vmax, 20)
        for n, style, lab in ((0, ":", "Coulomb (constant)"), (1, "-.", r"viscous ($\propto v$)"),
                              (2, (0, (6, 2, 1, 2, 1, 2)), r"inertial ($\propto v^2$)")):
            ax.plot(vv, mu0 * (vv / v0) ** n, linestyle=style, color="0.35", lw=0.9, label=lab)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"speed: $\bar v$ of a steady slope run, or a pitch's mean speed (m/s)")
    ax.set_ylabel(r"$\mu_{eff}$ = tan θ (slope) or energy lost per distance / (m g) (level)")
    ax.set_title("Friction of asperity collisions: fitted power laws $\\mu = c\\,v^n$")
    ax.legend(fontsize=6.5, loc="lower right")
    return fig


@summary_figure("incline_phase", "Incline: regime map slope x size ratio R/r with theta_T, theta_acc "
                         "(each cell from every v0)")
def fig_phase(inputs):
    summ, _ = _parts(inputs)
    ph = inc.phase_table(summ)
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    ratios = sorted({r["ratio"] for r in ph["cells"]})
    slopes = sorted({r["slope"] for r in ph["cells"]})
    v0s = sorted({r["v0"] for r in ph["cells"]})
    n = len(v0s)
    for r in ph["cells"]:
        i, j, k = ratios.index(r["ratio"]), slopes.index(r["slope"]), v0s.index(r["v0"])
        ax.add_patch(plt.Rectangle((j - 0.45 + 0.9 * k / n, i - 0.45), 0.9 / n, 0.9,
                                   color=REGIME_COLOURS[r["regime"]], ec="white", lw=0.4))
    # boundaries: the left edge of the first steady-or-accelerating (θ_T) and of the first
    # accelerating (θ_acc) cell of each row, per v0 (a staircase; the v0 are offset a little)
    for k, v0 in enumerate(v0s):
        for key, style in (("theta_T", "-"), ("theta_acc", "--")):
            colour = "k" if k == 0 else "0.5"
            for row in ph["boundaries"]:
                t = row[key].get(v0, math.nan)
                if math.isfinite(t):
                    y = ratios.index(row["ratio"])
                    x = slopes.index(t) - 0.5 + 0.06 * (k - 0.5 * (n - 1))
                    ax.plot([x, x], [y - 0.48, y + 0.48], style, color=colour, lw=2.0)
            ax.plot([], [], style, color=colour, lw=2.0,
                    label=f"{key.replace('theta_', 'θ_')} (v0 = {v0:g} m/s)")
    geo = [math.degrees(math.asin(1.0 / (1.0 + q))) for q in ratios]
    ax.plot(np.interp(geo, slopes, np.arange(len(slopes))), range(len(ratios)), ":",
            color="0.3", label="troughs vanish: asin(1/(1+R/r))")
    ax.set_xticks(range(len(slopes)))
    ax.set_xticklabels([f"{s:g}" for s in slopes])
    ax.set_yticks(range(len(ratios)))
    ax.set_yticklabels([f"{q:g}" for q in ratios])
    ax.set_xlim(-0.6, len(slopes) - 0.4)
    ax.set_ylim(-0.6, len(ratios) - 0.4)
    ax.set_xlabel(r"slope $\theta$ (°) (each cell split by $v_0$: "
                  + ", ".join(f"{v:g}" for v in v0s) + " m/s, left to right)")
    ax.set_ylabel("size ratio R/r (body / base radius)")
    ax.grid(False)
    ax.set_title("Regime map (DEM): coexistence where a cell has two colours")
    leg = ax.legend(fontsize=7, loc="upper right")
    ax.add_artist(leg)
    _legend_regimes(ax, loc="lower left")
    return fig


@summary_figure("incline_trapping", "Incline: distance before rest vs slope and v0, with the fit of "
                            "L* = r exp[A (R/r)^3 sin^2 theta]")
def fig_trapping(inputs):
    summ, _ = _parts(inputs)
    tr = inc.trapping_table(summ)
    fig, ax = plt.subplots(figsize=(7.0, 4.8))
    for (dm, v0), pts in sorted(tr["series"].items()):
        th, L = pts
        ax.plot(th, L, "o-" if dm == "reduced" else "s--", ms=4, lw=0.8,
                label=f"{dm}, v0 = {v0:g} m/s")
    f = tr["fit"]
    if math.isfinite(f["A"]):
        th = np.linspace(0, max(max(p[0]) for p in tr["series"].values()), 50)
        ax.plot(th, tr["r"] * np.exp(f["A"] * tr["ratio"] ** 3 * np.sin(np.radians(th)) ** 2),
                "k:", label=f"L* = r exp[A (R/r)³ sin²θ], A = {f['A']:.3g} ± {f['A_err']:.2g} "
                            f"(R² = {f['r2']:.2f})")
    ax.set_yscale("log")
    ax.set_xlabel(r"slope $\theta$ (°)")
    ax.set_ylabel("distance travelled before rest $S_{stop}$ (m)")
    ax.set_title("Trapping below the steady range (validation row, β = 0.9)")
    ax.legend(fontsize=6.5)
    return fig


@summary_figure("incline_random", "Incline: v-bar on seeded random rows vs the uniform row of the same "
                          "mean pitch")
def fig_random(inputs):
    summ, _ = _parts(inputs)
    rnd = inc.random_table(summ)
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    v = rnd["v_mixed"]
    if len(v):
        ax.hist(v, bins=min(20, max(5, len(v) // 3)), color="0.6", label=(
            f"{len(v)} steady of {rnd['n_mixed']} random rows: mean {np.mean(v):.4f} m/s, "
            f"sd {np.std(v, ddof=1) if len(v) > 1 else 0:.2g}"))
    if math.isfinite(rnd["v_uniform"]):
        ax.axvline(rnd["v_uniform"], color="k", lw=1.5,
                   label=f"uniform row, same mean pitch: {rnd['v_uniform']:.4f} m/s")
    ax.set_xlabel(r"mean velocity $\bar v$ (m/s)")
    ax.set_ylabel("rows")
    counts = ", ".join(f"{k} {n}" for k, n in rnd["regimes"].items() if n)
    ax.set_title(f"Random spacing at θ = {rnd['slope']:g}° ({counts})")
    ax.legend(fontsize=7)
    return fig
