"""Peer comparison with LAMMPS (issue 7 item 4): the validation scene in LAMMPS' granular
package against bumpsim's DEM kernel, same contact law, damping, masses and time step.

    .venv/bin/python bench/lammps_compare.py          # needs `lmp` (apt-get install lammps)

Not run in CI. Writes ``bench/results/lammps.json`` and ``lammps.md``; the deck is
``bench/lammps/validation.in``.

Mapping (LAMMPS 29Sep2021, ``pair_style granular``; docs/performance.md)
- Hertz: ``hertz/material E e ν`` gives ``F = 4/3 E_eff √R_eff δ^{3/2}`` with
  ``E_eff = E/(2(1−ν²))`` for two equal materials and ``R_eff = r r_j/(r + r_j)``; bumpsim's
  ``K = 4/3 E* √R*`` with ``E* = G/(1−ν)`` is the same law for ``E = 2G(1+ν)``.
- Dashpot: ``damping tsuji`` is ``F_d = α √(m_eff k_n a) δ̇`` with ``k_n a = K δ^{1/2}`` (the
  secant stiffness ``F_e/δ``); bumpsim's ``F_d = 2β √(m_c k) δ̇`` with ``k = 1.5 K δ^{1/2}``
  (tangent) or ``K δ^{1/2}`` (secant) is the same force for ``α = 2β√1.5`` or ``α = 2β``. LAMMPS
  takes the restitution ``e`` and sets ``α = 1.2728 − 4.2783e + … + 4.8218e⁶`` (Tsuji's fit); the
  ``e`` passed here is the root of that polynomial for the wanted α (so no fit error enters).
  α ≤ 1.2728 (e ≥ 0) limits the mapping to β ≤ 0.52 (tangent) or 0.64 (secant).
- Dashpot mass: ``m_eff = m m_j/(m + m_j)`` when the base discs are merely not integrated
  (bumpsim ``damping_mass: reduced``, base mass ρπr_j² from ``density/disc``); with the base in
  ``fix freeze`` LAMMPS takes ``m_eff = m`` (``damping_mass: body``).
- ``dashpot: no_tension`` = ``limit_damping`` (total normal force clipped at 0).
- Integrator: both velocity Verlet at the same Δt; LAMMPS evaluates the dashpot with the
  half-step velocity (explicit), bumpsim implicitly in the closing half kick (docs).
"""
from __future__ import annotations

import math
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from _common import ROOT, bumpsim, machine, md_table, write_json, write_text
from bumpsim.solvers import setup
from work_precision import first_passage

DECK = ROOT / "bench" / "lammps" / "validation.in"
COMBOS = [("reduced", "full"), ("reduced", "no_tension"), ("body", "full"), ("body", "no_tension")]


def tsuji_alpha(e):
    return (1.2728 - 4.2783 * e + 11.087 * e ** 2 - 22.348 * e ** 3 + 27.467 * e ** 4
            - 18.022 * e ** 5 + 4.8218 * e ** 6)


def tsuji_cor(alpha):
    """The restitution to pass to ``damping tsuji`` so that LAMMPS uses this α."""
    if not (tsuji_alpha(1.0) < alpha <= tsuji_alpha(0.0)):
        raise ValueError(f"alpha = {alpha}: outside what damping tsuji can express")
    return brentq(lambda e: tsuji_alpha(e) - alpha, 0.0, 1.0, xtol=1e-15, rtol=1e-15)


def mapping(scene):
    c = scene.contact
    if c["law"] != "hertz":
        raise ValueError("only the Hertz law is mapped")
    factor = math.sqrt(1.5) if c["dashpot_stiffness"] == "tangent" else 1.0
    alpha = 2.0 * c["damping"] * factor
    return {"E": 2.0 * c["shear_modulus"] * (1.0 + c["poisson"]), "nu": c["poisson"],
            "alpha": alpha, "cor": tsuji_cor(alpha),
            "limit": int(c["dashpot"] == "no_tension"),
            "freeze": int(c["damping_mass"] == "body")}


def run_lammps(scene, t_end, every=100, lmp="lmp"):
    m = mapping(scene)
    dt = setup.time_step(scene)
    nsteps = int(math.ceil(t_end / dt))
    with tempfile.TemporaryDirectory() as tmp:
        traj = Path(tmp) / "traj.txt"
        log = Path(tmp) / "log.lammps"
        cmd = [lmp, "-in", str(DECK), "-log", str(log), "-screen", "none",
               "-var", "dt", repr(dt), "-var", "nsteps", str(nsteps),
               "-var", "nbase", str(len(scene.base_x)), "-var", "v0", repr(scene.vx0),
               "-var", "E", repr(m["E"]), "-var", "nu", repr(m["nu"]),
               "-var", "cor", repr(m["cor"]), "-var", "limit", str(m["limit"]),
               "-var", "freeze", str(m["freeze"]), "-var", "every", str(every),
               "-var", "out", str(traj)]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=tmp)
        wall_total = time.perf_counter() - t0
        text = log.read_text()
        loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", text).group(1))
        data = np.loadtxt(traj, comments="#")
    return {"t": data[:, 0], "x": data[:, 1], "y": data[:, 2], "vx": data[:, 3],
            "vy": data[:, 4], "loop_s": loop, "process_s": wall_total, "steps": nsteps,
            "mapping": m}


