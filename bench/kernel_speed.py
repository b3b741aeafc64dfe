"""Time per step of the DEM kernels' time loops on the workflow's own runs, before/after
(issue 11: the kernels' share of a warm reproduction).

    .venv/bin/python bench/kernel_speed.py [--base REV] [--repeats 7] [--mixed 20]

Writes ``bench/results/kernel_speed.json`` and ``bench/results/kernel_speed.md``.

- The kernels' arguments are those of real runs of the default workflow, captured through the
  drivers of this tree (``bumpsim.simulate`` with every kernel call recorded): a sample of the
  ``mixed`` batch runs (``solver.end: trapped``, every kernel call of a run, re-integrations
  included), two ``conventions`` runs, two incline runs (the ``vbar`` batch's 2°, 602 base
  discs; the friction group's 4° run, 400 base discs, μ = 0: the disc kernel) and the two
  friction runs on the rotating-body kernel (validation μ = 0.5, the 4° incline μ = 0.5) and
  a free clump (``config/scenes/clumps/C1B2_free.yaml``: trough start, settling included).
- *before* is the package as it was at ``--base`` (default :data:`BASE_COMMIT`, read with
  ``git archive`` into a temporary folder), *after* this tree; each runs in its own worker
  process (its own ``NUMBA_CACHE_DIR``, numba's JIT dispatchers), the same arguments, the two
  workers alternating per case and repeat (A B, then B A) so that load changes hit both
  alike. Time = the worker thread's CPU time around the kernel call (``time.thread_time``),
  per step = time / ``steps``; a group's figure (e.g. the mixed sample) is its summed time
  over its summed steps, per repeat; medians over the repeats.
- Every output is compared bitwise between the two (SHA-256 of the meaningful rows of every
  returned buffer, status and step count): the script fails if any differs.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: the kernels before the time-loop work of session 4 (main at its start)
BASE_COMMIT = "b6f5f08"

#: the scene overrides of the captured runs (config/config.yaml's values, as the workflow's
#: batch command lines pass them)
MIXED = ["surface.kind=mixed", "surface.count=80", "surface.seed=2019",
         "surface.radius_mean=0.04", "surface.radius_sd=0.01", "surface.gap_reading=absolute",
         "surface.gap_mean=0.02", "surface.gap_sd=0.0065", "start.disc=21",
         "start.disc_policy=next_on_envelope", "start.vx=0.5", "contact.damping=0.9",
         "solver.method=dem", "solver.end=trapped"]
CONVENTIONS = ["solver.method=dem", "solver.end=trapped"]
INCLINE = ["contact.damping=0.9", "solver.t_max=30.0", "solver.restitution=matched",
           "surface.count=602", "solver.dt_safety=0.02", "solver.method=dem"]
FRICTION_INCLINE = ["start.vx=0.5", "contact.damping=0.5", "contact.damping_mass=body",
                    "surface.count=400", "solver.t_max=20.0", "solver.method=dem",
                    "surface.slope=4.0"]


def cases(n_mixed: int, only: str = "") -> dict:
    """group -> {run name: scene overrides} (groups whose name contains ``only``)."""
    return {g: runs for g, runs in _cases(n_mixed).items() if only in g}


def _cases(n_mixed: int) -> dict:
    return {
        "mixed": {f"sample {k}": MIXED + [f"surface.sample={k}"] for k in range(n_mixed)},
        "conventions reduced full β 0.5 v0 0.5": {
            "run": CONVENTIONS + ["start.vx=0.5", "contact.damping=0.5"]},
        "conventions body no_tension β 0.3 v0 1.0": {
            "run": CONVENTIONS + ["start.vx=1.0", "contact.damping=0.3",
                                  "contact.dashpot=no_tension", "contact.damping_mass=body"]},
        "incline vbar 2° reduced (602 discs)": {
            "run": INCLINE + ["surface.slope=2.0", "start.vx=0.5",
                              "contact.damping_mass=reduced"]},
        "incline 4° μ 0 (400 discs)": {"run": FRICTION_INCLINE + ["contact.friction=0.0"]},
        "friction μ 0.5 (body kernel)": {
            "run": ["start.vx=0.5", "contact.damping=0.5", "contact.friction=0.5",
                    "solver.method=dem"]},
        "incline 4° μ 0.5 (body kernel, 400 discs)": {
            "run": FRICTION_INCLINE + ["contact.friction=0.5"]},
        "clumps C1B2 free (body kernel)": {
            "run": (str(ROOT / "config" / "scenes" / "clumps" / "C1B2_free.yaml"), [])},
    }


# ------------------------------------------------------------------------------ worker side
def digest(out) -> str:
    """SHA-256 of a kernel's output: the meaningful rows of its buffers, status, steps."""
    h = hashlib.sha256()
    samples, n_s, colls, n_c, impacts, n_i, status, steps = out[:8]
    parts = [samples[:n_s], colls[:n_c], impacts[:n_i]]
    if len(out) > 8:                       # run_clump: friction samples, diagnostics
        fs, diag = out[8:]
        parts += [fs[:n_s] if fs.shape[0] else fs, diag]
    for p in parts:
        h.update(repr((p.dtype.str, p.shape)).encode())
        h.update(p.tobytes())
    h.update(repr((int(n_s), int(n_c), int(n_i), int(status), int(steps))).encode())
    return h.hexdigest()


