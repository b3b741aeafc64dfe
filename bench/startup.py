"""Fixed cost of one ``bumpsim run`` process (issue 11 item 2): wall time of the whole command,
and where it goes.

    .venv/bin/python bench/startup.py                       # this tree
    .venv/bin/python bench/startup.py --before /tmp/old     # also a tree of an older commit,
                                                            # interleaved with this one

The scene is the LAMMPS comparison scene (``bench/lammps_compare.py``: body-mass damping,
β = 0.5, 60 base discs, Δt = 1e-5 s, v0 = 1.0 m/s), or with ``--scene`` an event, pitch-map,
paper or trapped run (:data:`SCENES`; results ``startup_<scene>.{json,md}``). Every repeat starts a fresh
``bumpsim run … -o out.nc`` process (the console script of the venv, with ``PYTHONPATH`` set to
the tree under test) after one untimed run that fills the numba cache: *warm cache* timings.
Trees are run interleaved (A B A B …) so load changes hit both alike; medians are reported,
with the load average beside them.

The breakdown runs the same steps inside one fresh process per repeat and times each: Python
start + ``import bumpsim.cli``, the scene (schema validation), the first kernel call (numba cache
load + dispatch + the run), the result and the NetCDF write (as each tree's ``bumpsim run``
does them); ``python -X importtime`` gives the
modules a whole ``bumpsim run`` imports. A tree that has ``bumpsim compile`` gets it run once
first (its ahead-of-time modules, bumpsim/solvers/aot.py); ``--jit-too`` adds the same tree with
them switched off (``BUMPSIM_AOT=0``: numba's JIT cache, as before).

Writes ``bench/results/startup.json`` and ``startup.md``.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import ROOT, machine, md_table, write_json, write_text

SETS = ["contact.damping_mass=body", "contact.damping=0.5", "surface.count=60",
        "solver.dt=1e-5", "start.vx=1.0"]
#: ``--scene``: the LAMMPS comparison scene (default) and runs of the kinds whose process once
#: imported numba with every kernel built ahead of time (docs/performance.md §6g.startup): the
#: event solver, the pitch map (an event run on a uniform slope: its regime attributes iterate
#: the map, thousands of event-kernel calls), the paper's algorithm, ``solver.end: trapped``
SCENES = {
    "lammps": SETS,
    "event": ["solver.method=event", "surface.kind=mixed", "surface.count=80"],
    "pitch_map": ["solver.method=event", "surface.slope=2", "surface.count=200",
                  "solver.t_max=5"],
    "paper": ["solver.method=paper", "solver.dt=1e-4"],
    "trapped": ["solver.end=trapped", "surface.kind=mixed", "surface.count=80",
                "start.disc=21", "start.vx=0.5", "contact.damping=0.9"],
}
BUMPSIM = Path(sys.executable).parent / "bumpsim"

#: runs inside one fresh process and prints the time of each step as JSON
PHASES = r"""
import json, sys, time
t0 = time.perf_counter()
import bumpsim.cli
t1 = time.perf_counter()
import bumpsim
scene = bumpsim.load_scene(None, SETS)
t2 = time.perf_counter()
traj = bumpsim.simulate(scene)
t3 = time.perf_counter()
from bumpsim import result
if hasattr(result, "write_fields"):      # what `bumpsim run` does since issue 11 (no xarray)
    fields = result.result_fields(scene, traj)
    t4 = time.perf_counter()
    result.write_fields(fields, OUT)
else:                                    # before: an xarray Dataset written by xarray
    ds = result.to_dataset(scene, traj)
    t4 = time.perf_counter()
    result.write_netcdf(ds, OUT)
t5 = time.perf_counter()
print(json.dumps({"import_cli": t1 - t0, "load_scene": t2 - t1, "simulate": t3 - t2,
                  "kernel": traj.wall_seconds, "result": t4 - t3, "write": t5 - t4,
                  "in_process_total": t5 - t0}))
