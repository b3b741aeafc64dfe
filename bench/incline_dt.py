"""The incline group's time step and run length, chosen from measured error (issue 11; the
group's CPU): every run of the workflow's incline batches at a ladder of ``solver.dt_safety``
(and optionally of ``solver.t_max``) against a finer reference.

    .venv/bin/python bench/incline_dt.py [--ref 0.005] [--ladder 0.02,0.03,0.05]
        [--t-max 30] [--config config/config.yaml]

The cases are exactly the workflow's: the `bumpsim batch` command lines of rule batch for
`results/incline/batches/*.nc`, read from a Snakemake dry run of the given config, run here in
one process (`bumpsim.experiments.run_batch`) with `solver.dt_safety` (and `solver.t_max`)
overridden. Per run, against the reference (dt_safety ``--ref``, same t_max):

- the regime (trapped / steady / accelerating / undetermined) must be the same;
- a run steady in both: |v̄ / v̄_ref − 1| ≤ 1 % (v̄ pitch-synchronous on the second half);
- reported beside: the rest trough of runs trapped in both, the kernel steps.

The rule, per part of the group (:func:`choose`): the largest ladder value at which, at it
and at every smaller one, every run has the reference's regime, its steady v̄ within 1 % and
its rest trough, except runs that already fail at the finest ladder value (not converged at it
either; listed by name). Writes ``bench/results/incline_dt.json`` and ``.md``
(``--from-json`` redoes the tables from the JSON).
"""
from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
import time

import numpy as np

from _common import ROOT, machine, md_table, write_json, write_text

REGIME = {1: "trapped", 2: "steady", 3: "accelerating", 4: "undetermined"}
VBAR_TOL = 0.01


def workflow_batches(config: str) -> dict:
    """name -> (sets, sweeps) of the incline batches, from the workflow's own command lines."""
    out = subprocess.run(
        [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "--directory",
         "/tmp/incline_dt_dry", "-n", "-p", "--forceall", "--configfile", config,
         "--config", "cli=bumpsim", "--", "incline"],
        capture_output=True, text=True, cwd=ROOT)
    batches = {}
    for line in out.stdout.splitlines():
        if " batch -o results/incline/batches/" not in line:
            continue
        words = shlex.split(line.split(">")[0])
        name = words[words.index("-o") + 1].rsplit("/", 1)[1][:-3]
        sets = [w.split("=", 1)[1] for w in words if w.startswith("--set=")]
        sweeps = [w.split("=", 1)[1] for w in words if w.startswith("--sweep=")]
        batches[name] = (sets, sweeps)
    if not batches:
        raise SystemExit(f"no incline batches in the dry run of {config}:\n{out.stdout[-2000:]}"
                         f"\n{out.stderr[-2000:]}")
    return batches


def run_all(batches: dict, dt_safety: float, t_max: float | None) -> dict:
    from bumpsim.experiments import parse_sweep, run_batch

    rows = {}
    for name, (sets, sweeps) in batches.items():
        extra = [f"solver.dt_safety={dt_safety}"] if dt_safety is not None else []
        if t_max is not None:
            extra.append(f"solver.t_max={t_max}")
        t0 = time.process_time()
        s = run_batch(None, sets + extra, [parse_sweep(w) for w in sweeps], show_progress=False)
        cpu = time.process_time() - t0
        for i in range(s.sizes["run"]):
            rows[f"{name}/{s['case'].values[i]}"] = {
                "part": name, "regime": REGIME[int(s["regime"].values[i])],
                "v_bar": float(s["v_bar"].values[i]), "status": int(s["status"].values[i]),
                "rest_trough": int(s["rest_trough"].values[i]),
                "S_stop": float(s["S_stop"].values[i]), "steps": int(s["steps"].values[i]),
                "kernel_s": float(s["wall_seconds"].values[i])}
        rows[f"{name}/__cpu__"] = {"part": name, "cpu_s": cpu}
        print(f"dt_safety {dt_safety} t_max {t_max}: {name} {s.sizes['run']} runs, "
              f"{cpu:.1f} s CPU", flush=True)
    return rows


