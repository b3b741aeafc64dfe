"""Friction figures (issue 13, SPEC §9.2): the validation scene at several Coulomb μ — travel,
spin, the dissipation split between the dashpots (E_beta) and slip (E_mu), and how much of the
travel the disc rolls or slides (docs/friction.md)."""
from __future__ import annotations

import numpy as np

from .common import colours, figure, plt, scene_of, split


def _slope(ds) -> float:
    return float(scene_of(ds)["surface"].get("slope", 0.0) or 0.0)


def _by_mu(inputs, incline=False):
    """(μ, path, Dataset) of the level runs (or, ``incline``, the runs on a slope), by μ."""
    runs, _ = split(inputs)
    out = [(float(scene_of(ds)["contact"].get("friction", 0.0)), p, ds) for p, ds in runs
           if (_slope(ds) != 0.0) == incline]
    return sorted(out, key=lambda r: r[0])


def _setting(ds) -> str:
    c = scene_of(ds)["contact"]
    v0 = float(ds["vx"].values[0])
    return (rf"$v_0$ = {v0:g} m/s, $\beta$ = {c['damping']:g}, "
            rf"$\beta_s$ = {c.get('shear_damping', 0.0):g}")


@figure("friction_vx", "friction: v_x and the rolling speed -r omega vs S for each mu")
def fig_friction_vx(inputs):
    runs = _by_mu(inputs)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6.4), sharex=True)
    for (mu, _p, ds), col in zip(runs, colours(len(runs))):
        r = float(ds.attrs["body_radius"])
        label = rf"$\mu$ = {mu:g} (stop {ds.attrs['S_stop']:.3g} m)"
        a1.plot(ds["S"], ds["vx"], color=col, lw=0.9, label=label)
        a2.plot(ds["S"], -r * ds["omega"], color=col, lw=0.9, label=rf"$\mu$ = {mu:g}")
    a1.set_ylabel(r"$v_x$ (m/s)")
    a2.set_ylabel(r"$-r\,\omega$ (m/s)")
    a2.set_xlabel("distance S (m)")
    if runs:
        a1.set_title("Coulomb friction on the validation scene — " + _setting(runs[0][2]))
    a2.text(0.01, 0.03, r"rolling without slip on a crest: $v_t = v\cdot t - r\omega = 0$; "
            r"$\mu = 0$: no spin", transform=a2.transAxes, fontsize=8)
    a1.legend()
    return fig


@figure("friction_budget", "friction: E_beta and E_mu vs S, the dissipation split and the "
        "rolling/sliding/flight shares of the travel for each mu")
def fig_friction_budget(inputs):
    from ..experiments.metrics import friction_metrics

    runs = _by_mu(inputs)
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.3), gridspec_kw={"width_ratios": [1.6, 1, 1]})
    a1, a2, a3 = axes
    mus, split_rows, shares = [], [], []
    for (mu, _p, ds), col in zip(runs, colours(len(runs))):
        a1.plot(ds["S"], ds["E_beta"], color=col, lw=1.0, label=rf"$E_\beta$, $\mu$ = {mu:g}")
        if "E_mu" in ds.variables:
            a1.plot(ds["S"], ds["E_mu"], color=col, lw=1.0, ls="--",
                    label=rf"$E_\mu$, $\mu$ = {mu:g}")
        m = friction_metrics(ds)
        mus.append(mu)
        split_rows.append((float(ds["E_beta"].values[-1]), m["E_mu"], m["E_shear"],
                           float(ds.attrs["S_stop"])))
        shares.append((m.get("rolling_share_travel", np.nan),
                       m.get("sliding_share_travel", np.nan)))
    a1.set_xlabel("distance S (m)")
    a1.set_ylabel("cumulative energy (J)")
    a1.set_title(r"dissipation: dashpots $E_\beta$ (solid), slip $E_\mu$ (dashed)")
    a1.legend(ncol=2, fontsize=7)
    x = np.arange(len(mus))
    eb = np.array([r[0] for r in split_rows])
    em = np.array([r[1] for r in split_rows])
    es = np.array([r[2] for r in split_rows])
    a2.bar(x, eb, color="tab:red", label=r"$E_\beta$ (dashpots)")
    a2.bar(x, em, bottom=eb, color="tab:purple", label=r"$E_\mu$ (slip)")
    a2.bar(x, es, bottom=eb + em, color="tab:brown", label=r"$E_{shear}$ (shear springs)")
    top = max([r[0] + r[1] + max(r[2], 0.0) for r in split_rows] or [1.0])
    for xi, r in zip(x, split_rows):
        a2.text(xi, 0.5 * r[0], f"stop\n{r[3]:.3g} m", ha="center", va="center",
                fontsize=8, color="white")
    a2.set_ylim(0, 1.25 * top)
    a2.set_xticks(x, [f"{m:g}" for m in mus])
    a2.set_xlabel(r"$\mu$")
    a2.set_ylabel("energy at the end (J)")
    a2.set_title("where the energy went")
    a2.legend(fontsize=7, loc="upper left", ncol=1)
    roll = np.array([s[0] for s in shares])
    slide = np.array([s[1] for s in shares])
    fly = 1.0 - roll - slide
    ok = np.isfinite(roll)
    a3.bar(x[ok], roll[ok], color="tab:green", label="rolling (no contact slides)")
    a3.bar(x[ok], slide[ok], bottom=roll[ok], color="tab:orange", label="sliding")
    a3.bar(x[ok], fly[ok], bottom=roll[ok] + slide[ok], color="tab:gray", label="flight")
    for xi in x[~ok]:
        a3.text(xi, 0.5, "frictionless:\nevery contact\nslides", ha="center", va="center",
                fontsize=7)
    a3.set_xlim(-0.6, len(x) - 0.4)
    a3.set_xticks(x, [f"{m:g}" for m in mus])
    a3.set_ylim(0, 1.3)
    a3.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
    a3.set_xlabel(r"$\mu$")
    a3.set_ylabel("share of the travel time")
    a3.set_title("travel (to the last primary collision)")
    a3.legend(fontsize=7, loc="upper right", ncol=3)
    if runs:
        fig.suptitle("Coulomb friction on the validation scene — " + _setting(runs[0][2]),
                     fontsize=10)
    return fig


