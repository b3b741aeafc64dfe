"""The reproduction itself, timed (issue 11 item 5): ``snakemake -j2`` of the default
configuration into a fresh results folder, cold and warm, with the time of every rule.

    .venv/bin/python bench/reproduction.py               # cold once, warm once (~1-2 min idle)
    .venv/bin/python bench/reproduction.py --warm 2      # more warm repeats

- **cold**: an empty temporary working folder and an empty ``NUMBA_CACHE_DIR`` (every kernel is
  compiled by the first job that needs it);
- **warm**: the same folder and cache again with ``--forceall`` (every job reruns; the kernels
  load from the cache).

For each run: total wall time of the ``snakemake`` command, the load average before and after
(the machine is shared: other people's jobs inflate wall times), the CPU time of snakemake and
everything it started (``getrusage`` of the children), and per rule the jobs' ``benchmark:``
TSVs (``results/benchmarks/<rule>/...``: wall ``s`` and ``cpu_time`` summed over the rule's
jobs). Writes ``bench/results/reproduction.json`` and ``reproduction.md`` (quoted in the
README).
"""
from __future__ import annotations

import argparse
import csv
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from _common import ROOT, machine, md_table, write_json, write_text

SNAKEMAKE = Path(sys.executable).parent / "snakemake"

#: runs snakemake's CLI in this Python and writes its own CPU time (RUSAGE_SELF: scheduling,
#: DAG, benchmark polling; not the jobs) to the file named by $BUMPSIM_SMK_RUSAGE at exit
_SELF_TIMED = """
import atexit, os, resource, sys
def _w():
    r = resource.getrusage(resource.RUSAGE_SELF)
    with open(os.environ["BUMPSIM_SMK_RUSAGE"], "w") as f:
        f.write(f"{r.ru_utime + r.ru_stime}")
atexit.register(_w)
sys.argv = ["snakemake"] + sys.argv[1:]
from snakemake.cli import main
sys.exit(main())
"""


def rule_of(tsv: Path, bench_root: Path) -> str:
    """``benchmarks/simulate/trajectories.tsv`` -> ``simulate``; ``benchmarks/batch/mixed/1.tsv``
    -> ``batch mixed`` (the batch jobs split by experiment, they dominate);
    ``benchmarks/gather/incline.tsv`` -> ``gather incline``."""
    parts = tsv.relative_to(bench_root).parts
    if parts[0] == "batch" and len(parts) > 2:
        return f"batch {parts[1]}"
    if parts[0] == "gather" and len(parts) > 1:
        return f"gather {Path(parts[1]).stem}"
    return parts[0]


def benchmarks(work: Path) -> dict:
    root = work / "results" / "benchmarks"
    rules = defaultdict(lambda: {"jobs": 0, "wall_s": 0.0, "cpu_s": 0.0, "max_wall_s": 0.0})
    jobs = []
    for tsv in sorted(root.rglob("*.tsv")):
        with tsv.open() as f:
            row = next(csv.DictReader(f, delimiter="\t"))
        wall = float(row["s"])
        cpu = float(row.get("cpu_time") or 0.0)
        r = rules[rule_of(tsv, root)]
        r["jobs"] += 1
        r["wall_s"] += wall
        r["cpu_s"] += cpu
        r["max_wall_s"] = max(r["max_wall_s"], wall)
        jobs.append({"job": str(tsv.relative_to(root).with_suffix("")), "wall_s": wall,
                     "cpu_s": cpu})
    return {"rules": dict(rules), "jobs": jobs}


def run_snakemake(work: Path, cache: Path, extra=(), cores=2) -> dict:
    env = dict(os.environ, CI="true", NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT),
               PATH=f"{SNAKEMAKE.parent}{os.pathsep}{os.environ.get('PATH', '')}")
    own = work.parent / "snakemake_rusage.txt"
    env["BUMPSIM_SMK_RUSAGE"] = str(own)
    cmd = [sys.executable, "-c", _SELF_TIMED, "-s", str(ROOT / "Snakefile"), "--directory",
           str(work), f"-j{cores}", "--quiet", "all", *extra]
    load0 = os.getloadavg()[0]
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"snakemake failed ({p.returncode}):\n{p.stderr[-3000:]}"
                           f"\n{p.stdout[-3000:]}")
    b = benchmarks(work)
    total = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    smk = float(own.read_text())
    return {"wall_s": wall, "load_before": load0, "load_after": os.getloadavg()[0],
            "cpu_total_s": total, "snakemake_cpu_s": smk, "jobs_cpu_s": total - smk,
            "jobs": len(b["jobs"]), "jobs_tsv_cpu_s": sum(j["cpu_s"] for j in b["jobs"]),
            "rules": b["rules"], "job_list": b["jobs"]}