def compare(ref: dict, got: dict) -> dict:
    """Per run: regime change, relative v̄ difference of runs steady in both, trough change."""
    out = {}
    for key, r in ref.items():
        if key.endswith("__cpu__"):
            continue
        g = got[key]
        d = {"regime_ref": r["regime"], "regime": g["regime"],
             "regime_same": r["regime"] == g["regime"], "dv": None, "trough_same": None}
        if r["regime"] == g["regime"] == "steady":
            d["dv"] = g["v_bar"] / r["v_bar"] - 1.0
        if r["regime"] == g["regime"] == "trapped":
            d["trough_same"] = r["rest_trough"] == g["rest_trough"]
        out[key] = d
    return out


def summary_rows(ref, runs, cmp, values):
    parts = sorted({r["part"] for r in ref.values()})
    rows = []
    for v in values:
        c, g = cmp[v], runs[v]
        for part in parts + ["all"]:
            keys = [k for k in c if part == "all" or ref[k]["part"] == part]
            dv = [abs(c[k]["dv"]) for k in keys if c[k]["dv"] is not None]
            tr = [c[k]["trough_same"] for k in keys if c[k]["trough_same"] is not None]
            steps = sum(g[k]["steps"] for k in keys)
            steps_ref = sum(ref[k]["steps"] for k in keys)
            rows.append([f"{v:g}", part, len(keys),
                         sum(not c[k]["regime_same"] for k in keys), len(dv),
                         f"{np.median(dv) * 100:.3f}" if dv else "—",
                         f"{max(dv) * 100:.3f}" if dv else "—",
                         sum(dv_ > VBAR_TOL for dv_ in dv), f"{sum(tr)}/{len(tr)}",
                         f"{steps:.3g}", f"{steps / steps_ref:.3f}"])
    return rows


#: parts whose outputs are the regime, v̄ and the rest trough of each run (what the rule
#: checks); `level` gives the per-pitch friction law of trapped level runs, not checked here:
#: it keeps the group's value
RULE_PARTS = ("vbar", "independence", "trapping", "phase", "random")


def _fails(d) -> bool:
    return (not d["regime_same"] or (d["dv"] is not None and abs(d["dv"]) > VBAR_TOL)
            or d["trough_same"] is False)


def choose(cmp: dict, ref: dict, ladder: list) -> tuple[dict, set]:
    """Per part (``phase_v0~*`` batches together): the largest ladder value at which, at it
    and at every smaller one, every run has the reference's regime, its steady v̄ within 1 %
    and its rest trough, except runs that already fail at the finest ladder value (not
    converged at it either)."""
    unconverged = {k for k, d in cmp[ladder[0]].items() if _fails(d)}
    chosen = {}
    for part in RULE_PARTS:
        keys = [k for k in cmp[ladder[0]] if ref[k]["part"].split("_v0~")[0] == part]
        best = None
        for v in ladder:
            if any(_fails(cmp[v][k]) for k in keys if k not in unconverged):
                break
            best = v
        chosen[part] = best
    return chosen, unconverged


def derived(rows: dict) -> str:
    """The random part's headline: mean v̄ of the random rows against the uniform row."""
    mixed = [r["v_bar"] for k, r in rows.items() if k.startswith("random/kind~mixed")]
    uni = rows.get("random/kind~uniform_sample~0", {}).get("v_bar", float("nan"))
    if not mixed:
        return "—"
    return (f"{np.mean(mixed):.4f} (sd {np.std(mixed, ddof=1):.4f}) vs {uni:.4f}: "
            f"{(np.mean(mixed) / uni - 1) * 100:+.2f} %")


