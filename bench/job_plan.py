"""The job plan of ``snakemake -j2`` on two cores: critical path and packing (issue 11).

    .venv/bin/python bench/job_plan.py                        # costs of bench/results/reproduction.json
    .venv/bin/python bench/job_plan.py --costs DIR/results/benchmarks   # a run's own TSVs
    .venv/bin/python bench/job_plan.py --set work_precision=4 --set 'batch_mixed_*=3.5'
    .venv/bin/python bench/job_plan.py --prio 'gather_*=10'     # what if (priorities)

The DAG (jobs and their dependencies, ``snakemake --forceall --d3dag``) and the jobs'
priorities (``snakemake --forceall -n``) of the workflow in this tree, the configuration given
(default ``config/config.yaml``), are combined with per-job costs: the CPU time of each job in
a reproduction (``bench/results/reproduction.json``, the warm run: the jobs' own benchmark
TSVs, ``bumpsim chain --benchmark``) or in the TSVs of a run, overridden by ``--set
RULE=SECONDS`` (shell patterns allowed). A job with no cost known costs ``--default``.

It then replays Snakemake's local scheduler: ``--startup`` seconds of Snakemake itself before
the first job, then whenever a core is free the ready job of highest priority starts (Snakemake
maximises the summed priority of the jobs it starts; among equal priorities its ILP solver picks
any, here: ``--ties dag`` the DAG's job order, ``longest`` the costliest first, ``shortest``),
each job taking its cost plus ``--per-job`` seconds of Snakemake. A single-threaded job's wall
time on an idle core is about its CPU time, so the replay estimates the wall time of the run on
an otherwise idle machine. Printed: the critical path (longest chain of costs through the DAG,
a lower bound with ``--startup``), the other bound (total cost / cores), the replayed makespan,
the idle core-seconds and when each job starts on which core.

Writes nothing unless ``--json FILE`` is given.
"""
from __future__ import annotations

import argparse
import csv
import fnmatch
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SNAKEMAKE = Path(sys.executable).parent / "snakemake"


def _snakemake(workdir, configfile, *args) -> str:
    env = dict(os.environ, PYTHONPATH=str(ROOT), CI="true")
    cmd = [str(SNAKEMAKE), "-s", str(ROOT / "Snakefile"), "--directory", str(workdir),
           "--forceall", *(["--configfile", str(configfile)] if configfile else []), *args]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stderr[-3000:]}")
    return p.stdout


def dag(configfile=None, directory=None) -> dict:
    """``{jobid: {"rule", "priority", "deps": [jobid]}}`` of the workflow (rule ``all`` too),
    planned in ``directory`` (default: an empty one; work_precision's priority depends on
    its reference cache there)."""
    with tempfile.TemporaryDirectory(prefix="job-plan-") as tmp:
        work = directory or tmp
        d3 = json.loads(_snakemake(work, configfile, "--d3dag"))
        dry = _snakemake(work, configfile, "-n")
    jobs = {n["value"]["jobid"]: {"rule": n["value"]["rule"], "priority": 0, "deps": []}
            for n in d3["nodes"]}
    for e in d3["edges"]:
        jobs[e["v"]]["deps"].append(e["u"])
    jobid = None
    for line in dry.splitlines():
        if m := re.match(r"\s+jobid: (\d+)", line):
            jobid = int(m[1])
        elif (m := re.match(r"\s+priority: (-?\d+)", line)) and jobid in jobs:
            jobs[jobid]["priority"] = int(m[1])
    return jobs


def _rule_of_tsv(name: str) -> str:
    """``batch/mixed/1`` -> ``batch_mixed_1``; ``compare/paper_comparison`` -> ``compare``;
    ``work_precision/work_precision`` -> ``work_precision``."""
    head = name.split("/", 1)[0]
    return head if head in ("compare", "work_precision") else name.replace("/", "_")


def costs(source: Path) -> dict:
    """rule (job) name -> CPU seconds, from a reproduction JSON (its last warm run) or a
    folder of benchmark TSVs."""
    out = {}
    if source.is_dir():
        for tsv in sorted(source.rglob("*.tsv")):
            with tsv.open() as f:
                row = next(csv.DictReader(f, delimiter="\t"))
            out[_rule_of_tsv(str(tsv.relative_to(source).with_suffix("")))] = float(
                row.get("cpu_time") or row["s"])
        return out
    runs = json.loads(source.read_text())["runs"]
    warm = [r for r in runs if r["kind"] != "cold"] or runs
    for j in warm[-1]["job_list"]:
        out[_rule_of_tsv(j["job"])] = float(j["cpu_s"])
    return out


def critical_path(jobs: dict, cost: dict) -> tuple[float, list]:
    memo = {}

    def longest(j):
        if j not in memo:
            best = max(((longest(d)[0], d) for d in jobs[j]["deps"]), default=(0.0, None))
            memo[j] = (best[0] + cost[j], best[1])
        return memo[j]

    end = max(jobs, key=lambda j: longest(j)[0])
    chain, j = [], end
    while j is not None:
        chain.append(j)
        j = longest(j)[1]
    return longest(end)[0], chain[::-1]


