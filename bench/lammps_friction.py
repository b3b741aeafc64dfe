"""Friction peer check with LAMMPS (issue 13.4, SPEC §9.2): Coulomb friction and rolling of the
disc on the row of discs, LAMMPS' ``pair_style granular`` with ``tangential mindlin/force``
(PFC's incremental shear spring) against bumpsim's ``contact.friction``.

    .venv/bin/python bench/lammps_friction.py            # LAMMPS runs (cached) + bumpsim side
    .venv/bin/python bench/lammps_friction.py --lammps-only

Cases (body-mass damping, full dashpot, β = 0.5, β_s = 0, G = 100 GPa, the validation row):
- ``validation``: v0 ∈ {0.5, 1.0} m/s × μ ∈ {0.1, 0.5}, to rest: the rest trough;
- ``slope``: θ = 4°, μ ∈ {0.5, 0} (frictionless for the slopes issue), v0 = 0.5 m/s: the steady
  mean velocity v̄, measured pitch-synchronously (SPEC §9.1): from the first touches of new base
  discs (the time the centre distance first falls to r + r_j, linearly interpolated between
  samples every 1e-4 s), v̄ = (x_J2 − x_J1)/(t_J2 − t_J1) over the discs touched after
  ``SLOPE_TRANSIENT`` s; its steadiness is the difference between the v̄ of the window's two
  halves.

LAMMPS (``bench/_lammps.py`` has the mapping): ``jkr E e ν 0`` (JKR with zero cohesion is
the Hertz force, and its Coulomb bound is μ F_n^h as SPEC §9.2; with ``hertz/material`` LAMMPS
bounds by μ |F_n^h + F_n^d|; ``dmt`` reads an uninitialised cohesion in its bound in this
version), ``tangential mindlin/force NULL 0 μ`` (k_t = 8 G_eff a, PFC's Hertz k_s),
rolling and twisting off, ``fix nve/sphere disc``, at Δt = ``DT_LAMMPS`` = 2e-6 s and
``DT_CHECK`` = 5e-6 s, and at ``DT_FINE`` = 1e-6 s where those two disagree on the rest trough
(LAMMPS' half-step dashpot is first order: the frictionless comparison scene at v0 = 1.0 rests
one trough too far for every Δt ≥ 2e-6 s, lammps_wp.md); on the slope v̄ at the two Δt and
their first-order (Richardson) extrapolation. Variants, at ``DT_CHECK`` (compare them with the
main model at the same Δt), that show what LAMMPS' own definitions change: ``mindlin`` (the
displacement kept, times the current k_t) and ``hertz/material`` (the bound on
|F_n^h + F_n^d|); with ``--sensitivity`` also β ± 1 % (the rest trough of some cases sits on a
threshold, SPEC §9.2). The validation cases use 60 base discs (the body stops within 3.5 m).

bumpsim side: run with ``contact.friction``, ``contact.shear_damping`` and ``surface.slope``
when this bumpsim has them (``bumpsim.load_scene`` accepts the keys), else reported as "bumpsim
side not yet available".

Writes ``bench/results/lammps_friction.json``, ``lammps_friction.md``, ``lammps_friction.png``
and the LAMMPS traces (every 2e-3 s) ``bench/results/lammps_friction_traces.npz``.
"""
from __future__ import annotations

import argparse

import numpy as np

import _lammps
from _common import RESULTS, bumpsim, machine, md_table, write_json, write_text
from lammps_compare import rms_first_passage, time_name

DT_LAMMPS = 2e-6
DT_CHECK = 5e-6
DT_FINE = 1e-6
TRACE_EVERY = 1e-4
STORE_EVERY = 2e-3
T_MAX = 60.0
SLOPE_DEG = 4.0
SLOPE_COUNT = 260
SLOPE_T_MAX = 20.0
SLOPE_TRANSIENT = 8.0
V0S = (0.5, 1.0)
MUS = (0.1, 0.5)
R_BODY = 0.3            # m, the validation body (for −ω r in the figure)


