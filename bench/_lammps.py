"""Running bumpsim's scenes in LAMMPS (``pair_style granular``), shared by
``bench/lammps_compare.py`` (work–precision, issue 11.4) and ``bench/lammps_friction.py``
(friction peer check, issue 13.4). The deck is ``bench/lammps/disc_on_row.in``.

Mapping of a bumpsim scene to LAMMPS 29 Sep 2021 (Debian's ``lammps``), term by term
(docs/performance.md §6 has the table and where the definitions differ):

- Hertz: ``hertz/material E e ν`` gives ``F = 4/3 E_eff √R_eff δ^{3/2}`` with
  ``E_eff = E/(2(1−ν²))`` for two equal materials and ``R_eff = r r_j/(r + r_j)``; bumpsim's
  ``K = 4/3 E* √R*`` with ``E* = G/(1−ν)`` (SPEC §2) is the same law for ``E = 2G(1+ν)``.
  ``jkr E e ν 0`` (zero cohesion, with an explicit pair ``cutoff`` r + r_j) is the same normal
  force (1e-12 m apart over a run, measured); it differs only in the normal force its Coulomb
  bound uses (below).
- Dashpot: ``damping tsuji`` is ``F_d = α √(m_eff k_n a) δ̇`` with ``k_n a = K δ^{1/2}`` (the
  secant stiffness); bumpsim's ``2β √(m_c k) δ̇`` with ``k = 1.5 K δ^{1/2}`` (tangent) or
  ``K δ^{1/2}`` (secant) is the same force for ``α = 2β√1.5`` or ``α = 2β``. LAMMPS takes a
  restitution ``e`` and sets ``α = 1.2728 − 4.2783e + … + 4.8218e⁶`` (Tsuji's fit); the ``e``
  passed is the root of that polynomial for the wanted α, so the fit's error does not enter.
  α ≤ 1.2728 limits the mapping to β ≤ 0.52 (tangent) or 0.64 (secant).
- Dashpot mass: base atoms not integrated → ``m_eff = m m_j/(m + m_j)`` (``damping_mass:
  reduced``); base atoms in ``fix freeze`` → ``m_eff = m`` (``damping_mass: body``).
- ``dashpot: no_tension`` = ``limit_damping``.
- Friction (SPEC §9.2): ``tangential mindlin/force NULL x_γt μ`` (the force is kept and
  incremented by ``−k_t v_t Δt``: PFC's incremental spring) or ``mindlin`` (the displacement is
  kept and multiplied by the current ``k_t``); ``NULL`` gives ``k_t = 8 G_eff a`` with
  ``G_eff = G/(2(2−ν))``, ``a = √(R_eff δ)`` = the PFC Hertz shear stiffness of SPEC §9.2. The
  shear dashpot is ``x_γt`` times the normal one, ``x_γt α √(m_eff k_n a) v_t``; SPEC's
  ``2 β_s √(m_c k_s)`` is that for ``x_γt = 2 β_s √(k_s/(k_n a)) / α`` with
  ``k_s/(k_n a) = 3(1−ν)/(2−ν)``. Rolling and twisting resistance are off.
- Bodies: ``fix nve/sphere disc`` (I = ½ m r², spin about z), ``fix enforce2d``; gravity along
  ``(sin θ, −cos θ)`` for a slope θ (SPEC §9.1).
- End: bumpsim ends at rest (slower than ``rest_speed`` for ``rest_time``); the deck stops when
  20 speed samples spread over a window of ``rest_time`` are all below ``rest_speed``
  (``fix halt``), tested at the end of each window (so LAMMPS may run up to ``rest_time``
  longer), or after ``t_max``.
"""
from __future__ import annotations

import hashlib
import json
import math
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from _common import ROOT, RESULTS

DECK = ROOT / "bench" / "lammps" / "disc_on_row.in"
CACHE = RESULTS / "cache"          # dense LAMMPS traces, not in git (its own .gitignore)
HALT_SAMPLES = 20


def find_lmp() -> str:
    lmp = shutil.which("lmp") or shutil.which("lmp_serial")
    if lmp is None:
        raise SystemExit("LAMMPS (lmp) not found: apt-get install -y lammps")
    return lmp


def lammps_version(lmp: str) -> str:
    out = subprocess.run([lmp, "-h"], capture_output=True, text=True).stdout
    line = next((ln.strip() for ln in out.splitlines()
                 if ln.startswith("Large-scale Atomic/Molecular")), "LAMMPS")
    return line.replace("Large-scale Atomic/Molecular Massively Parallel Simulator - ",
                        "LAMMPS ")


