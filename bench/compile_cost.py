"""Cold compile cost of every kernel entry point (issue 11): what a process pays with an empty
numba cache, per kernel, through numba's JIT and as an ahead-of-time module
(``bumpsim compile``, bumpsim/solvers/aot.py), and what it pays once all is built.

    .venv/bin/python bench/compile_cost.py [--kernels disc,body,event,paper] [--census DIR]

For each kernel, fresh processes (``bumpsim.precompile.compile_kernels([name])``: the
kernel's warm-up scenes through the real drivers) with

- **JIT, cold**: an empty ``NUMBA_CACHE_DIR``, ``BUMPSIM_AOT=0``: numba compiles the kernel and
  every jitted callee (each specialization once) and writes its cache;
- **JIT, warm**: the same again (cache loads);
- **AOT, cold**: an empty ``NUMBA_CACHE_DIR``: the AOT module is built (the callees are
  JIT-compiled and cached on the way, as pycc compiles through their dispatchers);
- **AOT, warm**: the same again (the module is loaded, no build).

Wall and CPU time (user + sys of the child), the specializations numba compiled (per
function, from numba's ``numba:compile`` events: inclusive and exclusive seconds) and the time
spent holding the LLVM lock. ``--census DIR`` lists the cache index of a numba cache folder
(e.g. the one a whole ``snakemake -j2`` reproduction filled): every specialization compiled,
duplicates (several signatures of one function) marked.

``--speed`` also times each kernel's AOT export against its JIT dispatcher on full runs of a
few scenes (same arguments, interleaved, thread CPU time, median of 7; the AOT modules must be
built: ``bumpsim compile``) and checks the outputs are bitwise equal.

Writes ``bench/results/compile_cost.json`` and ``compile_cost.md``.

``--before REV`` measures instead the cold cost of ``bumpsim compile`` (the AOT build, as the
workflow's compile jobs run it) of the sources at git revision ``REV`` (``git archive`` into a
temporary folder) against this tree, interleaved (before, after, before, ...; ``--repeats``
rounds, medians): per kernel alone (``--kernels NAME``, an empty cache each) and the workflow's
two compile jobs started together on one empty cache (:data:`JOBS`: the CPU of both, the wall
time of each). ``--after REV`` compares against revision ``REV`` instead of this tree;
``--kernels ""`` measures the jobs only. Writes ``compile_cost_ab.json`` and
``compile_cost_ab.md``.
"""
from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import ROOT, machine, md_table, write_json, write_text

CHILD = r"""
import json, sys, time
import bumpsim
from bumpsim import precompile
names = sys.argv[1].split(",")
use_aot = sys.argv[2] == "1"
records, stack, llvm = [], [], [0.0]
if sys.argv[3] == "1":   # numba's compile events (imports numba: not for a warm AOT run)
    from numba.core import event as ev

    class Compiles(ev.Listener):
        def on_start(self, event):
            d = event.data["dispatcher"]
            stack.append([f"{d.py_func.__module__.split('.')[-1]}.{d.py_func.__name__}",
                          str(event.data["args"]), time.perf_counter(), 0.0])

        def on_end(self, event):
            name, args, t0, inner = stack.pop()
            took = time.perf_counter() - t0
            if stack:
                stack[-1][3] += took
            records.append({"function": name, "args": args, "inclusive": took,
                            "exclusive": took - inner})

    class Lock(ev.Listener):
        def on_start(self, event):
            self.t0 = time.perf_counter()

        def on_end(self, event):
            llvm[0] += time.perf_counter() - self.t0

    ev.register("numba:compile", Compiles())
    ev.register("numba:llvm_lock", Lock())
t0 = time.perf_counter()
report = precompile.compile_kernels(names, use_aot=use_aot)
print(json.dumps({"wall_in_process": time.perf_counter() - t0, "report": report,
                  "compiles": records, "llvm_lock": llvm[0]}))
"""


