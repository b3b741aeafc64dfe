"""CPU of the workflow's gather jobs (``gather_<group>``: summaries, figures, recordings, incline
tables), per job, for one or two trees, warm (issue 11).

    .venv/bin/snakemake -j2 --directory /tmp/x                  # a results folder, made once
    .venv/bin/python bench/gather.py --results /tmp/x           # this tree
    .venv/bin/python bench/gather.py --results /tmp/x --before /tmp/old   # and an older tree

Each tree's gather command lines are the ones its own workflow runs: ``snakemake -n -p
--forceall`` of the tree's Snakefile on a copy of the results folder (one copy per tree, so the
trees never read each other's outputs), every line that runs ``bumpsim chain --benchmark
results/benchmarks/gather/<group>.tsv``. Every job is run once untimed (file cache, bytecode),
then ``--repeats`` times, trees interleaved job by job (A B A B ...) so that load changes hit
both alike; the ``bumpsim`` console script of this venv runs with ``PYTHONPATH`` set to the tree.
The CPU time is the job's own benchmark TSV (``bumpsim chain --benchmark``: user + system of the
process, what the workflow's ``benchmarks.csv`` reports); medians are reported, with the load
average beside them. The PNGs each tree wrote are listed (pixels, bytes) beside the table.

Writes ``bench/results/gather.json`` and ``gather.md``.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import ROOT, machine, md_table, write_json, write_text

VENV_BIN = Path(sys.executable).parent
GATHER = re.compile(r"chain --benchmark results/benchmarks/gather/([A-Za-z0-9_]+)\.tsv")


def gather_commands(tree: Path, work: Path) -> dict:
    """group -> shell command of every gather job the tree's workflow runs in ``work``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    r = subprocess.run([str(VENV_BIN / "snakemake"), "-s", str(tree / "Snakefile"),
                        "--directory", str(work), "-n", "-p", "--forceall"],
                       capture_output=True, text=True, env=env)
    if r.returncode:
        raise SystemExit(f"snakemake -n failed for {tree}:\n{(r.stdout + r.stderr)[-3000:]}")
    jobs = {}
    for line in r.stdout.splitlines():
        m = GATHER.search(line)
        if m and "chain --benchmark" in line:
            jobs[m.group(1)] = line.split("Shell command:", 1)[-1].strip()
    if not jobs:
        raise SystemExit(f"no gather jobs in the dry run of {tree}")
    return jobs


def run_job(tree: Path, work: Path, group: str, command: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree),
               NUMBA_CACHE_DIR=os.environ.get("NUMBA_CACHE_DIR", str(work / ".numba")))
    tsv = work / "results" / "benchmarks" / "gather" / f"{group}.tsv"
    tsv.unlink(missing_ok=True)
    t0 = time.perf_counter()
    r = subprocess.run(["bash", "-c", command], cwd=work, env=env)
    wall = time.perf_counter() - t0
    if r.returncode or not tsv.is_file():
        log = work / "results" / "logs" / "gather" / f"{group}.log"
        tail = log.read_text()[-2000:] if log.is_file() else ""
        raise SystemExit(f"{tree}: gather_{group} failed (exit {r.returncode})\n{tail}")
    head, row = tsv.read_text().splitlines()[:2]
    rec = dict(zip(head.split("\t"), row.split("\t")))
    return {"cpu": float(rec["cpu_time"]), "wall": wall, "rss_mb": float(rec["max_rss"])}