def base_cfg(v0, mu=0.0, slope=0.0, beta=0.5, count=60, dt=None, t_max=T_MAX,
             output_every=TRACE_EVERY):
    """The bumpsim scene of a case (the friction and slope keys only when non-zero, so that a
    bumpsim without them can still build the frictionless horizontal scene)."""
    cfg = {"contact": {"damping": beta, "damping_mass": "body", "dashpot": "full"},
           "surface": {"count": count}, "start": {"vx": float(v0)},
           "solver": {"t_max": t_max, "output_every": output_every}}
    if dt is not None:
        cfg["solver"]["dt"] = float(dt)
    if mu > 0.0:
        cfg["contact"].update(friction=float(mu), shear_damping=0.0)
    if slope != 0.0:
        cfg["surface"]["slope"] = float(slope)
    return cfg


def frictionless_scene(cfg):
    """The scene without the friction/slope keys (for the geometry and the normal contact)."""
    c = {k: dict(v) for k, v in cfg.items()}
    c["contact"].pop("friction", None)
    c["contact"].pop("shear_damping", None)
    c["surface"].pop("slope", None)
    return bumpsim.load_scene(c)


def bumpsim_has(keys) -> str | None:
    """None if this bumpsim accepts the scene ``keys`` (a dict), else the error text."""
    try:
        bumpsim.load_scene(keys)
    except Exception as err:                       # SceneError: unknown key
        return f"{type(err).__name__}: {err}"
    return None


def first_touches(t, x, y, base_x, reach):
    """Times of the first touch of each new base disc: the first time the centre distance to
    disc j falls to ``reach`` = r + r_j (linear interpolation of the distance between samples).
    Returns (disc indices, times), in order of touch."""
    idx, times = [], []
    hi = len(base_x)
    j_lo = 0
    for j in range(hi):
        if base_x[j] < x[0] - 1e-12:
            continue
        d = np.hypot(x - base_x[j], y) - reach
        k = np.flatnonzero(d <= 0.0)
        if len(k) == 0:
            if base_x[j] > x.max() + reach:
                break
            continue
        k = int(k[0])
        if k == 0:
            continue                                 # in contact at the start
        f = d[k - 1] / (d[k - 1] - d[k])
        idx.append(j)
        times.append(t[k - 1] + f * (t[k] - t[k - 1]))
        j_lo = j
    del j_lo
    return np.array(idx, dtype=int), np.array(times)


def mean_velocity(t, x, y, base_x, reach, transient=SLOPE_TRANSIENT):
    """Pitch-synchronous mean velocity (SPEC §9.1) after ``transient`` s, with its two halves."""
    j, tj = first_touches(t, x, y, base_x, reach)
    keep = tj >= transient
    j, tj = j[keep], tj[keep]
    if len(j) < 5:
        return {"v_mean": float("nan"), "n_pitches": int(max(len(j) - 1, 0))}
    xj = base_x[j]
    h = len(j) // 2
    v = (xj[-1] - xj[0]) / (tj[-1] - tj[0])
    v1 = (xj[h] - xj[0]) / (tj[h] - tj[0])
    v2 = (xj[-1] - xj[h]) / (tj[-1] - tj[h])
    per = np.diff(xj) / np.diff(tj)
    return {"v_mean": float(v), "v_first_half": float(v1), "v_second_half": float(v2),
            "halves_rel_diff": float(abs(v2 - v1) / v), "n_pitches": int(len(j) - 1),
            "pitch_v_sd": float(np.std(per)), "t_window": [float(tj[0]), float(tj[-1])],
            "discs_window": [int(j[0]) + 1, int(j[-1]) + 1]}


def cases():
    out = []
    for v0 in V0S:
        for mu in MUS:
            out.append({"name": f"validation v0={v0} mu={mu}", "kind": "validation",
                        "v0": v0, "mu": mu, "slope": 0.0})
    for mu in (0.5, 0.0):
        out.append({"name": f"slope {SLOPE_DEG:g} deg mu={mu}", "kind": "slope", "v0": 0.5,
                    "mu": mu, "slope": SLOPE_DEG})
    return out


