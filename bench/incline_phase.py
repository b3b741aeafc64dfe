"""The fine θ × R/r phase diagram of the incline experiment (issue 12, speed target) and the cost
of a slope step against a level one.

    .venv/bin/python bench/incline_phase.py [--slopes 60] [--ratios 2,3,4,5,6,7,8,10]
        [--v0 0.1,2.0] [--t-max 60] [--workers 2] [--dt-safety 0.02] [--quick]

Writes ``bench/results/incline_phase.json`` and ``bench/results/incline_phase.md``.

- **Phase diagram**: ``slopes × ratios × v0`` DEM runs (β = 0.9, ``damping_mass: body``, a 0.3 m
  body on touching base discs of radius 0.3/(R/r), a row of ``--row-length`` m), ``t_max`` s
  each, classified by :func:`bumpsim.result.regime_attrs` (the regime attributes every result
  carries). The runs go through the public path (:func:`bumpsim.solvers.simulate` on scenes
  from :func:`bumpsim.load_scene`); what this entry point saves is the per-run overhead: one
  scene is resolved per size ratio, the others are copies with the slope and v0 changed
  (``dataclasses.replace``), no Dataset is built, and the runs are spread over ``--workers``
  processes (interleaved, so each gets every size ratio). Wall time is measured from before
  the worker processes start to the last result.
- **Cost per step**: the same scene level (β = 0, never at rest) and inclined (2°, β = 0 and
  β = 0.9), run to the same number of steps, interleaved, median ns/step; the ratio is the
  claim "a slope run costs the same per step as a flat one".
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing as mp
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from _common import bumpsim, machine, md_table, write_json, write_text

BODY_R = 0.3


def base_config(ratio: float, t_max: float, row_length: float, dt_safety) -> dict:
    rb = BODY_R / ratio
    cfg = {"body": {"radius": BODY_R},
           "surface": {"radius": rb, "count": int(math.ceil(row_length / (2 * rb))) + 2},
           "contact": {"damping": 0.9, "damping_mass": "body"},
           "solver": {"t_max": t_max, "output_every": 0.05}}
    if dt_safety is not None:
        cfg["solver"]["dt_safety"] = dt_safety
    return cfg


_SCENES: dict = {}


def _scene_for(ratio, slope, v0, t_max, row_length, dt_safety):
    """A scene of this size ratio with the slope and v0 changed: resolved once per ratio and
    process, then copied (the surface, envelope flags and start do not depend on θ or v0)."""
    key = (ratio, t_max, row_length, dt_safety)
    if key not in _SCENES:
        _SCENES[key] = bumpsim.load_scene(base_config(ratio, t_max, row_length, dt_safety))
    sc = _SCENES[key]
    cfg = {**sc.config, "surface": {**sc.config["surface"], "slope": float(slope)},
           "start": {**sc.config["start"], "vx": float(v0)}}
    return dataclasses.replace(sc, config=cfg, vx0=float(v0))


def run_cases(cases, t_max, row_length, dt_safety):
    """Worker: run the given (ratio, slope, v0) cases; return their regimes and timings."""
    from bumpsim.result import regime_attrs
    from bumpsim.solvers import simulate

    out = []
    for ratio, slope, v0 in cases:
        t0 = time.perf_counter()
        sc = _scene_for(ratio, slope, v0, t_max, row_length, dt_safety)
        traj = simulate(sc)
        r = regime_attrs(sc, traj, sc.x0)
        out.append({"ratio": ratio, "slope": slope, "v0": v0, "regime": r["regime"],
                    "v_bar": r["v_bar"], "status": traj.status, "steps": traj.steps,
                    "kernel_s": traj.wall_seconds, "run_s": time.perf_counter() - t0,
                    "S_stop": float(traj.samples["x"][-1] - sc.x0)})
    return out


def warm_up() -> float:
    """Compile (or load from numba's cache) the disc kernel in this process before the clock
    starts; the worker processes are forked from it and inherit the machine code. Returns the
    seconds it took (a cold cache compiles: reported beside the timed map)."""
    from bumpsim.solvers import simulate

    t0 = time.perf_counter()
    simulate(bumpsim.load_scene({"surface": {"slope": 1.0, "count": 20},
                                 "solver": {"t_max": 0.01}}))
    return time.perf_counter() - t0


def phase_map(slopes, ratios, v0s, t_max, row_length, dt_safety, workers):
    cases = [(q, s, v) for q in ratios for s in slopes for v in v0s]
    chunks = [cases[k::workers] for k in range(workers)]
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    if workers == 1:
        results = run_cases(cases, t_max, row_length, dt_safety)
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork")) as pool:
            futs = [pool.submit(run_cases, c, t_max, row_length, dt_safety) for c in chunks]
            results = [r for f in futs for r in f.result()]
    wall = time.perf_counter() - t0
    return results, wall, time.process_time() - cpu0


def time_step_check(results, t_max, row_length, dt_safety, every):
    """Every ``every``-th cell once more at a quarter of the time step (outside the timed map):
    how many regimes agree, and the largest relative v̄ difference of cells steady in both."""
    if not every:
        return None
    fine_dts = (dt_safety if dt_safety is not None else
                bumpsim.load_scene().solver["dt_safety"]) / 4.0
    sub = results[::every]
    fine = run_cases([(r["ratio"], r["slope"], r["v0"]) for r in sub], t_max, row_length,
                     fine_dts)
    same = sum(a["regime"] == b["regime"] for a, b in zip(sub, fine))
    dv = [abs(a["v_bar"] - b["v_bar"]) / b["v_bar"] for a, b in zip(sub, fine)
          if a["regime"] == b["regime"] == "steady" and b["v_bar"] > 0]
    differ = [(a["ratio"], a["slope"], a["v0"], a["regime"], b["regime"])
              for a, b in zip(sub, fine) if a["regime"] != b["regime"]]
    return {"cells": len(sub), "dt_safety_fine": fine_dts, "same_regime": same,
            "max_rel_v_bar_difference": max(dv) if dv else float("nan"),
            "median_rel_v_bar_difference": float(np.median(dv)) if dv else float("nan"),
            "differ": differ}


def step_cost(repeats: int):
    """Median ns per step of the same scene level and on a 2° slope (interleaved)."""
    from bumpsim.solvers import simulate

    # the level β = 0.9 run would stop at rest after ~20 s: its rest test is switched off
    # (rest_speed 1e-30 m/s), so it too runs all 10 s, rocking in its last trough
    cfgs = {"level, β = 0": (0.0, 0.0), "2°, β = 0": (2.0, 0.0),
            "level, β = 0.9 (no rest)": (0.0, 0.9), "2°, β = 0.9": (2.0, 0.9)}
    scenes = {k: bumpsim.load_scene({"surface": {"slope": s, "count": 400},
                                     "contact": {"damping": b},
                                     "solver": {"t_max": 10.0, "output_every": 0.05,
                                                "rest_speed": 1e-30}})
              for k, (s, b) in cfgs.items()}
    for sc in scenes.values():
        simulate(sc)                      # compile / load the cache
    times = {k: [] for k in scenes}
    steps = {}
    for _ in range(repeats):
        for k, sc in scenes.items():
            tr = simulate(sc)
            times[k].append(tr.wall_seconds / tr.steps * 1e9)
            steps[k] = tr.steps
    med = {k: float(np.median(v)) for k, v in times.items()}
    return med, steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--slopes", type=int, default=60, help="slopes from 0.1° to --max-slope")
    ap.add_argument("--max-slope", type=float, default=20.0)
    ap.add_argument("--ratios", default="2,3,4,5,6,7,8,10")
    ap.add_argument("--v0", default="0.1,2.0")
    ap.add_argument("--t-max", type=float, default=60.0)
    ap.add_argument("--row-length", type=float, default=130.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dt-safety", type=float, default=None,
                    help="solver.dt_safety of the runs (default: the scene default)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--check-every", type=int, default=8,
                    help="rerun every n-th cell at a quarter of the time step (0: no check)")
    ap.add_argument("--quick", action="store_true", help="8 slopes x 3 ratios, 10 s")
    a = ap.parse_args()
    ratios = [float(x) for x in a.ratios.split(",")]
    v0s = [float(x) for x in a.v0.split(",")]
    n_sl, t_max = a.slopes, a.t_max
    if a.quick:
        n_sl, ratios, t_max = 8, ratios[::3], 10.0
    slopes = [float(f"{x:.4g}") for x in np.geomspace(0.1, a.max_slope, n_sl)]
    warm = warm_up()
    results, wall, cpu_main = phase_map(slopes, ratios, v0s, t_max, a.row_length,
                                        a.dt_safety, a.workers)
    from bumpsim.experiments.incline import phase_boundaries

    bounds = phase_boundaries([r["ratio"] for r in results], [r["slope"] for r in results],
                              [r["v0"] for r in results], [r["regime"] for r in results])
    check = time_step_check(results, t_max, a.row_length, a.dt_safety, a.check_every)
    med, steps = step_cost(a.repeats)
    run_cpu = sum(r["run_s"] for r in results)
    kern = sum(r["kernel_s"] for r in results)
    counts = {g: sum(r["regime"] == g for r in results)
              for g in ("trapped", "steady", "accelerating", "undetermined")}
    data = {"machine": machine(), "runs": len(results), "slopes": slopes, "ratios": ratios,
            "v0": v0s, "t_max": t_max, "row_length": a.row_length, "dt_safety": a.dt_safety,
            "workers": a.workers, "warm_up_s": warm, "wall_s": wall, "run_seconds_sum": run_cpu,
            "kernel_seconds_sum": kern, "steps_sum": int(sum(r["steps"] for r in results)),
            "regimes": counts, "boundaries": bounds, "step_cost_ns": med, "step_cost_steps": steps,
            "time_step_check": check,
            "results": results}
    write_json(data, "incline_phase.json")
    sc0 = bumpsim.load_scene(base_config(ratios[0], t_max, a.row_length, a.dt_safety))
    dt_note = (f"solver.dt_safety = {a.dt_safety}" if a.dt_safety is not None else
               f"the default solver.dt_safety = {sc0.solver['dt_safety']}")
    lines = [
        "# Incline: the fine phase diagram and the cost of a slope step", "",
        f"`python bench/incline_phase.py` ({'quick' if a.quick else 'full'}); machine: "
        f"{data['machine']['cpu']}, {data['machine']['logical_cpus']} logical CPUs, load average "
        f"{', '.join(f'{x:.1f}' for x in data['machine']['load_average'])} at the end.", "",
        f"**{len(results)} DEM runs** ({len(slopes)} slopes 0.1–{a.max_slope:g}° × "
        f"{len(ratios)} size ratios × {len(v0s)} v0, {t_max:g} s simulated each, β = 0.9, "
        f"damping_mass body, {dt_note}) in **{wall:.1f} s wall** on {a.workers} worker "
        f"process(es) (from before the pool starts to the last result): {run_cpu:.1f} s of runs "
        f"summed over the workers, {kern:.1f} s of it in the kernel, "
        f"{data['steps_sum']:.3g} steps; the kernel was compiled or loaded from numba's cache "
        f"before the clock started ({warm:.1f} s; forked workers inherit it). Regimes: "
        + ", ".join(f"{k} {v}" for k, v in counts.items()) + ".", "",
        "## Boundaries", "",
    ]
    rows = []
    for b in bounds:
        rows.append([f"{b['ratio']:g}"] + [f"{b['theta_T'].get(v, math.nan):.3g}" for v in v0s]
                    + [f"{b['theta_acc'].get(v, math.nan):.3g}" for v in v0s]
                    + [f"{math.degrees(math.asin(1 / (1 + b['ratio']))):.3g}",
                       "; ".join(f"{t:.3g}°" for t, _ in b["coexist"]) or "none"])
    lines += [md_table(["R/r"] + [f"θ_T (v0 {v:g})" for v in v0s]
                      + [f"θ_acc (v0 {v:g})" for v in v0s] + ["θ_geo", "coexistence at"], rows)]
    if check:
        lines += ["", "## The time step", "",
                  f"Every {a.check_every}th cell ({check['cells']}) rerun at dt_safety = "
                  f"{check['dt_safety_fine']:.4g} (a quarter): the same regime in "
                  f"{check['same_regime']} of {check['cells']}; steady v̄ differs by "
                  f"{100 * check['median_rel_v_bar_difference']:.2g} % (median), "
                  f"{100 * check['max_rel_v_bar_difference']:.2g} % (largest)."
                  + (" Cells that differ (R/r, θ, v0, coarse, fine): "
                     + "; ".join(f"{q:g}, {t:g}°, {v:g}: {x} / {y}"
                                 for q, t, v, x, y in check["differ"]) + "."
                     if check["differ"] else "")]
    lines += ["", "## Cost per step, level vs slope (median of "
              f"{a.repeats} interleaved repeats, 400-disc row, 10 s simulated)", ""]
    base = med["level, β = 0"]
    lines += [md_table(["run", "steps", "ns/step", "ratio to level β = 0",
                        "ratio to the level run of the same β"],
                       [[k, str(steps[k]), f"{v:.1f}", f"{v / base:.3f}",
                         f"{v / med['level, β = 0.9 (no rest)' if '0.9' in k else 'level, β = 0']:.3f}"]
                        for k, v in med.items()])]
    write_text("\n".join(lines) + "\n", "incline_phase.md")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