def worker(tree: str, calls_path: str) -> None:
    """Serve ``run K`` requests on stdin: run captured call K with the kernels of ``tree``."""
    sys.path.insert(0, tree)
    import bumpsim

    # numba's cache misses edits of a jitted callee in another module (STACK.md): key the
    # worker's cache folder on the tree's kernel sources, as bumpsim does without a set folder
    os.environ["NUMBA_CACHE_DIR"] = str(Path(os.environ["NUMBA_CACHE_DIR"])
                                        / bumpsim.kernel_source_digest()[:16])
    from bumpsim.solvers import kernels

    with open(calls_path, "rb") as f:
        calls = pickle.load(f)
    for line in sys.stdin:
        k = int(line.split()[1])
        _group, _run, name, args = calls[k]
        fn = kernels.jit_kernel(name)
        c0 = time.thread_time()
        out = fn(*args)
        cpu = time.thread_time() - c0
        print(json.dumps({"cpu": cpu, "steps": int(out[7]), "digest": digest(out)}),
              flush=True)


# ------------------------------------------------------------------------------ parent side
def capture(n_mixed: int, only: str = "") -> list:
    """``[(group, run, kernel name, args)]``: every kernel call of the runs of :func:`cases`,
    through this tree's drivers."""
    import bumpsim
    from bumpsim.solvers import kernels

    calls = []
    current = {}

    class Recorder:
        def __init__(self, name):
            self.name = name

        def __call__(self, *args):
            calls.append((current["group"], current["run"], self.name, args))
            return kernels.jit_kernel(self.name)(*args)

    saved = dict(kernels._loaded)
    kernels._loaded.update(disc=Recorder("disc"), body=Recorder("body"))
    try:
        for group, runs in cases(n_mixed, only).items():
            for run, overrides in runs.items():
                current.update(group=group, run=run)
                source, overrides = (overrides if isinstance(overrides, tuple)
                                     else (None, overrides))
                bumpsim.simulate(bumpsim.load_scene(source, overrides))
    finally:
        kernels._loaded.clear()
        kernels._loaded.update(saved)
    return calls