@figure("friction_incline", "friction on an incline: v_x vs t and the pitch-synchronous steady "
        "v-bar for each mu (SPEC §9: does v-bar depend on mu?)")
def fig_friction_incline(inputs):
    from ..result import time_seconds

    runs = _by_mu(inputs, incline=True)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.3), gridspec_kw={"width_ratios": [1.7, 1]})
    mus, vb, err, regimes = [], [], [], []
    for (mu, _p, ds), col in zip(runs, colours(len(runs))):
        t = time_seconds(ds)
        a = ds.attrs
        a1.plot(t, ds["vx"], color=col, lw=0.5, alpha=0.8,
                label=rf"$\mu$ = {mu:g}: {a.get('regime', '?')}")
        v = float(a.get("v_bar", np.nan))
        if np.isfinite(v):
            a1.axhline(v, color=col, lw=1.2, ls="--")
        mus.append(mu)
        vb.append(v)
        err.append(float(a.get("v_bar_error", np.nan)))
        regimes.append(str(a.get("regime", "?")))
    a1.set_xlabel("time t (s)")
    a1.set_ylabel(r"$v_x$ (m/s)")
    a1.set_title(r"$v_x$ and the pitch-synchronous $\bar v$ (dashed)")
    a1.legend(fontsize=7)
    mus, vb, err = np.array(mus), np.array(vb), np.array(err)
    ok = np.isfinite(vb)
    a2.errorbar(mus[ok], vb[ok], yerr=np.nan_to_num(err[ok]), fmt="o-", color="k", capsize=3)
    if ok.sum() >= 2:
        mean = float(np.mean(vb[ok]))
        spread = float((vb[ok].max() - vb[ok].min()) / mean)
        a2.axhspan(0.99 * mean, 1.01 * mean, color="tab:blue", alpha=0.15, label="mean ± 1 %")
        a2.set_title(rf"steady $\bar v$: spread {100 * spread:.2g} % over $\mu$")
        a2.legend(fontsize=7)
    for m, r, v in zip(mus, regimes, vb):
        if not np.isfinite(v):
            a2.text(m, 0.0, r, rotation=90, fontsize=7, ha="center", va="bottom")
    a2.set_xlabel(r"$\mu$")
    a2.set_ylabel(r"$\bar v$ (m/s)")
    if runs:
        sc = scene_of(runs[0][2])
        c = sc["contact"]
        fig.suptitle(rf"incline {_slope(runs[0][2]):g}°, $v_0$ = {float(runs[0][2]['vx'][0]):g} "
                     rf"m/s, $\beta$ = {c['damping']:g} ({c['damping_mass']} mass), "
                     rf"$\beta_s$ = {c.get('shear_damping', 0.0):g}", fontsize=10)
    return fig
