"""``solver.end: trapped`` against full runs to rest (issue 11, the reproduction's kernel cost;
docs/performance.md §4b).

Every DEM run of three experiments, as the workflow builds them (config/config.yaml,
workflow/rules/common.smk): ``mixed`` (2 gap readings x 250 samples), ``conventions`` (DEM:
v0 x damping_mass x dashpot x beta = 108) and ``gap_sweep`` (r-bar x eta = 44). Each case is
run twice in this process, interleaved: to rest (the default) and with ``solver.end: trapped``.
Per case: status and rest trough equal, |ΔS_stop|, the collision records of the full run before
``t_trapped`` bitwise equal to the trapped run's (and the records the full run adds after it),
steps, kernel time (``wall_seconds``) and the thread CPU of the whole ``simulate`` (kernel +
equilibrium), the largest E_m of the full run after ``t_trapped`` against the barrier the test
used (the argument of ``bumpsim.solvers.equilibrium``, checked), and every summary metric of
``bumpsim.experiments.metrics.run_metrics`` that differs.

Writes ``bench/results/trapped.json`` (per case) and ``trapped.md`` (the tables).
``--quick``: 20 mixed samples, 12 conventions, 8 gap cases.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from _common import bumpsim, machine, md_table, write_json, write_text

from bumpsim.api import simulate
from bumpsim.experiments.metrics import run_metrics
from bumpsim.result import to_dataset
from bumpsim.solvers import equilibrium as eq
from bumpsim.solvers.driver import disc_arrays
from bumpsim.trajectory import DEM_COLLISION_FIELDS


def mixed_cases(n):
    g = {"absolute": (0.02, 0.0065), "percent": (20.0, 6.5)}
    out = []
    for reading in ("absolute", "percent"):
        for k in range(n):
            out.append((f"mixed/{reading}/{k:03d}", [
                ("surface.kind", "mixed"), ("surface.count", 80), ("surface.seed", 2019),
                ("surface.radius_mean", 0.04), ("surface.radius_sd", 0.01),
                ("surface.gap_reading", reading), ("surface.gap_mean", g[reading][0]),
                ("surface.gap_sd", g[reading][1]), ("start.disc", 21),
                ("start.disc_policy", "next_on_envelope"), ("start.vx", 0.5),
                ("contact.damping", 0.9), ("solver.method", "dem"), ("surface.sample", k)]))
    return out


def convention_cases(quick):
    out = []
    betas = [0.1, 0.5, 0.9] if quick else [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    for v0 in ([0.5] if quick else [0.3, 0.5, 1.0]):
        for dm in ("reduced", "body"):
            for dp in ("full", "no_tension"):
                for b in betas:
                    out.append((f"conventions/v0~{v0}/{dm}/{dp}/beta~{b}", [
                        ("start.vx", v0), ("solver.method", "dem"),
                        ("contact.damping_mass", dm), ("contact.dashpot", dp),
                        ("contact.damping", b)]))
    return out


def gap_cases(quick):
    out = []
    for r in ([0.05, 0.07] if quick else [0.04, 0.05, 0.06, 0.07]):
        for eta in ([0.0, 0.3, 0.6, 1.0] if quick else
                    [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]):
            out.append((f"gap_sweep/r~{r}/eta~{eta}", [
                ("start.vx", 1.0), ("contact.damping", 0.9), ("solver.method", "dem"),
                ("surface.radius", r), ("surface.gap_ratio", eta)]))
    return out


def timed(scene):
    c0 = time.thread_time()
    traj = simulate(scene)
    return traj, time.thread_time() - c0


def trough(scene, x):
    return int(np.searchsorted(scene.base_x, x, side="right"))


def compare(name, sets):
    full_sc = bumpsim.load_scene(None, sets)
    trap_sc = bumpsim.load_scene(None, sets + [("solver.end", "trapped")])
    full, cpu_full = timed(full_sc)
    trap, cpu_trap = timed(trap_sc)
    xs = full_sc.x0
    a = trap.extra_attrs
    t_tr = float(a["t_trapped"])
    rec = {"case": name, "status_full": full.status, "status_trapped": trap.status,
           "rest_by": a["rest_by"], "t_trapped": t_tr, "t_end_full": float(full.samples["time"][-1]),
           "troughs_integrated": int(a["troughs_integrated"]), "trap_waits": int(a["trap_waits"]),
           "steps_full": full.steps, "steps_trapped": trap.steps,
           "kernel_full_s": full.wall_seconds, "kernel_trapped_s": trap.wall_seconds,
           "cpu_full_s": cpu_full, "cpu_trapped_s": cpu_trap,
           "S_full": float(full.samples["x"][-1] - xs), "S_trapped": float(trap.samples["x"][-1] - xs)}
    rec["dS"] = rec["S_trapped"] - rec["S_full"]
    ct_all = full.collisions["collision_t"]
    rec["t_last_collision"] = float(ct_all[-1]) if len(ct_all) else 0.0
    rec["trough_full"] = trough(full_sc, full.samples["x"][-1])
    rec["trough_trapped"] = trough(full_sc, trap.samples["x"][-1])
    ct = full.collisions["collision_t"]
    before = ct < t_tr if np.isfinite(t_tr) else np.ones(len(ct), bool)
    rec["collisions_after_trap"] = int(np.sum(~before))
    rec["collisions_equal"] = bool(
        int(before.sum()) == len(trap.collisions["collision_t"]) and all(
            full.collisions[f][before].tobytes() == trap.collisions[f].tobytes()
            for f in DEM_COLLISION_FIELDS))
    rec["collision_fields_differ"] = sorted(
        f for f in DEM_COLLISION_FIELDS if int(before.sum()) == len(trap.collisions[f])
        and full.collisions[f][before].tobytes() != trap.collisions[f].tobytes())
    if rec["collision_fields_differ"] == ["collision_E_s_max"]:
        # the last record's peak strain runs to the end of the run: compare the others
        k = int(before.sum()) - 1
        rec["last_E_s_max_diff"] = float(trap.collisions["collision_E_s_max"][k]
                                         - full.collisions["collision_E_s_max"][k])
        rec["collisions_equal_but_last_E_s_max"] = bool(
            full.collisions["collision_E_s_max"][before][:k].tobytes()
            == trap.collisions["collision_E_s_max"][:k].tobytes())
    it = full.impacts["impact_t"]
    rec["impacts_after_trap"] = int(np.sum(it >= t_tr)) if np.isfinite(t_tr) else 0
    rec["dE_dissipated"] = float(trap.samples["E_beta"][-1] - full.samples["E_beta"][-1])
    # the argument, checked: the full run's E_m after t_trapped stays below the barrier used
    if np.isfinite(t_tr):
        s = full.samples
        after = s["time"] > t_tr
        e_m = (s["E_k"] + s["E_s"] + s["U"])[after]
        arr = disc_arrays(full_sc)
        arr = dict(arr, y_floor=eq.guard_floor(full_sc, arr))    # as the trapped run has it
        tl, trr = eq.trap_barriers(full_sc, arr, float(full.extra_attrs["dt"]), full_sc.x0,
                                   full_sc.y0, full_sc.vx0, full_sc.vy0)
        i = int(np.clip(np.searchsorted(full_sc.base_x, a["x_trapped"], side="right") - 1, 0,
                        len(full_sc.base_x) - 1))
        rec["barrier_margin_J"] = float(min(tl[i], trr[i]) - e_m.max()) if e_m.size else np.nan
        rec["E_rocking_J"] = float(a["E_rocking"])
    else:
        rec["barrier_margin_J"] = np.nan
        rec["E_rocking_J"] = np.nan
    m_full, g_full = run_metrics(to_dataset(full_sc, full), 15, full_sc.config)
    m_trap, g_trap = run_metrics(to_dataset(trap_sc, trap), 15, trap_sc.config)
    rec["ragged_differ"] = sorted(
        k for k in g_full if k != "__params__" and not np.array_equal(
            np.asarray(g_full[k], dtype=float), np.asarray(g_trap[k], dtype=float),
            equal_nan=True))
    diff = {}
    for k, v in m_full.items():
        w = m_trap[k]
        if not (v == w or (isinstance(v, float) and np.isnan(v) and np.isnan(w))):
            diff[k] = float(w) - float(v)
    rec["metric_diffs"] = diff
    return rec


def experiment_rows(recs):
    rows = []
    for exp in ("mixed", "conventions", "gap_sweep"):
        rs = [r for r in recs if r["case"].startswith(exp + "/")]
        if not rs:
            continue
        ended = [r for r in rs if r["rest_by"] == "equilibrium"]
        sf = sum(r["steps_full"] for r in rs)
        st = sum(r["steps_trapped"] for r in rs)
        kf = sum(r["kernel_full_s"] for r in rs)
        kt = sum(r["kernel_trapped_s"] for r in rs)
        cf = sum(r["cpu_full_s"] for r in rs)
        ct = sum(r["cpu_trapped_s"] for r in rs)
        rows.append({
            "experiment": exp, "runs": len(rs), "ended_trapped": len(ended),
            "status_equal": sum(r["status_full"] == r["status_trapped"] for r in rs),
            "trough_equal": sum(r["trough_full"] == r["trough_trapped"] for r in rs),
            "max_abs_dS": max(abs(r["dS"]) for r in rs),
            "collisions_equal": sum(r["collisions_equal"] for r in rs),
            "runs_with_collisions_after_trap": sum(r["collisions_after_trap"] > 0 for r in rs),
            "troughs_integrated": sum(r["troughs_integrated"] for r in rs),
            "trap_waits": sum(r["trap_waits"] for r in rs),
            "min_barrier_margin_J": float(np.nanmin([r["barrier_margin_J"] for r in rs]
                                                    + [np.inf])),
            "max_abs_dE_dissipated": max(abs(r["dE_dissipated"]) for r in rs),
            "steps_full": sf, "steps_trapped": st, "steps_saved": 1 - st / sf,
            # at a fixed Δt per run, steps ∝ simulated time: the share of each run's steps
            # after its last primary collision, and after t_trapped (medians over the runs)
            "median_share_after_last_collision": float(np.median(
                [1 - r["t_last_collision"] / r["t_end_full"] for r in rs])),
            "median_share_after_t_trapped": float(np.median(
                [1 - r["steps_trapped"] / r["steps_full"] for r in rs])),
            "kernel_full_s": kf, "kernel_trapped_s": kt, "kernel_ratio": kf / kt,
            "cpu_full_s": cf, "cpu_trapped_s": ct, "cpu_ratio": cf / ct})
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true")
    a = p.parse_args(argv)
    cases = (mixed_cases(10 if a.quick else 250) + convention_cases(a.quick)
             + gap_cases(a.quick))
    info = machine()
    compare(*cases[0])          # warm-up: numba cache load
    recs = []
    t0 = time.time()
    for n, (name, sets) in enumerate(cases):
        recs.append(compare(name, sets))
        if n % 50 == 0:
            print(f"{n}/{len(cases)} {time.time() - t0:.0f} s", flush=True)
    rows = experiment_rows(recs)
    metric_counts = {}
    for r in recs:
        for k, v in r["metric_diffs"].items():
            c = metric_counts.setdefault(k, [0, 0.0])
            c[0] += 1
            c[1] = max(c[1], abs(v))
    info["load_average_end"] = list(__import__("os").getloadavg())
    write_json({"machine": info, "experiments": rows, "metric_diffs": metric_counts,
                "cases": recs}, "trapped" + ("_quick" if a.quick else "") + ".json")
    md = ["# `solver.end: trapped` vs full runs to rest (bench/trapped.py)\n",
          f"{info['cpu']}, {info['logical_cpus']} logical CPUs, load average "
          f"{info['load_average'][0]:.1f} at start, {info['load_average_end'][0]:.1f} at end; "
          f"numba {info['numba']}. Each case run to rest and trapped, interleaved, one process; "
          "kernel = `wall_seconds` (the kernel calls), CPU = thread CPU of `simulate` (kernel + "
          "equilibrium + driver).\n"]
    hdr = ["experiment", "runs", "ended trapped", "status equal", "trough equal",
           "max abs ΔS_stop (m)", "collisions before t_trapped bitwise equal",
           "runs with collisions after t_trapped", "troughs integrated (>1 minimum)",
           "waits for an untouched disc",
           "min barrier − max E_m after t_trapped (J)", "max abs ΔE_dissipated (J)",
           "steps full", "steps trapped", "steps saved",
           "median share of a run after its last collision / after t_trapped", "kernel full / trapped (s)",
           "kernel ratio", "CPU full / trapped (s)", "CPU ratio"]
    md.append(md_table(hdr, [[
        r["experiment"], r["runs"], r["ended_trapped"], r["status_equal"], r["trough_equal"],
        f"{r['max_abs_dS']:.2e}", r["collisions_equal"], r["runs_with_collisions_after_trap"],
        r["troughs_integrated"], r["trap_waits"], f"{r['min_barrier_margin_J']:.3g}",
        f"{r['max_abs_dE_dissipated']:.2e}", f"{r['steps_full']:,}",
        f"{r['steps_trapped']:,}", f"{100 * r['steps_saved']:.1f} %",
        f"{100 * r['median_share_after_last_collision']:.0f} % / "
        f"{100 * r['median_share_after_t_trapped']:.0f} %",
        f"{r['kernel_full_s']:.2f} / {r['kernel_trapped_s']:.2f}", f"{r['kernel_ratio']:.2f}",
        f"{r['cpu_full_s']:.2f} / {r['cpu_trapped_s']:.2f}", f"{r['cpu_ratio']:.2f}"]
        for r in rows]))
    md.append("\nSummary metrics (`run_metrics`) that differ between the two ends: runs, "
              "largest |difference|\n")
    md.append(md_table(["metric", "runs", "max abs difference"],
                       [[k, v[0], f"{v[1]:.3g}"] for k, v in sorted(metric_counts.items())]))
    ragged = {}
    for r in recs:
        for k in r["ragged_differ"]:
            ragged[k] = ragged.get(k, 0) + 1
    md.append("\nPer-run lists of the summary (`run_metrics`' ragged part: collision lists, "
              "first impacts, pitches, base radii and gaps) that differ: "
              + (", ".join(f"{k} ({n} runs)" for k, n in sorted(ragged.items())) or "none")
              + ".\n")
    write_text("\n".join(md), "trapped" + ("_quick" if a.quick else "") + ".md")
    print("\n".join(md))


if __name__ == "__main__":
    main()