def compare(damping_mass, dashpot, lmp="lmp", dt_safety=0.005):
    cfg = {"contact": {"damping": 0.5, "damping_mass": damping_mass, "dashpot": dashpot},
           "solver": {"output_every": 1e-4, "dt_safety": dt_safety}}
    sc = bumpsim.load_scene(cfg)
    ds = bumpsim.run(sc)
    walls = [float(bumpsim.run(sc).attrs["wall_seconds"]) for _ in range(3)]
    t_end = float(ds["time"].values[-1]) + 2.0
    lm = run_lammps(sc, t_end, lmp=lmp)
    x0 = sc.x0
    S_l = lm["x"] - x0
    S_stop_l = float(S_l[-1])
    trough_l = int(np.searchsorted(sc.base_x, lm["x"][-1], side="right"))
    # v_x(S) at first passage, on the common forward range
    s_b, v_b = first_passage(ds["S"].values, ds["vx"].values)
    s_l, v_l = first_passage(S_l, lm["vx"])
    hi = min(s_b.max(), s_l.max())
    grid = np.linspace(0.0, hi, 20000)
    rms = float(np.sqrt(np.mean((np.interp(grid, s_b, v_b) - np.interp(grid, s_l, v_l)) ** 2)))
    # the same time trace (LAMMPS prints every 100 steps; bumpsim samples every 1e-4 s)
    vx_b_at_l = np.interp(lm["t"], ds["time"].values, ds["vx"].values)
    t_ok = lm["t"] <= ds["time"].values[-1]
    rms_t = float(np.sqrt(np.mean((vx_b_at_l[t_ok] - lm["vx"][t_ok]) ** 2)))
    rec = {"damping_mass": damping_mass, "dashpot": dashpot, "dt": setup.time_step(sc),
           "bumpsim_status": ds.attrs["status"], "bumpsim_S_stop": float(ds.attrs["S_stop"]),
           "bumpsim_rest_trough": int(ds.attrs["rest_trough"]),
           "bumpsim_steps": int(ds.attrs["steps"]), "bumpsim_kernel_s": float(np.median(walls)),
           "lammps_S_stop": S_stop_l, "lammps_rest_trough": trough_l,
           "lammps_final_speed": float(math.hypot(lm["vx"][-1], lm["vy"][-1])),
           "lammps_steps": lm["steps"], "lammps_loop_s": lm["loop_s"],
           "lammps_process_s": lm["process_s"], "rms_vx_of_S": rms, "rms_vx_of_t": rms_t,
           "lammps_cor_passed": lm["mapping"]["cor"], "alpha": lm["mapping"]["alpha"]}
    rec["cost_ratio_per_step"] = ((rec["lammps_loop_s"] / rec["lammps_steps"])
                                  / (rec["bumpsim_kernel_s"] / rec["bumpsim_steps"]))
    print(rec, flush=True)
    return rec


def main():
    lmp = shutil.which("lmp") or shutil.which("lmp_serial")
    if lmp is None:
        raise SystemExit("LAMMPS (lmp) not found: apt-get install -y lammps")
    version = subprocess.run([lmp, "-h"], capture_output=True, text=True).stdout
    version = next((ln.strip() for ln in version.splitlines()
                    if ln.startswith("Large-scale Atomic/Molecular")), "LAMMPS")
    version = version.replace("Large-scale Atomic/Molecular Massively Parallel Simulator - ",
                              "LAMMPS ")
    rows = [compare(dm, dp, lmp) for dm, dp in COMBOS]
    # the difference must shrink with the time step (both integrate the same ODE)
    conv = [compare("reduced", "full", lmp, dt_safety=f) for f in (0.01, 0.0025)]
    write_json({"machine": machine(), "lammps": version, "rows": rows,
                "convergence": conv}, "lammps.json")
    table = [(f"{r['damping_mass']}, {r['dashpot']}",
              f"{r['bumpsim_rest_trough']} / {r['lammps_rest_trough']}",
              f"{r['bumpsim_S_stop']:.6f} / {r['lammps_S_stop']:.6f}",
              f"{r['rms_vx_of_S']:.1e}", f"{r['rms_vx_of_t']:.1e}",
              f"{r['bumpsim_kernel_s']:.3f} / {r['lammps_loop_s']:.2f}",
              f"{r['cost_ratio_per_step']:.0f}") for r in rows]
    write_text(f"# bumpsim vs LAMMPS ({version})\n\nValidation scene (β = 0.5, v0 = 0.5 m/s, "
               f"G = 100 GPa), Δt = {rows[0]['dt']:.4g} s in both; LAMMPS run 2 s past "
               "bumpsim's rest.\n\n"
               + md_table(["convention", "rest trough bumpsim / LAMMPS",
                           "S_stop (m) bumpsim / LAMMPS", "RMS Δv_x(S) (m/s)",
                           "RMS Δv_x(t) (m/s)", "time (s) bumpsim kernel / LAMMPS loop",
                           "LAMMPS/bumpsim cost per step"], table)
               + "\nConvergence (reduced, full): RMS Δv_x(S) = "
               + ", ".join(f"{r['rms_vx_of_S']:.1e} m/s at Δt = {r['dt']:.3g} s"
                           for r in sorted(conv + rows[:1], key=lambda r: -r["dt"]))
               + ".\n", "lammps.md")


if __name__ == "__main__":
    main()
