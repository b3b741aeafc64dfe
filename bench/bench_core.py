"""Core DEM kernel throughput (issue 2): steps per second on one core, before/after, and cost per
step against the number of base discs.

    .venv/bin/python bench/bench_core.py [--repeats 7] [--quick]

Writes ``bench/results/core.json`` and ``bench/results/core.md``.

- *before* is the kernel as first committed (commit 6139786, read from git history into a
  temporary module, see :func:`baseline_kernel`), *after* is
  ``bumpsim.solvers.dem_disc`` (its gravity given as the vector ``(0, −g)`` and the guard's floor,
  :func:`legacy_args` maps them back); both run the same arguments interleaved, and their
  outputs are checked to be bitwise identical.
- cost per step for 100, 10⁴ and 10⁶ base discs (the validation scene on a longer row): the
  kernel only (the scene's and ``disc_arrays``' O(N) set-up in Python is reported beside it).
- friction (issue 13, ``bench/results/core_friction.{json,md}``; ``--friction-only`` runs just
  this): steps/s of the rotating-body kernel with the shear contact (μ = 0.5, β_s = 0 and 0.5)
  against the same kernel frictionless and against the frictionless disc kernel (the fast
  path), on the validation disc and on a free C1B2 clump; the body kernel as it was before
  friction (commit 5f0abc7, numba's default error model) is timed beside it and checked
  bitwise against today's frictionless path. Fixed Δt and 3 s simulated without the rest test,
  so every kernel takes the same steps.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from _common import (bumpsim, interleaved, kernel_args, machine, md_table, same_output,
                     write_json, write_text)
from bumpsim.solvers import dem_body, dem_disc as dem, driver

SCENES = {
    "validation (β=0.5, v0=0.5)": {},
    "β=0.9": {"contact": {"damping": 0.9}},
    "no_tension": {"contact": {"dashpot": "no_tension"}},
    "mixed seed 1 (β=0.9, disc 21)": {"surface": {"kind": "mixed", "count": 120, "seed": 1},
                                      "start": {"disc": 21, "disc_policy": "next_on_envelope"},
                                      "contact": {"damping": 0.9}},
}


BASELINE_COMMIT = "6139786"


def baseline_kernel():
    """The DEM kernel as first committed, loaded from git history (no copy kept in the tree).

    Compiled without numba's cache: its callees live in another module (STACK.md)."""
    import importlib.util
    import subprocess
    import tempfile
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    src = subprocess.run(["git", "show", f"{BASELINE_COMMIT}:bumpsim/dem.py"], cwd=root,
                         check=True, capture_output=True, text=True).stdout
    src = src.replace("cache=True", "cache=False").replace("from .contact", "from bumpsim.contact")
    src = src.replace("from .trajectory", "from bumpsim.trajectory")
    path = Path(tempfile.mkdtemp()) / "baseline_dem_v0.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("baseline_dem_v0", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def legacy_args(args):
    """The first kernel's arguments from today's: ``(..., mass, g_x, g_y, y_floor, x0, ...)``
    becomes ``(..., mass, g, x0, ...)`` (g_x = 0; the floor was computed inside), and the crest
    points ``(n, 2)`` their heights (column y; level line)."""
    assert args[13] == 0.0
    crests = (np.ascontiguousarray(args[7][:, 1]), np.ascontiguousarray(args[8][:, 1]))
    return args[:7] + crests + args[9:13] + (-args[14],) + args[16:-2]   # no trap arrays


class _Legacy:
    """The baseline kernel behind today's argument list."""

    def __init__(self, module):
        self._run = module.run_disc

    def run_disc(self, *args):
        return self._run(*legacy_args(args))