"""


#: label suffix of a tree run with its ahead-of-time modules switched off (numba's JIT cache)
JIT_SUFFIX = " (JIT)"


def env_for(tree: Path, name: str = "") -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env.pop("NUMBA_CACHE_DIR", None)
    env["CI"] = "true"
    if name.endswith(JIT_SUFFIX):
        env["BUMPSIM_AOT"] = "0"
    return env


def has_compile(tree: Path) -> bool:
    return (tree / "bumpsim" / "precompile.py").is_file()


def run_cli(tree: Path, out: Path, name: str = "") -> tuple[float, float]:
    """Wall and CPU time (user + sys) of one ``bumpsim run`` process."""
    import resource

    cmd = [str(BUMPSIM), "run", "-o", str(out), "-q"] + [f"--set={s}" for s in SETS]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env_for(tree, name), check=True, cwd=tree)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def run_phases(tree: Path, out: Path, name: str = "") -> dict:
    code = f"SETS = {SETS!r}\nOUT = {str(out)!r}\n" + PHASES
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", code], env=env_for(tree, name), check=True,
                       cwd=tree, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    d = json.loads(p.stdout.strip().splitlines()[-1])
    d["process_wall"] = wall
    d["interpreter_and_exit"] = wall - d["in_process_total"]
    return d


def import_profile(tree: Path, out: Path, name: str = "", top=15) -> list:
    """The slowest top-level packages a whole ``bumpsim run`` imports (cumulative µs)."""
    cmd = [sys.executable, "-X", "importtime", "-m", "bumpsim.cli", "run", "-q", "-o",
           str(out)] + [f"--set={s}" for s in SETS]
    p = subprocess.run(cmd, env=env_for(tree, name), cwd=tree, capture_output=True, text=True,
                       check=True)
    rows = []
    for line in p.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cum, name = line.split(":", 1)[1].split("|")
        name = name.strip()
        if cum.strip().isdigit() and "." not in name and not name.startswith("_"):
            rows.append((name, int(cum)))     # a root package (nested ones included)
    rows.sort(key=lambda r: -r[1])
    return rows[:top]


def measure(trees: dict, repeats: int) -> dict:
    res = {name: {"cli": [], "cli_cpu": [], "phases": []} for name in trees}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.nc"
        for name, tree in trees.items():     # warm-up: fill the numba cache of each tree
            if has_compile(tree):            # and build its AOT modules (bumpsim compile)
                subprocess.run([str(BUMPSIM), "compile", "-q"], env=env_for(tree, name),
                               check=True, cwd=tree)
            run_cli(tree, out, name)
        for i in range(repeats):
            for name, tree in trees.items():
                wall, cpu = run_cli(tree, out, name)
                res[name]["cli"].append(wall)
                res[name]["cli_cpu"].append(cpu)
                res[name]["phases"].append(run_phases(tree, out, name))
        for name, tree in trees.items():
            res[name]["imports"] = import_profile(tree, out, name)
    return res


def markdown(res, meta, load_end, repeats) -> str:
    lines = ["# Start-up of `bumpsim run` (bench/startup.py)\n",
             f"{meta['cpu']}, {meta['logical_cpus']} logical CPUs (shared); load average "
             f"{meta['load_average'][0]:.2f} at start, {load_end:.2f} at end; {repeats} "
             "interleaved repeats per tree, medians; warm numba cache. Scene: `bumpsim run "
             + " ".join(f"--set {s}" for s in SETS) + "`"
             + (" (the LAMMPS comparison scene).\n" if SETS == SCENES["lammps"] else ".\n")]
    rows = []
    for name, r in res.items():
        c, u = np.array(r["cli"]), np.array(r["cli_cpu"])
        rows.append((name, f"{np.median(c):.3f}", f"{c.min():.3f}", f"{c.max():.3f}",
                     f"{np.median(u):.3f}", f"{u.min():.3f}"))
    lines.append(md_table(["tree", "`bumpsim run` wall, median (s)", "min", "max",
                           "CPU (user + sys), median (s)", "min"], rows))
    lines.append("\nOn a shared machine the CPU time is the steadier figure (a process "
                 "waiting for a core adds wall time, not CPU time).\n")
    keys = ["interpreter_and_exit", "import_cli", "load_scene", "simulate", "kernel",
            "result", "write", "process_wall"]
    lines.append("\n## Where the time goes (one fresh process per repeat, medians, s)\n")
    rows = [[k] + [f"{np.median([p[k] for p in r['phases']]):.3f}" for r in res.values()]
            for k in keys]
    lines.append(md_table(["step"] + list(res), rows))
    lines.append("\n`simulate` includes the numba cache load and first dispatch; `kernel` is "
                 "the time inside the compiled loop (the run's `wall_seconds`); `result` builds "
                 "the result (before: an xarray Dataset, which imports xarray and pandas; "
                 "after: plain arrays), `write` writes the NetCDF file.\n")
    for name, r in res.items():
        lines.append(f"\n## `bumpsim run` ({name}): slowest top-level imports\n")
        lines.append(md_table(["module", "cumulative (ms)"],
                              [(m, f"{us / 1000:.0f}") for m, us in r["imports"]]))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--before", type=Path, action="append", default=[],
                   help="a tree of an older commit to compare with, as NAME=PATH or PATH "
                        "(repeatable)")
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--name", default="after", help="label of this tree (default: after)")
    p.add_argument("--jit-too", action="store_true",
                   help="also this tree with its AOT modules off (BUMPSIM_AOT=0: numba's JIT "
                        "cache), as '<name> (JIT)'")
    p.add_argument("--scene", choices=list(SCENES), default="lammps",
                   help="the run to time (default: the LAMMPS comparison scene; others write "
                        "startup_<scene>.{json,md})")
    a = p.parse_args(argv)
    global SETS
    SETS = SCENES[a.scene]
    stem = "startup" if a.scene == "lammps" else f"startup_{a.scene}"
    meta = machine()
    trees = {}
    for item in a.before:
        name, _, path = str(item).rpartition("=")
        trees[name or "before"] = Path(path).resolve()
    trees[a.name] = ROOT
    if a.jit_too:
        trees[a.name + JIT_SUFFIX] = ROOT
    res = measure(trees, a.repeats)
    load_end = os.getloadavg()[0]
    out = {"machine": meta, "load_end": load_end, "scene_sets": SETS, "repeats": a.repeats,
           "trees": {k: str(v) for k, v in trees.items()}, "results": res,
           "medians": {k: float(np.median(v["cli"])) for k, v in res.items()},
           "cpu_medians": {k: float(np.median(v["cli_cpu"])) for k, v in res.items()}}
    write_json(out, f"{stem}.json")
    write_text(markdown(res, meta, load_end, a.repeats), f"{stem}.md")
    print(json.dumps({"wall": out["medians"], "cpu": out["cpu_medians"]}))


if __name__ == "__main__":
    main()
