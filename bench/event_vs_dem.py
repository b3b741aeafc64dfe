"""Speed: one validation run with the exact ``event`` solver, the DEM at its default time step
(``dt: auto``) and the paper's algorithm at Δt = 1e-4 s (SPEC §7; issues 3 and 11). See
docs/stiffness_convergence.md and docs/performance.md.

For each case the methods are run interleaved (A B C A B C ..., so that load changes on the
shared machine hit all alike), ``--repeat`` times in this process after one warm-up run each
(numba cache load / JIT), and the median and minimum are reported of

* ``kernel``: the result's ``wall_seconds`` (time inside the compiled kernel: DEM, paper and,
  since issue 11, the event loop);
* ``run``: the whole ``bumpsim.run(scene_dict)`` call (scene validation, restitution, solver,
  Dataset assembly);
* ``solve`` (event rows): the whole ``solve_event`` call from arrays (profile, kernel, wrapping);
* ``cpu``: this thread's CPU time (``time.thread_time``) of ``bumpsim.simulate(scene)`` on the
  built scene (solver set-up + kernel + Trajectory; immune to being descheduled on a loaded
  machine, which inflates the wall times).

The row ``event (Python loop)`` is the event solver as it was before issue 11 (a Python loop per
event, kept as ``tests/event_oracle.py``), timed on the same arrays: its ``kernel`` and ``solve``
are both its whole call, ``cpu`` the CPU time of that call. The ratio table gives, per case,
DEM / event (kernel wall time and CPU time) and old Python event / compiled event.

``--fresh N`` also times N fresh processes (``python -c "import bumpsim; bumpsim.run(...)"``:
interpreter, imports, numba cache load, run) for the validation case.

Usage::

    python bench/event_vs_dem.py            # -> bench/results/event_vs_dem.{json,md}
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"

CASES = ((0.5, 0.5), (0.5, 0.9), (1.0, 0.5))          # (v0, β); the first is the validation run
METHODS = {   # label: solver section overrides
    "event": {"method": "event"},
    "event (matched e)": {"method": "event", "restitution": "matched"},
    "dem (dt auto)": {"method": "dem", "dt": "auto"},
    "paper (dt 1e-4)": {"method": "paper", "paper_dt": 1e-4},
}


PYTHON_EVENT = "event (Python loop)"


def scene(v0: float, beta: float, solver: dict) -> dict:
    return {"contact": {"damping": beta}, "start": {"vx": v0}, "solver": dict(solver)}


def time_one(cfg: dict) -> tuple[float, float, object]:
    import bumpsim

    t0 = time.perf_counter()
    ds = bumpsim.run(cfg)
    total = time.perf_counter() - t0
    return float(ds.attrs["wall_seconds"]), total, ds


def event_arrays(cfg: dict) -> dict:
    """The arrays ``solve_event`` gets from the scene ``cfg`` (as ``solvers.simulate`` passes
    them)."""
    import bumpsim
    from bumpsim.solvers import setup

    sc = bumpsim.load_scene(cfg)
    return dict(base_x=sc.base_x, base_r=sc.base_r, body_radius=sc.body_radius,
                mass=sc.body_mass, restitution=setup.restitution(sc), x0=sc.x0, y0=sc.y0,
                vx0=sc.vx0, vy0=sc.vy0, gravity=sc.gravity, t_max=float(sc.solver["t_max"]),
                output_every=float(sc.solver["output_every"]),
                rest_speed=float(sc.solver["rest_speed"]))


def time_solve(fn, kw: dict) -> tuple[float, float, float]:
    t0, c0 = time.perf_counter(), time.thread_time()
    tr = fn(**kw)
    return tr.wall_seconds, time.perf_counter() - t0, time.thread_time() - c0


def cpu_simulate(scene) -> float:
    import bumpsim

    c0 = time.thread_time()
    bumpsim.simulate(scene)
    return time.thread_time() - c0


def bench(repeat: int, fresh: int, log=print) -> dict:
    sys.path.insert(0, str(HERE.parent / "tests"))
    import event_oracle
    from bumpsim.solvers import event

    rows = []
    for ci, (v0, beta) in enumerate(CASES):
        import bumpsim

        cfgs = {label: scene(v0, beta, solver) for label, solver in METHODS.items()}
        built = {label: bumpsim.load_scene(cfg) for label, cfg in cfgs.items()}
        kw = event_arrays(cfgs["event"])
        acc = {label: {"kernel": [], "run": [], "solve": [], "cpu": []} for label in
               list(METHODS) + [PYTHON_EVENT]}
        last = {}
        for rep in range(repeat + 1):                      # rep 0: warm-up (cache load / JIT)
            for label, cfg in cfgs.items():
                k, t, ds = time_one(cfg)
                c = cpu_simulate(built[label])
                last[label] = ds
                if rep:
                    acc[label]["kernel"].append(k)
                    acc[label]["run"].append(t)
                    acc[label]["cpu"].append(c)
            _, t_new, _ = time_solve(event.solve_event, kw)
            k_old, t_old, c_old = time_solve(event_oracle.solve_event, kw)
            if rep:
                acc["event"]["solve"].append(t_new)
                acc[PYTHON_EVENT]["kernel"].append(k_old)
                acc[PYTHON_EVENT]["solve"].append(t_old)
                acc[PYTHON_EVENT]["cpu"].append(c_old)
        for label in list(METHODS) + [PYTHON_EVENT]:
            a = acc[label]
            ds = last[label if label in last else "event"]
            row = dict(v0=v0, beta=beta, method=label,
                       solver=METHODS.get(label, {"method": "event", "loop": "python"}),
                       kernel_median=statistics.median(a["kernel"]), kernel_min=min(a["kernel"]),
                       repeats=repeat, steps=int(ds.attrs["steps"]),
                       status=ds.attrs["status"], S_stop=float(ds.attrs["S_stop"]),
                       rest_trough=int(ds.attrs["rest_trough"]),
                       energy_residual=float(ds.attrs["energy_residual"]),
                       samples=int(ds.sizes["time"]))
            if a["run"]:
                row.update(run_median=statistics.median(a["run"]), run_min=min(a["run"]))
            if a["solve"]:
                row.update(solve_median=statistics.median(a["solve"]), solve_min=min(a["solve"]))
            row.update(cpu_median=statistics.median(a["cpu"]), cpu_min=min(a["cpu"]))
            if "dt" in ds.attrs and label in METHODS:
                row["dt"] = float(ds.attrs["dt"])
            rows.append(row)
            if ci == 0 and fresh and label in METHODS:
                cfg = cfgs[label]
                code = ("import time; t0 = time.perf_counter(); import bumpsim; "
                        f"bumpsim.run({cfg!r}); print(time.perf_counter() - t0)")
                times = []
                for _ in range(fresh):
                    t0 = time.perf_counter()
                    out = subprocess.run([sys.executable, "-c", code], check=True,
                                         capture_output=True, text=True)
                    times.append((time.perf_counter() - t0, float(out.stdout.split()[-1])))
                row["process_median"] = statistics.median(t for t, _ in times)
                row["process_inner_median"] = statistics.median(t for _, t in times)
            log(f"v0={v0} beta={beta} {label:20s} kernel {row['kernel_median']:.4f} s "
                f"steps {row['steps']} S_stop {row['S_stop']:.4f} trough {row['rest_trough']}")
    return {"rows": rows, "ratios": ratios(rows),
            "machine": {"python": platform.python_version(),
                                      "cpus": os.cpu_count(),
                                      "load_average": list(os.getloadavg()),
                                      "platform": platform.platform()},
            "note": "medians over repeats after one warm-up run in the same process; the "
                    "machine was shared (load_average at the end)"}


def ratios(rows) -> list:
    """Per case: DEM (dt auto) kernel / event kernel, and the old Python event loop / the
    compiled event solver (whole calls from arrays; also old whole call / new kernel)."""
    out = []
    for v0, beta in CASES:
        r = {row["method"]: row for row in rows if row["v0"] == v0 and row["beta"] == beta}
        ev, dem, old = r["event"], r["dem (dt auto)"], r[PYTHON_EVENT]
        out.append(dict(v0=v0, beta=beta,
                        dem_over_event_kernel=dem["kernel_median"] / ev["kernel_median"],
                        dem_over_event_cpu=dem["cpu_median"] / ev["cpu_median"],
                        python_over_compiled_cpu=old["cpu_median"] / ev["cpu_median"],
                        python_over_compiled_solve=old["solve_median"] / ev["solve_median"],
                        python_over_compiled_kernel=old["kernel_median"] / ev["kernel_median"]))
    return out


def markdown(res: dict) -> str:
    rows = res["rows"]
    lines = ["# Speed: event vs DEM vs paper (one validation run)", "",
             "Generated by `bench/event_vs_dem.py`. Validation scene (r = 0.3 m, touching "
             "r̄ = 0.05 m row, G = 1e11 Pa, Hertz, reduced damping mass), each run to rest. "
             f"Median (min) of {rows[0]['repeats']} runs after a warm-up, one core, shared machine "
             f"(load average {res['machine']['load_average'][0]:.1f} on "
             f"{res['machine']['cpus']} cores at the end). kernel = the result's "
             "`wall_seconds`; run = the whole `bumpsim.run(dict)` call.", "",
             "| v0 | β | method | kernel (s) | run (s) | CPU (s) | steps/events | output samples "
             "| status | S_stop (m) | trough | energy residual |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        run = (f"{r['run_median']:.4f} ({r['run_min']:.4f})" if "run_median" in r else
               f"solve {r['solve_median']:.4f}")
        lines.append(f"| {r['v0']} | {r['beta']} | {r['method']} | {r['kernel_median']:.4f} "
                     f"({r['kernel_min']:.4f}) | {run} | {r['cpu_median']:.4f} | "
                     f"{r['steps']} | {r['samples']} | {r['status']} | {r['S_stop']:.4f} | "
                     f"{r['rest_trough']} | {r['energy_residual']:.1e} |")
    lines += ["", "Ratios of medians (DEM at its default Δt over the compiled event solver, both "
              "kernel time; the Python event loop before issue 11 over the compiled solver, both "
              "whole `solve_event` calls from arrays, and old whole call over new kernel):", "",
              "| v0 | β | DEM / event (kernel) | DEM / event (CPU) | Python loop / compiled "
              "(solve) | Python loop / compiled (CPU) | Python loop / compiled kernel |",
              "|---|---|---|---|---|---|---|"]
    for q in res["ratios"]:
        lines.append(f"| {q['v0']} | {q['beta']} | {q['dem_over_event_kernel']:.1f} | "
                     f"{q['dem_over_event_cpu']:.1f} | "
                     f"{q['python_over_compiled_solve']:.1f} | "
                     f"{q['python_over_compiled_cpu']:.1f} | "
                     f"{q['python_over_compiled_kernel']:.1f} |")
    fresh = [r for r in rows if "process_median" in r]
    if fresh:
        lines += ["", "Fresh process (`python -c 'import bumpsim; bumpsim.run(...)'`, validation "
                  "case; median; inner = import + run measured inside the process):", "",
                  "| method | process (s) | inner (s) |", "|---|---|---|"]
        for r in fresh:
            lines.append(f"| {r['method']} | {r['process_median']:.2f} | "
                         f"{r['process_inner_median']:.2f} |")
    lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=11)
    ap.add_argument("--fresh", type=int, default=3)
    ap.add_argument("--out", default=str(RESULTS))
    a = ap.parse_args(argv)
    res = bench(a.repeat, a.fresh)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "event_vs_dem.json").write_text(json.dumps(res, indent=2) + "\n")
    (out / "event_vs_dem.md").write_text(markdown(res))
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
