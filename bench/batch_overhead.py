"""Per-run Python overhead of ``bumpsim batch`` (issue 11): the thread CPU time of a batch minus
the thread CPU time inside the DEM kernel, per run.

    .venv/bin/python bench/batch_overhead.py [--runs 30] [--repeats 3] [--trees A B ...]

The batch is the workflow's mixed scene (seed 2019, 80 discs, start on disc 21 or the next on
the envelope, β 0.9, v0 0.5 m/s), samples 0..runs-1, run by ``run_batch`` in one process after a
warm-up batch (JIT and imports paid before). The kernel ``run_disc`` is wrapped to sum its
thread CPU time; what remains per run is scene loading, the Trajectory, the result fields and
the metrics. With ``--trees``, each tree (a checkout of this repository) is measured in its own
subprocess (``PYTHONPATH=tree``), interleaved. Writes ``bench/results/batch_overhead.json`` and
``.md``.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

WORKER = r'''
import json, sys, time
import bumpsim
import bumpsim.solvers.driver as drv
from bumpsim.experiments import run_batch
K = [0.0]
_orig = drv.run_disc
def wrapped(*a):
    t = time.thread_time(); out = _orig(*a); K[0] += time.thread_time() - t; return out
drv.run_disc = wrapped
common = ["surface.kind=mixed", "surface.count=80", "surface.seed=2019", "start.disc=21",
          "start.disc_policy=next_on_envelope", "contact.damping=0.9", "solver.method=dem"]
n, repeats = int(sys.argv[1]), int(sys.argv[2])
run_batch(None, common, [("surface.sample", [0, 1])], show_progress=False)
out = []
for _ in range(repeats):
    K[0] = 0.0
    t = time.thread_time()
    run_batch(None, common, [("surface.sample", list(range(n)))], show_progress=False)
    out.append(((time.thread_time() - t) - K[0]) / n * 1e3)
print(json.dumps({"file": bumpsim.__file__, "ms": out}))
'''


def measure(tree: str, runs: int, repeats: int) -> list[float]:
    env = dict(os.environ, PYTHONPATH=tree)
    res = subprocess.run([sys.executable, "-c", WORKER, str(runs), str(repeats)], env=env,
                         cwd="/", capture_output=True, text=True, check=True)
    out = json.loads(res.stdout.strip().splitlines()[-1])
    if not os.path.realpath(out["file"]).startswith(os.path.realpath(tree) + os.sep):
        raise SystemExit(f"{tree}: the worker imported {out['file']}")
    return out["ms"]


def main():
    from _common import ROOT, machine, md_table, write_json, write_text

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds over the trees")
    ap.add_argument("--trees", nargs="+", default=[str(ROOT)])
    a = ap.parse_args()
    got = {t: [] for t in a.trees}
    m = machine()
    for _ in range(a.rounds):
        for t in a.trees:
            got[t] += measure(t, a.runs, a.repeats)
    def commit(t):
        r = subprocess.run(["git", "-C", t, "log", "-1", "--format=%h %s"], capture_output=True,
                           text=True)
        return r.stdout.strip()[:60] or "?"

    rows = [[f"{t} ({commit(t)})", len(v), f"{sorted(v)[len(v) // 2]:.2f}", f"{min(v):.2f}", f"{max(v):.2f}"]
            for t, v in got.items()]
    md = ["# Per-run Python overhead of bumpsim batch (bench/batch_overhead.py)", "",
          f"{m['cpu']}, load average at start {', '.join(f'{x:.1f}' for x in m['load_average'])};"
          f" {m['date']}. {a.runs} mixed runs per batch, thread CPU minus the kernel's thread "
          "CPU, per run (ms).", "",
          md_table(["tree", "batches", "median (ms)", "min", "max"], rows)]
    write_text("\n".join(md), "batch_overhead.md")
    write_json({"machine": m, "runs": a.runs, "per_run_ms": got,
                "time": time.strftime("%Y-%m-%d %H:%M:%S")}, "batch_overhead.json")
    print("\n".join(md))


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