def case_cfg(c, beta=0.5, dt=None, output_every=TRACE_EVERY):
    if c["kind"] == "slope":
        return base_cfg(c["v0"], c["mu"], c["slope"], beta, count=SLOPE_COUNT, dt=dt,
                        t_max=SLOPE_T_MAX, output_every=output_every)
    return base_cfg(c["v0"], c["mu"], 0.0, beta, dt=dt, output_every=output_every)


def summarize(c, sc, t, x, y, vx, omega, status, x_end):
    rec = {"status": status}
    if c["kind"] == "validation":
        rec.update(S_stop=float(x_end - sc.x0), rest_trough=_lammps.rest_trough(sc.base_x, x_end))
    else:
        reach = sc.body_radius + float(sc.base_r[0])
        rec.update(mean_velocity(t, x, y, sc.base_x, reach))
        rec["S_end"] = float(x_end - sc.x0)
    rec["spin_max"] = float(np.max(np.abs(omega))) if len(omega) else float("nan")
    return rec


def lammps_case(c, lmp, dt, beta=0.5, tangential="mindlin/force", bound="elastic"):
    cfg = case_cfg(c, beta)
    sc = frictionless_scene(cfg)
    every = max(1, int(round(TRACE_EVERY / dt)))
    t_max = SLOPE_T_MAX if c["kind"] == "slope" else T_MAX
    v = _lammps.deck_vars(sc, dt=dt, t_max=t_max, every=every, rest=c["kind"] == "validation",
                          slope=c["slope"], friction=c["mu"], shear_damping=0.0,
                          tangential=tangential, bound=bound)
    lab = (f"fr_{c['kind']}_v{c['v0']}_mu{c['mu']}_b{beta}_{tangential.replace('/', '-')}_"
           f"{bound}_dt{dt:.0e}")
    r = _lammps.run(v, lmp, label=lab)
    status = "rest" if r["steps"] < int(v["nsteps"]) else "t_max"
    x_end = float(r["final"][1])
    if x_end > sc.base_x[-1]:
        status = "off_substrate"
    rec = summarize(c, sc, r["t"], r["x"], r["y"], r["vx"], r["omega"], status, x_end)
    rec.update(code="lammps", dt=dt, beta=beta, tangential=tangential, bound=bound,
               steps=int(r["steps"]), loop_s=float(r["loop_s"]), pair_coeff=" ".join(
                   [v["normal"], "tangential", v["tangential"], v["extra"]]))
    print(f"  LAMMPS {c['name']} dt={dt:.0e} beta={beta} {tangential} {bound}: "
          f"{ {k: rec[k] for k in rec if k in ('status', 'rest_trough', 'S_stop', 'v_mean', 'halves_rel_diff', 'spin_max')} }",
          flush=True)
    return rec, r, sc


