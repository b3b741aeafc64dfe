"""The default DEM time step chosen from measured error (issue 11 item 1).

    .venv/bin/python bench/dt_default.py            # ~10 min on 2 shared cores
    .venv/bin/python bench/dt_default.py --quick    # fewer samples, coarser check (~3 min)

``dt: auto`` sets ``Δt = dt_safety × T`` (``Scene.contact_period``). For a ladder of
``dt_safety`` values this script measures, against converged runs at a fixed ``Δt = DT_REF``
(1e-6 s; the reference's own trough is checked with a second run at ``DT_REF/2``):

1. **energy residual** (``max |E_t − E_t(0)| / E_k(0)``) of the validation scene (β 0.5,
   v0 0.5 m/s) and of a mixed sample (the workflow's mixed scene: seed 2019, 80 discs,
   gaps in mm, start on disc 21 or the next on the envelope, β 0.9, v0 0.5 m/s; sample 4, the
   one ``bench/work_precision.py`` uses); bound 1e-3;
2. **RMS v_x(S) error** on the same scenes against the converged run (forward sweep, as
   ``bench/work_precision.py``); bound 1e-4 m/s;
3. **rest trough** of every case of the conventions sweep (damping_mass {reduced, body} ×
   dashpot {full, no_tension} × β {0.5, 0.9} × v0 {0.3, 0.5, 1.0}, validation surface) equal to
   the converged one.

The rule: the largest ``dt_safety`` of the ladder at which *every* one of these holds (and at
every smaller ladder value, so that the choice is not an accident of one lucky point).

Reported beside the rule, not part of it: the rest troughs of all 9 β of the workflow's
conventions figure, the three measures on a population of the workflow's mixed samples
(0..39: how many stay within the bounds), the clump cases' S_stop (their kernel uses the same ``dt_safety``, shortened for a
rotating body), steps and kernel time. Writes ``bench/results/dt_default.json`` and ``.md``.
"""
from __future__ import annotations

import argparse
import glob
import json
import time

import numpy as np

from _common import RESULTS, ROOT, bumpsim, machine, md_table, write_json, write_text
from work_precision import first_passage, rms_vx

LADDER = [0.005, 0.0075, 0.01, 0.0125, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1]
#: mixed samples in the rule: sample 4, the mixed scene of bench/work_precision.py (the first
#: sample of seed 2019 that travels over more than a few discs; chosen there before this study)
RULE_MIXED_SAMPLES = [4]
DT_REF = 1e-6
ENERGY_MAX = 1e-3
RMS_VX_MAX = 1e-4
OUTPUT_EVERY = 2e-5     # dense samples for the v_x(S) comparison (as work_precision.py)

VALIDATION = {"contact": {"damping": 0.5}, "start": {"vx": 0.5}}


def mixed_scene(sample: int) -> dict:
    """The workflow's mixed scene (config/config.yaml `mixed`, gap reading `absolute`)."""
    return {"surface": {"kind": "mixed", "count": 80, "seed": 2019, "sample": sample,
                        "radius_mean": 0.04, "radius_sd": 0.01, "gap_mean": 0.02,
                        "gap_sd": 0.0065, "gap_reading": "absolute"},
            "start": {"disc": 21, "disc_policy": "next_on_envelope", "vx": 0.5},
            "contact": {"damping": 0.9}}


def convention_scene(mass, dashpot, beta, v0) -> dict:
    return {"contact": {"damping": beta, "damping_mass": mass, "dashpot": dashpot},
            "start": {"vx": v0}}


def with_solver(base: dict, solver: dict, output_every=1e-3) -> dict:
    cfg = {k: dict(v) for k, v in base.items()}
    cfg["solver"] = {"t_max": 60.0, "output_every": output_every, **solver}
    return cfg


def run(base, solver, dense=False):
    return bumpsim.run(with_solver(base, solver, OUTPUT_EVERY if dense else 1e-3))


