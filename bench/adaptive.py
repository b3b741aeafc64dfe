"""Does a stiffness-adaptive time step pay? (issue 7 item 3)

    .venv/bin/python bench/adaptive.py

Runs the validation and mixed scenes of bench/work_precision.py with the fixed ``dt: auto`` rule
and with the adaptive prototype of ``bench/adaptive_dem.py`` at the same ``dt_safety`` values,
and measures the errors against a fine fixed-step DEM reference (Δt = 1e-7 s; its own error is
< 1e-11 m in S_stop and < 1e-6 m/s in v_x, bench/results/work_precision.md). Writes
``bench/results/adaptive.json`` and ``adaptive.md``.
"""
from __future__ import annotations

import math
import time


from _common import bumpsim, kernel_args, machine, md_table, write_json, write_text
from bumpsim import dem
from bumpsim.result import to_dataset
from work_precision import SCENES, first_passage, rms_vx

SAFETIES = [0.005, 0.01, 0.02, 0.05]
DT_REF = 1e-7


def adaptive_run(scene):
    import adaptive_dem

    K = float(scene.stiffness().max())
    m, g = scene.body_mass, scene.gravity
    if scene.contact["law"] == "hertz":
        d_static = (m * g / K) ** (2.0 / 3.0)
        k_floor = 1.5 * K * math.sqrt(d_static)
    else:
        k_floor = K
    dt_floor = scene.solver["dt_safety"] * 2 * math.pi * math.sqrt(m / (2 * k_floor))
    args = list(kernel_args(scene, dt=dt_floor))
    args += [k_floor, dt_floor]
    c0 = time.thread_time()
    out = adaptive_dem.run_disc(*args)
    cpu = time.thread_time() - c0
    return out, cpu, dt_floor


def dataset_from(scene, out):
    from bumpsim.trajectory import (COLLISION_FIELDS, IMPACT_FIELDS, SAMPLE_FIELDS,
                                    STATUS_NAMES, Trajectory)
    samples, n_s, colls, n_c, impacts, n_i, status, steps = out
    tr = Trajectory(
        samples={k: samples[:n_s, i].copy() for i, k in enumerate(SAMPLE_FIELDS)},
        collisions={k: colls[:n_c, i].copy() for i, k in enumerate(COLLISION_FIELDS)},
        impacts={k: impacts[:n_i, i].copy() for i, k in enumerate(IMPACT_FIELDS)},
        status=STATUS_NAMES[int(status)], steps=int(steps), wall_seconds=0.0)
    return to_dataset(scene, tr)


def main():
    rows = []
    for name, base in SCENES.items():
        cfg = {k: dict(v) for k, v in base.items()}
        cfg["solver"] = {"dt": DT_REF, "output_every": 2e-5}
        ref = bumpsim.run(cfg)
        curve = first_passage(ref["S"].values, ref["vx"].values)
        S_ref = float(ref.attrs["S_stop"])
        for safety in SAFETIES:
            cfg = {k: dict(v) for k, v in base.items()}
            cfg["solver"] = {"dt_safety": safety, "output_every": 2e-5}
            sc = bumpsim.load_scene(cfg)
            fixed = bumpsim.run(sc)
            args = kernel_args(sc)
            dem.run_disc(*args)
            c0 = time.thread_time()
            dem.run_disc(*args)
            cpu_fixed = time.thread_time() - c0
            adaptive_run(sc)                     # JIT warm-up
            out, cpu_ad, dt_floor = adaptive_run(sc)
            ad = dataset_from(sc, out)
            for kind, ds, cpu, dt in (("fixed", fixed, cpu_fixed, sc.time_step()),
                                      ("adaptive", ad, cpu_ad, dt_floor)):
                rows.append({"scene": name, "dt_safety": safety, "rule": kind, "dt": dt,
                             "steps": int(ds.attrs["steps"]), "cpu_s": cpu,
                             "status": ds.attrs["status"],
                             "err_S_stop": abs(float(ds.attrs["S_stop"]) - S_ref),
                             "rms_vx": rms_vx(ds, curve),
                             "energy_residual": float(ds.attrs["energy_residual"])})
                r = rows[-1]
                print(f"{name:10s} safety={safety:<6g} {kind:8s} steps={r['steps']:>9,} "
                      f"cpu={cpu:.3f}s errS={r['err_S_stop']:.1e} rms={r['rms_vx']:.1e} "
                      f"eres={r['energy_residual']:.1e} {r['status']}", flush=True)
    write_json({"machine": machine(), "rows": rows, "dt_ref": DT_REF}, "adaptive.json")
    table = [(r["scene"], r["dt_safety"], r["rule"], f"{r['dt']:.3g}", f"{r['steps']:,}",
              f"{r['cpu_s']:.3f}", f"{r['err_S_stop']:.1e}", f"{r['rms_vx']:.1e}",
              f"{r['energy_residual']:.1e}", r["status"]) for r in rows]
    write_text("# Fixed vs adaptive time step (bench/adaptive.py)\n\nReference: fixed "
               f"Δt = {DT_REF:g} s. Adaptive `dt` column = its largest step (static load).\n\n"
               + md_table(["scene", "dt_safety", "rule", "dt (s)", "steps", "CPU (s)",
                           "error S_stop (m)", "RMS Δv_x (m/s)", "energy residual", "status"],
                          table), "adaptive.md")


if __name__ == "__main__":
    main()