def pngs(work: Path, since: float) -> dict:
    """The PNGs written since ``since`` (epoch seconds): pixels and bytes."""
    from PIL import Image

    out = {}
    for p in sorted((work / "results" / "figures").glob("*.png")):
        if p.stat().st_mtime < since:
            continue
        with Image.open(p) as im:
            out[p.stem] = {"size": list(im.size), "bytes": p.stat().st_size}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", required=True, type=Path,
                    help="a folder in which `snakemake -j2` has run (its results/ is copied)")
    ap.add_argument("--before", type=Path, default=None, help="a tree of an older commit")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--jobs", default=None, help="groups to run (comma-separated; default all)")
    ap.add_argument("--keep", type=Path, default=None,
                    help="keep the per-tree work folders here (default: a temporary folder)")
    args = ap.parse_args()
    trees = ([("before", args.before.resolve())] if args.before else []) + [("after", ROOT)]
    base = args.keep or Path(tempfile.mkdtemp(prefix="bench-gather-"))
    work, commands = {}, {}
    for label, tree in trees:
        work[label] = base / label
        if not (work[label] / "results").is_dir():
            shutil.copytree(args.results / "results", work[label] / "results", symlinks=True)
        commands[label] = gather_commands(tree, work[label])
    groups = list(dict.fromkeys(g for label, _ in trees for g in commands[label]))
    if args.jobs:
        groups = [g for g in groups if g in args.jobs.split(",")]
    runs = {label: {g: [] for g in commands[label] if g in groups} for label, _ in trees}
    load, start = [os.getloadavg()[0]], time.time()
    for label, tree in trees:                      # untimed: file cache, bytecode
        for g in runs[label]:
            run_job(tree, work[label], g, commands[label][g])
    for _ in range(args.repeats):
        for g in groups:
            for label, tree in trees:
                if g in runs[label]:
                    runs[label][g].append(run_job(tree, work[label], g, commands[label][g]))
        load.append(os.getloadavg()[0])
    med = {label: {g: {k: float(np.median([r[k] for r in rs])) for k in ("cpu", "wall", "rss_mb")}
                   for g, rs in runs[label].items()} for label, _ in trees}
    totals = {label: {k: sum(m[k] for m in med[label].values()) for k in ("cpu", "wall")}
              for label, _ in trees}
    figures = {label: pngs(work[label], start) for label, _ in trees}
    info = machine()
    info["load_during"] = [min(load), max(load)]
    commits = {}
    for label, tree in trees:
        r = subprocess.run(["git", "-C", str(tree), "describe", "--always", "--dirty"],
                           capture_output=True, text=True)
        commits[label] = r.stdout.strip()
    write_json({"machine": info, "repeats": args.repeats, "commits": commits,
                "commands": commands, "runs": runs, "median": med, "totals": totals,
                "figures": figures}, "gather.json")

    labels = [label for label, _ in trees]
    header = ["gather job"] + [f"CPU {lb} (s)" for lb in labels]
    header += ["after / before"] if len(labels) == 2 else []
    header += [f"wall {lb} (s)" for lb in labels] + [f"max RSS {lb} (MB)" for lb in labels]
    rows = []
    for g in groups:
        cells = [g]
        cpu = [med[lb].get(g, {}).get("cpu") for lb in labels]
        cells += ["—" if c is None else f"{c:.2f}" for c in cpu]
        if len(labels) == 2:
            cells.append("—" if None in cpu else f"{cpu[1] / cpu[0]:.2f}")
        cells += ["—" if g not in med[lb] else f"{med[lb][g]['wall']:.2f}" for lb in labels]
        cells += ["—" if g not in med[lb] else f"{med[lb][g]['rss_mb']:.0f}" for lb in labels]
        rows.append(cells)
    tot = ["**all**"] + [f"**{totals[lb]['cpu']:.2f}**" for lb in labels]
    if len(labels) == 2:
        tot.append(f"**{totals['after']['cpu'] / totals['before']['cpu']:.2f}**")
    tot += [f"{totals[lb]['wall']:.2f}" for lb in labels] + [""] * len(labels)
    rows.append(tot)
    fig_rows = []
    for name in sorted({n for lb in labels for n in figures[lb]}):
        cells = [name]
        for lb in labels:
            f = figures[lb].get(name)
            cells += ["—", "—"] if f is None else [f"{f['size'][0]}×{f['size'][1]}",
                                                  f"{f['bytes'] / 1e3:.0f}"]
        fig_rows.append(cells)
    fig_header = ["figure"] + [h for lb in labels for h in (f"pixels {lb}", f"kB {lb}")]
    text = (f"# Gather jobs: CPU per job, warm\n\n{info['cpu']}, {info['logical_cpus']} logical "
            f"CPUs, load average {info['load_during'][0]:.1f}-{info['load_during'][1]:.1f} "
            f"while measured; {args.repeats} interleaved repeats, medians; CPU = user + system "
            "of the job's process (its `chain --benchmark` TSV). Trees: "
            + ", ".join(f"{lb} {commits[lb]}" for lb in labels) + ".\n\n"
            + md_table(header, rows) + "\n## Figures written\n\n" + md_table(fig_header, fig_rows))
    write_text(text, "gather.md")
    print(text)


if __name__ == "__main__":
    main()
