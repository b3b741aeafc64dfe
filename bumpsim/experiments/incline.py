"""The incline experiments (SPEC §9, issue 12.3): friction law, independence, trapping, phase
diagram and random spacing, computed from sweep summaries. No physics here beyond the
definitions of the measured quantities; every number comes from the result files.

Definitions (docs/incline.md):

- **μ_eff of a steady run** = tan θ at its v̄ (SPEC §9.1).
- **μ_eff(v) of any run, per pitch**: between successive primary collisions k, k+1,
  ``μ = −(E_m,k+1 − E_m,k) / (m |g_y| |x_k+1 − x_k|)`` at the pitch speed
  ``v = |x_k+1 − x_k| / (t_k+1 − t_k)`` (:func:`bumpsim.experiments.metrics.pitch_friction`, the
  summaries' ``pitch_v``, ``pitch_mu``); ``E_m = E_k + E_s + U`` with the tilted U, ``|g_y| = g
  cos θ`` the normal load per unit mass (on a level line: m g), so a steady slope gives tan θ
  on average and a level line its deceleration law.
- **power-law fit** ``μ = c v^n``: ordinary least squares of ln μ on ln v; the standard error of
  n from the residuals.
- **trapping distance** = S_stop of a trapped run; the form ``L* = r exp[A (R/r)³ sin²θ]``
  (Henrique et al. 1998, for a 3D ball) is fitted as ``ln(L/r) = A (R/r)³ sin²θ`` (the form
  as written, through the origin) and with a free intercept per v0.
- **phase boundaries** per size ratio and per v0: θ_T = the smallest slope of the map at which
  the run is steady or accelerating (undetermined runs do not count), θ_acc = the smallest slope
  at which it accelerates; where the v0 differ at one slope, the regimes coexist.
"""
from __future__ import annotations

import math

import numpy as np


def power_law_fit(v, mu) -> dict:
    """Fit ``μ = c vⁿ`` by least squares in log–log (positive pairs only): ``n``, its standard
    error ``n_err``, ``c``, the residual standard deviation of ln μ, the number of points and the
    speed range."""
    v, mu = np.asarray(v, dtype=np.float64), np.asarray(mu, dtype=np.float64)
    ok = np.isfinite(v) & np.isfinite(mu) & (v > 0) & (mu > 0)
    v, mu = v[ok], mu[ok]
    out = {"n": math.nan, "n_err": math.nan, "c": math.nan, "resid_sd": math.nan,
           "points": int(len(v)), "v_min": math.nan, "v_max": math.nan}
    if len(v) < 3:
        return out
    lx, ly = np.log(v), np.log(mu)
    A = np.vstack([lx, np.ones_like(lx)]).T
    (n, lc), *_ = np.linalg.lstsq(A, ly, rcond=None)
    resid = ly - (n * lx + lc)
    s2 = float(np.sum(resid ** 2)) / (len(v) - 2)
    sxx = float(np.sum((lx - lx.mean()) ** 2))
    out.update(n=float(n), n_err=math.sqrt(s2 / sxx) if sxx > 0 else math.nan,
               c=float(math.exp(lc)), resid_sd=math.sqrt(s2), v_min=float(v.min()),
               v_max=float(v.max()))
    return out


def law_at(fit: dict, v):
    """``c vⁿ`` of a :func:`power_law_fit` result."""
    return fit["c"] * np.asarray(v, dtype=np.float64) ** fit["n"]


def nearest_classic_law(fit: dict) -> str:
    """Which classic friction law the fitted exponent is nearest: Coulomb (n = 0), viscous (1)
    or inertial (2)."""
    if not math.isfinite(fit["n"]):
        return "n/a"
    names = {0: "Coulomb", 1: "viscous", 2: "inertial"}
    return names[min(names, key=lambda k: abs(fit["n"] - k))]