def before_after(repeats):
    v0 = _Legacy(baseline_kernel())

    rows = []
    for name, cfg in SCENES.items():
        scene = bumpsim.load_scene(cfg)
        args = kernel_args(scene)
        old, new = interleaved([v0.run_disc, dem.run_disc], args, repeats)
        steps = int(new["out"][7])
        rec = {"scene": name, "steps": steps, "identical": same_output(old["out"], new["out"])}
        for tag, r in (("before", old), ("after", new)):
            rec[f"{tag}_wall_median_s"] = float(np.median(r["wall"]))
            rec[f"{tag}_cpu_median_s"] = float(np.median(r["cpu"]))
            rec[f"{tag}_steps_per_s_wall"] = steps / float(np.median(r["wall"]))
            rec[f"{tag}_steps_per_s_cpu"] = steps / float(np.median(r["cpu"]))
        rec["speedup_wall"] = float(np.median(np.array(old["wall"]) / np.array(new["wall"])))
        rec["speedup_cpu"] = float(np.median(np.array(old["cpu"]) / np.array(new["cpu"])))
        rows.append(rec)
        print(f"{name:32s} before {rec['before_steps_per_s_cpu']:.3g}/s  after "
              f"{rec['after_steps_per_s_cpu']:.3g}/s  x{rec['speedup_cpu']:.2f}  identical="
              f"{rec['identical']}", flush=True)
    return rows