def summary(ds) -> dict:
    a = ds.attrs
    return {"status": str(a["status"]), "S_stop": float(a["S_stop"]),
            "rest_trough": int(a["rest_trough"]), "energy_residual": float(a["energy_residual"]),
            "steps": int(a["steps"]), "wall_seconds": float(a["wall_seconds"]),
            "dt": float(a["dt"])}


def accuracy_scenes(mixed_samples) -> dict:
    out = {"validation": VALIDATION}
    out.update({f"mixed_{k}": mixed_scene(k) for k in mixed_samples})
    return out


def _accuracy_case(job):
    """Reference and ladder runs of one accuracy scene (dense output for v_x(S))."""
    base, ladder = job
    ref = run(base, {"dt": DT_REF}, dense=True)
    curve = first_passage(ref["S"].values, ref["vx"].values)
    rows = {}
    for s in ladder:
        ds = run(base, {"dt_safety": s}, dense=True)
        rows[s] = {**summary(ds), "rms_vx": rms_vx(ds, curve),
                   "err_S_stop": abs(float(ds.attrs["S_stop"]) - float(ref.attrs["S_stop"]))}
    return {"reference": summary(ref), "forward_range": float(curve[0].max()), "ladder": rows}


def _convention_case(job):
    (mass, dashpot, beta, v0), in_rule, ladder = job
    base = convention_scene(mass, dashpot, beta, v0)
    return {"damping_mass": mass, "dashpot": dashpot, "beta": beta, "v0": v0,
            "in_rule": in_rule, "reference": summary(run(base, {"dt": DT_REF})),
            "reference_half": summary(run(base, {"dt": DT_REF / 2})) if in_rule else None,
            "ladder": {s: summary(run(base, {"dt_safety": s})) for s in ladder}}


def _clump_case(job):
    """A clump scene at Δt = DT_REF and on the ladder; a run that raises is recorded as such."""
    path, ladder = job

    def one(override):
        try:
            return summary(bumpsim.run(path, [override]))
        except Exception as exc:                 # e.g. SceneError of a trough start
            return {"status": "error", "error": f"{type(exc).__name__}: {exc}",
                    "S_stop": float("nan"), "rest_trough": -1}

    return {"reference": one(f"solver.dt={DT_REF}"),
            "ladder": {s: one(f"solver.dt_safety={s}") for s in ladder}}


def _pool_map(fn, jobs, workers):
    if workers <= 1:
        return [fn(j) for j in jobs]
    import multiprocessing as mp

    with mp.get_context("fork").Pool(workers) as pool:
        return pool.map(fn, jobs, chunksize=1)


def measure(ladder, mixed_samples, n_population, full_betas, workers=2, checkpoint=None):
    """Run every stage (each case in a pool of ``workers`` processes; results are
    deterministic, the pool only shares the load). After each stage the results so far are
    written to ``checkpoint``; with ``checkpoint`` holding finished stages they are reused."""
    t_start = time.perf_counter()
    res = {}
    if checkpoint is not None and checkpoint.exists():
        res = json.loads(checkpoint.read_text(), object_hook=_float_keys)
    run(VALIDATION, {"dt": 1e-4})                                  # JIT / cache warm-up
    betas_rule = [0.5, 0.9]
    betas_info = [b for b in (0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8) if full_betas]
    combos = [(m, d) for m in ("reduced", "body") for d in ("full", "no_tension")]
    stages = [
        ("accuracy", _accuracy_case,
         {name: (base, ladder) for name, base in accuracy_scenes(mixed_samples).items()}),
        ("conventions", _convention_case,
         {f"{m}/{d}/beta={b}/v0={v}": ((m, d, b, v), True, ladder)
          for m, d in combos for b in betas_rule for v in (0.3, 0.5, 1.0)}),
        ("clumps", _clump_case,
         {p.rsplit("/", 1)[1].removesuffix(".yaml"): (p, ladder) for p in
          sorted(glob.glob(str(ROOT / "config" / "scenes" / "clumps" / "*.yaml")))}),
        ("population", _accuracy_case,
         {str(k): (mixed_scene(k), ladder) for k in range(n_population)}),
        ("conventions_info", _convention_case,
         {f"{m}/{d}/beta={b}/v0={v}": ((m, d, b, v), False, ladder)
          for m, d in combos for b in betas_info for v in (0.3, 0.5, 1.0)}),
    ]
    for stage, fn, jobs in stages:
        done = res.get(stage, {})
        todo = {k: j for k, j in jobs.items() if k not in done}
        if todo:
            done.update(zip(todo, _pool_map(fn, list(todo.values()), workers)))
        res[stage] = {k: done[k] for k in jobs}
        print(f"{stage}: {len(jobs)} cases ({len(todo)} run) "
              f"[{time.perf_counter() - t_start:.0f} s]", flush=True)
        if checkpoint is not None:
            checkpoint.write_text(json.dumps(res, default=float))
    res["conventions"] = {**res["conventions"], **res.pop("conventions_info")}
    res["seconds"] = time.perf_counter() - t_start
    return res