def bumpsim_case(c, dt=None):
    ds = bumpsim.run(case_cfg(c, dt=dt))
    sc = frictionless_scene(case_cfg(c))
    tn = time_name(ds)
    x = ds["x"].values
    rec = summarize(c, sc, ds[tn].values, x, ds["y"].values, ds["vx"].values,
                    ds["omega"].values, ds.attrs["status"], float(x[-1]))
    if c["kind"] == "validation":
        rec["rest_trough"] = int(ds.attrs["rest_trough"])
        rec["S_stop"] = float(ds.attrs["S_stop"])
    rec.update(code="bumpsim", dt=float(dt) if dt else "auto", steps=int(ds.attrs["steps"]),
               kernel_s=float(ds.attrs["wall_seconds"]))
    for k in ("regime", "v_bar"):                 # bumpsim's own classification (SPEC §9.1)
        if k in ds.attrs:
            rec[f"bumpsim_{k}"] = ds.attrs[k] if k == "regime" else float(ds.attrs[k])
    print(f"  bumpsim {c['name']} dt={dt}: {rec}", flush=True)
    return rec, ds, sc


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lammps-only", action="store_true")
    ap.add_argument("--no-variants", action="store_true", help="skip the LAMMPS variants")
    ap.add_argument("--sensitivity", action="store_true", help="also β ± 1 % (LAMMPS)")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite the table and figure from the result files")
    a = ap.parse_args()
    if a.report_only:
        import json

        res = json.loads((RESULTS / "lammps_friction.json").read_text())
        with np.load(RESULTS / "lammps_friction_traces.npz") as z:
            store = {k: z[k] for k in z.files}
        write_report(res)
        plot(res, store)
        return
    lmp = _lammps.find_lmp()
    missing = {"friction": bumpsim_has({"contact": {"friction": 0.1}}),
               "shear_damping": bumpsim_has({"contact": {"shear_damping": 0.0}}),
               "slope": bumpsim_has({"surface": {"slope": 4.0}})}
    res = {"machine": machine(), "lammps": _lammps.lammps_version(lmp),
           "dt_lammps": DT_LAMMPS, "dt_check": DT_CHECK, "bumpsim_missing": missing,
           "cases": []}
    store = {}
    for c in cases():
        print(c["name"], flush=True)
        rows = []
        main_rec, r, sc = lammps_case(c, lmp, DT_LAMMPS)
        rows.append(main_rec)
        check = lammps_case(c, lmp, DT_CHECK)[0]
        rows.append(check)
        if c["kind"] == "validation" and check["rest_trough"] != main_rec["rest_trough"]:
            rows.append(lammps_case(c, lmp, DT_FINE)[0])      # not converged at DT_LAMMPS?
        if not a.no_variants and c["mu"] > 0:
            rows.append(lammps_case(c, lmp, DT_CHECK, tangential="mindlin")[0])
            rows.append(lammps_case(c, lmp, DT_CHECK, bound="total")[0])
            if a.sensitivity and c["kind"] == "validation":
                for beta in (0.495, 0.505):
                    rows.append(lammps_case(c, lmp, DT_CHECK, beta=beta)[0])
        k = max(1, int(round(STORE_EVERY / TRACE_EVERY)))
        key = c["name"].replace(" ", "_").replace("=", "")
        store[f"{key}__t"] = r["t"][::k]
        store[f"{key}__S"] = r["x"][::k] - sc.x0
        store[f"{key}__vx"] = r["vx"][::k]
        store[f"{key}__omega"] = r["omega"][::k]
        entry = {**c, "rows": rows}
        need = ["friction"] if c["mu"] > 0 else []
        need += ["slope"] if c["slope"] else []
        absent = [n for n in need if missing[n]]
        if a.lammps_only or absent:
            entry["bumpsim"] = ("bumpsim side not yet available (no "
                                + ", ".join(f"`{n}` key" for n in absent) + ")"
                                if absent else "not run (--lammps-only)")
        else:
            for dt in (None, DT_LAMMPS):
                brec, ds, _ = bumpsim_case(c, dt)
                rows.append(brec)
                if dt is None:
                    tn = time_name(ds)
                    store[f"{key}__bumpsim_t"] = ds[tn].values[::k]
                    store[f"{key}__bumpsim_S"] = ds["x"].values[::k] - sc.x0
                    store[f"{key}__bumpsim_vx"] = ds["vx"].values[::k]
                    store[f"{key}__bumpsim_omega"] = ds["omega"].values[::k]
                    if c["kind"] == "validation":
                        brec["rms_vx_vs_lammps"] = rms_first_passage(
                            ds["x"].values - sc.x0, ds["vx"].values,
                            {"S": r["x"] - sc.x0, "vx": r["vx"]})
            entry["bumpsim"] = "run"
        res["cases"].append(entry)
        write_all(res, store)          # after every case: a long run leaves usable results


def write_all(res, store):
    from bumpsim.result import atomic_output

    write_json(res, "lammps_friction.json")
    with atomic_output(RESULTS / "lammps_friction_traces.npz") as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **store)
    write_report(res)
    plot(res, store)