def replay(jobs: dict, cost: dict, cores=2, startup=2.7, per_job=0.06, ties="dag") -> dict:
    """Snakemake's local scheduling on ``cores`` cores (see the module doc)."""
    done_at, start_at, core_of = {}, {}, {}
    free = [startup] * cores
    pending = set(jobs)
    key = {"dag": lambda j: j, "longest": lambda j: -cost[j], "shortest": lambda j: cost[j]}[ties]
    t = startup
    while pending:
        ready = [j for j in pending if all(d in done_at and done_at[d] <= t
                                           for d in jobs[j]["deps"])]
        c = min(range(cores), key=lambda i: free[i])
        if ready and free[c] <= t:
            j = min(ready, key=lambda j: (-jobs[j]["priority"], key(j)))
            start_at[j], core_of[j] = t, c
            done_at[j] = t + cost[j] + (per_job if cost[j] > 0 else 0.0)
            free[c] = done_at[j]
            pending.remove(j)
            continue
        # advance to the next event: a core frees up or a running job ends
        upcoming = [x for x in list(free) + list(done_at.values()) if x > t]
        t = min(upcoming)
    end = max(done_at.values())
    busy = sum(done_at[j] - start_at[j] for j in jobs)
    return {"makespan": end, "idle_core_seconds": cores * (end - startup) - busy,
            "start": start_at, "end": done_at, "core": core_of}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--costs", type=Path, default=ROOT / "bench" / "results" / "reproduction.json",
                   help="reproduction JSON (its warm run) or a folder of benchmark TSVs")
    p.add_argument("--configfile", type=Path, help="merged over config/config.yaml")
    p.add_argument("--directory", type=Path,
                   help="plan in this working folder (default: an empty one)")
    p.add_argument("--set", action="append", default=[], metavar="RULE=SECONDS",
                   help="cost of a job (shell patterns: 'batch_mixed_*=3.5')")
    p.add_argument("--prio", action="append", default=[], metavar="RULE=N",
                   help="replay with this priority instead of the workflow's (patterns allowed)")
    p.add_argument("--default", type=float, default=0.5,
                   help="cost of a job with no measurement (default 0.5 s: rule benchmarks)")
    p.add_argument("--cores", type=int, default=2)
    p.add_argument("--startup", type=float, default=2.7,
                   help="Snakemake's own seconds before the first job (default 2.7)")
    p.add_argument("--per-job", type=float, default=0.06,
                   help="Snakemake's seconds per job (default 0.06)")
    p.add_argument("--ties", choices=["dag", "longest", "shortest"], default="dag")
    p.add_argument("--json", type=Path, help="write the replay here")
    a = p.parse_args(argv)
    jobs = dag(a.configfile, a.directory)
    measured = costs(a.costs)
    cost = {}
    for j, info in jobs.items():
        r = info["rule"]
        cost[j] = 0.0 if r == "all" else measured.get(r, a.default)
        for spec in a.set:
            pat, _, val = spec.partition("=")
            if fnmatch.fnmatchcase(r, pat):
                cost[j] = float(val)
        for spec in a.prio:
            pat, _, val = spec.partition("=")
            if fnmatch.fnmatchcase(r, pat):
                info["priority"] = int(val)
    total = sum(cost.values())
    cp, chain = critical_path(jobs, cost)
    res = replay(jobs, cost, a.cores, a.startup, a.per_job, a.ties)
    name = {j: jobs[j]["rule"] for j in jobs}
    print(f"{len(jobs) - 1} jobs, total cost {total:.1f} s; bounds: critical path "
          f"{a.startup + cp:.1f} s (with start-up), total / {a.cores} cores "
          f"{a.startup + total / a.cores:.1f} s")
    print("critical path: " + " -> ".join(f"{name[j]} ({cost[j]:.1f})" for j in chain
                                          if name[j] != "all"))
    print(f"replay (ties: {a.ties}): makespan {res['makespan']:.1f} s, idle "
          f"{res['idle_core_seconds']:.1f} core-s")
    for j in sorted(jobs, key=lambda j: res["start"][j]):
        if name[j] != "all":
            print(f"  core {res['core'][j]}  {res['start'][j]:6.1f} - {res['end'][j]:6.1f}  "
                  f"prio {jobs[j]['priority']:4d}  {name[j]}")
    if a.json:
        a.json.write_text(json.dumps({"jobs": {name[j]: {"cost": cost[j],
                                                         "priority": jobs[j]["priority"],
                                                         "start": res["start"][j],
                                                         "end": res["end"][j],
                                                         "core": res["core"][j]}
                                               for j in jobs},
                                      "makespan": res["makespan"],
                                      "idle_core_seconds": res["idle_core_seconds"],
                                      "critical_path": [name[j] for j in chain],
                                      "total": total}, indent=1))


if __name__ == "__main__":
    main()