def _float_keys(d):
    """JSON object hook: ladder keys (dt_safety values) back to floats."""
    out = {}
    for k, v in d.items():
        try:
            out[float(k) if "." in k else k] = v
        except ValueError:
            out[k] = v
    return out


def verdicts(res, ladder) -> dict:
    """Per ladder value: does each criterion of the rule hold?"""
    out = {}
    for s in ladder:
        acc = res["accuracy"]
        e = max(v["ladder"][s]["energy_residual"] for v in acc.values())
        r = max(v["ladder"][s]["rms_vx"] for v in acc.values())
        conv = [v for v in res["conventions"].values() if v["in_rule"]]
        moved = [k for k, v in res["conventions"].items() if v["in_rule"]
                 and v["ladder"][s]["rest_trough"] != v["reference"]["rest_trough"]]
        bad_status = [k for k, v in res["conventions"].items() if v["in_rule"]
                      and v["ladder"][s]["status"] != v["reference"]["status"]]
        out[s] = {"max_energy_residual": e, "max_rms_vx": r, "energy_ok": e <= ENERGY_MAX,
                  "rms_ok": r <= RMS_VX_MAX, "troughs_ok": not moved and not bad_status,
                  "troughs_moved": moved, "conventions_in_rule": len(conv)}
        out[s]["ok"] = out[s]["energy_ok"] and out[s]["rms_ok"] and out[s]["troughs_ok"]
    def largest(key):                      # the largest value with every smaller one also ok
        best = None
        for s in ladder:
            if not out[s][key]:
                break
            best = s
        return best

    return {"per_safety": out, "chosen": largest("ok"),
            "alone": {k: largest(k) for k in ("energy_ok", "rms_ok", "troughs_ok")}}


