"""CPU time of every job of the reproduction, two trees interleaved (issue 11: where the CPU of
a warm ``snakemake -j2`` goes outside the kernels).

    .venv/bin/python bench/jobs_ab.py --before /tmp/old-tree [--repeats 3]

For each tree (``--before DIR`` and this one) the job plan of the default configuration
(``snakemake --forceall -n -p``: every job's shell command; ``--d3dag``: their order) is run
job by job, in dependency order, in a working folder of its own, the two trees alternating job
by job (A B A B ...: a change of the machine's load hits both alike), with one
``NUMBA_CACHE_DIR`` for both (warm: ``bumpsim compile`` fills it before the first pass; the
trees must have the same kernel sources, or each needs its own cache, ``--cache-before``). A
job's CPU time is user + system of its process tree (``getrusage`` of the children), its wall
time from start to end. Jobs are grouped by rule family (``batch mixed``: all batch jobs of the
mixed experiment, however many); the table gives the median over ``--repeats`` passes of each
group's summed CPU. The work-precision reference cache of each folder is filled by the first
pass (so later passes are warm, as a ``--forceall`` rerun).

Writes ``bench/results/jobs_ab.{json,md}``.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from _common import ROOT, machine, md_table, write_json, write_text

SNAKEMAKE = Path(sys.executable).parent / "snakemake"


def _env(tree: Path, cache: Path) -> dict:
    return dict(os.environ, CI="true", PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(cache),
                PATH=f"{SNAKEMAKE.parent}{os.pathsep}{os.environ.get('PATH', '')}")


def plan(tree: Path, work: Path, cache: Path) -> list[tuple[str, str]]:
    """``[(rule, shell command)]`` of every job of ``tree``'s workflow, in an order that runs
    each job after the jobs it needs."""
    base = [str(SNAKEMAKE), "-s", str(tree / "Snakefile"), "--directory", str(work),
            "--forceall"]
    env = _env(tree, cache)
    d3 = json.loads(subprocess.run(base + ["--d3dag"], env=env, capture_output=True, text=True,
                                   check=True).stdout)
    dry = subprocess.run(base + ["-n", "-p"], env=env, capture_output=True, text=True,
                         check=True).stdout
    shell, files, jobid, pending = {}, defaultdict(list), None, []
    for line in dry.splitlines():
        if m := re.match(r"\s+(output|log|benchmark): (.*)", line):
            pending += [f.strip() for f in m[2].split(",")]
        elif m := re.match(r"\s+jobid: (\d+)", line):
            jobid = int(m[1])
            files[jobid] += pending
            pending = []
        elif line.startswith("Shell command: ") and jobid is not None:
            shell[jobid] = line[len("Shell command: "):]
    for fs in files.values():          # Snakemake makes the folders of a job's outputs
        for f in fs:
            (work / f).parent.mkdir(parents=True, exist_ok=True)
    rule = {n["value"]["jobid"]: n["value"]["rule"] for n in d3["nodes"]}
    deps = defaultdict(set)
    for e in d3["edges"]:
        deps[e["v"]].add(e["u"])
    order, seen = [], set()

    def visit(j):
        if j not in seen:
            seen.add(j)
            for d in sorted(deps[j]):
                visit(d)
            order.append(j)

    for j in sorted(rule):
        visit(j)
    # not `benchmarks`: it reads the `benchmark:` file Snakemake writes for work_precision,
    # which a job run here has not
    return [(rule[j], shell[j]) for j in order if j in shell and rule[j] != "benchmarks"]


def family(rule: str) -> str:
    """``batch_mixed_2`` -> ``batch mixed``; ``gather_extras`` -> ``gather extras``;
    ``simulate_trajectories`` -> ``simulate trajectories``; ``compile_dem`` -> ``compile``."""
    if m := re.fullmatch(r"batch_(.+)_\d+", rule):
        return f"batch {m[1]}"
    for head in ("gather", "simulate"):
        if rule.startswith(head + "_"):
            return f"{head} {rule[len(head) + 1:]}"
    return "compile" if rule.startswith("compile_") else rule


def run_job(cmd: str, work: Path, env: dict) -> tuple[float, float]:
    """(CPU s, wall s) of one job's shell command run in ``work``."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(["bash", "-c", cmd], cwd=work, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"{cmd[:200]} failed ({p.returncode}): {p.stderr[-2000:]}")
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), wall


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--before", type=Path, required=True, help="the tree to compare with")
    p.add_argument("--cache", type=Path, help="NUMBA_CACHE_DIR of both (default: a new one)")
    p.add_argument("--cache-before", type=Path, help="its own NUMBA_CACHE_DIR (default: shared)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--keep", type=Path, help="working folders here (default: temporary)")
    p.add_argument("--only", metavar="REGEX",
                   help="only the job families matching REGEX (e.g. 'batch|work_precision'; "
                        "their inputs must not come from the jobs left out)")
    a = p.parse_args(argv)
    tmp = Path(a.keep or tempfile.mkdtemp(prefix="jobs-ab-"))
    cache = a.cache or tmp / "numba"
    trees = {"before": a.before.resolve(), "after": ROOT}
    caches = {"before": a.cache_before or cache, "after": cache}
    works, plans = {}, {}
    for name, tree in trees.items():
        works[name] = tmp / name
        works[name].mkdir(parents=True, exist_ok=True)
        caches[name].mkdir(parents=True, exist_ok=True)
        subprocess.run([sys.executable, "-m", "bumpsim.cli", "compile"], check=True,
                       env=_env(tree, caches[name]), capture_output=True)
        plans[name] = [(r, c) for r, c in plan(tree, works[name], caches[name])
                       if a.only is None or re.search(a.only, family(r))]
    passes = {name: [] for name in trees}
    load = []
    for rep in range(a.repeats + 1):          # pass 0 fills the work-precision cache
        load.append(os.getloadavg()[0])
        got = {name: defaultdict(lambda: [0.0, 0.0, 0]) for name in trees}
        n = max(len(pl) for pl in plans.values())
        for i in range(n):
            for name in trees:
                if i < len(plans[name]):
                    rule, cmd = plans[name][i]
                    cpu, wall = run_job(cmd, works[name], _env(trees[name], caches[name]))
                    g = got[name][family(rule)]
                    g[0] += cpu
                    g[1] += wall
                    g[2] += 1
        if rep:
            for name in trees:
                passes[name].append({k: list(v) for k, v in got[name].items()})
        print(f"pass {rep}: " + ", ".join(
            f"{name} {sum(v[0] for v in got[name].values()):.1f} s CPU" for name in trees),
            flush=True)
    load.append(os.getloadavg()[0])

    def med(xs):
        xs = sorted(xs)
        return xs[len(xs) // 2] if len(xs) % 2 else 0.5 * (xs[len(xs) // 2 - 1] + xs[len(xs) // 2])

    groups = sorted({k for ps in passes.values() for q in ps for k in q})
    rows, res = [], {"machine": machine(), "load": load, "repeats": a.repeats,
                     "before": str(trees["before"]), "passes": passes, "groups": {}}
    totals = {name: med([sum(v[0] for v in q.values()) for q in passes[name]]) for name in trees}
    for g in sorted(groups, key=lambda g: -med([q.get(g, [0])[0] for q in passes["before"]])):
        cells = {}
        for name in trees:
            cpu = med([q[g][0] for q in passes[name] if g in q]) if any(
                g in q for q in passes[name]) else None
            jobs = passes[name][0][g][2] if g in passes[name][0] else 0
            cells[name] = (jobs, cpu)
        res["groups"][g] = {k: {"jobs": v[0], "cpu_s": v[1]} for k, v in cells.items()}
        b, f = cells["before"], cells["after"]
        ratio = f"{f[1] / b[1]:.2f}" if b[1] and f[1] is not None else "—"
        rows.append((g, f"{b[0]} / {b[1]:.2f}" if b[1] is not None else "—",
                     f"{f[0]} / {f[1]:.2f}" if f[1] is not None else "—", ratio))
    rows.append(("**all jobs**", f"{sum(len(p) for p in [plans['before']])} / "
                 f"{totals['before']:.1f}", f"{len(plans['after'])} / {totals['after']:.1f}",
                 f"{totals['after'] / totals['before']:.2f}"))
    res["totals"] = totals
    meta = res["machine"]
    md = ["# CPU per job, two trees interleaved (bench/jobs_ab.py)\n",
          f"{meta['cpu']}, {meta['logical_cpus']} logical CPUs (shared); {meta['date']}; load "
          f"average {min(load):.1f}–{max(load):.1f}. Before: `{trees['before']}`; after: this "
          f"tree. Median of {a.repeats} passes (after a first one that fills the "
          "work-precision cache) of every job of the default configuration"
          + (f" in the families matching `{a.only}`" if a.only else "") + " run one by one in "
          "dependency order, the trees alternating job by job; CPU = user + system of the "
          "job's processes.\n",
          md_table(["jobs", "before: jobs / CPU (s)", "after: jobs / CPU (s)", "after / before"],
                   rows)]
    write_json(res, "jobs_ab.json")
    write_text("\n".join(md), "jobs_ab.md")
    print("\n".join(md))


if __name__ == "__main__":
    main()