class Worker:
    def __init__(self, tree: Path, cache: Path, calls_path: Path):
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(tree))
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker", str(tree), str(calls_path)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)

    def run(self, k: int) -> dict:
        self.proc.stdin.write(f"run {k}\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("worker died")
        return json.loads(line)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def export_tree(rev: str, dest: Path) -> None:
    """The package ``bumpsim/`` as it was at ``rev`` (``git archive``) under ``dest``."""
    root = Path(__file__).resolve().parent.parent
    dest.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "archive", rev, "bumpsim"], cwd=root, check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default=BASE_COMMIT,
                    help="git revision of the 'before' kernels, or a folder holding a bumpsim/ "
                         "package")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--mixed", type=int, default=20, help="mixed samples captured")
    ap.add_argument("--cache", default=None,
                    help="folder for the workers' numba caches (default: a temporary one)")
    ap.add_argument("--no-write", action="store_true", help="print, do not write results")
    ap.add_argument("--only", default="", help="groups whose name contains this text")
    args = ap.parse_args(argv)

    from _common import RESULTS, machine, md_table, write_json, write_text

    root = Path(__file__).resolve().parent.parent
    if Path(args.base).is_dir():          # a folder holding a bumpsim/ package (a snapshot)
        rev = Path(args.base).resolve().name
    else:
        rev = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=root,
                             check=True, capture_output=True, text=True).stdout.strip()
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, check=True,
                          capture_output=True, text=True).stdout.strip()
    dirty = bool(subprocess.run(["git", "status", "--porcelain", "bumpsim"], cwd=root,
                                check=True, capture_output=True, text=True).stdout.strip())
    tmp = Path(tempfile.mkdtemp(prefix="kernel-speed-"))
    cache = Path(args.cache) if args.cache else tmp
    if Path(args.base).is_dir():
        base_tree = Path(args.base).resolve()
    else:
        base_tree = tmp / f"base-{rev}"
        export_tree(rev, base_tree)
    calls = capture(args.mixed, args.only)
    calls_path = tmp / "calls.pkl"
    with open(calls_path, "wb") as f:
        pickle.dump(calls, f)
    trees = {"before": base_tree, "after": root}
    workers = {k: Worker(t, cache / f"nc-{k}", calls_path) for k, t in trees.items()}
    order = list(workers)
    t_start = time.time()
    try:
        digests = {k: [w.run(i)["digest"] for i in range(len(calls))]  # warm-up + JIT
                   for k, w in workers.items()}
        per = {k: [[None] * len(calls) for _ in range(args.repeats)] for k in workers}
        for r in range(args.repeats):
            for i in range(len(calls)):
                for k in (order if (r + i) % 2 == 0 else order[::-1]):
                    res = workers[k].run(i)
                    per[k][r][i] = res
                    if res["digest"] != digests[k][i]:
                        raise RuntimeError(f"{k}: call {i} not reproducible")
    finally:
        for w in workers.values():
            w.close()
    differ = [f"{calls[i][0]} / {calls[i][1]}" for i in range(len(calls))
              if digests["before"][i] != digests["after"][i]]

    groups = list(dict.fromkeys(c[0] for c in calls))
    rows, table = [], []
    for g in groups:
        idx = [i for i, c in enumerate(calls) if c[0] == g]
        steps = sum(per["after"][0][i]["steps"] for i in idx)
        ns = {k: [1e9 * sum(per[k][r][i]["cpu"] for i in idx) / steps
                  for r in range(args.repeats)] for k in workers}
        ratio = [a / b for a, b in zip(ns["after"], ns["before"])]
        row = {"group": g, "kernel": calls[idx[0]][2], "calls": len(idx),
               "runs": len({calls[i][1] for i in idx}), "steps": steps,
               "ns_per_step_before": statistics.median(ns["before"]),
               "ns_per_step_after": statistics.median(ns["after"]),
               "ratio_median": statistics.median(ratio),
               "ns_per_step_before_all": ns["before"], "ns_per_step_after_all": ns["after"],
               "bitwise_equal": all(digests["before"][i] == digests["after"][i] for i in idx)}
        rows.append(row)
        table.append([g, row["kernel"], row["runs"], f"{steps:,}",
                      f"{row['ns_per_step_before']:.1f}", f"{row['ns_per_step_after']:.1f}",
                      f"{row['ratio_median']:.3f}", "yes" if row["bitwise_equal"] else "**no**"])
    m = machine()
    report = {"machine": m, "base": rev, "head": head, "head_dirty": dirty,
              "repeats": args.repeats, "mixed_samples": args.mixed,
              "seconds": time.time() - t_start, "groups": rows, "differ": differ}
    text = (f"# Kernel time per step, before ({rev}) / after ({head}{'+' if dirty else ''}) "
            f"(bench/kernel_speed.py)\n\n"
            f"{m['cpu']}, {m['logical_cpus']} logical CPUs, load average at start "
            f"{m['load_average'][0]:.2f}; numba {m['numba']}. Each case run by two worker "
            f"processes (before, after) alternating, {args.repeats} repeats; thread CPU time "
            f"per step, medians; ratio = median over repeats of after/before. Outputs "
            f"compared bitwise (SHA-256 of every returned buffer's meaningful rows, status, "
            f"steps).\n\n"
            + md_table(["scene", "kernel", "runs", "steps", "before ns/step",
                        "after ns/step", "after/before", "bitwise equal"], table))
    print(text)
    if not args.no_write:
        write_json(report, "kernel_speed.json")
        write_text(text, "kernel_speed.md")
        print(f"wrote {RESULTS / 'kernel_speed.md'}")
    if differ:
        print("outputs differ:", ", ".join(differ), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--worker":
        worker(sys.argv[2], sys.argv[3])
    else:
        sys.exit(main())
