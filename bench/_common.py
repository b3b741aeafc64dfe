"""Helpers shared by the benchmark scripts: kernel arguments, timing, machine facts, output.

Timing on a shared machine (2 logical CPUs, other people's test runs beside us): every number is
the median of several repeats, kernels being compared are run interleaved (A B A B ...) so
that load changes hit both alike, and both wall time (``perf_counter``) and this thread's CPU
time (``thread_time``, immune to being descheduled but not to a busy sibling hyperthread) are
recorded. Compare ratios, not absolute numbers, across machines.
"""
from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "bench" / "results"
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import bumpsim  # noqa: E402
from bumpsim.solvers import setup  # noqa: E402
from bumpsim.solvers.driver import disc_arrays, disc_kernel_args  # noqa: E402


def kernel_args(scene, *, dt=None, t_max=None, output_every=None, rest_speed=None,
                full_scan=False, arrays=None):
    """Positional arguments of :func:`bumpsim.solvers.dem_disc.run_disc` for ``scene`` (as
    :func:`bumpsim.solvers.driver.simulate_disc` builds them), with optional overrides.

    ``full_scan``: contact search over *all* base discs at every step (lo = 0, hi = N-1) instead
    of the discs that can reach the body's interval. ``rest_speed = 0`` disables the rest test.
    """
    a = disc_arrays(scene) if arrays is None else arrays
    if full_scan:
        a = dict(a, lo=np.zeros_like(a["lo"]), hi=np.full_like(a["hi"], len(scene.base_x) - 1))
    return disc_kernel_args(scene, a, setup.time_step(scene) if dt is None else dt, scene.x0,
                            scene.y0, scene.vx0, scene.vy0, t_max=t_max,
                            output_every=output_every, rest_speed=rest_speed)


def time_call(fn, args, repeats=5, warmup=True):
    """Run ``fn(*args)`` ``repeats`` times; return (wall seconds list, cpu seconds list, last
    output)."""
    if warmup:
        fn(*args)
    wall, cpu = [], []
    out = None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        out = fn(*args)
        cpu.append(time.thread_time() - c0)
        wall.append(time.perf_counter() - t0)
    return wall, cpu, out


def interleaved(fns, args, repeats=5):
    """Time several kernels on the same arguments, interleaved. Returns per-kernel dicts with
    wall/cpu lists and the last output."""
    res = [{"wall": [], "cpu": [], "out": fn(*args)} for fn in fns]   # warm-up (and JIT)
    for _ in range(repeats):
        for fn, r in zip(fns, res):
            t0, c0 = time.perf_counter(), time.thread_time()
            r["out"] = fn(*args)
            r["cpu"].append(time.thread_time() - c0)
            r["wall"].append(time.perf_counter() - t0)
    return res


def same_output(a, b) -> bool:
    """Bitwise equality of two :func:`run_disc` outputs (meaningful rows only)."""
    s1, n1, c1, nc1, i1, ni1, st1, k1 = a
    s2, n2, c2, nc2, i2, ni2, st2, k2 = b
    return (n1 == n2 and nc1 == nc2 and ni1 == ni2 and st1 == st2 and k1 == k2
            and np.array_equal(s1[:n1], s2[:n2]) and np.array_equal(c1[:nc1], c2[:nc2])
            and np.array_equal(i1[:ni1], i2[:ni2]))


def machine() -> dict:
    """Facts that qualify the numbers: CPU, load, versions (numba's from its metadata: no
    numba import)."""
    from importlib.metadata import version

    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "logical_cpus": os.cpu_count(), "load_average": list(os.getloadavg()),
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": version("numba"), "bumpsim": bumpsim.__version__,
            "date": time.strftime("%Y-%m-%d %H:%M:%S")}


def write_json(obj, name):
    return write_text(json.dumps(obj, indent=2, default=float) + "\n", name)


def write_text(text, name):
    """Write ``bench/results/<name>`` atomically (``bumpsim.result.atomic_output``)."""
    from bumpsim.result import atomic_output

    path = RESULTS / name
    with atomic_output(path) as tmp:
        Path(tmp).write_text(text)
    return path


def md_table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out) + "\n"