def substrate_scaling(repeats, counts):
    """Kernel cost per step for each substrate length; the lengths are run interleaved (round
    robin) so that machine load hits them alike."""
    v0 = _Legacy(baseline_kernel())

    cases = []
    for n in counts:
        t0 = time.perf_counter()
        scene = bumpsim.load_scene({"surface": {"count": int(n)}})
        t_scene = time.perf_counter() - t0
        t0 = time.perf_counter()
        args = kernel_args(scene)
        t_arrays = time.perf_counter() - t0
        cases.append({"n": int(n), "args": args, "t_scene": t_scene, "t_arrays": t_arrays,
                      "cpu": [], "wall": [], "cpu0": [],
                      "out": dem.run_disc(*args), "out0": v0.run_disc(*args)})
    for _ in range(repeats):
        for c in cases:
            t0, c0 = time.perf_counter(), time.thread_time()
            c["out"] = dem.run_disc(*c["args"])
            c["cpu"].append(time.thread_time() - c0)
            c["wall"].append(time.perf_counter() - t0)
    for _ in range(max(2, repeats // 2)):
        for c in cases:
            c0 = time.thread_time()
            v0.run_disc(*c["args"])
            c["cpu0"].append(time.thread_time() - c0)
    rows = []
    ref = cases[0]["out"]
    for c in cases:
        out = c["out"]
        steps = int(out[7])
        rec = {"base_discs": c["n"], "steps": steps,
               "ns_per_step_cpu": 1e9 * float(np.median(c["cpu"])) / steps,
               "ns_per_step_wall": 1e9 * float(np.median(c["wall"])) / steps,
               "before_ns_per_step_cpu": 1e9 * float(np.median(c["cpu0"])) / steps,
               "setup_load_scene_s": c["t_scene"], "setup_dem_arrays_s": c["t_arrays"],
               "same_result_as_smallest": bool(np.array_equal(out[0][:out[1]],
                                                              ref[0][:ref[1]]))}
        rows.append(rec)
        print(f"N={c['n']:>8d}  {rec['ns_per_step_cpu']:.1f} ns/step (before "
              f"{rec['before_ns_per_step_cpu']:.1f})  Python set-up "
              f"{c['t_scene'] + c['t_arrays']:.3f} s", flush=True)
    base = rows[0]["ns_per_step_cpu"]
    for r in rows:
        r["cost_ratio_to_smallest"] = r["ns_per_step_cpu"] / base
    return rows


BODY_BASELINE_COMMIT = "5f0abc7"
FRICTION_DT = 5e-6          # s, every kernel of the friction benchmark
FRICTION_T_MAX = 3.0        # s simulated, rest test off
FRICTION_SCENES = {
    "disc, validation (v0 = 0.5)": {},
    "C1B2 free, crest start (v0 = 1)": {"body": {"shape": "clump", "clump": "C",
                                                 "rotation": "free"},
                                        "surface": {"clump": "B"}, "start": {"vx": 1.0}},
}


def body_baseline_kernel():
    """The rotating-body kernel before friction (no shear contact, numba's default error
    model), loaded from git history like :func:`baseline_kernel`."""
    import importlib.util
    import subprocess
    import tempfile
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    src = subprocess.run(["git", "show", f"{BODY_BASELINE_COMMIT}:bumpsim/solvers/dem_body.py"],
                         cwd=root, check=True, capture_output=True, text=True).stdout
    src = src.replace("cache=True", "cache=False").replace("from ..", "from bumpsim.")
    src = src.replace("from .common", "from bumpsim.solvers.common")
    path = Path(tempfile.mkdtemp()) / "baseline_dem_body.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("baseline_dem_body", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _body_args(scene):
    a = driver.clump_arrays(scene)
    touched0 = [int(np.searchsorted(scene.base_x, scene.x0, side="right") - 1)]
    return driver.clump_kernel_args(a, scene, a["damp"], scene.x0, scene.y0, scene.theta0,
                                    scene.vx0, scene.vy0, 0.0, touched0, FRICTION_DT,
                                    FRICTION_T_MAX, 1e-3, driver.MAX_IMPACTS)


def friction_cost(repeats):
    """Steps/s of the frictional kernel against the frictionless paths (module docstring)."""
    old = body_baseline_kernel()
    # rest_speed: the smallest valid value, so the body kernel never rests (the disc kernel
    # takes 0 = no rest test)
    solver = {"dt": FRICTION_DT, "t_max": FRICTION_T_MAX, "rest_speed": 1e-300}
    rows = []
    for name, cfg in FRICTION_SCENES.items():
        def scene(mu=0.0, beta_s=0.0):
            c = {**cfg, "solver": solver, "contact": {"friction": mu, "shear_damping": beta_s}}
            return bumpsim.load_scene(c)

        base = _body_args(scene())
        # the old kernel has no (friction, shear_coef, shear_damp) after the three mode codes
        old_args = base[:19] + base[22:]
        kernels = {"body kernel before friction (5f0abc7)": (old.run_clump, old_args),
                   "body kernel, μ = 0": (dem_body.run_clump, base),
                   "body kernel, μ = 0.5": (dem_body.run_clump, _body_args(scene(0.5))),
                   "body kernel, μ = 0.5, β_s = 0.5": (dem_body.run_clump,
                                                        _body_args(scene(0.5, 0.5)))}
        if "disc" in name:
            kernels = {"disc kernel (fast path)": (dem.run_disc, kernel_args(
                scene(), dt=FRICTION_DT, t_max=FRICTION_T_MAX, rest_speed=0.0)), **kernels}
        res = {k: {"wall": [], "cpu": [], "out": fn(*args)} for k, (fn, args) in kernels.items()}
        for _ in range(repeats):
            for k, (fn, args) in kernels.items():
                t0, c0 = time.perf_counter(), time.thread_time()
                res[k]["out"] = fn(*args)
                res[k]["cpu"].append(time.thread_time() - c0)
                res[k]["wall"].append(time.perf_counter() - t0)
        o, n = res["body kernel before friction (5f0abc7)"]["out"], res["body kernel, μ = 0"]["out"]
        identical = bool(n[7] == o[7] and n[6] == o[6] and np.array_equal(n[0][:n[1]], o[0][:o[1]])
                         and np.array_equal(n[2][:n[3]], o[2][:o[3]]))
        frictionless = float(np.median(res["body kernel, μ = 0"]["cpu"]))
        fast = float(np.median(res["disc kernel (fast path)"]["cpu"])) if "disc" in name else None
        for k, r in res.items():
            steps = int(r["out"][7])
            cpu = float(np.median(r["cpu"]))
            rows.append({"scene": name, "kernel": k, "steps": steps,
                         "steps_per_s_cpu": steps / cpu,
                         "steps_per_s_wall": steps / float(np.median(r["wall"])),
                         "cost_vs_body_frictionless": cpu / frictionless,
                         "cost_vs_disc_fast_path": cpu / fast if fast else None,
                         "bitwise_before_vs_mu0": identical})
            print(f"{name:34s} {k:36s} {steps / cpu:.3g} steps/s (CPU)  x{cpu / frictionless:.2f}"
                  f" of μ=0 body" + (f", x{cpu / fast:.2f} of the disc kernel" if fast else ""),
                  flush=True)
    return rows


def friction_markdown(res) -> str:
    m = res["machine"]
    out = [f"# Frictional kernel benchmark (issue 13)\n\n{m['cpu']}, {m['logical_cpus']} logical "
           f"CPUs, load average {m['load_average'][0]:.2f} at start, "
           f"{m['load_average_end'][0]:.2f} at the end; numba {m['numba']}; {res['repeats']} "
           f"interleaved repeats, medians of thread CPU time. Δt = {FRICTION_DT} s, "
           f"{FRICTION_T_MAX} s simulated without the rest test (same steps for every kernel). "
           "Cost = CPU time per run relative to the frictionless body kernel / to the disc "
           "kernel.\n"]
    rows = [(r["scene"], r["kernel"], f"{r['steps']:,}", f"{r['steps_per_s_cpu']:.3g}",
             f"{r['steps_per_s_wall']:.3g}", f"{r['cost_vs_body_frictionless']:.2f}",
             "" if r["cost_vs_disc_fast_path"] is None else f"{r['cost_vs_disc_fast_path']:.2f}")
            for r in res["friction"]]
    out.append(md_table(["scene", "kernel", "steps", "steps/s (CPU)", "steps/s (wall)",
                         "cost / body μ=0", "cost / disc kernel"], rows))
    same = all(r["bitwise_before_vs_mu0"] for r in res["friction"])
    out.append(f"\nBody kernel before friction vs today's at μ = 0: "
               f"{'bitwise identical' if same else 'DIFFERENT'} (samples, collisions, status, "
               "steps).\n")
    return "\n".join(out)


def markdown(res) -> str:
    m = res["machine"]
    out = [f"# Core kernel benchmark\n\n{m['cpu']}, {m['logical_cpus']} logical CPUs, load "
           f"average at start {m['load_average'][0]:.2f}; numba {m['numba']}, numpy "
           f"{m['numpy']}; {res['repeats']} interleaved repeats, medians. CPU = thread CPU "
           f"time (not descheduling-sensitive), wall = elapsed.\n",
           "## Steps per second, before/after (one core)\n"]
    rows = [(r["scene"], f"{r['steps']:,}", f"{r['before_steps_per_s_cpu']:.3g}",
             f"{r['after_steps_per_s_cpu']:.3g}", f"{r['speedup_cpu']:.2f}",
             f"{r['before_steps_per_s_wall']:.3g}", f"{r['after_steps_per_s_wall']:.3g}",
             "yes" if r["identical"] else "NO") for r in res["before_after"]]
    out.append(md_table(["scene", "steps", "before /s (CPU)", "after /s (CPU)", "speed-up",
                         "before /s (wall)", "after /s (wall)", "bitwise identical"], rows))
    out.append("\n## Cost per step against substrate length (validation scene)\n")
    rows = [(f"{r['base_discs']:,}", f"{r['ns_per_step_cpu']:.1f}",
             f"{r['cost_ratio_to_smallest']:.3f}", f"{r['before_ns_per_step_cpu']:.1f}",
             f"{r['setup_load_scene_s'] + r['setup_dem_arrays_s']:.3f}",
             "yes" if r["same_result_as_smallest"] else "NO") for r in res["scaling"]]
    out.append(md_table(["base discs", "ns/step (CPU)", "ratio to 100", "before ns/step",
                         "Python set-up (s)", "same result"], rows))
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--quick", action="store_true", help="3 repeats, N up to 10^5")
    p.add_argument("--friction-only", action="store_true",
                   help="only the frictional kernel's section (core_friction.{json,md})")
    a = p.parse_args(argv)
    repeats = 3 if a.quick else a.repeats
    counts = [100, 10_000, 100_000] if a.quick else [100, 10_000, 1_000_000]
    fres = {"machine": machine(), "repeats": repeats, "friction": friction_cost(repeats)}
    fres["machine"]["load_average_end"] = list(__import__("os").getloadavg())
    write_json(fres, "core_friction.json")
    print(f"wrote {write_text(friction_markdown(fres), 'core_friction.md')}")
    if a.friction_only:
        return fres
    res = {"machine": machine(), "repeats": repeats}
    res["before_after"] = before_after(repeats)
    res["scaling"] = substrate_scaling(repeats, counts)
    res["machine"]["load_average_end"] = list(__import__("os").getloadavg())
    write_json(res, "core.json")
    path = write_text(markdown(res), "core.md")
    print(f"wrote {path}")
    return res


if __name__ == "__main__":
    main()