def markdown(res, v, ladder, meta) -> str:
    acc = res["accuracy"]
    val = acc["validation"]["ladder"]
    lines = ["# Default time step from measured error (bench/dt_default.py)\n",
             f"{meta['cpu']}, {meta['logical_cpus']} logical CPUs (shared), load average at "
             f"start {meta['load_average'][0]:.2f}, at end {res['load_end']:.2f}; "
             f"{res['seconds']:.0f} s. References: fixed Δt = {DT_REF:g} s. Accuracy scenes: "
             f"validation and mixed sample(s) {', '.join(k[6:] for k in acc if k != 'validation')} "
             "(the workflow's mixed scene, gaps in mm). Bounds: energy residual ≤ "
             f"{ENERGY_MAX:g}, RMS v_x(S) error ≤ {RMS_VX_MAX:g} m/s, every rest trough of the "
             f"{v['per_safety'][ladder[0]]['conventions_in_rule']} conventions cases equal to the "
             "converged one.\n",
             "## The rule\n"]
    rows = []
    for s in ladder:
        p = v["per_safety"][s]
        rows.append((f"{s:g}", f"{val[s]['dt']:.3g}", f"{1 / s:.0f}", f"{val[s]['steps']:,}",
                     f"{val[s]['wall_seconds']:.3f}", f"{p['max_energy_residual']:.2e}",
                     f"{p['max_rms_vx']:.2e}",
                     "all equal" if p["troughs_ok"] else f"{len(p['troughs_moved'])} moved",
                     "**yes**" if p["ok"] else "no"))
    lines.append(md_table(["dt_safety", "Δt validation (s)", "steps per period",
                           "steps (validation)", "kernel (s; see the load)", "max energy residual",
                           "max RMS Δv_x (m/s)", "rest troughs", "all hold"], rows))
    names = {"energy_ok": "energy residual", "rms_ok": "RMS Δv_x(S)", "troughs_ok": "rest troughs"}
    lines.append("\nEach criterion alone would allow: " + ", ".join(
        f"{names[k]} {'none' if x is None else f'{x:g}'}" for k, x in v["alone"].items()) + ".\n")
    if v["chosen"] is None:
        lines.append("\nNo value of the ladder satisfies every criterion.\n")
    else:
        lines.append(f"\nChosen: **dt_safety = {v['chosen']:g}** — the largest value of the "
                     "ladder at which every criterion holds at it and at every smaller value.\n")

    lines.append("\n## Per scene: energy residual / RMS Δv_x(S) (m/s) / |ΔS_stop| (m)\n")
    hdr = ["scene", "ref S_stop (m)"] + [f"{s:g}" for s in ladder]
    rows = []
    for name, d in acc.items():
        rows.append([name, f"{d['reference']['S_stop']:.6f}"] + [
            f"{d['ladder'][s]['energy_residual']:.1e} / {d['ladder'][s]['rms_vx']:.1e} / "
            f"{d['ladder'][s]['err_S_stop']:.0e}" for s in ladder])
    lines.append(md_table(hdr, rows))

    lines.append("\n## Conventions sweep: rest trough (converged; moved at dt_safety …)\n")
    rows = []
    for key, d in res["conventions"].items():
        moved = [f"{s:g}→{d['ladder'][s]['rest_trough']}" for s in ladder
                 if d["ladder"][s]["rest_trough"] != d["reference"]["rest_trough"]]
        rows.append((d["damping_mass"], d["dashpot"], d["beta"], d["v0"],
                     "yes" if d["in_rule"] else "info", d["reference"]["rest_trough"],
                     d["reference_half"]["rest_trough"] if d["reference_half"] else "",
                     ", ".join(moved) or "—",
                     f"{max(d['ladder'][s]['energy_residual'] for s in ladder):.1e}"))
    lines.append(md_table(["damping_mass", "dashpot", "β", "v0", "in rule",
                           f"trough Δt={DT_REF:g}", f"trough Δt={DT_REF / 2:g}", "moved (dt_safety→trough)",
                           "max residual on ladder"], rows))

    if res["population"]:
        pop = res["population"]
        n = len(pop)
        lines.append(f"\n## Mixed samples 0–{n - 1} (info, not in the rule)\n\nThe same measures on "
                     "the first samples of the workflow's mixed experiment (absolute gaps). "
                     "'forward range' = the S range of the v_x(S) comparison (max S of the "
                     "converged run's forward sweep): median "
                     f"{np.median([d['forward_range'] for d in pop.values()]):.2f} m.\n")
        rows = []
        for s in ladder:
            rms = np.array([d["ladder"][s]["rms_vx"] for d in pop.values()])
            en = np.array([d["ladder"][s]["energy_residual"] for d in pop.values()])
            moved = [k for k, d in pop.items()
                     if d["ladder"][s]["rest_trough"] != d["reference"]["rest_trough"]]
            rows.append((f"{s:g}", f"{int((rms <= RMS_VX_MAX).sum())} / {n}",
                         f"{np.median(rms):.1e}", f"{rms.max():.1e}",
                         f"{int((en <= ENERGY_MAX).sum())} / {n}", f"{en.max():.1e}",
                         f"{n - len(moved)} / {n}", ", ".join(map(str, moved)) or "—"))
        lines.append(md_table(["dt_safety", f"RMS Δv_x ≤ {RMS_VX_MAX:g}", "median RMS Δv_x",
                               "max RMS Δv_x", f"residual ≤ {ENERGY_MAX:g}", "max residual",
                               "same rest trough", "moved"], rows))

    lines.append(f"\n## Clump cases: S_stop (m) against Δt = {DT_REF:g} s (info)\n")
    hdr = ["case", "ref S_stop", "ref trough"] + [f"{s:g}" for s in ladder]
    rows = []
    for name, d in res["clumps"].items():
        ref = d["reference"]
        rows.append([name, f"{ref['S_stop']:.6f}", ref["rest_trough"]] + [
            f"{d['ladder'][s]['S_stop'] - ref['S_stop']:+.1e} ({d['ladder'][s]['rest_trough']}, "
            f"{d['ladder'][s]['status']})" for s in ladder])
    lines.append(md_table(hdr, rows))
    lines.append("\nCells: S_stop − S_stop(ref) (rest trough, status).\n")
    errors = sorted({r["error"] for d in res["clumps"].values()
                     for r in [d["reference"], *d["ladder"].values()] if "error" in r})
    if errors:
        lines.append("Runs that raised: " + "; ".join(errors) + "\n")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="β {0.5, 0.9} only, 10 population "
                   "samples")
    p.add_argument("--ladder", type=float, nargs="+", default=LADDER)
    p.add_argument("--mixed", type=int, nargs="+", default=RULE_MIXED_SAMPLES,
                   help="mixed samples in the rule (default: %(default)s)")
    p.add_argument("--population", type=int, default=40,
                   help="mixed samples 0..n-1 measured beside the rule (info)")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    p.add_argument("--report-partial", action="store_true",
                   help="only write the tables of the stages finished in the checkpoint")
    p.add_argument("--resume", action="store_true",
                   help="reuse the finished stages of bench/results/dt_default.partial.json")
    a = p.parse_args(argv)
    import os

    meta = machine()
    ladder = sorted(a.ladder)
    n_population = min(10, a.population) if a.quick else a.population
    ckpt = RESULTS / "dt_default.partial.json"
    if a.report_partial:            # the tables of the finished stages, nothing run
        res = json.loads(ckpt.read_text(), object_hook=_float_keys)
        res.setdefault("population", {})
        res["conventions"] = {**res.get("conventions", {}), **res.pop("conventions_info", {})}
        res.setdefault("clumps", {})
        res.setdefault("seconds", float("nan"))
        res["load_end"] = os.getloadavg()[0]
        v = verdicts(res, ladder)
        write_text(markdown(res, v, ladder, meta) + "\n(Partial: the stages finished so far.)\n",
                   "dt_default.md")
        print(f"chosen dt_safety = {v['chosen']}")
        return
    if not a.resume and ckpt.exists():
        ckpt.unlink()
    RESULTS.mkdir(parents=True, exist_ok=True)
    res = measure(ladder, a.mixed, n_population, full_betas=not a.quick, workers=a.workers,
                  checkpoint=ckpt)
    res["load_end"] = os.getloadavg()[0]
    v = verdicts(res, ladder)
    out = {"machine": meta, "ladder": ladder, "dt_ref": DT_REF, "bounds":
           {"energy_residual": ENERGY_MAX, "rms_vx": RMS_VX_MAX}, "results": res, "verdict": v}
    write_json(out, "dt_default.json")
    write_text(markdown(res, v, ladder, meta), "dt_default.md")
    ckpt.unlink()
    print(f"chosen dt_safety = {v['chosen']}")


if __name__ == "__main__":
    main()
