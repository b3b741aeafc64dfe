"""Skip what a scene doesn't need (SPEC §7, issue 7 item 3): each saving measured on and off,
batch throughput on 2 cores, scaling with substrate length and run length.

    .venv/bin/python bench/skip.py [--repeats 5] [--quick]

Writes ``bench/results/skip.json`` and ``bench/results/skip.md``. Kernel times are this
thread's CPU time (median of interleaved repeats); batch throughput is wall time.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import time

import numpy as np

from _common import bumpsim, kernel_args, machine, md_table, write_json, write_text
from bumpsim.solvers import dem_disc as dem
from bumpsim.solvers import setup

MIXED = {"surface": {"kind": "mixed", "count": 80, "seed": 2019, "radius_mean": 0.04,
                     "radius_sd": 0.01, "gap_mean": 0.02, "gap_sd": 0.0065},
         "start": {"disc": 21, "disc_policy": "next_on_envelope", "vx": 0.5},
         "contact": {"damping": 0.9}}


def _med(xs):
    return float(np.median(xs))


def on_off(repeats):
    """Each saving on and off, same scene, same kernel, interleaved."""
    rows = []
    run = dem.run_disc

    def pair(name, scene, on_args, off_args, note=""):
        run(*on_args)                                             # warm-up/JIT
        res_on = {"cpu": []}
        res_off = {"cpu": []}
        for _ in range(repeats):
            for args, res in ((on_args, res_on), (off_args, res_off)):
                c0 = time.thread_time()
                res["out"] = run(*args)
                res["cpu"].append(time.thread_time() - c0)
        o_on, o_off = res_on["out"], res_off["out"]
        rec = {"saving": name, "note": note,
               "on_s": _med(res_on["cpu"]), "off_s": _med(res_off["cpu"]),
               "steps_on": int(o_on[7]), "steps_off": int(o_off[7]),
               "samples_on": int(o_on[1]), "samples_off": int(o_off[1]),
               "identical_dynamics": bool(np.array_equal(o_on[0][:o_on[1]][-1:, :5],
                                                         o_off[0][:o_off[1]][-1:, :5]))}
        rec["gain"] = rec["off_s"] / rec["on_s"]
        rows.append(rec)
        print(f"{name:44s} on {rec['on_s']:.4f} s  off {rec['off_s']:.4f} s  x{rec['gain']:.2f}",
              flush=True)

    for n in (200, 2000):
        sc = bumpsim.load_scene({"surface": {"count": n}})
        pair(f"contact search near the body (N = {n})", sc, kernel_args(sc),
             kernel_args(sc, full_scan=True), "off: every base disc tested every step")
    sc = bumpsim.load_scene()
    dt = setup.time_step(sc)
    a_on, a_off = kernel_args(sc), kernel_args(sc, output_every=0.5 * dt)
    pair("decimated output (every 1e-3 s)", sc, a_on, a_off, "off: a sample every step")
    a_off = kernel_args(sc, rest_speed=0.0)
    pair("end at rest", sc, a_on, a_off, "off: run to t_max = 60 s")
    # memory of the output, on and off
    mem = {"samples_decimated": rows[-2]["samples_on"], "samples_every_step":
           rows[-2]["samples_off"], "bytes_per_sample": 13 * 8}
    # single-disc kernel vs the general (rotating) clump kernel on the same disc
    t_disc, t_clump = [], []
    bumpsim.run({"body": {"shape": "clump", "clump": "A"}})
    for _ in range(max(2, repeats // 2)):
        t_disc.append(float(bumpsim.run({}).attrs["wall_seconds"]))
        t_clump.append(float(bumpsim.run({"body": {"shape": "clump", "clump": "A"}})
                             .attrs["wall_seconds"]))
    rows.append({"saving": "single-disc kernel (no rotation, one contact list)",
                 "note": "off: the clump kernel (dem_clump) on clump A, wall", "on_s": _med(t_disc),
                 "off_s": _med(t_clump), "gain": _med(t_clump) / _med(t_disc)})
    print(f"{rows[-1]['saving']:44s} x{rows[-1]['gain']:.2f}", flush=True)
    return rows, mem


def adaptive_potential():
    """What an ideal stiffness-adaptive time step could save on the validation scene.

    From a run with dense output, the current contact stiffness is recovered from the strain
    energy (one Hertz contact: δ = (E_s/(0.4 K))^{2/5}, k_t = 1.5 K δ^{1/2}) and an ideal rule
    ``dt = dt_safety · 2π √(m/(2 k_t))`` is integrated over the run, with the static-load
    stiffness as the floor in flight (a step must still resolve the next contact's onset). The
    ratio of fixed to adaptive steps bounds the gain of any such rule at the same accuracy per
    contact period; it ignores the cost of the rule and of the accuracy lost at onsets.
    """
    sc = bumpsim.load_scene({"solver": {"output_every": 1e-4}})
    ds = bumpsim.run(sc)
    K = float(setup.stiffness(sc).max())
    m = sc.body_mass
    e_s = np.maximum(ds["E_s"].values, 0.0)
    delta = (e_s / (0.4 * K)) ** 0.4
    d_static = (m * sc.gravity / K) ** (2.0 / 3.0)
    k_t = 1.5 * K * np.sqrt(np.maximum(delta, d_static))
    safety = float(sc.solver["dt_safety"])
    dt_ad = safety * 2 * math.pi * np.sqrt(m / (2 * k_t))
    t = ds["time"].values
    steps_ad = float(np.sum(np.diff(t) / dt_ad[1:]))
    steps_fixed = int(ds.attrs["steps"])
    return {"steps_fixed": steps_fixed, "steps_ideal_adaptive": steps_ad,
            "potential_gain": steps_fixed / steps_ad, "dt_fixed": float(ds.attrs["dt"]),
            "dt_adaptive_median": float(np.median(dt_ad)), "dt_adaptive_min": float(dt_ad.min()),
            "fraction_time_in_contact": float(np.mean(e_s > 0))}


# ------------------------------------------------------------------------------ batches
def _init_worker():
    bumpsim.run({"solver": {"t_max": 0.01}})       # imports + numba cache load per process


def _one(sample):
    cfg = {k: dict(v) for k, v in MIXED.items()}
    cfg["surface"]["sample"] = int(sample)
    ds = bumpsim.run(cfg)
    return float(ds.attrs["S_stop"]), ds.attrs["status"], int(ds.attrs["steps"])


def batch_throughput(n_runs):
    rows = []
    _init_worker()
    t0 = time.perf_counter()
    serial = [_one(s) for s in range(n_runs)]
    t_serial = time.perf_counter() - t0
    rows.append({"workers": "1 (in process)", "runs": n_runs, "wall_s": t_serial,
                 "runs_per_s": n_runs / t_serial})
    ctx = mp.get_context("fork")
    for procs in (1, 2):
        t0 = time.perf_counter()
        with ctx.Pool(procs, initializer=_init_worker) as pool:
            t_ready = time.perf_counter() - t0
            t1 = time.perf_counter()
            out = pool.map(_one, range(n_runs), chunksize=max(1, n_runs // (4 * procs)))
            t_map = time.perf_counter() - t1
        assert out == serial
        rows.append({"workers": f"{procs} (Pool)", "runs": n_runs, "wall_s": t_map,
                     "pool_start_s": t_ready, "runs_per_s": n_runs / t_map})
    steps = sum(s[2] for s in serial)
    for r in rows:
        r["mean_steps_per_run"] = steps / n_runs
        print(f"batch {r['workers']:15s} {r['runs_per_s']:.1f} runs/s", flush=True)
    return rows


# ------------------------------------------------------------------------------ scaling
def substrate_scaling(counts):
    from bumpsim.result import to_dataset
    from bumpsim.solvers.driver import simulate_disc as simulate_dem

    rows = []
    for n in counts:
        t0 = time.perf_counter()
        sc = bumpsim.load_scene({"surface": {"count": int(n)}})
        t1 = time.perf_counter()
        tr = simulate_dem(sc)
        t2 = time.perf_counter()
        to_dataset(sc, tr)
        t3 = time.perf_counter()
        rows.append({"base_discs": int(n), "load_scene_s": t1 - t0,
                     "simulate_dem_s": t2 - t1, "kernel_s": tr.wall_seconds,
                     "to_dataset_s": t3 - t2, "steps": tr.steps,
                     "kernel_ns_per_step": 1e9 * tr.wall_seconds / tr.steps})
        print(f"N={n:>8d} load {t1 - t0:.3f}s simulate {t2 - t1:.3f}s (kernel "
              f"{tr.wall_seconds:.3f}s) dataset {t3 - t2:.3f}s", flush=True)
    return rows


def run_length_scaling(t_maxes):
    rows = []
    for t_max in t_maxes:
        cfg = {"contact": {"damping": 0.0}, "surface": {"count": 20_000},
               "start": {"disc": 10_000}, "solver": {"t_max": float(t_max), "dt": 1e-5}}
        sc = bumpsim.load_scene(cfg)
        args = kernel_args(sc)
        c0 = time.thread_time()
        out = dem.run_disc(*args)
        cpu = time.thread_time() - c0
        rows.append({"t_max_s": t_max, "steps": int(out[7]), "cpu_s": cpu,
                     "ns_per_step": 1e9 * cpu / int(out[7]), "samples": int(out[1]),
                     "sample_buffer_MB": out[0].nbytes / 1e6})
        print(f"t_max={t_max:>6g}s steps={int(out[7]):>10d} {rows[-1]['ns_per_step']:.1f} ns/step "
              f"buffer {rows[-1]['sample_buffer_MB']:.1f} MB", flush=True)
    return rows


def markdown(res) -> str:
    m = res["machine"]
    out = [f"# Skip what a scene doesn't need\n\n{m['cpu']}, {m['logical_cpus']} logical CPUs "
           f"(shared), load average {m['load_average'][0]:.2f}; {res['repeats']} repeats, "
           "medians of thread CPU time.\n", "## Savings on and off (validation scene)\n"]
    rows = [(r["saving"], f"{r['on_s']:.4f}", f"{r['off_s']:.4f}", f"{r['gain']:.2f}",
             r["note"]) for r in res["on_off"]]
    out.append(md_table(["saving", "on (s)", "off (s)", "gain", "off means"], rows))
    mem = res["output_memory"]
    out.append(f"\nOutput buffer: {mem['samples_decimated']:,} samples decimated vs "
               f"{mem['samples_every_step']:,} every step ({mem['bytes_per_sample']} B each: "
               f"{mem['samples_decimated'] * mem['bytes_per_sample'] / 1e6:.1f} MB vs "
               f"{mem['samples_every_step'] * mem['bytes_per_sample'] / 1e6:.0f} MB).\n")
    a = res["adaptive"]
    out.append(f"\n## Adaptive time step: potential\n\nIdeal stiffness-adaptive rule at the same "
               f"dt_safety: {a['steps_ideal_adaptive']:,.0f} steps instead of "
               f"{a['steps_fixed']:,} (x{a['potential_gain']:.2f}); adaptive dt median "
               f"{a['dt_adaptive_median']:.3g} s vs fixed {a['dt_fixed']:.3g} s; in contact "
               f"{100 * a['fraction_time_in_contact']:.0f} % of the time.\n")
    out.append("\n## Batch throughput (mixed surfaces, seed 2019, samples 0..n-1)\n")
    rows = [(r["workers"], r["runs"], f"{r['wall_s']:.2f}", f"{r['runs_per_s']:.1f}",
             f"{r.get('pool_start_s', 0):.2f}", f"{r['mean_steps_per_run']:,.0f}")
            for r in res["batch"]]
    out.append(md_table(["workers", "runs", "wall (s)", "runs/s", "pool start (s)",
                         "steps/run"], rows))
    out.append("\n## Scaling with substrate length (validation scene, whole pipeline)\n")
    rows = [(f"{r['base_discs']:,}", f"{r['load_scene_s']:.3f}", f"{r['simulate_dem_s']:.3f}",
             f"{r['kernel_s']:.3f}", f"{r['to_dataset_s']:.3f}",
             f"{r['kernel_ns_per_step']:.1f}") for r in res["substrate"]]
    out.append(md_table(["base discs", "load_scene (s)", "simulate_dem (s)", "kernel (s)",
                         "to_dataset (s)", "kernel ns/step"], rows))
    out.append("\n## Scaling with run length (β = 0, 20 000 discs, Δt = 1e-5 s)\n")
    rows = [(f"{r['t_max_s']:g}", f"{r['steps']:,}", f"{r['cpu_s']:.3f}",
             f"{r['ns_per_step']:.1f}", f"{r['samples']:,}", f"{r['sample_buffer_MB']:.1f}")
            for r in res["run_length"]]
    out.append(md_table(["t_max (s)", "steps", "CPU (s)", "ns/step", "samples",
                         "sample buffer (MB)"], rows))
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--quick", action="store_true")
    a = p.parse_args(argv)
    repeats = 2 if a.quick else a.repeats
    res = {"machine": machine(), "repeats": repeats}
    res["on_off"], res["output_memory"] = on_off(repeats)
    res["adaptive"] = adaptive_potential()
    print(res["adaptive"], flush=True)
    res["batch"] = batch_throughput(10 if a.quick else 60)
    res["substrate"] = substrate_scaling([100, 10_000] if a.quick
                                         else [100, 1_000, 10_000, 100_000, 1_000_000])
    res["run_length"] = run_length_scaling([1, 10] if a.quick else [1, 10, 100, 1000])
    write_json(res, "skip.json")
    path = write_text(markdown(res), "skip.md")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