def trapping_fit(L, theta_deg, ratio, r, v0=None) -> dict:
    """Fit the trapping distances ``L`` (m) of trapped runs at slopes ``theta_deg`` > 0, size
    ratios ``ratio`` = R/r and base radii ``r`` (m) to ``ln(L/r) = A (R/r)³ sin²θ`` (through the
    origin, the form as written) and ``ln(L/r) = c_v0 + A' (R/r)³ sin²θ`` (free intercept per
    v0). Returns A, A_err, its R² (of ln(L/r)), and A', A'_err, R² of the second fit."""
    L, th, q, r = (np.asarray(a, dtype=np.float64) for a in (L, theta_deg, ratio, r))
    v0 = np.zeros_like(L) if v0 is None else np.asarray(v0, dtype=np.float64)
    ok = np.isfinite(L) & (L > 0) & (th > 0)
    L, th, q, r, v0 = L[ok], th[ok], q[ok], r[ok], v0[ok]
    out = {"points": int(len(L)), "A": math.nan, "A_err": math.nan, "r2": math.nan,
           "A_free": math.nan, "A_free_err": math.nan, "r2_free": math.nan,
           "intercepts": {}}
    if len(L) < 3:
        return out
    xv = q ** 3 * np.sin(np.radians(th)) ** 2
    y = np.log(L / r)
    sst = float(np.sum((y - y.mean()) ** 2))
    A = float(np.sum(xv * y) / np.sum(xv * xv))
    res = y - A * xv
    s2 = float(np.sum(res ** 2)) / (len(y) - 1)
    out.update(A=A, A_err=math.sqrt(s2 / float(np.sum(xv * xv))),
               r2=1.0 - float(np.sum(res ** 2)) / sst if sst > 0 else math.nan)
    groups = np.unique(v0)
    cols = [xv] + [(v0 == g).astype(float) for g in groups]
    M = np.vstack(cols).T
    if len(y) > M.shape[1]:
        coef, *_ = np.linalg.lstsq(M, y, rcond=None)
        res2 = y - M @ coef
        s2b = float(np.sum(res2 ** 2)) / (len(y) - M.shape[1])
        cov = s2b * np.linalg.pinv(M.T @ M)
        out.update(A_free=float(coef[0]), A_free_err=math.sqrt(float(cov[0, 0])),
                   r2_free=1.0 - float(np.sum(res2 ** 2)) / sst if sst > 0 else math.nan,
                   intercepts={float(g): float(c) for g, c in zip(groups, coef[1:])})
    return out


def phase_boundaries(ratio, theta_deg, v0, regime) -> list[dict]:
    """θ_T and θ_acc per size ratio and v0 (module doc), and the slopes where the starts
    disagree on a definite regime (coexistence; ``undetermined`` runs do not count).
    ``regime``: names of :data:`bumpsim.regimes.REGIMES` per run."""
    ratio, th, v0 = (np.asarray(a, dtype=np.float64) for a in (ratio, theta_deg, v0))
    regime = np.asarray(regime).astype(str)
    rows = []
    for q in np.unique(ratio):
        mq = np.isclose(ratio, q)
        starts = np.unique(v0[mq])
        row = {"ratio": float(q), "theta_T": {}, "theta_acc": {}, "coexist": []}
        for s in starts:
            m = mq & np.isclose(v0, s)
            o = np.argsort(th[m])
            ts, rs = th[m][o], regime[m][o]
            free = ts[(rs == "steady") | (rs == "accelerating")]
            acc = ts[rs == "accelerating"]
            row["theta_T"][float(s)] = float(free.min()) if len(free) else math.nan
            row["theta_acc"][float(s)] = float(acc.min()) if len(acc) else math.nan
        for t_ in np.unique(th[mq]):
            rs = set(regime[mq & np.isclose(th, t_)]) - {"undetermined"}
            if len(rs) > 1:
                row["coexist"].append((float(t_), "/".join(sorted(rs))))
        rows.append(row)
    return rows


