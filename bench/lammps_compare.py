"""bumpsim against LAMMPS at equal accuracy (issue 11.4; issue 7.4 for the conventions table).

    .venv/bin/python bench/lammps_compare.py              # work–precision, ~5 min, needs `lmp`
    .venv/bin/python bench/lammps_compare.py --full       # + LAMMPS at 5e-7, 2e-7 s (~4 min more)
    .venv/bin/python bench/lammps_compare.py --plot-only  # redraw from lammps_wp.json + cache
    .venv/bin/python bench/lammps_compare.py conventions  # the four dashpot conventions, one Δt

Not run in CI. The deck is ``bench/lammps/disc_on_row.in``, the mapping of every term in
``bench/_lammps.py`` and docs/performance.md §6. LAMMPS runs are cached in
``bench/results/cache/`` (not in git): rerunning the script only reruns bumpsim.

Work–precision (default command). The LAMMPS comparison scene: the validation scene (disc
r = 0.3 m on touching 0.05 m discs, G = 100 GPa, Hertz with the tangent-stiffness dashpot)
with ``damping_mass: body``, ``dashpot: full``, β = 0.5, 60 base discs, v0 ∈ {0.5, 1.0} m/s.
Both codes run it at fixed Δt (bumpsim 2e-4 … 1e-6 s, LAMMPS 1e-4 … 1e-6 s) to rest.

- Reference (the converged run): bumpsim at Δt = 1e-7 s. Its own error is estimated from a
  second run at 2e-7 s (second order: |ref(2Δt) − ref(Δt)|/3). LAMMPS at its finest Δt is
  compared with it too (both codes integrate the same ODE; the difference is LAMMPS's error).
- Errors: ``err_S_stop = |S_stop − S_stop,ref|`` (m); ``rms_vx`` = RMS over S of
  ``v_x(S) − v_x,ref(S)`` on the forward sweep (first passage, as bench/work_precision.py), on
  20 000 points of the common range, from samples every 1e-4 s in both codes (at the same
  times). The measuring floor (the reference sampled every 1e-4 s against itself sampled every
  2e-5 s) is written to the results.
- Time: bumpsim's ``wall_seconds`` (kernel, median of 3 in one process, default output every
  1e-3 s) and the whole ``bumpsim run scene.yaml -o out.nc`` process (median of 3, warm numba
  cache); LAMMPS's ``Loop time`` (the time stepping) and its whole process, from a run without
  trace output (a trace every 10 steps costs LAMMPS +60 %, measured), median of 3 when < 1 s.
  Both stop at rest (the LAMMPS deck's rest test: ``bench/_lammps.py``).
- Speed ratio at equal error: each code's cheapest-run frontier (cost against error), log–log
  interpolated; ``LAMMPS time / bumpsim time`` at errors both frontiers reach.

Writes ``bench/results/lammps_wp.json``, ``lammps_wp.md``, ``lammps_wp.png``.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import _lammps
from _common import RESULTS, ROOT, bumpsim, machine, md_table, write_json, write_text
from bumpsim.solvers import setup
from work_precision import first_passage

V0S = (0.5, 1.0)
BUMPSIM_DTS = [2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6]
LAMMPS_DTS = [1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6]
LAMMPS_DTS_FULL = [5e-7, 2e-7]
DT_REF = 1e-7
TRACE_EVERY = 1e-4          # s, both codes
FLOOR_EVERY = 2e-5
T_MAX = 60.0
COMBOS = [("reduced", "full"), ("reduced", "no_tension"), ("body", "full"), ("body", "no_tension")]


def scene_cfg(v0, dt=None, output_every=TRACE_EVERY, damping_mass="body", dashpot="full",
              count=60):
    cfg = {"contact": {"damping": 0.5, "damping_mass": damping_mass, "dashpot": dashpot},
           "surface": {"count": count}, "start": {"vx": v0 if isinstance(v0, str) else float(v0)},
           "solver": {"t_max": T_MAX, "output_every": output_every}}
    if dt is not None:
        cfg["solver"]["dt"] = float(dt)
    return cfg


def time_name(ds):
    """The time coordinate (``t``, or ``time`` after its rename)."""
    return "time" if "time" in ds.coords or "time" in ds.variables else "t"


def trace_of(ds, x0):
    return {"t": ds[time_name(ds)].values, "S": ds["x"].values - x0, "vx": ds["vx"].values}


def rms_first_passage(S, vx, ref, n=20000):
    s, v = first_passage(S, vx)
    s_ref, v_ref = first_passage(ref["S"], ref["vx"])
    hi = min(s.max(), s_ref.max())
    grid = np.linspace(0.0, hi, n)
    return float(np.sqrt(np.mean((np.interp(grid, s, v) - np.interp(grid, s_ref, v_ref)) ** 2)))


def bumpsim_process_wall(cfg, repeats=3):
    """Median wall time and CPU time (user + system, from the children's rusage) of
    ``bumpsim run scene.yaml -o out.nc`` (a fresh process each)."""
    exe = Path(sys.executable).parent / "bumpsim"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "scene.yaml"
        scene.write_text(json.dumps(cfg))       # JSON is YAML
        out = Path(tmp) / "out.nc"
        for _ in range(repeats):
            c0, t0 = _lammps.children_cpu(), time.perf_counter()
            subprocess.run([str(exe), "run", str(scene), "-o", str(out), "-q"], check=True,
                           env=env)
            walls.append(time.perf_counter() - t0)
            cpus.append(_lammps.children_cpu() - c0)
    return float(np.median(walls)), float(np.median(cpus))


def bumpsim_point(v0, dt, ref, x0, repeats=3):
    ds = bumpsim.run(scene_cfg(v0, dt))
    timed = scene_cfg(v0, dt, output_every=1e-3)
    walls, cpus = [], []
    for _ in range(repeats):
        c0 = time.thread_time()
        walls.append(float(bumpsim.run(timed).attrs["wall_seconds"]))
        cpus.append(time.thread_time() - c0)
    tr = trace_of(ds, x0)
    rec = {"code": "bumpsim", "v0": v0, "dt": dt, "status": ds.attrs["status"],
           "S_stop": float(ds.attrs["S_stop"]), "rest_trough": int(ds.attrs["rest_trough"]),
           "steps": int(ds.attrs["steps"]), "t_end": float(tr["t"][-1]),
           "err_S_stop": abs(float(ds.attrs["S_stop"]) - ref["S_stop"]),
           "rms_vx": rms_first_passage(tr["S"], tr["vx"], ref),
           "time_kernel": float(np.median(walls)), "cpu_kernel": float(np.median(cpus))}
    rec["time_process"], rec["cpu_process"] = bumpsim_process_wall(timed, repeats)
    print(f"  bumpsim v0={v0} dt={dt:.0e} {rec['status']} trough={rec['rest_trough']} "
          f"S={rec['S_stop']:.9f} errS={rec['err_S_stop']:.1e} rms={rec['rms_vx']:.2e} "
          f"kernel={rec['time_kernel']:.3f}s cpu={rec['cpu_kernel']:.3f}s "
          f"process={rec['time_process']:.2f}s cpu={rec['cpu_process']:.2f}s", flush=True)
    return rec


def lammps_point(v0, dt, ref, sc, lmp, repeats=3):
    every = max(1, int(round(TRACE_EVERY / dt)))
    tr = _lammps.run(_lammps.deck_vars(sc, dt=dt, t_max=T_MAX, every=every), lmp,
                     label=f"wp_v{v0}_dt{dt:.0e}")
    timed_vars = _lammps.deck_vars(sc, dt=dt, t_max=T_MAX, every=0)
    timed = [_lammps.run(timed_vars, lmp, label=f"wpt_v{v0}_dt{dt:.0e}")]
    if timed[0]["loop_s"] < 1.0 and not timed[0]["cached"]:
        timed += [_lammps.run(timed_vars, lmp, cache=False) for _ in range(repeats - 1)]
    x_end = float(tr["final"][1])
    S = tr["x"] - sc.x0
    rec = {"code": "lammps", "v0": v0, "dt": dt, "status": "rest" if timed[0]["steps"] <
           int(timed_vars["nsteps"]) else "t_max", "S_stop": x_end - sc.x0,
           "rest_trough": _lammps.rest_trough(sc.base_x, x_end), "steps": int(timed[0]["steps"]),
           "t_end": float(tr["final"][0]), "err_S_stop": abs(x_end - sc.x0 - ref["S_stop"]),
           "rms_vx": rms_first_passage(S, tr["vx"], ref),
           "time_kernel": float(np.median([r["loop_s"] for r in timed])),
           "cpu_kernel": float(np.median([r["loop_s"] * r["cpu_share"] for r in timed])),
           "time_process": float(np.median([r["process_s"] for r in timed])),
           "cpu_process": float(np.median([r["process_cpu_s"] for r in timed])),
           "cpu_share_loop": float(np.median([r["cpu_share"] for r in timed])),
           "trace_loop_s": float(tr["loop_s"]), "trace_every_steps": every}
    print(f"  lammps  v0={v0} dt={dt:.0e} {rec['status']} trough={rec['rest_trough']} "
          f"S={rec['S_stop']:.9f} errS={rec['err_S_stop']:.1e} rms={rec['rms_vx']:.2e} "
          f"loop={rec['time_kernel']:.3f}s cpu={rec['cpu_kernel']:.3f}s "
          f"process={rec['time_process']:.2f}s cpu={rec['cpu_process']:.2f}s", flush=True)
    return rec, {"S": S, "vx": tr["vx"], "t": tr["t"]}


def frontier(rows, key):
    """Cheapest-run frontier: (cost, error) with error strictly falling as cost rises."""
    pts = sorted((r[key], r["rms_vx"]) for r in rows if r["rms_vx"] > 0)
    out = []
    for c, e in pts:
        if not out or e < out[-1][1]:
            out.append((c, e))
    return out


def cost_at(front, err):
    """log–log interpolated cost of reaching ``err`` on a frontier (None outside its range)."""
    es = [e for _, e in front]
    if len(front) < 2 or not (min(es) <= err <= max(es)):
        return None
    le = np.log([e for _, e in front])[::-1]
    lc = np.log([c for c, _ in front])[::-1]
    return float(np.exp(np.interp(math.log(err), le, lc)))


def order(rows, lo=None, hi=None):
    """Least-squares slope of log rms_vx against log Δt over rows with lo ≤ Δt ≤ hi."""
    pts = [(r["dt"], r["rms_vx"]) for r in rows
           if (lo is None or r["dt"] >= lo) and (hi is None or r["dt"] <= hi)]
    if len(pts) < 2:
        return float("nan")
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def workprec(lmp, full=False):
    version = _lammps.lammps_version(lmp)
    bumpsim.run(scene_cfg(0.5, 1e-4))         # JIT / cache warm-up
    bumpsim_process_wall(scene_cfg(0.5, 1e-4, output_every=1e-3), repeats=1)
    result = {"machine": machine(), "lammps": version, "scene": scene_cfg("v0"),
              "dt_ref": DT_REF, "cases": []}
    traces = {}
    for v0 in V0S:
        print(f"v0 = {v0}", flush=True)
        sc = bumpsim.load_scene(scene_cfg(v0, DT_REF))
        ds_ref = bumpsim.run(scene_cfg(v0, DT_REF))
        ref = {**trace_of(ds_ref, sc.x0), "S_stop": float(ds_ref.attrs["S_stop"])}
        ds_ref2 = bumpsim.run(scene_cfg(v0, 2 * DT_REF))
        ds_fine = bumpsim.run(scene_cfg(v0, DT_REF, output_every=FLOOR_EVERY))
        fine = trace_of(ds_fine, sc.x0)
        case = {"v0": v0, "ref_S_stop": ref["S_stop"],
                "ref_rest_trough": int(ds_ref.attrs["rest_trough"]),
                "ref_status": ds_ref.attrs["status"],
                "ref_own_err_S_stop": abs(float(ds_ref2.attrs["S_stop"]) - ref["S_stop"]) / 3,
                "ref_own_rms_vx": rms_first_passage(trace_of(ds_ref2, sc.x0)["S"],
                                                    trace_of(ds_ref2, sc.x0)["vx"], ref) / 3,
                "measuring_floor_rms_vx": rms_first_passage(ref["S"], ref["vx"], fine),
                "rows": []}
        print(f"  reference dt={DT_REF}: {case['ref_status']} trough={case['ref_rest_trough']} "
              f"S={ref['S_stop']:.9f} own errS={case['ref_own_err_S_stop']:.1e} "
              f"own rms={case['ref_own_rms_vx']:.1e} floor={case['measuring_floor_rms_vx']:.1e}",
              flush=True)
        for dt in BUMPSIM_DTS:
            case["rows"].append(bumpsim_point(v0, dt, ref, sc.x0))
        dts = LAMMPS_DTS + (LAMMPS_DTS_FULL if full else [])
        for dt in dts:
            rec, tr = lammps_point(v0, dt, ref, sc, lmp)
            case["rows"].append(rec)
            traces[(v0, dt)] = tr
        lam = [r for r in case["rows"] if r["code"] == "lammps"]
        finest = min(lam, key=lambda r: r["dt"])
        case["lammps_finest"] = {"dt": finest["dt"], "rest_trough": finest["rest_trough"],
                                 "rms_vx_vs_ref": finest["rms_vx"]}
        # LAMMPS against its own finest run: its self-convergence
        ft = traces[(v0, finest["dt"])]
        for r in lam:
            if r["dt"] > finest["dt"]:
                tr = traces[(v0, r["dt"])]
                r["rms_vx_vs_lammps_finest"] = rms_first_passage(tr["S"], tr["vx"], ft)
        result["cases"].append(case)
        write_json(result, "lammps_wp.json")
    analyse(result)
    write_json(result, "lammps_wp.json")
    write_report(result)
    plot(result, RESULTS / "lammps_wp.png")


ORDER_RANGE = (1e-5, 1e-4)   # Δt range of the order fits: above the RMS measuring floor
EQUAL_ERRORS = (1e-3, 5e-4, 3e-4, 2e-4, 1e-4)


def analyse(res):
    """Observed orders and the equal-error speed ratios (from the rows; idempotent)."""
    for case in res["cases"]:
        bs = [r for r in case["rows"] if r["code"] == "bumpsim"]
        lam = [r for r in case["rows"] if r["code"] == "lammps"]
        case["order_bumpsim"] = order(bs, *ORDER_RANGE)
        case["order_lammps"] = order(lam, *ORDER_RANGE)
        ratios = []
        for kind in ("cpu_kernel", "time_kernel", "cpu_process", "time_process"):
            fb, fl = frontier(bs, kind), frontier(lam, kind)
            for err in EQUAL_ERRORS:
                cb, cl = cost_at(fb, err), cost_at(fl, err)
                ratios.append({"timing": kind, "rms_vx": err, "bumpsim_s": cb, "lammps_s": cl,
                               "ratio": (cl / cb) if (cb and cl) else None})
        case["equal_error"] = ratios
        right = {code: [r["dt"] for r in case["rows"] if r["code"] == code
                        and r["rest_trough"] == case["ref_rest_trough"]] for code in
                 ("bumpsim", "lammps")}
        wrong = {code: [r["dt"] for r in case["rows"] if r["code"] == code
                        and r["rest_trough"] != case["ref_rest_trough"]] for code in
                 ("bumpsim", "lammps")}
        case["largest_dt_right_trough_below_all_wrong"] = {
            code: max([d for d in right[code] if all(d < w for w in wrong[code])], default=None)
            for code in right}


def _fmt(x, f="{:.2g}"):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f.format(x)


def write_report(res):
    out = [f"# bumpsim against LAMMPS at equal accuracy ({res['lammps']})\n",
           "The LAMMPS comparison scene (validation scene, `damping_mass: body`, `dashpot: full`, "
           "β = 0.5, 60 base discs); both codes at fixed Δt to rest. Errors against bumpsim at "
           f"Δt = {res['dt_ref']:g} s (RMS measuring floor ~2–5e-6 m/s: below it the "
           "numbers are sampling noise). Times: kernel / loop = bumpsim `wall_seconds` and "
           "LAMMPS `Loop time` (wall), and their CPU time (bumpsim: thread CPU time of the "
           "whole in-process `bumpsim.run`; LAMMPS: `Loop time` × its reported CPU share); "
           "process = the whole `bumpsim run scene.yaml -o out.nc` or `lmp` process, wall and "
           "CPU (user + system). On this loaded shared machine the CPU times are the robust "
           "ones. Machine: "
           f"{res['machine']['cpu']}, {res['machine']['logical_cpus']} logical CPUs (shared), "
           f"load {res['machine']['load_average'][0]:.1f}.\n"]
    for case in res["cases"]:
        out.append(f"\n## v0 = {case['v0']} m/s\n\nReference: {case['ref_status']} in trough "
                   f"{case['ref_rest_trough']} (between base discs {case['ref_rest_trough']} and "
                   f"{case['ref_rest_trough'] + 1}), S_stop = {case['ref_S_stop']:.9f} m; its "
                   f"own error (from 2Δt): S_stop {case['ref_own_err_S_stop']:.1e} m, RMS v_x "
                   f"{case['ref_own_rms_vx']:.1e} m/s; measuring floor of RMS v_x "
                   f"{case['measuring_floor_rms_vx']:.1e} m/s. Observed order of the RMS v_x "
                   f"error (fit over Δt = {ORDER_RANGE[0]:g} … {ORDER_RANGE[1]:g} s): bumpsim "
                   f"{case['order_bumpsim']:.2f}, LAMMPS {case['order_lammps']:.2f}. Largest Δt "
                   "with the converged rest trough (and every finer Δt too): bumpsim "
                   f"{_fmt(case['largest_dt_right_trough_below_all_wrong']['bumpsim'], '{:g}')} s,"
                   " LAMMPS "
                   f"{_fmt(case['largest_dt_right_trough_below_all_wrong']['lammps'], '{:g}')} s."
                   "\n\n")
        rows = [(r["code"], f"{r['dt']:.0e}", r["status"], r["rest_trough"],
                 f"{r['S_stop']:.7f}", f"{r['err_S_stop']:.1e}", f"{r['rms_vx']:.2e}",
                 _fmt(r.get("rms_vx_vs_lammps_finest"), "{:.2e}"), f"{r['steps']:,}",
                 f"{r['time_kernel']:.3g}", f"{r['cpu_kernel']:.3g}",
                 f"{r['time_process']:.3g}", f"{r['cpu_process']:.3g}") for r in case["rows"]]
        out.append(md_table(["code", "Δt (s)", "status", "rest trough", "S_stop (m)",
                             "error S_stop (m)", "RMS Δv_x(S) (m/s)",
                             "RMS Δv_x vs LAMMPS finest", "steps", "kernel / loop wall (s)",
                             "kernel / loop CPU (s)", "process wall (s)", "process CPU (s)"],
                            rows))
        names = {"time_kernel": "kernel / loop, wall", "cpu_kernel": "kernel / loop, CPU",
                 "time_process": "process, wall", "cpu_process": "process, CPU"}
        eq = [(names[r["timing"]], f"{r['rms_vx']:.0e}",
               _fmt(r["bumpsim_s"], "{:.3g}"), _fmt(r["lammps_s"], "{:.3g}"),
               _fmt(r["ratio"], "{:.0f}")) for r in case["equal_error"]]
        out.append("\nEqual error (log–log interpolation on each code's cheapest-run "
                   "frontier; — = outside a code's measured range):\n\n")
        out.append(md_table(["timing", "RMS Δv_x (m/s)", "bumpsim (s)", "LAMMPS (s)",
                             "LAMMPS / bumpsim"], eq))
    write_text("".join(out), "lammps_wp.md")


def plot(res, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from bumpsim.result import atomic_output

    fig, axs = plt.subplots(2, 2, figsize=(11, 8.5))
    colors = {0.5: "tab:blue", 1.0: "tab:red"}
    for case in res["cases"]:
        c = colors.get(case["v0"], "k")
        for code, mk in (("bumpsim", "o"), ("lammps", "s")):
            rs = sorted((r for r in case["rows"] if r["code"] == code), key=lambda r: r["dt"])
            lab = f"{code}, v0 = {case['v0']}"
            axs[0, 0].loglog([r["cpu_kernel"] for r in rs], [r["rms_vx"] for r in rs],
                             mk + "-", color=c, label=lab + " (kernel / loop)")
            axs[0, 0].loglog([r["cpu_process"] for r in rs], [r["rms_vx"] for r in rs],
                             mk + ":", color=c, mfc="none", label=lab + " (process)")
            axs[0, 1].loglog([r["dt"] for r in rs], [r["rms_vx"] for r in rs], mk + "-",
                             color=c, label=lab)
            axs[1, 0].semilogx([r["dt"] for r in rs],
                               [r["rest_trough"] - case["ref_rest_trough"] + (0.04 if code ==
                                "lammps" else 0.0) for r in rs], mk + "-", color=c, label=lab)
    d = np.array([1e-6, 1e-4])
    axs[0, 1].loglog(d, 3e-5 * (d / 1e-5), "k--", lw=0.8, label="order 1")
    axs[0, 1].loglog(d, 3e-6 * (d / 1e-5) ** 2, "k-.", lw=0.8, label="order 2")
    axs[0, 0].set(xlabel="CPU time (s)", ylabel="RMS Δv_x(S) (m/s)",
                  title="work–precision, CPU (solid: kernel / loop; dotted: process)")
    axs[0, 0].legend(fontsize=6)
    axs[0, 1].set(xlabel="Δt (s)", ylabel="RMS Δv_x(S) (m/s)", title="convergence")
    axs[0, 1].legend(fontsize=7)
    axs[1, 0].set(xlabel="Δt (s)", ylabel="rest trough − converged rest trough",
                  title="rest trough (converged: v0 0.5 → 15, v0 1.0 → 28)", ylim=(-0.5, 1.5))
    axs[1, 0].legend(fontsize=7)
    # v_x(S) over the last crests, v0 = 1.0, Δt = 1e-5 s: LAMMPS passes one crest more
    ax = axs[1, 1]
    case = next((cs for cs in res["cases"] if cs["v0"] == 1.0), None)
    if case is not None:
        sc = bumpsim.load_scene(scene_cfg(1.0, DT_REF))
        ref = trace_of(bumpsim.run(scene_cfg(1.0, DT_REF)), sc.x0)
        b = trace_of(bumpsim.run(scene_cfg(1.0, 1e-5)), sc.x0)
        lmp = _lammps.find_lmp()
        lt = _lammps.run(_lammps.deck_vars(sc, dt=1e-5, t_max=T_MAX, every=10), lmp,
                         label="wp_v1.0_dt1e-05")
        lo = case["ref_S_stop"] - 0.45
        for tr, lab, st in ((ref, f"bumpsim Δt = {DT_REF:g} s (reference)", "k-"),
                            (b, "bumpsim Δt = 1e-5 s", "c--"),
                            ({"S": lt["x"] - sc.x0, "vx": lt["vx"]}, "LAMMPS Δt = 1e-5 s",
                             "m-")):
            keep = tr["S"] >= lo
            ax.plot(tr["S"][keep], tr["vx"][keep], st, lw=0.9, label=lab)
        for k in range(1, len(sc.base_x)):
            s = sc.base_x[k - 1] - sc.x0
            if lo <= s <= case["ref_S_stop"] + 0.2:
                ax.axvline(s, color="0.85", lw=0.6, zorder=0)
        ax.set(xlabel="S (m)", ylabel="v_x (m/s)",
               title="v0 = 1.0: the last crests (grey: base disc centres)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_output(png) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


# ------------------------------------------------------------------ conventions (issue 7.4)
def conventions(lmp):
    """The four dashpot conventions (validation scene, β = 0.5, v0 = 0.5, 200 discs) at the
    default Δt in both codes: rest trough, S_stop, v_x(S) and per-step cost."""
    version = _lammps.lammps_version(lmp)
    rows = []
    for dm, dp in COMBOS:
        cfg = scene_cfg(0.5, damping_mass=dm, dashpot=dp, count=200)
        cfg["solver"].pop("t_max")
        sc = bumpsim.load_scene(cfg)
        dt = setup.time_step(sc)
        cfg["solver"]["dt"] = dt
        ds = bumpsim.run(cfg)
        walls = [float(bumpsim.run({**cfg, "solver": {**cfg["solver"], "output_every": 1e-3}})
                       .attrs["wall_seconds"]) for _ in range(3)]
        ref = trace_of(ds, sc.x0)
        lm = _lammps.run(_lammps.deck_vars(sc, dt=dt, t_max=T_MAX,
                                           every=max(1, int(round(TRACE_EVERY / dt)))), lmp,
                         label=f"conv_{dm}_{dp}")
        x_end = float(lm["final"][1])
        rec = {"damping_mass": dm, "dashpot": dp, "dt": dt,
               "bumpsim_rest_trough": int(ds.attrs["rest_trough"]),
               "bumpsim_S_stop": float(ds.attrs["S_stop"]), "bumpsim_steps": int(ds.attrs["steps"]),
               "bumpsim_kernel_s": float(np.median(walls)),
               "lammps_rest_trough": _lammps.rest_trough(sc.base_x, x_end),
               "lammps_S_stop": x_end - sc.x0, "lammps_steps": int(lm["steps"]),
               "lammps_loop_s_with_trace": float(lm["loop_s"]),
               "rms_vx_of_S": rms_first_passage(lm["x"] - sc.x0, lm["vx"], ref),
               "lammps_masses": [lm["mass_body"], lm["mass_base"]]}
        print(rec, flush=True)
        rows.append(rec)
    write_json({"machine": machine(), "lammps": version, "rows": rows}, "lammps.json")
    table = [(f"{r['damping_mass']}, {r['dashpot']}",
              f"{r['bumpsim_rest_trough']} / {r['lammps_rest_trough']}",
              f"{r['bumpsim_S_stop']:.6f} / {r['lammps_S_stop']:.6f}",
              f"{r['rms_vx_of_S']:.1e}") for r in rows]
    write_text(f"# bumpsim vs LAMMPS ({version}): dashpot conventions\n\nValidation scene "
               "(β = 0.5, v0 = 0.5 m/s, G = 100 GPa, 200 base discs), Δt = "
               f"{rows[0]['dt']:.4g} s (`dt: auto`) in both, both to rest. Cost: "
               "lammps_wp.md.\n\n"
               + md_table(["convention", "rest trough bumpsim / LAMMPS",
                           "S_stop (m) bumpsim / LAMMPS", "RMS Δv_x(S) (m/s)"], table),
               "lammps.md")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("command", nargs="?", default="workprec", choices=["workprec", "conventions"])
    ap.add_argument("--full", action="store_true", help="LAMMPS also at 5e-7 and 2e-7 s")
    ap.add_argument("--plot-only", action="store_true")
    a = ap.parse_args()
    lmp = _lammps.find_lmp()
    if a.command == "conventions":
        conventions(lmp)
    elif a.plot_only:
        res = json.loads((RESULTS / "lammps_wp.json").read_text())
        analyse(res)
        write_json(res, "lammps_wp.json")
        write_report(res)
        plot(res, RESULTS / "lammps_wp.png")
    else:
        workprec(lmp, full=a.full)


if __name__ == "__main__":
    main()