def run_child(names, cache: Path, use_aot: bool, events: bool = True) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT), CI="true",
               BUMPSIM_AOT="1" if use_aot else "0")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", CHILD, ",".join(names), "1" if use_aot else "0",
                        "1" if events else "0"],
                       env=env, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(p.stderr)
    d = json.loads(p.stdout.strip().splitlines()[-1])
    d["wall"] = wall
    d["cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return d


def census(folder: Path) -> list:
    """``[(function, signature)]`` of every entry of numba's cache index files in ``folder``."""
    import numba  # noqa: F401  (the index pickles numba types)

    rows = []
    for f in sorted(folder.rglob("*.nbi")):
        with open(f, "rb") as fh:
            pickle.load(fh)
            _stamp, overloads = pickle.loads(fh.read())
        for key in overloads:
            rows.append((f.name.rsplit("-", 1)[0], str(key[0])))
    return rows


def measure(names) -> dict:
    out = {}
    for name in names:
        with tempfile.TemporaryDirectory() as jit_dir, tempfile.TemporaryDirectory() as aot_dir:
            r = {"jit_cold": run_child([name], Path(jit_dir), False),
                 "jit_warm": run_child([name], Path(jit_dir), False),
                 "aot_cold": run_child([name], Path(aot_dir), True),
                 "aot_warm": run_child([name], Path(aot_dir), True, events=False)}
            r["census_jit"] = census(Path(jit_dir))
        out[name] = r
        print(name, {k: round(v["cpu"], 2) for k, v in r.items() if isinstance(v, dict)},
              flush=True)
    return out


#: full runs for --speed (``--set`` lists of the default scene)
SPEED_SCENES = {
    "disc": [[], ["contact.damping_mass=body", "surface.count=60", "solver.dt=1e-5",
                  "start.vx=1.0"]],
    "body": [["contact.friction=0.5", "solver.t_max=3"],
             ["body.shape=clump", "body.clump=B", "solver.t_max=3"]],
    "event": [["solver.method=event"], ["solver.method=event", "surface.kind=mixed"]],
    "paper": [["solver.method=paper"]],
}


def speed(repeats=7) -> dict:
    import numpy as np

    from bumpsim import precompile
    from bumpsim.solvers import aot, kernels

    def same(a, b):
        if isinstance(a, tuple):
            return all(same(x, y) for x, y in zip(a, b))
        if isinstance(a, np.ndarray):
            return a.tobytes() == b.tobytes()
        return a == b or (a != a and b != b)

    out = {}
    for name, scenes in SPEED_SCENES.items():
        table = aot.load(name)
        if not table:
            raise SystemExit(f"--speed: no AOT module of {name}: run `bumpsim compile` first")
        jit = kernels.jit_kernel(name)
        for sets, args in zip(scenes, precompile.kernel_arguments(name, scenes)):
            fn = table[aot.type_key(args)]
            ta, tj, equal = [], [], True
            for _ in range(repeats + 1):
                for f, acc in ((fn, ta), (jit, tj)):
                    t0 = time.thread_time()
                    r = f(*args)
                    acc.append(time.thread_time() - t0)
                equal = equal and same(r, jit(*args))
            label = f"{name}: {' '.join(sets) or 'default scene'}"
            out[label] = {"aot": float(np.median(ta[1:])), "jit": float(np.median(tj[1:])),
                          "bitwise_equal": bool(equal)}
            print(label, out[label], flush=True)
    return out


def markdown(res, meta, census_rows, load_end, speeds=None) -> str:
    lines = ["# Cold compile cost of the kernels (bench/compile_cost.py)\n",
             f"{meta['cpu']}, {meta['logical_cpus']} logical CPUs (shared); load average "
             f"{meta['load_average'][0]:.2f} at start, {load_end:.2f} at end. One fresh "
             "process per cell: `compile_kernels([kernel])` (the kernel's warm-up scenes "
             "through the real drivers, `bumpsim compile --kernels NAME`). CPU = user + sys "
             "of the process.\n"]
    rows = []
    for name, r in res.items():
        spec = len(r["jit_cold"]["compiles"])
        top = sum(c["exclusive"] for c in r["jit_cold"]["compiles"]
                  if c["function"].split(".")[-1] in ("run_disc", "run_clump", "event_kernel",
                                                      "_paper_kernel"))
        rows.append((name, f"{r['jit_cold']['cpu']:.1f}", f"{r['jit_cold']['wall']:.1f}",
                     str(spec), f"{top:.1f}", f"{r['jit_cold']['llvm_lock']:.1f}",
                     f"{r['jit_warm']['cpu']:.2f}", f"{r['aot_cold']['cpu']:.1f}",
                     f"{r['aot_warm']['cpu']:.2f}"))
    tot = [sum(r[k]["cpu"] for r in res.values())
           for k in ("jit_cold", "jit_warm", "aot_cold", "aot_warm")]
    rows.append(("**all**", f"{tot[0]:.1f}", "", "", "", "", f"{tot[1]:.2f}", f"{tot[2]:.1f}",
                 f"{tot[3]:.2f}"))
    lines.append(md_table(["kernel", "JIT cold CPU (s)", "JIT cold wall (s)",
                           "specializations compiled", "of which the kernel itself (s, excl.)",
                           "LLVM lock held (s)", "JIT warm CPU (s)", "AOT cold CPU (s)",
                           "AOT warm CPU (s)"], rows))
    lines.append("\n*AOT cold* builds the module (one export per argument signature of the "
                 "drivers) and JIT-compiles the callees on the way; *AOT warm* loads the "
                 "module and runs the warm-up scenes (no numba target initialisation).\n")
    for name, r in res.items():
        comp = sorted(r["jit_cold"]["compiles"], key=lambda c: -c["exclusive"])
        lines.append(f"\n## {name}: specializations compiled cold (JIT), slowest first\n")
        lines.append(md_table(["function", "exclusive (s)", "inclusive (s)", "argument types"],
                              [(c["function"], f"{c['exclusive']:.2f}",
                                f"{c['inclusive']:.2f}", c["args"][:90] + (
                                    "…" if len(c["args"]) > 90 else ""))
                               for c in comp]))
    if speeds:
        lines.append("\n## Kernel speed: AOT export vs JIT dispatcher (thread CPU, median of "
                     "7, interleaved, same arguments)\n")
        lines.append(md_table(["kernel: scene (`--set`)", "AOT (s)", "JIT (s)", "AOT / JIT",
                               "outputs bitwise equal"],
                              [(k, f"{v['aot']:.4f}", f"{v['jit']:.4f}",
                                f"{v['aot'] / v['jit']:.3f}", "yes" if v["bitwise_equal"]
                                else "**no**") for k, v in speeds.items()]))
    if census_rows is not None:
        by_fn = {}
        for fn, sig in census_rows:
            by_fn.setdefault(fn, []).append(sig)
        dup = {fn: sigs for fn, sigs in by_fn.items() if len(sigs) > 1}
        lines.append(f"\n## Census of a whole reproduction's cache\n\n{len(census_rows)} "
                     f"specializations of {len(by_fn)} functions; {len(dup)} functions with "
                     "more than one:\n")
        lines.append(md_table(["function", "signatures"],
                              [(fn, "<br>".join(s[:110] for s in sigs))
                               for fn, sigs in sorted(dup.items())]))
    return "\n".join(lines)


#: the workflow's two compile jobs (workflow/rules/common.smk, COMPILE_PARTS)
JOBS = ("disc,body", "event,paper")


def _cold_compiles(tree: Path, parts) -> list:
    """``bumpsim compile --kernels P`` for every ``P`` of ``parts`` started together, with the
    sources of ``tree`` and one empty cache: ``[{"wall", "cpu"}]`` per part (CPU: user + sys
    of the process and of the processes it waited for, the AOT build process)."""
    with tempfile.TemporaryDirectory(prefix="compile-ab-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(tree), CI="true")
        code = ("import resource, subprocess, sys, time; t0 = time.perf_counter(); "
                "p = subprocess.run([sys.executable, '-m', 'bumpsim.cli', 'compile', "
                "'--kernels', sys.argv[1]], capture_output=True, text=True); "
                "r = resource.getrusage(resource.RUSAGE_CHILDREN); "
                "print(p.returncode, time.perf_counter() - t0, r.ru_utime + r.ru_stime); "
                "print(p.stdout, p.stderr, file=sys.stderr)")
        procs = [subprocess.Popen([sys.executable, "-c", code, part], env=env, cwd=cache,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for part in parts]
        out = []
        for part, p in zip(parts, procs):
            stdout, stderr = p.communicate()
            rc, wall, cpu = stdout.split()
            if rc != "0" or "AOT module" not in stderr:
                raise RuntimeError(f"bumpsim compile --kernels {part} ({tree}): {stderr}")
            out.append({"wall": float(wall), "cpu": float(cpu)})
        return out


def before_after(rev: str, names, repeats: int, after: str | None = None) -> dict:
    """Cold ``bumpsim compile`` of revision ``rev`` against this tree (or revision ``after``),
    interleaved (module doc): ``{"kernels": {name: {"before": [cpu...], "after": [...]}}, "jobs": {"before":
    [[{wall, cpu} per job] per round], "after": ...}}``."""
    import io
    import tarfile

    res = {"rev": rev, "after_rev": after, "kernels": {n: {"before": [], "after": []} for n in names},
           "jobs": {"before": [], "after": []}}
    def extract(revision, folder):
        tar = subprocess.run(["git", "-C", str(ROOT), "archive", revision], check=True,
                             capture_output=True).stdout
        tarfile.open(fileobj=io.BytesIO(tar)).extractall(folder)
        return Path(folder)

    with tempfile.TemporaryDirectory(prefix="compile-before-") as old, \
            tempfile.TemporaryDirectory(prefix="compile-after-") as new:
        trees = {"before": extract(rev, old), "after": extract(after, new) if after else ROOT}
        for i in range(repeats):
            for name in names:
                for which, tree in trees.items():
                    res["kernels"][name][which].append(_cold_compiles(tree, [name])[0]["cpu"])
                print(i, name, {k: v[-1] for k, v in res["kernels"][name].items()}, flush=True)
            for which, tree in trees.items():
                res["jobs"][which].append(_cold_compiles(tree, JOBS))
                print(i, "jobs", which, res["jobs"][which][-1], flush=True)
    return res


def markdown_ab(res, meta, load_end) -> str:
    import statistics as st

    med = st.median
    n = len(res["jobs"]["after"])
    lines = ["# Cold `bumpsim compile` before/after (bench/compile_cost.py --before)\n",
             f"{meta['cpu']}, {meta['logical_cpus']} logical CPUs (shared); load average "
             f"{meta['load_average'][0]:.2f} at start, {load_end:.2f} at end. Before = "
             f"revision `{res['rev']}`, after = "
             f"{'revision `' + res['after_rev'] + '`' if res.get('after_rev') else 'this tree'}; {n} interleaved rounds, medians "
             "(CPU = user + sys of the process and of the processes it waited for: the AOT "
             "build process, gcc). An empty `NUMBA_CACHE_DIR` for every process (kernels "
             "alone) or for each pair of jobs.\n"]
    rows = []
    for name, r in res["kernels"].items():
        b, a = med(r["before"]), med(r["after"])
        rows.append((name, f"{b:.1f}", f"{a:.1f}", f"{a / b:.2f}",
                     " / ".join(f"{x:.1f}" for x in r["before"]),
                     " / ".join(f"{x:.1f}" for x in r["after"])))
    lines.append("## Each kernel alone (`bumpsim compile --kernels NAME`, cold)\n")
    lines.append(md_table(["kernel", "before CPU (s)", "after CPU (s)", "after / before",
                           "before, each round", "after, each round"], rows))
    lines.append("\n## The workflow's two compile jobs started together on one empty cache\n")
    rows = []
    for which in ("before", "after"):
        rounds = res["jobs"][which]
        for j, part in enumerate(JOBS):
            rows.append((which, f"`--kernels {part}`", f"{med(r[j]['cpu'] for r in rounds):.1f}",
                         f"{med(r[j]['wall'] for r in rounds):.1f}"))
        rows.append((which, "**both**", f"{med(sum(x['cpu'] for x in r) for r in rounds):.1f}",
                     f"{med(max(x['wall'] for x in r) for r in rounds):.1f} (slower job)"))
    lines.append(md_table(["", "job", "CPU (s)", "wall (s)"], rows))
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kernels", default="disc,body,event,paper")
    p.add_argument("--census", type=Path, default=None,
                   help="a numba cache folder to list (e.g. filled by a whole reproduction)")
    p.add_argument("--speed", action="store_true",
                   help="also AOT vs JIT kernel speed (needs `bumpsim compile` done)")
    p.add_argument("--before", metavar="REV", default=None,
                   help="cold `bumpsim compile` of git revision REV against this tree")
    p.add_argument("--after", metavar="REV", default=None,
                   help="with --before: compare against git revision REV instead of this tree "
                        "(the tree may change while the rounds run)")
    p.add_argument("--repeats", type=int, default=3, help="rounds of --before")
    a = p.parse_args(argv)
    meta = machine()
    if a.before:
        res = before_after(a.before, [n for n in a.kernels.split(",") if n], a.repeats,
                           a.after)
        load_end = os.getloadavg()[0]
        write_json({"machine": meta, "load_end": load_end, **res}, "compile_cost_ab.json")
        write_text(markdown_ab(res, meta, load_end), "compile_cost_ab.md")
        return
    names = a.kernels.split(",")
    speeds = speed() if a.speed else None
    res = measure(names)
    rows = census(a.census) if a.census else None
    load_end = os.getloadavg()[0]
    write_json({"machine": meta, "load_end": load_end, "results": res,
                "census": rows, "speed": speeds}, "compile_cost.json")
    write_text(markdown(res, meta, rows, load_end, speeds), "compile_cost.md")


if __name__ == "__main__":
    main()