def t_max_study(args) -> None:
    """``--t-max-ladder``: the runs at the configured time steps with shorter ``solver.t_max``
    against the configured run (t_max of the config). The trajectory up to the shorter t_max is
    the same (same Δt); what changes is the window of v̄ (the second half of the run) and the
    regime test on it. Per part: the shortest t_max at which, at it and at every longer one,
    every run keeps the configured run's regime, steady v̄ within 1 % and rest trough (no
    exclusions)."""
    ladder = sorted((float(x) for x in args.t_max_ladder.split(",")), reverse=True)
    m = machine()
    t0 = time.time()
    batches = workflow_batches(args.config)
    ref = run_all(batches, None, None)
    runs = {v: run_all(batches, None, v) for v in ladder}
    cmp = {v: compare(ref, runs[v]) for v in ladder}
    chosen = {}
    for part in RULE_PARTS + ("level",):
        keys = [k for k in cmp[ladder[0]] if ref[k]["part"].split("_v0~")[0] == part]
        best = None
        for v in ladder:
            if any(_fails(cmp[v][k]) for k in keys):
                break
            best = v
        chosen[part] = best
    head = ["t_max (s)", "part", "runs", "regime changed", "steady in both",
            "median |Δv̄|/v̄ (%)", "max |Δv̄|/v̄ (%)", "beyond 1 %", "same rest trough",
            "steps", "steps / configured"]
    changed = {v: sorted(f"{k}: {d['regime_ref']} → {d['regime']}" for k, d in cmp[v].items()
                         if not d["regime_same"]) for v in ladder}
    beyond = {v: sorted(f"{k}: {d['dv'] * 100:+.2f} %" for k, d in cmp[v].items()
                        if d["dv"] is not None and abs(d["dv"]) > VBAR_TOL) for v in ladder}
    lines = ["# Incline group: run length from measured error (bench/incline_dt.py "
             "--t-max-ladder)", "",
             f"{m.get('cpu', '')}, load average at start "
             f"{', '.join(f'{x:.1f}' for x in m.get('load_average', []))}; {m.get('date', '')}; "
             f"{time.time() - t0:.0f} s wall.", "",
             "Every run of the workflow's incline batches at its configured time step, with "
             f"solver.t_max {', '.join(f'{v:g}' for v in ladder)} s against the configured run. "
             "Rule per part: the shortest t_max at which, at it and at every longer one, every "
             f"run keeps the configured run's regime, steady v̄ within {VBAR_TOL:.0%} and rest "
             "trough (no exclusions).", "",
             md_table(["part", "shortest t_max (s)"],
                      [[p, f"**{v:g}**" if v is not None else "none (keeps the config's)"]
                       for p, v in chosen.items()]),
             md_table(head, summary_rows(ref, runs, cmp, ladder)), ""]
    for v in ladder:
        lines += [f"t_max {v:g}: regime changes: " + ("; ".join(changed[v]) or "none")
                  + "; v̄ beyond 1 %: " + ("; ".join(beyond[v]) or "none"), ""]
    write_text("\n".join(lines), f"incline_tmax{args.tag}.md")
    write_json({"ladder": ladder, "chosen": chosen, "reference": ref,
                "runs": {str(v): runs[v] for v in ladder},
                "compare": {str(v): cmp[v] for v in ladder}, "machine": m},
               f"incline_tmax{args.tag}.json")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-max-ladder", default=None, metavar="T1,T2,...",
                    help="the run-length study instead (t_max values below the config's)")
    ap.add_argument("--ref", type=float, default=0.005)
    ap.add_argument("--ladder", default="0.02,0.03,0.05,0.07")
    ap.add_argument("--t-max", type=float, default=None,
                    help="override solver.t_max of every run (default: the config's)")
    ap.add_argument("--config", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--tag", default="", help="suffix of the result files")
    ap.add_argument("--from-json", action="store_true",
                    help="only redo the tables from bench/results/incline_dt<tag>.json")
    args = ap.parse_args()
    if args.t_max_ladder:
        return t_max_study(args)
    tag = args.tag
    t0 = time.time()
    if args.from_json:
        import json

        d = json.loads((ROOT / "bench" / "results" / f"incline_dt{tag}.json").read_text())
        ladder, ref = d["ladder"], d["reference"]
        runs = {v: d["runs"][str(v)] for v in ladder}
        m, wall = d["machine"], d.get("wall_s", float("nan"))
        args.ref, args.t_max = d["ref"], d["t_max"]
    else:
        ladder = [float(x) for x in args.ladder.split(",")]
        m = machine()
        batches = workflow_batches(args.config)
        ref = run_all(batches, args.ref, args.t_max)
        runs = {v: run_all(batches, v, args.t_max) for v in ladder}
        wall = time.time() - t0
    cmp = {v: compare(ref, runs[v]) for v in ladder}
    chosen, unconverged = choose(cmp, ref, ladder)
    head = ["dt_safety", "part", "runs", "regime changed", "steady in both",
            "median |Δv̄|/v̄ (%)", "max |Δv̄|/v̄ (%)", "beyond 1 %", "same rest trough",
            "steps", "steps / reference"]
    table = md_table(head, summary_rows(ref, runs, cmp, ladder))
    changed = {v: sorted(f"{k}: {d['regime_ref']} → {d['regime']}" for k, d in cmp[v].items()
                         if not d["regime_same"]) for v in ladder}
    beyond = {v: sorted(f"{k}: {d['dv'] * 100:+.2f} %" for k, d in cmp[v].items()
                        if d["dv"] is not None and abs(d["dv"]) > VBAR_TOL) for v in ladder}
    troughs = {v: sorted(k for k, d in cmp[v].items() if d["trough_same"] is False)
               for v in ladder}
    cpu = {v: {k.split("/")[0]: r["cpu_s"] for k, r in runs[v].items() if k.endswith("__cpu__")}
           for v in ladder}
    cpu_ref = {k.split("/")[0]: r["cpu_s"] for k, r in ref.items() if k.endswith("__cpu__")}
    lines = [f"# Incline group: time step{' and run length' if args.t_max else ''} from "
             "measured error (bench/incline_dt.py)", "",
             f"{m.get('cpu', '')}, load average at start "
             f"{', '.join(f'{x:.1f}' for x in m.get('load_average', []))}; {m.get('date', '')}; "
             f"{wall:.0f} s wall.", "",
             f"Every run of the workflow's incline batches (t_max "
             f"{'as configured' if args.t_max is None else args.t_max}) at dt_safety "
             f"{', '.join(f'{v:g}' for v in ladder)} against the reference {args.ref:g}.", "",
             "**Rule, per part**: the largest ladder value at which, at it and at every smaller "
             f"one, every run has the reference's regime, its steady v̄ within {VBAR_TOL:.0%} "
             "and its rest trough, except runs that already fail at the finest ladder value "
             f"({ladder[0]:g}: not converged at it either, {len(unconverged)} runs, listed "
             "below). The phase batches count as one part. `level` (the per-pitch friction law "
             "of trapped level runs, not checked by this rule) keeps the group's value.", "",
             md_table(["part", "chosen dt_safety"],
                      [[p, f"**{v:g}**" if v is not None else "none"]
                       for p, v in chosen.items()]),
             table, "", f"Runs that fail at {ladder[0]:g} already (excluded): "
             + (", ".join(sorted(unconverged)) or "none"), "",
             "Random rows against the uniform row (mean v̄, the random part's headline): "
             f"reference {derived(ref)}; "
             + "; ".join(f"{v:g}: {derived(runs[v])}" for v in ladder), ""]
    for v in ladder:
        lines += [f"dt_safety {v:g}: regime changes: " + ("; ".join(changed[v]) or "none")
                  + "; v̄ beyond 1 %: " + ("; ".join(beyond[v]) or "none")
                  + "; rest trough moved: " + ("; ".join(troughs[v]) or "none")
                  + "; CPU of the batches (s, in one process): "
                  + ", ".join(f"{k} {c:.1f}" for k, c in cpu[v].items()), ""]
    lines += ["Reference CPU (s): " + ", ".join(f"{k} {c:.1f}" for k, c in cpu_ref.items()), ""]
    write_text("\n".join(lines), f"incline_dt{tag}.md")
    if not args.from_json:
        write_json({"ref": args.ref, "ladder": ladder, "t_max": args.t_max, "chosen": chosen,
                    "reference": ref, "runs": {str(v): runs[v] for v in ladder},
                    "compare": {str(v): cmp[v] for v in ladder},
                    "unconverged": sorted(unconverged), "machine": m, "wall_s": wall},
                   f"incline_dt{tag}.json")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