def relative_spread(values) -> float:
    """(max − min) / mean of the finite values (NaN with fewer than two)."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if len(v) < 2 or v.mean() == 0:
        return math.nan
    return float((v.max() - v.min()) / abs(v.mean()))


# ------------------------------------------------------------------ tables from the summary
def _names(ds):
    from ..regimes import REGIMES

    flags = {v: k for k, v in REGIMES.items()}
    return np.array([flags.get(int(f), "undetermined") for f in ds["regime"].values])


def _part(ds, prefix: str):
    b = ds["batch"].values.astype(str)
    return ds.isel(run=np.nonzero(np.char.startswith(b, prefix))[0])


def _series(ds) -> np.ndarray:
    """Series label of each run: the solver, with its damping-mass convention (DEM) or its
    restitution (event: ``matched`` to a convention, or ``kawaguchi``)."""
    m = ds["method"].values.astype(str)
    dm = ds["damping_mass"].values.astype(str)
    rest = ds["restitution"].values.astype(str)
    return np.array([f"DEM {b}" if a == "dem" else
                     (f"event (matched, {b})" if e == "matched" else f"event ({e})")
                     for a, b, e in zip(m, dm, rest)])


def series_names(rows) -> list:
    seen = []
    for r in rows:
        if r["series"] not in seen:
            seen.append(r["series"])
    return seen


def vbar_table(ds) -> list[dict]:
    """(a) v̄(θ) rows of the ``vbar`` batch: series, slope, regime, v̄, its error and μ_eff."""
    d = _part(ds, "vbar")
    reg, ser = _names(d), _series(d)
    rows = []
    for i in np.lexsort((d["slope"].values, ser)):
        rows.append({"series": str(ser[i]), "slope": float(d["slope"].values[i]),
                     "regime": str(reg[i]), "v_bar": float(d["v_bar"].values[i]),
                     "v_bar_error": float(d["v_bar_error"].values[i]),
                     "S_stop": float(d["S_stop"].values[i])})
    return rows


def friction_law(ds, horizontal=()) -> dict:
    """(b) The friction law per series: the steady slope points (tan θ at v̄) with their
    power-law fit, and the per-pitch law of the level runs at the same β (the θ = 0 runs of the
    ``vbar`` batch and the ``horizontal`` summaries: the Figs. 7–8 runs) with its fit."""
    d = _part(ds, "vbar")
    reg, ser = _names(d), _series(d)
    out = {"slope": {}, "horizontal": {}}
    for name in dict.fromkeys(ser):
        m = (ser == name) & (reg == "steady") & (d["slope"].values > 0)
        v = d["v_bar"].values[m]
        mu = np.tan(np.radians(d["slope"].values[m]))
        o = np.argsort(v)
        out["slope"][name] = {"v": v[o], "mu": mu[o], "v_err": d["v_bar_error"].values[m][o],
                              "slope": d["slope"].values[m][o], "fit": power_law_fit(v, mu)}
    beta = float(np.median(d["beta"].values)) if d.sizes["run"] else math.nan
    level = [(ds_, _series(ds_), ds_["slope"].values if "slope" in ds_ else
              np.zeros(ds_.sizes["run"])) for ds_ in [d, _part(ds, "level"), *horizontal]]
    for name in dict.fromkeys([*ser] + [n for _, s_, _ in level for n in s_]):
        vs, mus, src = [], [], []
        for ds_, s_, th in level:
            same_beta = np.isclose(ds_["beta"].values.astype(float), beta)
            for i in np.nonzero((s_ == name) & (th == 0) & same_beta)[0]:
                v, mu = ds_["pitch_v"].values[i], ds_["pitch_mu"].values[i]
                ok = np.isfinite(v) & np.isfinite(mu)
                vs.append(v[ok])
                mus.append(mu[ok])
                src.append(str(ds_["case"].values[i]))
        if not vs:
            continue
        v, mu = np.concatenate(vs), np.concatenate(mus)
        out["horizontal"][name] = {"v": v, "mu": mu, "runs": src, "fit": power_law_fit(v, mu)}
    # the two laws in their common speed range: the level points there fitted alone, and the
    # level fit evaluated at each steady v̄ over tan θ
    for name, sl in out["slope"].items():
        h = out["horizontal"].get(name)
        if h is None or not math.isfinite(h["fit"]["n"]) or not len(sl["v"]):
            continue
        lo, hi = max(sl["v"].min(), h["fit"]["v_min"]), min(sl["v"].max(), h["fit"]["v_max"])
        inside = (sl["v"] >= lo) & (sl["v"] <= hi)
        sl["overlap"] = inside
        sl["common_range"] = (lo, hi)
        m = (h["v"] >= lo) & (h["v"] <= hi)
        h["fit_common"] = power_law_fit(h["v"][m], h["mu"][m])
        sl["fit_common"] = power_law_fit(sl["v"][inside], sl["mu"][inside])
        sl["horizontal_over_slope"] = law_at(h["fit_common"], sl["v"]) / sl["mu"]
    return out


def independence_table(ds) -> list[dict]:
    """(c) v̄ of the ``independence`` batch per slope: spread over v0 at fixed material, over
    the material (β × convention) at fixed v0, and over everything."""
    d = _part(ds, "independence")
    reg = _names(d)
    rows = []
    for th in np.unique(d["slope"].values):
        m = d["slope"].values == th
        v, b, dm, v0 = (d["v_bar"].values[m], d["beta"].values[m],
                        d["damping_mass"].values[m].astype(str), d["v0"].values[m])
        r_ = reg[m]
        steady = r_ == "steady"
        per_material = []
        for key in sorted(set(zip(b, dm))):
            mm = (b == key[0]) & (dm == key[1])
            per_material.append({"beta": float(key[0]), "damping_mass": key[1],
                                 "v_bar": {float(s): float(x) for s, x in zip(v0[mm], v[mm])},
                                 "regimes": {float(s): str(g) for s, g in zip(v0[mm], r_[mm])},
                                 "spread_v0": relative_spread(v[mm & steady])})
        per_start = []
        for s in sorted(set(v0)):
            ms = v0 == s
            per_start.append({"v0": float(s), "spread_material": relative_spread(v[ms & steady])})
        rows.append({"slope": float(th), "materials": per_material, "starts": per_start,
                     "spread_all": relative_spread(v[steady]),
                     "n_steady": int(steady.sum()), "n": int(m.sum())})
    return rows


def trapping_table(ds) -> dict:
    """(d) trapped runs of the ``trapping`` batch: S_stop against θ per (convention, v0) and the
    fits of :func:`trapping_fit` (validation row: R/r = 6)."""
    d = _part(ds, "trapping")
    reg = _names(d)
    trapped = reg == "trapped"
    ratio = d["body_radius"].values / d["surface_radius"].values
    series = {}
    for dm in np.unique(d["damping_mass"].values.astype(str)):
        for v0 in np.unique(d["v0"].values):
            m = trapped & (d["damping_mass"].values.astype(str) == dm) & (d["v0"].values == v0)
            o = np.argsort(d["slope"].values[m])
            series[(str(dm), float(v0))] = (d["slope"].values[m][o], d["S_stop"].values[m][o])
    fit = trapping_fit(d["S_stop"].values[trapped], d["slope"].values[trapped],
                       ratio[trapped], d["surface_radius"].values[trapped],
                       d["v0"].values[trapped])
    # the phase-diagram runs add size ratios (trapped cells there)
    p = _part(ds, "phase")
    fit_all = None
    if p.sizes["run"]:
        tp = _names(p) == "trapped"
        q = p["body_radius"].values / p["surface_radius"].values
        fit_all = trapping_fit(p["S_stop"].values[tp], p["slope"].values[tp], q[tp],
                               p["surface_radius"].values[tp], p["v0"].values[tp])
    return {"series": series, "fit": fit, "fit_phase": fit_all,
            "ratio": float(np.median(ratio)) if len(ratio) else math.nan,
            "r": float(np.median(d["surface_radius"].values)) if d.sizes["run"] else math.nan,
            "untrapped": int((~trapped).sum())}


def phase_table(ds) -> dict:
    """(e) every cell of the ``phase`` batch and the boundaries per size ratio and v0."""
    p = _part(ds, "phase")
    reg = _names(p)
    ratio = p["body_radius"].values / p["surface_radius"].values
    cells = [{"ratio": float(q), "slope": float(t), "v0": float(v), "regime": str(g),
              "v_bar": float(vb)}
             for q, t, v, g, vb in zip(ratio, p["slope"].values, p["v0"].values, reg,
                                       p["v_bar"].values)]
    return {"cells": cells,
            "boundaries": phase_boundaries(ratio, p["slope"].values, p["v0"].values, reg)}


def random_table(ds) -> dict:
    """(f) v̄ of the seeded mixed rows against the uniform row of the same mean pitch."""
    d = _part(ds, "random")
    reg = _names(d)
    kind = d["surface_kind"].values.astype(str)
    mixed, uni = kind == "mixed", kind == "uniform"
    v_mixed = d["v_bar"].values[mixed & (reg == "steady")]
    v_uni = d["v_bar"].values[uni & (reg == "steady")]
    return {"slope": float(d["slope"].values[0]) if d.sizes["run"] else math.nan,
            "n_mixed": int(mixed.sum()), "v_mixed": v_mixed,
            "v_uniform": float(v_uni[0]) if len(v_uni) else math.nan,
            "regimes": {k: int(np.sum(mixed & (reg == k))) for k in
                        ("steady", "trapped", "accelerating", "undetermined")}}


# ---------------------------------------------------------------------------------- report
def _f(x, digits=4):
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def _pm(x, e, digits=3):
    if not np.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g} ± {e:.2g}" if np.isfinite(e) else f"{x:.{digits}g}"


_LETTER = {"trapped": "T", "steady": "S", "accelerating": "A", "undetermined": "U"}


def report(ds, horizontal=()) -> tuple:
    """The incline tables (docs/incline.md): ``(markdown, xarray.Dataset)``."""
    import xarray as xr

    lines = ["# Inclined lines: regimes, friction law, phase diagram (SPEC §9, issue 12)", "",
             "Generated by `bumpsim incline-report` from the incline summary; every number is "
             "computed from the result files. Definitions: docs/incline.md. v̄ is measured "
             "pitch-synchronously on the second half of each run; ± is its standard error from "
             "the window scatter. Regimes: T trapped, S steady, A accelerating, U undetermined.",
             ""]
    data, attrs = {}, {}
    # (a) ------------------------------------------------------------------------------
    rows = vbar_table(ds)
    series = series_names(rows)
    slopes = sorted({r["slope"] for r in rows})
    lines += ["## (a) v̄(θ) on the validation row", "",
              "| θ (°) | " + " | ".join(series) + " |", "|---" * (len(series) + 1) + "|"]
    grid = {(r["series"], r["slope"]): r for r in rows}
    vb = np.full((len(series), len(slopes)), np.nan)
    ve = np.full_like(vb, np.nan)
    rg = np.zeros(vb.shape, dtype=np.int8)
    from ..regimes import REGIMES

    for j, th in enumerate(slopes):
        cells = []
        for i, s in enumerate(series):
            r = grid.get((s, th))
            if r is None:
                cells.append("—")
                continue
            vb[i, j], ve[i, j], rg[i, j] = r["v_bar"], r["v_bar_error"], REGIMES[r["regime"]]
            if r["regime"] == "steady":
                cells.append(f"S {_pm(r['v_bar'], r['v_bar_error'], 4)}")
            elif r["regime"] == "trapped":
                cells.append(f"T (S_stop {_f(r['S_stop'], 3)} m)")
            else:
                cells.append(_LETTER[r["regime"]])
        lines.append(f"| {th:g} | " + " | ".join(cells) + " |")
    lines.append("")
    data["v_bar"] = (("series", "slope"), vb, {"units": "m s-1", "long_name": "mean velocity"})
    data["v_bar_error"] = (("series", "slope"), ve, {"units": "m s-1",
                                                     "long_name": "standard error of v_bar"})
    data["regime"] = (("series", "slope"), rg, {
        "long_name": "regime", "flag_values": np.array(list(REGIMES.values()), dtype=np.int8),
        "flag_meanings": " ".join(REGIMES)})
    coords = {"series": ("series", np.array(series, dtype=object)),
              "slope": ("slope", np.array(slopes), {"units": "degree"})}
    # (b) ------------------------------------------------------------------------------
    law = friction_law(ds, horizontal)
    lines += ["## (b) The friction law μ = c vⁿ", "",
              "Slope runs: μ_eff = tan θ at the steady v̄. Level runs: energy lost per pitch over "
              "m g × pitch, at the pitch's mean speed (Figs. 7–8 runs and the θ = 0 runs). Classic "
              "laws: Coulomb n = 0, viscous n = 1, inertial n = 2.", "",
              "Both fitted over their whole speed range, then over the speed range they have in "
              "common (the comparison that says whether they agree: one law or two).", "",
              "| series | slope runs: n | c | v̄ range (m/s) | points | level runs: n | c | "
              "v range (m/s) | pitches | nearest law (slope / level) | common range (m/s) | "
              "n slope / n level there | differ by | level law / tan θ at the slope points |",
              "|---" * 14 + "|"]
    fit_rows = []
    empty = {"fit": power_law_fit([], [])}
    law_series = list(dict.fromkeys([*series, *law["horizontal"]]))
    for name in law_series:
        sl = law["slope"].get(name, empty)
        h = law["horizontal"].get(name, empty)
        fs, fh = sl["fit"], h["fit"]
        cs, ch = sl.get("fit_common", empty["fit"]), h.get("fit_common", empty["fit"])
        diff = ((cs["n"] - ch["n"]) / math.hypot(cs["n_err"], ch["n_err"])
                if all(np.isfinite([cs["n"], ch["n"], cs["n_err"], ch["n_err"]])) else math.nan)
        ratio = sl.get("horizontal_over_slope")
        inside = sl.get("overlap")
        if ratio is not None and inside is not None and inside.any():
            rtxt = (f"{_f(np.median(ratio[inside]), 3)} (median of {int(inside.sum())}; "
                    f"{_f(ratio[inside].min(), 3)}–{_f(ratio[inside].max(), 3)})")
            lo, hi = sl["common_range"]
            rng = f"{_f(lo, 3)}–{_f(hi, 3)}"
        else:
            rtxt, rng = "no common speed range", "—"
        lines.append(
            f"| {name} | {_pm(fs['n'], fs['n_err'])} | {_f(fs['c'], 3)} | "
            f"{_f(fs['v_min'], 3)}–{_f(fs['v_max'], 3)} | {fs['points']} | "
            f"{_pm(fh['n'], fh['n_err'])} | {_f(fh['c'], 3)} | {_f(fh['v_min'], 3)}–"
            f"{_f(fh['v_max'], 3)} | {fh['points']} | {nearest_classic_law(fs)} / "
            f"{nearest_classic_law(fh)} | {rng} | {_pm(cs['n'], cs['n_err'])} / "
            f"{_pm(ch['n'], ch['n_err'])} | {_f(diff, 2)} σ | {rtxt} |")
        fit_rows.append([fs["n"], fs["n_err"], fs["c"], fh["n"], fh["n_err"], fh["c"]])
    lines.append("")
    fr = np.array(fit_rows, dtype=float).reshape(len(law_series), 2, 3)
    coords["law"] = ("law", np.array(["slope", "level"], dtype=object))
    coords["law_series"] = ("law_series", np.array(law_series, dtype=object))
    for key, k, long_name in (("fit_n", 0, "fitted exponent n of mu = c v^n"),
                              ("fit_n_err", 1, "standard error of n"),
                              ("fit_c", 2, "prefactor c of mu = c v^n (v in m/s)")):
        data[key] = (("law_series", "law"), fr[:, :, k], {"units": "1", "long_name": long_name})
    # (c) ------------------------------------------------------------------------------
    ind = independence_table(ds)
    lines += ["## (c) Independence of the material and of the start", "",
              "Spread = (max − min)/mean of the steady v̄.", ""]
    for row in ind:
        v0s = sorted({s for m in row["materials"] for s in m["v_bar"]})
        lines += [f"θ = {row['slope']:g}°: {row['n_steady']} of {row['n']} runs steady; spread "
                  f"over everything {_f(100 * row['spread_all'], 3)} %.", "",
                  "| β | convention | " + " | ".join(f"v0 = {s:g}" for s in v0s)
                  + " | spread over v0 |", "|---" * (len(v0s) + 3) + "|"]
        for m in row["materials"]:
            cells = [(f"{m['v_bar'][s]:.4f}" if m["regimes"][s] == "steady"
                      else _LETTER[m["regimes"][s]]) if s in m["v_bar"] else "—" for s in v0s]
            lines.append(f"| {m['beta']:g} | {m['damping_mass']} | " + " | ".join(cells)
                         + f" | {_f(100 * m['spread_v0'], 3)} % |")
        lines.append("| spread over the material | | " + " | ".join(
            f"{_f(100 * s['spread_material'], 3)} %" for s in row["starts"]) + " | |")
        lines.append("")
    # (d) ------------------------------------------------------------------------------
    tr = trapping_table(ds)
    f = tr["fit"]
    lines += ["## (d) Trapping", "",
              f"Distance travelled before rest (S_stop, m) of the trapped runs on the validation "
              f"row (R/r = {_f(tr['ratio'], 3)}, r = {_f(tr['r'], 3)} m); "
              f"{tr['untrapped']} runs of the batch were not trapped.", ""]
    keys = sorted(tr["series"])
    th_all = sorted({float(t) for k in keys for t in tr["series"][k][0]})
    lines += ["| convention, v0 | " + " | ".join(f"θ = {t:g}°" for t in th_all) + " |",
              "|---" * (len(th_all) + 1) + "|"]
    for k in keys:
        th, L = tr["series"][k]
        val = {float(a): b for a, b in zip(th, L)}
        lines.append(f"| {k[0]}, {k[1]:g} | " + " | ".join(
            _f(val[t], 3) if t in val else "—" for t in th_all) + " |")
    lines += ["", f"Fit of ln(L/r) = A (R/r)³ sin²θ (the form as written, through the origin, "
                  f"θ > 0 only, {f['points']} runs): A = {_pm(f['A'], f['A_err'])}, R² = "
                  f"{_f(f['r2'], 2)}. With a free intercept per v0: A = "
                  f"{_pm(f['A_free'], f['A_free_err'])}, R² = {_f(f['r2_free'], 2)}, "
                  "intercepts ln(L0/r) = " + ", ".join(
                      f"{_f(c, 3)} (v0 = {v:g})" for v, c in f["intercepts"].items()) + "."]
    if tr["fit_phase"] is not None:
        g = tr["fit_phase"]
        lines += ["", f"Over the trapped cells of the phase diagram (all R/r, {g['points']} runs): "
                      f"A = {_pm(g['A'], g['A_err'])}, R² = {_f(g['r2'], 2)}; free intercepts: "
                      f"A = {_pm(g['A_free'], g['A_free_err'])}, R² = {_f(g['r2_free'], 2)}."]
        attrs.update(trapping_phase_A=g["A"], trapping_phase_A_err=g["A_err"],
                     trapping_phase_r2=g["r2"])
    lines.append("")
    attrs.update(trapping_A=f["A"], trapping_A_err=f["A_err"], trapping_r2=f["r2"],
                 trapping_A_free=f["A_free"], trapping_A_free_err=f["A_free_err"],
                 trapping_r2_free=f["r2_free"])
    # (e) ------------------------------------------------------------------------------
    ph = phase_table(ds)
    v0s = sorted({c["v0"] for c in ph["cells"]})
    lines += ["## (e) Phase diagram θ × R/r", "",
              "θ_T: the smallest slope of the map at which the run is steady or accelerating; "
              "θ_acc: the smallest at which it accelerates (per v0); θ_geo = asin(1/(1 + R/r)): above it "
              "the tilted profile has no trough left.", "",
              "| R/r | " + " | ".join(f"θ_T (v0 {v:g})" for v in v0s) + " | "
              + " | ".join(f"θ_acc (v0 {v:g})" for v in v0s)
              + " | θ_geo | coexistence (θ: regimes) |", "|---" * (2 * len(v0s) + 3) + "|"]
    tT = np.full((len(ph["boundaries"]), len(v0s)), np.nan)
    tA = np.full_like(tT, np.nan)
    for i, b in enumerate(ph["boundaries"]):
        for k, v in enumerate(v0s):
            tT[i, k] = b["theta_T"].get(v, math.nan)
            tA[i, k] = b["theta_acc"].get(v, math.nan)
        geo = math.degrees(math.asin(1.0 / (1.0 + b["ratio"])))
        co = "; ".join(f"{t:g}°: {g}" for t, g in b["coexist"]) or "none"
        lines.append(f"| {b['ratio']:g} | " + " | ".join(_f(x, 3) for x in tT[i]) + " | "
                     + " | ".join(_f(x, 3) for x in tA[i]) + f" | {geo:.3g} | {co} |")
    lines.append("")
    coords["ratio"] = ("ratio", np.array([b["ratio"] for b in ph["boundaries"]]),
                       {"units": "1", "long_name": "size ratio R/r"})
    coords["v0"] = ("v0", np.array(v0s), {"units": "m s-1"})
    data["theta_T"] = (("ratio", "v0"), tT, {"units": "degree", "long_name": "trapping angle"})
    data["theta_acc"] = (("ratio", "v0"), tA, {"units": "degree",
                                               "long_name": "onset of acceleration"})
    # (f) ------------------------------------------------------------------------------
    rnd = random_table(ds)
    v = rnd["v_mixed"]
    mean = float(np.mean(v)) if len(v) else math.nan
    sd = float(np.std(v, ddof=1)) if len(v) > 1 else math.nan
    se = sd / math.sqrt(len(v)) if len(v) > 1 else math.nan
    rel = (mean - rnd["v_uniform"]) / rnd["v_uniform"] if np.isfinite(rnd["v_uniform"]) else \
        math.nan
    lines += ["## (f) Random spacing", "",
              f"θ = {rnd['slope']:g}°: {rnd['n_mixed']} seeded random rows ("
              + ", ".join(f"{k} {n}" for k, n in rnd["regimes"].items())
              + f"); steady v̄ mean {_f(mean)} m/s, sd {_f(sd, 2)}, standard error "
              f"{_f(se, 2)}; uniform row of the same mean pitch {_f(rnd['v_uniform'])} m/s: "
              f"difference {_f(100 * rel, 2)} %.", ""]
    attrs.update(random_v_bar_mean=mean, random_v_bar_sd=sd, random_v_bar_uniform=rnd["v_uniform"],
                 random_relative_difference=rel, random_steady=rnd["regimes"]["steady"],
                 random_rows=rnd["n_mixed"])
    out = xr.Dataset({k: xr.Variable(*v) for k, v in data.items()},
                     coords={k: xr.Variable(*c) for k, c in coords.items()})
    out.attrs.update({"Conventions": "CF-1.8", "title": "bumpsim incline tables (issue 12)",
                      **{k: (float(x) if isinstance(x, (float, np.floating)) else x)
                         for k, x in attrs.items()}})
    return "\n".join(lines) + "\n", out


# ------------------------------------------------------------------- rows of the paper table
def checks(ds, horizontal=()) -> list:
    """The statements of SPEC §9 (Dippel, Batrouni, Henrique et al.) as rows of the paper
    table (:class:`bumpsim.experiments.comparison.Check`); "not run" without the incline
    summary. Every value is computed from the summaries."""
    from .checks import Check

    ref = "SPEC §9"
    rows = [
        Check("incline_three_regimes", ref, "three regimes as the slope grows: trapped, steady, "
              "accelerating (v-bar(theta) on the validation row, each series)", "T, S, A in order",
              "all three, in order of theta, for every series"),
        Check("incline_independent_of_start", ref, "steady v-bar independent of the initial "
              "conditions (Henrique et al. 1998)", "independent", "spread over v0 <= 2 %"),
        Check("incline_independent_of_material", ref, "steady v-bar (nearly) independent of the "
              "material: restitution via beta and damping mass (Dippel et al. 1996, 1997)",
              "nearly independent", "spread over beta x convention <= 10 %"),
        Check("incline_boundaries_depend_on_ratio", ref, "the regime boundaries depend strongly "
              "on the size ratio R/r", "strongly", "theta_T and theta_acc each change by a "
              "factor >= 2 over the R/r of the map"),
        Check("incline_random_like_regular", ref, "random spacing acts like a regular spacing of "
              "suitable length (Dippel et al. 1996): v-bar of random rows vs the uniform row of "
              "the same mean pitch", "alike", "mean within 5 %, >= 80 % of rows steady"),
        Check("incline_friction_viscous_then_constant", ref, "friction viscous below a "
              "threshold, constant at high velocity (Henrique et al. 1998): local exponents of "
              "mu_eff(v-bar) (DEM, default convention)", "n ~ 1 low, n ~ 0 high",
              "|n_low - 1| <= 0.3 and |n_high| <= 0.3"),
        Check("incline_slope_law_equals_level_law", ref, "the friction law of the steady slope "
              "runs equals the level runs' deceleration law (energy lost per distance / m g, "
              "Figs. 7-8 runs and theta = 0), same series and beta", "equal (SPEC 9.1)",
              "in the common speed range: exponents within 2 sigma and the level law within 20 % "
              "of tan theta (median), every series"),
        Check("incline_trapping_grows", ref, "the distance before trapping grows with the slope "
              "and with the initial energy (Henrique et al. 1998)", "grows with both",
              "S_stop non-decreasing in theta at each v0 and in v0 at each theta (trapped runs, "
              "each convention)"),
    ]
    if ds is None:
        return rows
    order = {k: i for i, k in enumerate(("trapped", "steady", "accelerating"))}
    txt, ok = [], True
    for name in series_names(vbar_table(ds)):
        sel = [r for r in vbar_table(ds) if r["series"] == name]
        seq = [r["regime"] for r in sel if r["regime"] in order]
        present = set(seq)
        mono = all(order[a] <= order[b] for a, b in zip(seq, seq[1:]))
        ok &= mono and len(present) == 3
        span = {g: [r["slope"] for r in sel if r["regime"] == g] for g in order}
        txt.append(f"{name}: " + ", ".join(
            f"{g[0].upper()} {min(v):g}–{max(v):g}°" for g, v in span.items() if v))
    rows[0].set("; ".join(txt), ok)
    ind = independence_table(ds)
    if ind:
        sv = [m["spread_v0"] for row in ind for m in row["materials"]]
        sm = [s["spread_material"] for row in ind for s in row["starts"]]
        worst_v = np.nanmax(sv) if np.isfinite(sv).any() else math.nan
        worst_m = np.nanmax(sm) if np.isfinite(sm).any() else math.nan
        rows[1].set(f"largest spread over v0 {_f(100 * worst_v, 2)} % "
                    f"({sum(r['n_steady'] for r in ind)} of {sum(r['n'] for r in ind)} runs "
                    "steady)", np.isfinite(worst_v) and worst_v <= 0.02)
        rows[2].set("spread over the material " + ", ".join(
            f"{_f(100 * s['spread_material'], 2)} % (θ {row['slope']:g}°, v0 {s['v0']:g})"
            for row in ind for s in row["starts"]),
            np.isfinite(worst_m) and worst_m <= 0.10)
    ph = phase_table(ds)
    if ph["boundaries"]:
        def factor(key):
            vals = [v for b in ph["boundaries"] for v in b[key].values() if np.isfinite(v)]
            return (max(vals) / min(vals)) if vals and min(vals) > 0 else math.nan
        fT, fA = factor("theta_T"), factor("theta_acc")
        rows[3].set(f"theta_T varies x{_f(fT, 3)}, theta_acc x{_f(fA, 3)} over R/r "
                    f"{min(b['ratio'] for b in ph['boundaries']):g}–"
                    f"{max(b['ratio'] for b in ph['boundaries']):g}",
                    np.isfinite(fT) and np.isfinite(fA) and fT >= 2 and fA >= 2)
    rnd = random_table(ds)
    if rnd["n_mixed"]:
        v = rnd["v_mixed"]
        frac = len(v) / rnd["n_mixed"]
        rel = (np.mean(v) - rnd["v_uniform"]) / rnd["v_uniform"] if len(v) else math.nan
        rows[4].set(f"mean {_f(np.mean(v) if len(v) else math.nan)} vs uniform "
                    f"{_f(rnd['v_uniform'])} m/s ({_f(100 * rel, 2)} %), {len(v)} of "
                    f"{rnd['n_mixed']} steady", np.isfinite(rel) and abs(rel) <= 0.05
                    and frac >= 0.8)
    law = friction_law(ds, horizontal)
    dem = [k for k in law["slope"] if k.startswith("DEM")]
    if dem:
        d = law["slope"][dem[0]]
        v, mu = d["v"], d["mu"]
        if len(v) >= 6:
            h = len(v) // 2
            lo, hi = power_law_fit(v[:h], mu[:h]), power_law_fit(v[h:], mu[h:])
            rows[5].set(f"{dem[0]}: n = {_pm(lo['n'], lo['n_err'])} for v-bar "
                        f"{_f(v[0], 2)}–{_f(v[h - 1], 2)}, {_pm(hi['n'], hi['n_err'])} for "
                        f"{_f(v[h], 2)}–{_f(v[-1], 2)} m/s",
                        abs(lo["n"] - 1) <= 0.3 and abs(hi["n"]) <= 0.3)
    parts, ok, any_ = [], True, False
    for name, sl in law["slope"].items():
        h = law["horizontal"].get(name)
        if h is None or not math.isfinite(sl["fit"]["n"]) or not math.isfinite(h["fit"]["n"]):
            continue
        any_ = True
        fs, fh = sl.get("fit_common"), h.get("fit_common")
        if fs is None or not (math.isfinite(fs["n"]) and math.isfinite(fh["n"])):
            continue
        sig = abs(fs["n"] - fh["n"]) / math.hypot(fs["n_err"], fh["n_err"])
        inside = sl.get("overlap")
        med = (float(np.median(sl["horizontal_over_slope"][inside]))
               if inside is not None and inside.any() else math.nan)
        ok &= sig <= 2 and np.isfinite(med) and abs(med - 1) <= 0.2
        parts.append(f"{name}: n {fs['n']:.2f} vs {fh['n']:.2f} ({sig:.1f} σ), ratio "
                     f"{_f(med, 3)}")
    if any_:
        rows[6].set("; ".join(parts), ok)
    tr = trapping_table(ds)
    if tr["series"]:
        bad, n = 0, 0
        for (dm, v0), (th, L) in tr["series"].items():
            d = np.diff(L)
            bad += int(np.sum(d < -1e-9))
            n += len(d)
        by_theta = {}
        for (dm, v0), (th, L) in tr["series"].items():
            for t_, l_ in zip(th, L):
                by_theta.setdefault((dm, float(t_)), []).append((v0, l_))
        for pts in by_theta.values():
            L = [l_ for _, l_ in sorted(pts)]
            d = np.diff(L)
            bad += int(np.sum(d < -1e-9))
            n += len(d)
        rows[7].set(f"{n - bad} of {n} steps grow", bad == 0)
    return rows