def tsuji_alpha(e):
    return (1.2728 - 4.2783 * e + 11.087 * e ** 2 - 22.348 * e ** 3 + 27.467 * e ** 4
            - 18.022 * e ** 5 + 4.8218 * e ** 6)


def tsuji_cor(alpha):
    """The restitution to pass to ``damping tsuji`` so that LAMMPS uses this α."""
    if not (tsuji_alpha(1.0) < alpha <= tsuji_alpha(0.0)):
        raise ValueError(f"alpha = {alpha}: outside what damping tsuji can express")
    return brentq(lambda e: tsuji_alpha(e) - alpha, 0.0, 1.0, xtol=1e-15, rtol=1e-15)


def mapping(scene, *, friction=0.0, shear_damping=0.0, tangential="mindlin/force",
            bound="elastic"):
    """LAMMPS pair_coeff words for a bumpsim scene's contact (module docstring).

    ``friction`` μ, ``shear_damping`` β_s (SPEC §9.2); ``tangential``: ``mindlin/force`` or
    ``mindlin``; ``bound``: ``elastic`` (Coulomb bound μ F_n^h as SPEC §9.2 and PFC, through
    ``jkr`` with zero cohesion) or ``total`` (μ |F_n^h + F_n^d|, LAMMPS' ``hertz/material``).
    """
    c = scene.contact
    if c["law"] != "hertz":
        raise ValueError("only the Hertz law is mapped")
    G, nu = float(c["shear_modulus"]), float(c["poisson"])
    factor = math.sqrt(1.5) if c["dashpot_stiffness"] == "tangent" else 1.0
    alpha = 2.0 * c["damping"] * factor
    cor = tsuji_cor(alpha)
    E = 2.0 * G * (1.0 + nu)
    limit = c["dashpot"] == "no_tension"
    extra = "damping tsuji" + (" limit_damping" if limit else "")
    if friction > 0.0 and bound == "elastic":
        # JKR with zero cohesion: the Hertz force, and a bound on the elastic force only. (DMT
        # would be the natural choice, but in this LAMMPS version its bound reads an
        # uninitialised cohesion: results change from run to run — measured; docs §6.4.)
        if limit:
            raise ValueError("LAMMPS' jkr model cannot limit_damping (dashpot: no_tension)")
        normal = f"jkr {E!r} {cor!r} {nu!r} 0.0"
        extra += f" cutoff {float(scene.body_radius + scene.base_r[0])!r}"
    elif bound in ("elastic", "total"):
        normal = f"hertz/material {E!r} {cor!r} {nu!r}"
    else:
        raise ValueError(f"bound = {bound!r}")
    if friction > 0.0:
        if tangential not in ("mindlin/force", "mindlin"):
            raise ValueError(f"tangential = {tangential!r}")
        xgt = 2.0 * shear_damping * math.sqrt(3.0 * (1.0 - nu) / (2.0 - nu)) / alpha
        tang = f"{tangential} NULL {xgt!r} {float(friction)!r}"
    else:
        tang = "linear_nohistory 0.0 0.0"
    return {"normal": normal, "tangential": tang, "extra": extra,
            "freeze": int(c["damping_mass"] == "body"), "E": E, "nu": nu, "alpha": alpha,
            "cor": cor}


def deck_vars(scene, *, dt, t_max, every, rest=True, slope=0.0, **friction):
    """All -var values of the deck for ``scene`` (uniform touching row, a disc on disc 1)."""
    m = mapping(scene, **friction)
    rj = float(scene.base_r[0])
    ok = (np.allclose(scene.base_r, rj, rtol=0, atol=1e-15)
          and np.allclose(np.diff(scene.base_x), 2.0 * rj, rtol=0, atol=1e-12)
          and abs(scene.base_x[0] - rj) < 1e-15 and scene.start_index == 0
          and scene.body_clump is None and scene.vy0 == 0.0)
    if not ok:
        raise ValueError("the deck builds a disc started on disc 1 of a uniform touching row")
    if float(scene.config["body"]["density"]) != 2000.0 or \
            float(scene.config["surface"]["density"]) != 2000.0:
        raise ValueError("the deck has densities 2000 kg/m^2")
    rb = float(scene.body_radius)
    th = math.radians(slope)
    v = {"dt": repr(float(dt)), "nsteps": str(int(math.ceil(t_max / dt - 1e-9))),
         "nbase": str(len(scene.base_x)), "rb": repr(rb), "rj": repr(rj),
         "v0": repr(float(scene.vx0)), "gx": repr(math.sin(th)), "gy": repr(-math.cos(th)),
         "normal": m["normal"], "tangential": m["tangential"], "extra": m["extra"],
         "freeze": str(m["freeze"]), "every": str(int(every)), "halt_every": "0",
         "halt_n": str(HALT_SAMPLES), "halt_stride": "1", "rest_speed": "0.0"}
    if abs(scene.gravity - 9.81) > 1e-12:
        raise ValueError("the deck has g = 9.81")
    if rest:
        s = scene.solver
        stride = max(1, int(math.ceil(float(s["rest_time"]) / dt / HALT_SAMPLES)))
        v.update(halt_every=str(stride * HALT_SAMPLES), halt_stride=str(stride),
                 rest_speed=repr(float(s["rest_speed"])))
    return v


