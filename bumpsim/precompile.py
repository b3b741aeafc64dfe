"""Compile the kernels up front (``bumpsim compile``, issue 11): build their ahead-of-time
modules (:mod:`bumpsim.solvers.aot`) and warm numba's JIT cache, one kernel per call, so that a
workflow can run this as its first jobs (one per kernel, in parallel) instead of several jobs
compiling the same kernel at once (docs/performance.md §6d).
"""
from __future__ import annotations

import time

from .scene import load_scene
from .solvers import aot, kernels, simulate

_SLOPED_EVENT = ["solver.t_max=0.05", "solver.method=event", "surface.slope=3",
                 "surface.count=20"]

#: per kernel: small scenes (``--set`` overrides of the default scene) whose runs reach the
#: kernel through every code path of the drivers with its own argument types; a scene given
#: as ``("pitch_map", sets)`` runs the pitch map of that scene (a sloped event run calls the
#: event kernel first, then the pitch map calls it with one more argument)
WARMUPS = {
    "disc": [["solver.t_max=0.002"], ["solver.t_max=0.002", "solver.end=trapped"]],
    "body": [["solver.t_max=0.002", "body.shape=clump", "body.clump=B"],
             ["solver.t_max=0.002", "contact.friction=0.5"],
             ["solver.t_max=0.002", "start.trough=3", "start.vx=0.3"]],
    "event": [["solver.t_max=0.05", "solver.method=event"], _SLOPED_EVENT,
              ("pitch_map", _SLOPED_EVENT)],
    "paper": [["solver.t_max=0.002", "solver.method=paper"]],
}


def _warm_up(item) -> None:
    if isinstance(item, tuple):
        from .solvers.pitch_map import steady_state_of_scene

        steady_state_of_scene(load_scene(None, item[1]))
    else:
        simulate(load_scene(None, item))


def kernel_arguments(name: str, items=None) -> list:
    """The argument tuples of the first call of kernel ``name`` in each of ``items`` (default
    :data:`WARMUPS` ``[name]``; scenes as ``--set`` lists): the drivers build them, the kernel
    does not run (:func:`bumpsim.solvers.kernels.probe`)."""
    calls = []
    for item in WARMUPS[name] if items is None else items:
        calls += [args for n, args in kernels.probe(lambda: _warm_up(item)) if n == name]
    return calls


def compile_kernels(names=None, use_aot=True, progress=None) -> dict:
    """Make every kernel of ``names`` (default: all of :data:`~bumpsim.solvers.kernels.KERNELS`)
    ready to run without compiling: build its AOT module (one export per argument signature
    the drivers pass, :func:`kernel_arguments`) if ``use_aot`` and none is built for this
    machine and these sources (all of them in one build process, :func:`build_modules`), then
    run :data:`WARMUPS` through the real drivers (numba's JIT
    compiles and caches whatever no AOT export covers). Cheap when all is built (a module load
    and a few short runs per kernel). Returns ``{name: {"seconds", "aot", "jit_calls",
    "error"}}`` (``aot``: module in use; ``jit_calls``: warm-up calls that needed the JIT)."""
    names = list(kernels.KERNELS) if names is None else list(names)
    for n in names:
        if n not in kernels.KERNELS:
            raise ValueError(f"unknown kernel {n!r} (known: {', '.join(kernels.KERNELS)})")
    report = {}
    todo = [n for n in names if use_aot and aot.enabled() and not kernels.kernel(n).table
            and aot.folder() is not None]
    built = build_modules(todo) if todo else {}
    for n in names:
        t0 = time.perf_counter() - built.get(n, {}).get("seconds", 0.0)
        error = None
        k = kernels.kernel(n)
        if n in built:
            error = built[n]["error"]
            k = kernels.reload(n)
        k.misses.clear()
        for item in WARMUPS[n]:
            _warm_up(item)
        report[n] = {"seconds": time.perf_counter() - t0, "aot": bool(k.table),
                     "jit_calls": len(k.misses), "error": error}
        if progress is not None:
            progress(n, report[n])
    return report


def build_modules(names) -> dict:
    """Build the AOT modules of kernels ``names`` in a process of their own
    (:func:`bumpsim.solvers.aot.prepare_build_process`; one process for all of them, so the
    callees they share are compiled once). Returns ``{name: {"seconds", "error"}}``; a build
    process that fails gives every kernel its error (their JIT remains)."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    package_root = str(Path(__file__).resolve().parents[1])     # these sources, not another
    path = os.environ.get("PYTHONPATH")
    env = dict(os.environ, PYTHONPATH=package_root + (os.pathsep + path if path else ""))
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "bumpsim.precompile", ",".join(names)],
                           env=env, capture_output=True, text=True)
    except OSError as exc:
        error = f"AOT build process: {exc}"
    else:
        lines = p.stdout.strip().splitlines()
        try:
            report = json.loads(lines[-1]) if p.returncode == 0 and lines else None
        except ValueError:
            report = None
        if isinstance(report, dict) and set(report) == set(names):
            return report
        tail = (p.stderr.strip().splitlines() or [""])[-1]
        error = f"AOT build process failed (exit code {p.returncode}): {tail}"
    return {n: {"seconds": (time.perf_counter() - t0) / len(names), "error": error}
            for n in names}


#: a build process of only these kernels compiles :data:`MIXINS_FIRST_SOURCES` of numba's C
#: helpers (shared by every module of a cache folder) before its kernels: the workflow's
#: lighter compile job (``event,paper``, ~12 s of CPU against ~12.5 s for ``disc,body`` without
#: the helpers), so that the helpers' gcc time (~1.7 s) is split between the two jobs instead
#: of all of it falling to ``disc,body``, which links its first module first and is the cold
#: run's critical path (docs/performance.md §6i.cold)
MIXINS_FIRST = frozenset({"event", "paper"})
#: the sources it compiles: ``modulemixin.c`` (with ``_helperlib.c``), ~0.85 s of the ~1.7 s
MIXINS_FIRST_SOURCES = ("modulemixin",)


def _build_here(names) -> dict:
    """The build process's work (:func:`build_modules`)."""
    report = {}
    try:
        aot.prepare_build_process()
    except Exception as exc:       # numba's internals differ: no module, the JIT remains
        return {n: {"seconds": 0.0, "error": f"{type(exc).__name__}: {exc}"} for n in names}
    if names and set(names) <= MIXINS_FIRST:
        try:
            aot.build_mixins(MIXINS_FIRST_SOURCES)
        except Exception:          # no C compiler, ...: the first build raises it again
            pass
    for n in names:
        t0 = time.perf_counter()
        error = None
        try:
            aot.build(n, kernels.jit_kernel(n), kernel_arguments(n))
        except Exception as exc:  # no C compiler, pycc gone, ...: the JIT remains
            error = f"{type(exc).__name__}: {exc}"
        report[n] = {"seconds": time.perf_counter() - t0, "error": error}
    return report


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(_build_here(sys.argv[1].split(","))))
