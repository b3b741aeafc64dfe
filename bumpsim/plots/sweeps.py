"""Sweep figures: Figs. 12–14 (gap sweep) and the convention study (SPEC §2)."""
from __future__ import annotations

import numpy as np

from .common import colours, summary_figure, plt, split


def _gap_summary(inputs):
    _, sums = split(inputs)
    if not sums:
        raise ValueError("gap figures need the gap_sweep summary")
    return sums[0][1]


def _gap_plot(inputs, xname, xlabel, title, scale=1.0):
    g = _gap_summary(inputs)
    r = g["surface_radius"].values.astype(float)
    eta = g["gap_ratio"].values.astype(float)
    S = g["S_stop"].values
    x = g[xname].values * scale
    fig, ax = plt.subplots(figsize=(7.0, 4.5))
    radii = np.unique(r)
    for c, rr, mk in zip(colours(len(radii)), radii, "osD^v<>p"):
        m = np.isclose(r, rr)
        o = np.argsort(eta[m])
        ax.plot(x[m][o], S[m][o], "-" + mk, color=c, ms=5, lw=0.8,
                label=r"$\bar r$" + f" = {rr:g} m")
        for xi, si, ei in zip(x[m][o][::5], S[m][o][::5], eta[m][o][::5]):
            ax.annotate(f"η={ei:g}", (xi, si), textcoords="offset points", xytext=(4, 3),
                        fontsize=7, color=c)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("final displacement $S_{stop}$ (m)")
    ax.set_title(title)
    ax.legend(title=r"base radius (η = 0 … 1)")
    return fig


@summary_figure("gap_ybar", "Fig. 12: S_stop vs mean surface height y-bar")
def fig_gap_ybar(inputs):
    return _gap_plot(inputs, "y_mean", r"average surface height $\bar y$ (mm)",
                     r"Fig. 12 — $S_{stop}$ vs $\bar y$ ($v_x^0$ = 1.0 m/s, $\beta_n$ = 0.9)",
                     scale=1e3)


@summary_figure("gap_var", "Fig. 13: S_stop vs surface-height variance Var(y)")
def fig_gap_var(inputs):
    return _gap_plot(inputs, "y_var", r"surface-height variance Var(y) (mm$^2$)",
                     r"Fig. 13 — $S_{stop}$ vs Var(y) ($v_x^0$ = 1.0 m/s, $\beta_n$ = 0.9)",
                     scale=1e6)


@summary_figure("gap_angle", "Fig. 14: S_stop vs collision angle gamma^c (eq. 44, SPEC §4)")
def fig_gap_angle(inputs):
    fig = _gap_plot(inputs, "gamma_c_uniform",
                    r"collision angle $\gamma^c = \pi - \arccos(\bar r(1+0.5\eta)/(r+\bar r))$ (°)",
                    r"Fig. 14 — $S_{stop}$ vs $\gamma^c$ (larger $\gamma^c$ = more head-on; the "
                    r"paper's text uses $\pi-\gamma^c$)", scale=180.0 / np.pi)
    return fig


@summary_figure("conventions", "S_stop vs beta for reduced/body x full/no_tension DEM beside the rigid "
        "model, at each v0 (SPEC §2)")
def fig_conventions(inputs):
    _, sums = split(inputs)
    cv = sums[0][1]
    v0s = np.unique(cv["v0"].values.astype(float))
    fig, axes = plt.subplots(1, len(v0s), figsize=(4.2 * len(v0s), 4.2), squeeze=False,
                             sharey=False)
    method = cv["method"].values.astype(str)
    dm = cv["damping_mass"].values.astype(str)
    dp = cv["dashpot"].values.astype(str)
    rest = cv["restitution"].values.astype(str)
    beta = cv["beta"].values.astype(float)
    v = cv["v0"].values.astype(float)
    S = cv["S_stop"].values
    styles = {("reduced", "full"): ("C0", "-o"), ("reduced", "no_tension"): ("C0", "--s"),
              ("body", "full"): ("C3", "-o"), ("body", "no_tension"): ("C3", "--s")}
    for ax, v0 in zip(axes[0], v0s):
        for (a, b), (c, st) in styles.items():
            m = np.isclose(v, v0) & (method == "dem") & (dm == a) & (dp == b)
            if m.any():
                o = np.argsort(beta[m])
                ax.plot(beta[m][o], S[m][o], st, color=c, ms=4, lw=1,
                        label=f"DEM m_c {a}, dashpot {b}")
        for r_, st in (("kawaguchi", "k-^"), ("matched", "k:v")):
            m = np.isclose(v, v0) & (method != "dem") & (rest == r_)
            if m.any():
                o = np.argsort(beta[m])
                ax.plot(beta[m][o], S[m][o], st, ms=4, lw=1.2,
                        label=f"rigid ({method[m][0]}), e {r_}")
        ax.set_title(r"$v_x^0$" + f" = {v0:g} m/s")
        ax.set_xlabel(r"damping ratio $\beta_n$")
        ax.set_ylabel("final displacement $S_{stop}$ (m)")
    axes[0, -1].legend()
    fig.suptitle("Dashpot conventions: travel distance vs damping (uniform row, "
                 r"$r_j$ = 0.05 m, r = 0.3 m)")
    return fig