def children_cpu() -> float:
    """User + system CPU seconds of this process's finished children."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _parse_log(text):
    loops = [(float(a), int(b)) for a, b in
             re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", text)]
    loop_s, steps = max(loops, key=lambda p: p[1])
    final = [float(w) for w in re.search(r"^FINAL (.*)$", text, re.M).group(1).split()]
    masses = [float(w) for w in re.search(r"^MASSES body (\S+) base (\S+)", text, re.M).groups()]
    shares = [float(p) for p in re.findall(r"([0-9.]+)% CPU use with", text)]
    return loop_s, steps, final, masses, (shares[0] / 100.0 if shares else float("nan"))


def run(v, lmp, *, cache=True, label=""):
    """Run the deck with variables ``v``; return the trace (t, x, y, vx, vy, omega) when
    ``every > 0``, the final state, LAMMPS' loop time (``loop_s``) and the whole process's wall
    time (``process_s``). Cached in ``bench/results/cache/`` by deck text, variables and LAMMPS
    version (the timings of a cached run are those of the run that made it)."""
    key = hashlib.sha256((DECK.read_text() + json.dumps(v, sort_keys=True)
                          + lammps_version(lmp)).encode()).hexdigest()[:20]
    path = CACHE / f"{label}{'_' if label else ''}{key}.npz"
    if cache and path.exists():
        with np.load(path, allow_pickle=False) as z:
            out = {k: z[k] for k in z.files}
        out = {k: (val.item() if val.ndim == 0 else val) for k, val in out.items()}
        out["cached"] = True
        return out
    with tempfile.TemporaryDirectory() as tmp:
        traj = Path(tmp) / "traj.txt"
        log = Path(tmp) / "log.lammps"
        cmd = [lmp, "-in", str(DECK), "-log", str(log), "-screen", "none", "-nocite"]
        for name, val in {**v, "out": str(traj)}.items():
            cmd += ["-var", name, val]
        c0, t0 = children_cpu(), time.perf_counter()
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True)
        process_s = time.perf_counter() - t0
        process_cpu_s = children_cpu() - c0
        text = log.read_text() if log.exists() else ""
        if proc.returncode != 0:
            raise RuntimeError(f"LAMMPS failed ({proc.returncode}): "
                               f"{(text or proc.stdout + proc.stderr)[-2000:]}")
        loop_s, steps, final, masses, cpu_share = _parse_log(text)
        data = (np.loadtxt(traj, comments="#", ndmin=2) if int(v["every"]) > 0
                else np.zeros((0, 6)))
    out = {"t": data[:, 0], "x": data[:, 1], "y": data[:, 2], "vx": data[:, 3],
           "vy": data[:, 4], "omega": data[:, 5], "loop_s": loop_s, "process_s": process_s,
           "process_cpu_s": process_cpu_s, "cpu_share": cpu_share,
           "steps": steps, "final": np.array(final), "mass_body": masses[0],
           "mass_base": masses[1]}
    if cache:
        CACHE.mkdir(parents=True, exist_ok=True)
        (CACHE / ".gitignore").write_text("*\n")
        tmpf = path.with_suffix(".tmp.npz")
        np.savez_compressed(tmpf, **{k: np.asarray(val) for k, val in out.items()})
        tmpf.replace(path)
    out["cached"] = False
    return out


def rest_trough(base_x, x):
    """k with x_k ≤ x < x_{k+1} (1-based; SPEC §8.2 ``rest_trough``)."""
    return int(np.searchsorted(base_x, x, side="right"))