def markdown(res, meta) -> str:
    lines = ["# The reproduction, timed (bench/reproduction.py)\n",
             f"`snakemake -j2` of `config/config.yaml` (rule `all`) into a fresh folder; "
             f"{meta['cpu']}, {meta['logical_cpus']} logical CPUs, shared with other users (load "
             f"average before → after each run is given); {meta['date']}. Cold: empty "
             "`NUMBA_CACHE_DIR`; warm: `--forceall` with the cache the cold run filled.\n"]
    rows = []
    for r in res["runs"]:
        rows.append((r["kind"], f"{r['wall_s']:.1f}", f"{r['load_before']:.1f} → "
                     f"{r['load_after']:.1f}", r["jobs"], f"{r['jobs_cpu_s']:.1f}",
                     f"{r['jobs_tsv_cpu_s']:.1f}", f"{r['cpu_total_s']:.1f}",
                     f"{r['snakemake_cpu_s']:.1f}"))
    lines.append(md_table(["run", "wall (s)", "load avg.", "jobs", "CPU of the jobs (s)",
                           "of it in the TSVs (s)", "CPU in all (s)", "snakemake itself (s)"],
                          rows))
    lines.append("\nCPU in all: user + system time of snakemake and every process it started "
                 "(`getrusage`); snakemake itself: its own process (parsing, DAG, scheduling, "
                 "the `benchmark:` sampling of work_precision); CPU of the jobs: the difference. "
                 "Per rule below: the jobs' benchmark TSVs, written by each job's process itself "
                 "(`bumpsim chain --benchmark`: exact); work_precision's is snakemake's last "
                 "sample of its processes (every 0.5 s for 15 s, then every 30 s: it can miss "
                 "the end of a long job). On two idle cores the wall time is bounded below by "
                 "about half the CPU in all.\n")
    names = sorted({k for r in res["runs"] for k in r["rules"]},
                   key=lambda k: -max(r["rules"].get(k, {}).get("cpu_s", 0) for r in res["runs"]))
    hdr = ["rule"] + [f"{r['kind']}: jobs / wall / CPU (s)" for r in res["runs"]]
    rows = []
    for k in names:
        cells = []
        for r in res["runs"]:
            x = r["rules"].get(k)
            cells.append(f"{x['jobs']} / {x['wall_s']:.1f} / {x['cpu_s']:.1f}" if x else "—")
        rows.append([k] + cells)
    lines.append("\n## Per rule (sums over the rule's jobs)\n")
    lines.append(md_table(hdr, rows))
    for r in res["runs"]:
        top = sorted(r["job_list"], key=lambda j: -j["cpu_s"])[:8]
        lines.append(f"\n## Longest jobs ({r['kind']}, by CPU)\n")
        lines.append(md_table(["job", "wall (s)", "CPU (s)"],
                              [(j["job"], f"{j['wall_s']:.1f}", f"{j['cpu_s']:.1f}")
                               for j in top]))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--warm", type=int, default=1, help="warm repeats (default 1)")
    p.add_argument("--keep", action="store_true", help="keep the temporary folder")
    a = p.parse_args(argv)
    meta = machine()
    tmp = Path(tempfile.mkdtemp(prefix="bumpsim-repro-"))
    work, cache = tmp / "work", tmp / "numba"
    work.mkdir()
    cache.mkdir()
    runs = []
    res = {"machine": meta, "runs": runs, "config": "config/config.yaml", "cores": 2}
    kinds = ["cold"] + (["warm"] if a.warm == 1 else [f"warm {i + 1}" for i in range(a.warm)])
    try:
        for kind in kinds:        # the results so far are written after every run
            extra = [] if kind == "cold" else ["--forceall"]
            runs.append({"kind": kind, **run_snakemake(work, cache, extra)})
            print(f"{kind}: {runs[-1]['wall_s']:.1f} s", flush=True)
            write_json(res, "reproduction.json")
            write_text(markdown(res, meta), "reproduction.md")
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    print(markdown(res, meta))


if __name__ == "__main__":
    main()
