"""The paper-vs-ours table (``bumpsim compare``): each number the paper reports (SPEC §6) checked
against the summaries and runs of the workflow, written as Markdown and CSV."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from .checks import Check
from .metrics import STATUS_FLAGS, per_disc_loss

__all__ = ["Check", "compare", "write_comparison"]


# --------------------------------------------------------------------------- the paper table
def _fmt(x, digits=3):
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if x is None or not np.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g}"


def _spearman(a, b) -> float:
    from scipy.stats import spearmanr

    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3:
        return np.nan
    return float(spearmanr(a[ok], b[ok]).statistic)


def _select(ds: xr.Dataset, **kw) -> xr.Dataset:
    mask = np.ones(ds.sizes["run"], dtype=bool)
    for k, v in kw.items():
        vals = ds[k].values
        if isinstance(v, float):
            mask &= np.isclose(vals.astype(float), v)
        else:
            mask &= vals == v
    return ds.isel(run=np.nonzero(mask)[0])


def _run_path(summary_path: Path, case: str) -> Path:
    return Path(summary_path).parent / "runs" / f"{case}.nc"


def _vx_rms(a: xr.Dataset, b: xr.Dataset) -> float:
    """RMS difference of v_x(S) of two runs over the common S range (S increasing part)."""
    sa, va = a["S"].values, a["vx"].values
    sb, vb = b["S"].values, b["vx"].values
    hi = min(np.nanmax(sa), np.nanmax(sb))
    grid = np.linspace(0.0, hi, 2000)

    def on_grid(s, v):  # first passage: S is monotonic while vx > 0
        keep = np.concatenate(([True], np.diff(np.maximum.accumulate(s)) > 0))
        return np.interp(grid, s[keep], v[keep])

    return float(np.sqrt(np.mean((on_grid(sa, va) - on_grid(sb, vb)) ** 2)))


def _sawtooth_teeth(ds: xr.Dataset) -> int:
    """Teeth of the v_x(S) saw: local maxima of v_x on the first forward passage, resampled on a
    grid of 1/20 of the median disc pitch, at least half a pitch apart and standing out by at
    least 1 % of v0 (so contact chatter and rounding do not count)."""
    from scipy.signal import find_peaks

    s, vx = ds["S"].values, ds["vx"].values
    keep = np.concatenate(([True], np.diff(np.maximum.accumulate(s)) > 0))
    s, vx = s[keep], vx[keep]
    pitch = float(np.median(np.diff(ds["base_x"].values)))
    if len(s) < 3 or s[-1] <= 0:
        return 0
    step = pitch / 20.0
    grid = np.arange(0.0, s[-1], step)
    v = np.interp(grid, s, vx)
    v0 = abs(float(vx[0])) or 1.0
    peaks, _ = find_peaks(v, distance=10, prominence=0.01 * v0)
    return int(len(peaks))


#: the inputs :func:`compare` reads (the workflow's experiment names)
INPUTS = ("validation", "damping", "energy_loss", "energy_budget", "gap_sweep", "mixed",
          "conventions", "clumps", "incline", "friction")


def compare(inputs: dict) -> list[Check]:
    """The paper-vs-ours table of SPEC §6 from the workflow's outputs.

    ``inputs``: name -> path, names :data:`INPUTS` (``energy_budget`` a run file, the others
    summaries); another name is a ValueError. A missing input gives rows marked "not run".
    Every value is computed from the results.
    """
    from ..result import open_result, open_shared

    if unknown := sorted(set(inputs) - set(INPUTS)):
        raise ValueError(f"compare: unknown input {unknown[0]!r} (known: {', '.join(INPUTS)})")
    get = {k: open_result(v) for k, v in inputs.items() if v and Path(v).exists()}
    rows: list[Check] = []

    # Figs. 7-8: rest trough 19 at v0 = 0.5 ---------------------------------------------
    for beta, src in ((0.5, "validation"), (0.1, "damping"), (0.9, "damping")):
        for method in ("dem", "event"):
            c = Check(f"rest_trough_{method}_beta{beta}", "Figs. 7-8",
                      f"v0 = 0.5, beta = {beta}, {method}: stops in the trough between base "
                      "discs 19 and 20", "19", "exact")
            if src in get:
                sel = _select(get[src], method=method, v0=0.5, beta=beta)
                if sel.sizes["run"]:
                    k = int(sel["rest_trough"].values[0])
                    c.set(f"{k} (S_stop = {_fmt(float(sel['S_stop'].values[0]), 4)} m)", k == 19)
            rows.append(c)
    # DEM vs analytical agreement (Fig. 7), saw-tooth ---------------------------------------
    if "validation" in get:
        val = get["validation"]
        v0s = sorted(set(np.round(val["v0"].values.astype(float), 6)))
    else:
        val, v0s = None, [0.3, 0.5, 1.0]
    for v0 in v0s:
        c = Check(f"dem_vs_event_S_stop_v{v0}", "Fig. 7",
                  f"v0 = {v0}, beta = 0.5: DEM and analytical final distances agree, i.e. "
                  "both stop in the same trough (a 5 % margin would be under one pitch: "
                  "5.4 % of S at v0 = 0.5, 10.5 % at 0.3)", "agree", "same rest trough")
        c2 = Check(f"dem_vs_event_vx_v{v0}", "Fig. 7",
                   f"v0 = {v0}: DEM and analytical v_x(S) curves agree", "agree",
                   "RMS(dv_x)/v0 <= 10 %")
        c3 = Check(f"sawtooth_v{v0}", "Fig. 7", f"v0 = {v0}: the v_x-S curve is a saw-tooth "
                   "(one tooth per base disc passed)", "saw-tooth", "|teeth - discs| <= 2")
        if val is not None:
            d, e = _select(val, method="dem", v0=v0), _select(val, method="event", v0=v0)
            if d.sizes["run"] and e.sizes["run"]:
                sd, se = float(d["S_stop"].values[0]), float(e["S_stop"].values[0])
                kd, ke = int(d["rest_trough"].values[0]), int(e["rest_trough"].values[0])
                rd = open_shared(_run_path(inputs["validation"], str(d["case"].values[0])))
                pitch = float(np.median(np.diff(rd["base_x"].values)))
                c.set(f"DEM trough {kd} ({_fmt(sd, 4)} m), event {ke} ({_fmt(se, 4)} m): "
                      f"dS = {100 * abs(sd - se) / abs(se):.1f} % = "
                      f"{abs(sd - se) / pitch:.2f} pitch (one pitch = "
                      f"{100 * pitch / abs(se):.1f} % of S_event)", kd == ke)
                re_ = open_shared(_run_path(inputs["validation"], str(e["case"].values[0])))
                rms = _vx_rms(rd, re_) / v0
                c2.set(f"{100 * rms:.1f} %", rms <= 0.10)
            if d.sizes["run"]:
                rd = open_shared(_run_path(inputs["validation"], str(d["case"].values[0])))
                teeth, discs = _sawtooth_teeth(rd), int(d["discs_passed"].values[0])
                c3.set(f"{teeth} teeth over {discs} discs", abs(teeth - discs) <= 2)
        rows += [c, c2, c3]
    # Fig. 8: collisions and bounces on the first disc ---------------------------------------
    for beta, n_coll in ((0.1, 2), (0.9, 1)):
        c = Check(f"first_disc_collisions_beta{beta}", "Fig. 8",
                  f"beta = {beta}: collisions (and bounces) on the first disc",
                  f"{n_coll} collision(s), {n_coll - 1} bounce(s)", "exact (DEM)")
        if "damping" in get:
            sel = _select(get["damping"], method="dem", beta=beta)
            if sel.sizes["run"]:
                k = sel["first_impacts"].values[0, 0]
                if np.isfinite(k):
                    c.set(f"{int(k)} collision(s), {int(k) - 1} bounce(s)", int(k) == n_coll)
        rows.append(c)
    # Fig. 9: energy lost per base disc (eq. 39, with ΔE_1) and at the primary collisions -----
    el = get.get("energy_loss")
    c9 = [Check("energy_loss_per_disc_falls", "Fig. 9", "v0 = 0.5: the energy lost per base disc "
                "(eq. 39, DeltaE_1 included; the disc the body comes to rest on left out) "
                "falls with the distance, for every beta",
                "falls", "Spearman rho(S, DeltaE_j) < 0 for every beta"),
          Check("energy_loss_primary_share_beta0.9", "Fig. 9", "beta = 0.9: the primary "
                "collision's loss is nearly the whole loss per base disc", "~1",
                "sum dE_primary / sum DeltaE_j >= 0.9"),
          Check("energy_loss_primary_share_beta0.1", "Fig. 9", "beta = 0.1: the primary "
                "collision takes only a part of the loss per base disc", "< 1",
                "sum dE_primary / sum DeltaE_j < 0.9")]
    if el is not None and el.sizes["run"]:
        rhos, shares = {}, {}
        for i in range(el.sizes["run"]):
            n_c = int(el["row_size_collision"].values[i])
            beta = round(float(el["beta"].values[i]), 6)
            # every disc passed: the last one hit, where the body rocks to rest, is left out
            de_j = per_disc_loss(el["collision_E_m"].values[i, :n_c],
                                 float(el["E_m_end"].values[i]))[:-1]
            rhos[beta] = _spearman(el["collision_S"].values[i, :n_c - 1], de_j)
            shares[beta] = float(np.sum(el["collision_dE"].values[i, :n_c - 1]) / np.sum(de_j))
        bs = sorted(rhos)
        c9[0].set(", ".join(f"beta {b:g}: {_fmt(rhos[b], 2)}" for b in bs),
                  all(np.isfinite(rhos[b]) and rhos[b] < 0 for b in bs))
        note = "all beta: " + ", ".join(f"{b:g}: {_fmt(shares[b], 2)}" for b in bs)
        for c, b, ok in ((c9[1], 0.9, lambda v: v >= 0.9), (c9[2], 0.1, lambda v: v < 0.9)):
            if b in shares:
                c.set(_fmt(shares[b], 3), ok(shares[b]), note)
    rows += c9
    # Fig. 10 ---------------------------------------------------------------------------------
    c1 = Check("strain_energy_after_0.5m", "Fig. 10", "v0 = 1.0, beta = 0.9: strain energy ~0 "
               "after S = 0.5 m (peak E_s of the impacts on the base discs first hit beyond "
               "S = 0.5 m, every time step: collision_E_s_max)", "~0",
               "peak E_s <= 1 % of E_t(0)")
    c2 = Check("total_energy_constant", "Fig. 10", "E_t constant", "constant",
               "max|E_t - E_t(0)|/E_t(0) <= 1e-3")
    if "energy_budget" in get:
        eb = get["energy_budget"]
        e0 = float(eb["E_t"].values[0])
        if "collision_E_s_max" in eb:
            peak = eb["collision_E_s_max"].values
            s_c = eb["collision_x"].values - float(eb.attrs["x_start"])
            late, early = peak[s_c > 0.5], peak[s_c <= 0.5]
            frac = float(late.max() / e0) if len(late) else 0.0
            c1.set(f"{100 * frac:.3g} %", frac <= 0.01,
                   f"peak before 0.5 m: {100 * (early.max() if len(early) else 0) / e0:.3g} %; "
                   f"{len(late)} discs hit beyond 0.5 m; from the kernel, independent of "
                   "output_every")
        else:
            c1.set("n/a (no collision_E_s_max: not a DEM run of this version)", False)
        res = float(eb.attrs["energy_residual"])
        c2.set(f"{res:.2g}", res <= 1e-3)
    rows += [c1, c2]
    # Figs. 12-14 -------------------------------------------------------------------------------
    g = get.get("gap_sweep")
    cs = [Check("gap_falls_with_radius", "Fig. 12", "S_stop falls as r-bar grows (fixed eta)",
                "falls", "all steps <= +1 mm"),
          Check("gap_falls_with_eta", "Fig. 12", "S_stop falls as eta grows (fixed r-bar)",
                "falls", "all steps <= +1 mm"),
          Check("gap_not_function_of_ybar", "Fig. 12", "S_stop is not a function of y-bar alone: "
                "the largest S_stop is at an intermediate y-bar (r-bar = 0.04, eta = 0)",
                "max at r-bar = 0.04, eta = 0, y-bar not extreme", "exact"),
          Check("gap_var_orders_better", "Fig. 13", "Var(y) orders S_stop better than y-bar",
                "better", "|rho_s(Var)| > |rho_s(y-bar)|"),
          Check("gap_monotonic_gamma", "Fig. 14", "S_stop is monotonic in gamma^c "
                "(smaller angle, farther)", "monotonic", "rank order violations = 0 (1 mm)")]
    if g is not None:
        r = g["surface_radius"].values.astype(float)
        eta = g["gap_ratio"].values.astype(float)
        S = g["S_stop"].values
        ups_r, ups_e, n_r, n_e = 0, 0, 0, 0
        for e_ in np.unique(eta):
            m = np.isclose(eta, e_)
            o = np.argsort(r[m])
            d = np.diff(S[m][o])
            ups_r += int(np.sum(d > 1e-3))
            n_r += len(d)
        for r_ in np.unique(r):
            m = np.isclose(r, r_)
            o = np.argsort(eta[m])
            d = np.diff(S[m][o])
            ups_e += int(np.sum(d > 1e-3))
            n_e += len(d)
        cs[0].set(f"{n_r - ups_r}/{n_r} steps fall", ups_r == 0)
        cs[1].set(f"{n_e - ups_e}/{n_e} steps fall", ups_e == 0)
        ybar = g["y_mean"].values
        i = int(np.argmax(S))
        inner = (ybar[i] > ybar.min()) and (ybar[i] < ybar.max())
        at = np.isclose(r[i], 0.04) and np.isclose(eta[i], 0.0)
        cs[2].set(f"max S_stop {_fmt(S[i], 4)} m at r-bar = {_fmt(r[i])}, eta = {_fmt(eta[i])}; "
                  f"y-bar {'intermediate' if inner else 'extreme'}", inner and at)
        rho_y = _spearman(S, ybar)
        rho_v = _spearman(S, g["y_var"].values)
        cs[3].set(f"rho_s(Var) = {_fmt(rho_v)}, rho_s(y-bar) = {_fmt(rho_y)}",
                  abs(rho_v) > abs(rho_y))
        gam = g["gamma_c_uniform"].values
        o = np.argsort(gam, kind="stable")
        viol = int(np.sum(np.diff(S[o]) > 1e-3))
        cs[4].set(f"{viol} violations, rho_s = {_fmt(_spearman(S, gam))}", viol == 0)
    rows += cs
    # Figs. 16-19 per gap reading ------------------------------------------------------------
    mx = get.get("mixed")
    readings = (sorted(set(mx["gap_reading"].values.astype(str))) if mx is not None
                else ["absolute", "percent"])
    for reading in readings:
        sub = _select(mx, gap_reading=reading) if mx is not None else None
        n = sub.sizes["run"] if sub is not None else 0
        tag = f"mixed_{reading}"
        k_idx = int(mx.attrs.get("collision_index", 15)) if mx is not None else 15
        cr = [Check(f"{tag}_on_row", "§4.6", f"gap reading {reading}: no run leaves the row",
                    "-", "0 runs off the substrate / unfinished"),
              Check(f"{tag}_passes_20", "§4.6", f"gap reading {reading}: the disc passes over "
                    "more than 20 base discs", "> 20", "median discs passed > 20"),
              Check(f"{tag}_has_15th", "Fig. 18", f"gap reading {reading}: a {k_idx}th primary "
                    "collision exists", "all 250", ">= 90 % of runs"),
              Check(f"{tag}_dE15_linear", "Fig. 18", f"gap reading {reading}: energy dissipated "
                    f"at the {k_idx}th collision grows ~linearly with the mean collision angle",
                    "linear, increasing", "Pearson r >= 0.5, slope > 0, >= 10 runs"),
              Check(f"{tag}_Lr1_fraction", "Fig. 19", f"gap reading {reading}: fraction of "
                    "surfaces stopping at the trough of the maximum collision angle (L_r = 1)",
                    "0.65", "+-0.10"),
              Check(f"{tag}_Lr_ge1_fraction", "Fig. 19", f"gap reading {reading}: fraction of "
                    "surfaces stopping at or before the trough of the maximum collision angle "
                    "(L_r >= 1; the reading of 'rest at the trough of gamma_max' that includes "
                    "bodies sent back from beyond it)", "0.65", "+-0.10"),
              Check(f"{tag}_Lr_uniform", "Fig. 19", f"gap reading {reading}: the other L_r "
                    "spread evenly over 0 ... 0.9 (runs with 0 <= L_r < 1 not at the trough; "
                    "those outside [0, 1] reported beside)", "even",
                    "KS test vs U(0, 0.9): p >= 0.05")]
        if n:
            st = sub["status"].values
            bad = int(np.sum(st != STATUS_FLAGS["rest"]))
            cr[0].set(f"{bad} of {n}", bad == 0)
            dp = sub["discs_passed"].values
            med = float(np.median(dp))
            cr[1].set(f"median {_fmt(med)}, {100 * np.mean(dp > 20):.0f} % > 20 "
                      f"(backwards: {int(np.sum(sub['S_stop'].values < 0))})", med > 20)
            dE = sub["dE_k"].values
            has = np.isfinite(dE)
            cr[2].set(f"{int(has.sum())} of {n} ({100 * has.mean():.0f} %)", has.mean() >= 0.9)
            ang = sub["mean_collision_angle"].values
            if has.sum() >= 10:
                rr = float(np.corrcoef(ang[has], dE[has])[0, 1])
                slope = float(np.polyfit(ang[has], dE[has], 1)[0])
                cr[3].set(f"r = {_fmt(rr)}, slope {_fmt(slope)} J/rad (n = {int(has.sum())})",
                          rr >= 0.5 and slope > 0)
            else:
                cr[3].set(f"only {int(has.sum())} runs have a {k_idx}th collision", False)
            at = sub["rests_at_gamma_max"].values
            ok = np.isfinite(at)
            frac = float(np.mean(at[ok])) if ok.any() else np.nan
            cr[4].set(f"{_fmt(frac)} ({int(np.nansum(at))} of {int(ok.sum())})",
                      np.isfinite(frac) and abs(frac - 0.65) <= 0.10)
            by = sub["rests_by_gamma_max"].values
            frac1 = float(np.mean(by[ok])) if ok.any() else np.nan
            cr[5].set(f"{_fmt(frac1)} ({int(np.nansum(by[ok]))} of {int(ok.sum())}; "
                      f"L_r > 1: {int(np.nansum(by[ok]) - np.nansum(at[ok]))})",
                      np.isfinite(frac1) and abs(frac1 - 0.65) <= 0.10)
            lr = sub["L_r"].values
            other = lr[np.isfinite(lr) & (at == 0)]
            rest = other[(other >= 0) & (other < 1)]
            beside = (f"outside [0, 1]: {int(np.sum(other < 0))} with L_r < 0, "
                      f"{int(np.sum(other > 1))} with L_r > 1; "
                      f"{int(np.sum(rest > 0.9))} in (0.9, 1)")
            if len(rest) >= 5:
                from scipy.stats import kstest

                p = float(kstest(rest, "uniform", args=(0.0, 0.9)).pvalue)
                cr[6].set(f"p = {_fmt(p)} (n = {len(rest)}); {beside}", p >= 0.05)
            else:
                cr[6].set(f"only {len(rest)} runs with L_r in [0, 1) (needs 5); {beside}",
                          False)
        rows += cr
    # convention study: which combination reproduces the paper --------------------------------
    cv = get.get("conventions")
    for dm in ("reduced", "body"):
        for dp in ("full", "no_tension"):
            c = Check(f"convention_{dm}_{dp}", "SPEC §2", f"DEM {dm}/{dp}: v0 = 0.5 stops between "
                      "discs 19 and 20 for beta = 0.1 and 0.9", "19, 19", "exact")
            if cv is not None:
                ks = []
                for beta in (0.1, 0.9):
                    sel = _select(cv, method="dem", damping_mass=dm, dashpot=dp, v0=0.5,
                                  beta=beta)
                    ks.append(int(sel["rest_trough"].values[0]) if sel.sizes["run"] else None)
                if None not in ks:
                    c.set(", ".join(map(str, ks)), ks == [19, 19])
            rows.append(c)
            c = Check(f"convention_{dm}_{dp}_first_disc", "SPEC §2 / Fig. 8",
                      f"DEM {dm}/{dp}: collisions on the first disc at v0 = 0.5 for beta = 0.1 "
                      "and 0.9", "2, 1", "exact")
            if cv is not None:
                ks = []
                for beta in (0.1, 0.9):
                    sel = _select(cv, method="dem", damping_mass=dm, dashpot=dp, v0=0.5,
                                  beta=beta)
                    k = sel["first_impacts"].values[0, 0] if sel.sizes["run"] else np.nan
                    ks.append(int(k) if np.isfinite(k) else None)
                if None not in ks:
                    c.set(", ".join(map(str, ks)), ks == [2, 1])
            rows.append(c)
    # Fig. 21 -----------------------------------------------------------------------------------
    c = Check("clump_C1B2_over_A1A2", "Fig. 21", "C1B2 travels about one tenth of A1A2's "
              "distance (rotation restricted)", "0.1", "0.05 ... 0.2")
    ck = get.get("clumps")
    if ck is not None:
        def pick(label):
            b, s_ = label[0], label[2]
            for i in range(ck.sizes["run"]):
                bc = str(ck["body_clump"].values[i]) or "A"
                if str(ck["body_shape"].values[i]) != "clump":
                    bc = "A"
                sc_ = str(ck["surface_clump"].values[i]) or "A"
                rot = str(ck["rotation"].values[i]) or "free"
                if bc == b and sc_ == s_ and (rot == "restricted" or bc == "A"):
                    return float(ck["S_stop"].values[i])
            return None
        sa, sc = pick("A1A2"), pick("C1B2")
        if sa and sc is not None:
            ratio = sc / sa
            c.set(f"{_fmt(ratio)} (C1B2 {_fmt(sc)} m, A1A2 {_fmt(sa)} m)", 0.05 <= ratio <= 0.2)
    rows.append(c)
    # SPEC §9: inclined lines (issue 12) -------------------------------------------------
    from .incline import checks

    rows += checks(get.get("incline"), [get[k] for k in ("validation", "damping") if k in get])
    rows += _friction_rows(get, inputs)
    return rows


def _incline_vbars(fr: xr.Dataset, summary_path) -> list[tuple]:
    """(μ, v̄, regime) of the friction summary's runs on a slope (their run files beside it:
    only their global attributes are read, with netCDF4, as xarray reads them)."""
    import netCDF4

    out = []
    if summary_path is None:
        return out
    for case, mu in zip(fr["case"].values.astype(str), fr["mu"].values.astype(float)):
        path = _run_path(Path(summary_path), case)
        if not case.startswith("slope~") or not path.exists():
            continue
        with netCDF4.Dataset(path) as nc:
            a = {k: nc.getncattr(k) for k in nc.ncattrs()}
        out.append((float(mu), float(a.get("v_bar", np.nan)), str(a.get("regime", "?"))))
    return sorted(out)


def _friction_rows(get: dict, inputs: dict) -> list[Check]:
    """Coulomb friction (SPEC §9.2): μ = 0 is the paper's frictionless model (the friction
    group's own numbers — S_stop, rolling share, E_mu/E_beta — are in its summary and figures:
    the paper has none to compare with)."""
    rows = []
    fr, val = get.get("friction"), get.get("validation")
    c = Check("friction_mu0_is_frictionless", "SPEC §9.2",
              "mu = 0 in the friction group is the paper's frictionless DEM (the validation run "
              "with the same v0 and beta stops at the same S_stop)", "same S_stop", "exact")
    if fr is not None and val is not None:
        f0 = _select(fr, mu=0.0)
        level = [i for i, case in enumerate(f0["case"].values.astype(str))
                 if not case.startswith("slope~")]
        f0 = f0.isel(run=level)
        if f0.sizes["run"]:
            v0, beta = float(f0["v0"].values[0]), float(f0["beta"].values[0])
            ref = _select(val, method="dem", v0=v0, beta=beta)
            if ref.sizes["run"]:
                a, b = float(f0["S_stop"].values[0]), float(ref["S_stop"].values[0])
                c.set(f"{a:.6g} m vs {b:.6g} m", a == b)
    rows.append(c)
    c = Check("friction_incline_vbar_independent_of_mu", "SPEC §9 (Dippel 1996, 1997)",
              "in the steady regime on an incline the mean velocity v-bar is (nearly) "
              "independent of the Coulomb friction coefficient", "independent",
              "all steady, spread <= 5 %")
    found = _incline_vbars(fr, inputs.get("friction")) if fr is not None else []
    if len(found) >= 2:
        vb = np.array([v for _, v, _ in found])
        steady = all(r == "steady" for _, _, r in found)
        spread = float((vb.max() - vb.min()) / vb.mean()) if steady else np.nan
        c.set(", ".join(f"mu {m:g}: {v:.4g} m/s ({r})" for m, v, r in found)
              + (f"; spread {100 * spread:.2g} %" if steady else ""), steady and spread <= 0.05,
              "pitch-synchronous v-bar of the friction group's incline runs (docs/friction.md)")
    rows.append(c)
    return rows


def write_comparison(rows: list[Check], md_path, csv_path, sources: dict | None = None) -> None:
    """Write the table as Markdown and CSV, each atomically."""
    import csv

    from ..result import atomic_output

    recs = [r.row() for r in rows]
    cols = ["id", "figure", "statement", "paper", "ours", "tolerance", "result", "note"]
    with atomic_output(csv_path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(recs)
    n_pass = sum(r["result"] == "pass" for r in recs)
    n_fail = sum(r["result"] == "FAIL" for r in recs)
    n_none = sum(r["result"] == "not run" for r in recs)
    lines = ["# Paper numbers vs bumpsim", "",
             "Generated by `bumpsim compare` from the workflow's results (SPEC §6); every value "
             "in the column *ours* is computed from the result files, never typed in.", "",
             f"**{n_pass} pass, {n_fail} fail, {n_none} not run.**", ""]
    if sources:
        lines += ["Sources: " + ", ".join(f"`{k}` = `{v}`" for k, v in sources.items()), ""]
    lines += ["| " + " | ".join(cols[1:]) + " |", "|" + "---|" * (len(cols) - 1)]
    for r in recs:
        lines.append("| " + " | ".join(str(r[c]).replace("|", "\\|") for c in cols[1:]) + " |")
    with atomic_output(md_path) as tmp:
        Path(tmp).write_text("\n".join(lines) + "\n")