def _row_text(r):
    if "rest_trough" in r:
        ans = f"{r['status']}, trough {r['rest_trough']}, S_stop {r['S_stop']:.4f} m"
    else:
        ans = (f"{r['status']}, v̄ = {r.get('v_mean', float('nan')):.5f} m/s "
               f"(halves differ {100 * r.get('halves_rel_diff', float('nan')):.2g} %, "
               f"{r.get('n_pitches', 0)} pitches)")
        if "bumpsim_v_bar" in r:
            ans += f"; bumpsim's own: {r.get('bumpsim_regime')}, v_bar = {r['bumpsim_v_bar']:.5f}"
    return ans


def write_report(res):
    out = [f"# Friction peer check: bumpsim against LAMMPS ({res['lammps']})\n\n",
           "Body-mass damping, full dashpot, β = 0.5 (unless noted), β_s = 0, G = 100 GPa, the "
           "validation row; LAMMPS `jkr` (zero cohesion: Hertz, Coulomb bound μ F_n^h) + "
           f"`tangential mindlin/force` at Δt = {res['dt_lammps']:g} s unless noted. "
           "The bumpsim side: "
           + ("available." if not any(res["bumpsim_missing"].values()) else
              "**not yet available** in this bumpsim ("
              + "; ".join(f"{k}: {v}" for k, v in res["bumpsim_missing"].items() if v)
              + ").") + "\n\n"]
    rows = []
    for c in res["cases"]:
        for r in c["rows"]:
            if r["code"] != "lammps":
                what = "bumpsim"
            elif "linear_nohistory" in r["pair_coeff"]:
                what = f"LAMMPS frictionless, β {r['beta']}"
            else:
                what = f"LAMMPS {r['tangential']}, bound {r['bound']}, β {r['beta']}"
            rows.append((c["name"], what, f"{r['dt']:.0e}" if isinstance(r["dt"], float)
                         else r["dt"], _row_text(r), f"{r.get('spin_max', float('nan')):.3g}"))
        if c["kind"] == "slope":
            main = [r for r in c["rows"] if r["code"] == "lammps" and r["beta"] == 0.5
                    and r["tangential"] == "mindlin/force" and r["bound"] == "elastic"]
            by_dt = {r["dt"]: r["v_mean"] for r in main}
            if res["dt_lammps"] in by_dt and res["dt_check"] in by_dt:
                v1, v2 = by_dt[res["dt_lammps"]], by_dt[res["dt_check"]]
                ratio = res["dt_check"] / res["dt_lammps"]
                c["v_mean_lammps_extrapolated"] = v1 + (v1 - v2) / (ratio - 1.0)
                rows.append((c["name"], "LAMMPS, first-order extrapolation Δt → 0", "0",
                             f"v̄ = {c['v_mean_lammps_extrapolated']:.4f} m/s", ""))
        if isinstance(c.get("bumpsim"), str) and c["bumpsim"] != "run":
            rows.append((c["name"], "bumpsim", "", c["bumpsim"], ""))
    out.append(md_table(["case", "code / variant", "Δt (s)", "result", "max |ω| (rad/s)"],
                        rows))
    write_text("".join(out), "lammps_friction.md")


def plot(res, store):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from bumpsim.result import atomic_output

    cs = res["cases"]
    fig, axs = plt.subplots(2, 3, figsize=(14, 7.5))
    for ax in axs.flat[len(cs):]:
        ax.set_visible(False)
    for ax, c in zip(axs.flat, cs):
        key = c["name"].replace(" ", "_").replace("=", "")
        ax.plot(store[f"{key}__S"], store[f"{key}__vx"], "m-", lw=0.8, label="LAMMPS v_x")
        if f"{key}__bumpsim_S" in store:
            ax.plot(store[f"{key}__bumpsim_S"], store[f"{key}__bumpsim_vx"], "k--", lw=0.8,
                    label="bumpsim v_x")
        if c["mu"] > 0:
            ax.plot(store[f"{key}__S"], -store[f"{key}__omega"] * R_BODY, "c-", lw=0.5,
                    label="LAMMPS −ω r (rolling without slip: = |v|)")
        ax.set(xlabel="S (m)", ylabel="v_x, −ω r (m/s)", title=c["name"])
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    with atomic_output(RESULTS / "lammps_friction.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


if __name__ == "__main__":
    main()
