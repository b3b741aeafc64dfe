"""Stiffness convergence: DEM with ``solver.restitution: matched`` -> the exact ``event`` solver
as the shear modulus G grows (SPEC §3, §7; issue 3). See docs/stiffness_convergence.md.

For each case (v0, β) of the validation scene, each ``damping_mass`` convention and each G, one
DEM run (``dt: auto``, which scales as G^{-2/5}) is compared with the ``event`` run whose
per-disc restitution is the e the same DEM law really produces
(``bumpsim.solvers.setup.restitution``):

* ``S_stop`` and ``rest_trough`` (full runs to rest);
* ``S_turn``: the first turning point (first zero of v_x; the event solver's exact
  ``x_first_turn``). It is continuous in G as long as both turn on the same arc, so it measures
  the energy lost on the way without the 0.1 m quantisation of S_stop;
* the v_x(S) curve on a common grid ``S ∈ [0, min(S_turn)]`` (step 1e-5 m). Before the first
  turning point v_x > 0, so S(t) is monotone and v_x(S) single valued; the rocking after it is
  left out (it is summarised by S_stop and the rest trough). Norms: RMS (L2), mean |·| (L1), max;
  RMS and L1 also on a fixed range ``[0, S_fix]`` (S_fix = smallest S_turn of the G series);
* the primary collisions, per base disc hit by both: |Δ collision_vx_after| (max and RMS over the
  discs), the same for collision_vx_before and for the ratio vx_after/vx_before;
* the accumulated energy difference ΔE_m (= −Δ dissipation) at the first contact with a disc, and
  the energy window of the event run that decides whether the rest trough agrees.

A diagnostic case with ``dashpot: no_tension`` tests the explanation of the observed G^{-1/3}.

The v_x(S) samples come from a second, finely sampled run (``output_every`` 2e-5 s) stopped just
after the first turning point (the dynamics do not depend on the output spacing): at G = 1e13
an impact lasts ~6e-4 s, resolved by ~30 samples.

Usage::

    python bench/stiffness_convergence.py            # -> bench/results/stiffness_convergence.*
    python bench/stiffness_convergence.py --quick    # 3 moduli, one case (smoke)
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"

MODULI = (1e8, 1e9, 1e10, 1e11, 1e12, 1e13)
EXT_MODULI = (1e14, 1e15)   # beyond the brief, first case only: does the body-mode trough come?
CASES = ((0.5, 0.5, "full"), (0.5, 0.9, "full"), (1.0, 0.5, "full"),   # (v0 m/s, β, dashpot)
         (0.5, 0.5, "no_tension"))   # diagnostic: no tensile dashpot on the contact being left
DAMPING_MASSES = ("reduced", "body")
FINE_OUTPUT = 2e-5          # s, sample spacing of the v_x(S) runs
S_STEP = 1e-5               # m, common S grid
CHECK_STEP = 0.01           # m, checkpoints of the running sums (fixed-range norms)
TURN_MARGIN = 0.02          # s simulated after the first turning point in the fine runs

METRICS = {   # name: (units, long name)
    "dS_stop": ("m", "|S_stop(DEM) - S_stop(event)|"),
    "dS_turn": ("m", "|S_turn(DEM) - S_turn(event)|, first turning point"),
    "vx_rms": ("m/s", "RMS of v_x(S) difference on S in [0, min S_turn]"),
    "vx_l1": ("m/s", "mean |v_x(S) difference| on S in [0, min S_turn]"),
    "vx_max": ("m/s", "max |v_x(S) difference| on S in [0, min S_turn]"),
    "vx_rms_fix": ("m/s", "RMS of v_x(S) difference on S in [0, S_fix], S_fix = min S_turn "
                          "of the whole G series (the same range for every G)"),
    "vx_l1_fix": ("m/s", "mean |v_x(S) difference| on S in [0, S_fix]"),
    "dvx_after_max": ("m/s", "max over common discs of |delta collision_vx_after|"),
    "dvx_after_rms": ("m/s", "RMS over common discs of delta collision_vx_after"),
    "dvx_before_max": ("m/s", "max over common discs of |delta collision_vx_before|"),
    "dratio_max": ("1", "max over common discs of |delta (collision_vx_after/vx_before)|"),
    "dratio_rms": ("1", "RMS over common discs of delta (collision_vx_after/vx_before)"),
    "dEm_K": ("1", "(E_m(DEM) - E_m(event))/E_k0 at the first contact with disc K (signed; "
                   "K = last disc hit in every run of the series)"),
}


#: the DEM time step of this study: dt_safety 0.005 (the package default when it was made;
#: pinned so that docs/stiffness_convergence.md stays reproducible; the default is 0.01 since
#: issue 11, and the study shows the DEM converged in Δt either way)
DT_SAFETY = 0.005


def scene_dict(G: float, v0: float, beta: float, damping_mass: str, method: str,
               output_every: float = 1e-3, t_max: float = 60.0, dashpot: str = "full") -> dict:
    """The validation scene (SPEC §8.1 defaults) with these settings."""
    return {"contact": {"shear_modulus": float(G), "damping": float(beta),
                        "damping_mass": damping_mass, "dashpot": dashpot},
            "start": {"vx": float(v0)},
            "solver": {"method": method, "restitution": "matched", "dt": "auto",
                       "dt_safety": DT_SAFETY,
                       "output_every": float(output_every), "t_max": float(t_max)}}


def first_turn(traj) -> tuple[float, float]:
    """(t, x) of the first zero crossing (+ -> <= 0) of v_x, linearly interpolated; NaN if none."""
    vx = traj.samples["vx"]
    i = np.flatnonzero((vx[:-1] > 0) & (vx[1:] <= 0))
    if len(i) == 0:
        return math.nan, math.nan
    i = int(i[0])
    w = vx[i] / (vx[i] - vx[i + 1])
    t, x = traj.samples["time"], traj.samples["x"]
    return float(t[i] + w * (t[i + 1] - t[i])), float(x[i] + w * (x[i + 1] - x[i]))


def vx_of_s(traj, x_start: float, s_end: float, grid: np.ndarray) -> np.ndarray:
    """v_x on ``grid`` (S values), from the samples before S first reaches ``s_end`` (monotone)."""
    s = traj.samples["x"] - x_start
    vx = traj.samples["vx"]
    stop = np.flatnonzero(vx <= 0)
    n = int(stop[0]) if len(stop) else len(s)
    s, vx = s[:n], vx[:n]
    if np.any(np.diff(s) <= 0):
        raise RuntimeError("S is not strictly increasing before the first turning point")
    if grid[-1] > s[-1] + 1e-12:
        raise RuntimeError(f"grid end {grid[-1]} beyond the monotone samples ({s[-1]})")
    return np.interp(grid, s, vx)


def collision_table(traj) -> dict[int, tuple[float, float, float]]:
    """disc -> (vx_before, vx_after, E_m at first contact) of each primary collision."""
    c = traj.collisions
    return {int(d): (float(b), float(a), float(e)) for d, b, a, e in
            zip(c["collision_disc"], c["collision_vx_before"], c["collision_vx_after"],
                c["collision_E_m"])}


def trough_window(ev: dict) -> tuple[float, float]:
    """Energy window (J, both > 0) inside which an extra loss ``-ΔE`` keeps the rest trough of the
    event run: ``ΔE > -E_k(last crest passed)`` (else the body stops one trough early) and
    ``ΔE < m g (y_crest - y_turn)`` (else it passes the crest it turned below)."""
    sc, fine = ev["scene"], ev["fine"]
    x_turn = sc.x0 + ev["S_turn"]
    crest_x = sc.base_x[sc.base_x < x_turn]
    xc = float(crest_x[-1])
    s = fine.samples
    n = int(np.flatnonzero(s["vx"] <= 0)[0]) if np.any(s["vx"] <= 0) else len(s["x"])
    v2 = np.interp(xc, s["x"][:n], s["vx"][:n] ** 2 + s["vy"][:n] ** 2)
    down = 0.5 * sc.body_mass * float(v2)
    j_next = int(np.searchsorted(sc.base_x, x_turn))
    y_crest = sc.body_radius + float(sc.base_r[j_next])
    y_turn = float(np.interp(x_turn, s["x"][:n], s["y"][:n]))
    up = sc.body_mass * sc.gravity * (y_crest - y_turn)
    return down, up


def sag_energy(scene) -> float:
    """Energy (J) by which a Hertz contact lowers a crest barrier: resting on a crest the body
    sinks by δ_s = (m g/K)^{2/3}, losing m g δ_s of potential and storing (2/5) m g δ_s of strain
    energy, so the DEM passes a crest with (3/5) m g δ_s less mechanical energy than the rigid
    body (and rests in a trough that much lower). Shifts the trough window of the DEM."""
    from bumpsim.solvers import setup

    K = float(np.max(setup.stiffness(scene)))
    w = scene.body_mass * scene.gravity
    return 0.6 * w * (w / K) ** (2.0 / 3.0)


def rest_trough(scene, x_end: float) -> int:
    return int(np.searchsorted(scene.base_x, x_end, side="right"))


def run_one(G: float, v0: float, beta: float, damping_mass: str, method: str,
            dashpot: str = "full") -> dict:
    """Full run (to rest) and fine run (to just past the first turn) of one solver."""
    from bumpsim.api import simulate
    from bumpsim.scene import load_scene
    from bumpsim.solvers import setup

    scene = load_scene(scene_dict(G, v0, beta, damping_mass, method, dashpot=dashpot))
    t0 = time.perf_counter()
    full = simulate(scene)
    wall_full = time.perf_counter() - t0
    t_turn, x_turn = first_turn(full)
    if method == "event" and math.isfinite(full.extra_attrs.get("x_first_turn", math.nan)):
        x_turn_exact = float(full.extra_attrs["x_first_turn"])
    else:
        x_turn_exact = x_turn
    fine_scene = load_scene(scene_dict(G, v0, beta, damping_mass, method,
                                       output_every=FINE_OUTPUT, t_max=t_turn + TURN_MARGIN,
                                       dashpot=dashpot))
    fine = simulate(fine_scene)
    x_end = float(full.samples["x"][-1])
    return dict(scene=scene, full=full, fine=fine, status=full.status,
                S_stop=x_end - scene.x0, rest_trough=rest_trough(scene, x_end),
                S_turn=x_turn_exact - scene.x0, S_turn_sampled=x_turn - scene.x0,
                t_turn=t_turn, steps=full.steps, wall=full.wall_seconds, wall_full=wall_full,
                dt=setup.time_step(scene) if method == "dem" else math.nan,
                e=float(setup.restitution(scene)[1]) if method == "event" else math.nan,
                collisions=collision_table(full))


def compare(dem: dict, ev: dict) -> dict:
    """The metrics of :data:`METRICS` for one DEM run against its event reference."""
    x0 = dem["scene"].x0
    s_end = min(dem["S_turn_sampled"], ev["S_turn_sampled"])
    grid = np.arange(0.0, s_end, S_STEP)
    d = vx_of_s(dem["fine"], x0, s_end, grid) - vx_of_s(ev["fine"], x0, s_end, grid)
    common = sorted(set(dem["collisions"]) & set(ev["collisions"]))
    da = np.array([dem["collisions"][k][1] - ev["collisions"][k][1] for k in common])
    db = np.array([dem["collisions"][k][0] - ev["collisions"][k][0] for k in common])
    ratio = {key: {k: r["collisions"][k][1] / r["collisions"][k][0] for k in common}
             for key, r in (("dem", dem), ("event", ev))}
    dq = np.array([ratio["dem"][k] - ratio["event"][k] for k in common])
    # running sums at S = 0, CHECK_STEP, ... for norms on a fixed range (see study())
    n_chk = np.arange(1, int(s_end / CHECK_STEP) + 1) * int(round(CHECK_STEP / S_STEP))
    n_chk = n_chk[n_chk <= len(d)]
    cum_l1 = np.cumsum(np.abs(d))[n_chk - 1]
    cum_l2 = np.cumsum(d ** 2)[n_chk - 1]
    return dict(dS_stop=abs(dem["S_stop"] - ev["S_stop"]),
                dS_turn=abs(dem["S_turn"] - ev["S_turn"]),
                vx_rms=float(np.sqrt(np.mean(d ** 2))), vx_l1=float(np.mean(np.abs(d))),
                vx_max=float(np.max(np.abs(d))),
                dvx_after_max=float(np.max(np.abs(da))),
                dvx_after_rms=float(np.sqrt(np.mean(da ** 2))),
                dvx_before_max=float(np.max(np.abs(db))),
                dratio_max=float(np.max(np.abs(dq))), dratio_rms=float(np.sqrt(np.mean(dq ** 2))),
                dEm={k: dem["collisions"][k][2] - ev["collisions"][k][2] for k in common},
                cum=(n_chk, cum_l1, cum_l2),
                n_common=len(common), n_coll_dem=len(dem["collisions"]),
                n_coll_event=len(ev["collisions"]), s_grid_end=float(s_end))


RATE_KEYS = ("vx_rms", "vx_l1", "vx_rms_fix", "vx_l1_fix", "dratio_max", "dvx_after_max",
             "dEm_K", "dS_turn")


def fit_rate(G, y) -> float:
    """Least-squares slope p of log y = p log G + c (NaN with < 2 finite positive points)."""
    G, y = np.asarray(G, float), np.asarray(y, float)
    ok = np.isfinite(y) & (y > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log10(G[ok]), np.log10(y[ok]), 1)[0])


def study(moduli=MODULI, cases=CASES, damping_masses=DAMPING_MASSES, ext_moduli=EXT_MODULI,
          log=print) -> dict:
    """Run every (case, damping_mass, G); ``ext_moduli`` are added for the first case only and
    are left out of the fitted rates."""
    rows = []
    for ci, case in enumerate(cases):
        v0, beta, dashpot = case
        for dm in damping_masses:
            for G in tuple(moduli) + (tuple(ext_moduli) if ci == 0 else ()):
                ev = run_one(G, v0, beta, dm, "event", dashpot)   # e is G independent
                dem = run_one(G, v0, beta, dm, "dem", dashpot)
                m = compare(dem, ev)
                row = dict(case=tuple(case), v0=v0, beta=beta, dashpot=dashpot,
                           damping_mass=dm, G=G, ext=G not in moduli,
                           e=ev["e"], dt=dem["dt"],
                           steps=dem["steps"], wall=dem["wall"], status_dem=dem["status"],
                           status_event=ev["status"], S_stop_dem=dem["S_stop"],
                           S_stop_event=ev["S_stop"], trough_dem=dem["rest_trough"],
                           trough_event=ev["rest_trough"], S_turn_dem=dem["S_turn"],
                           S_turn_event=ev["S_turn"], **m)
                row["E_k0"] = 0.5 * dem["scene"].body_mass * v0 ** 2
                row["window_down"], row["window_up"] = (w / row["E_k0"] for w in trough_window(ev))
                row["sag"] = sag_energy(dem["scene"]) / row["E_k0"]
                rows.append(row)
                log(f"v0={v0} beta={beta} {dashpot} {dm:7s} G={G:.0e} e={ev['e']:.4f} "
                    f"dt={dem['dt']:.2e} steps={dem['steps']} wall={dem['wall']:.2f}s "
                    f"trough {dem['rest_trough']}/{ev['rest_trough']} "
                    f"S_turn {dem['S_turn']:.6f}/{ev['S_turn']:.6f} "
                    f"rms={m['vx_rms']:.3e} l1={m['vx_l1']:.3e} "
                    f"dvx_after={m['dvx_after_max']:.3e}")
    for case in cases:
        for dm in damping_masses:
            rr = [r for r in rows if (r["case"], r["damping_mass"]) == (tuple(case), dm)]
            K = min(max(r["dEm"]) for r in rr if not r["ext"])
            n_fix = min(r["cum"][0][-1] for r in rr if not r["ext"])
            for r in rr:
                i = int(np.flatnonzero(r["cum"][0] == n_fix)[0])
                r["S_fix"] = n_fix * S_STEP
                r["vx_l1_fix"] = float(r["cum"][1][i] / n_fix)
                r["vx_rms_fix"] = float(np.sqrt(r["cum"][2][i] / n_fix))
                r["K"] = K
                r["dEm_K"] = r["dEm"].get(K, math.nan) / r["E_k0"]
                r["dEm_last"] = r["dEm"][max(r["dEm"])] / r["E_k0"]
                inside = (-r["window_down"] - r["sag"] < r["dEm_last"]
                          < r["window_up"] - r["sag"])
                r["window_predicts"] = int(inside == (r["trough_dem"] == r["trough_event"]))
    return {"rows": rows, "moduli": list(moduli), "cases": [tuple(c) for c in cases],
            "damping_masses": list(damping_masses), "ext_moduli": list(ext_moduli)}


# ------------------------------------------------------------------------------ outputs
def to_dataset(res: dict):
    import xarray as xr

    from bumpsim.result import versions

    moduli = res["moduli"] + res.get("ext_moduli", [])
    cases, dms = res["cases"], res["damping_masses"]
    shape = (len(cases), len(dms), len(moduli))
    names = list(METRICS) + ["S_stop_dem", "S_stop_event", "S_turn_dem", "S_turn_event",
                             "trough_dem", "trough_event", "dt", "steps", "wall", "e",
                             "window_down", "window_up", "K", "dEm_last", "window_predicts",
                             "sag"]
    arr = {n: np.full(shape, np.nan) for n in names}
    for r in res["rows"]:
        idx = (cases.index(r["case"]), dms.index(r["damping_mass"]),
               moduli.index(r["G"]))
        for n in names:
            arr[n][idx] = r[n]
    units = {**{k: v for k, v in METRICS.items()},
             "S_stop_dem": ("m", "S_stop of the DEM run"),
             "S_stop_event": ("m", "S_stop of the event run (matched e)"),
             "S_turn_dem": ("m", "first turning point S of the DEM run"),
             "S_turn_event": ("m", "first turning point S of the event run"),
             "trough_dem": ("1", "rest trough k (x_k <= x < x_k+1) of the DEM run"),
             "trough_event": ("1", "rest trough k of the event run"),
             "dt": ("s", "DEM time step (auto rule)"),
             "steps": ("1", "DEM time steps (full run)"),
             "wall": ("s", "DEM kernel wall time (full run)"),
             "e": ("1", "matched restitution of the event run (base discs)"),
             "window_down": ("1", "event: E_k at the last crest passed / E_k0 (an extra DEM "
                                  "loss beyond it stops the body one trough early)"),
             "window_up": ("1", "event: m g (crest - turn height) / E_k0 (a DEM gain beyond it "
                                "passes one more crest)"),
             "K": ("1", "base disc at which dEm_K is taken"),
             "dEm_last": ("1", "(E_m(DEM) - E_m(event))/E_k0 at the last disc both hit"),
             "window_predicts": ("1", "1 if (trough_dem == trough_event) == "
                                      "(-window_down - sag < dEm_last < window_up - sag), "
                                      "else 0"),
             "sag": ("1", "(3/5) m g (m g/K)^(2/3) / E_k0: the lowering of a crest barrier by "
                          "the Hertz rest overlap")}
    data = {n: (("case", "damping_mass", "G"), arr[n],
                {"units": units[n][0], "long_name": units[n][1]}) for n in names}
    coords = {"G": ("G", np.array(moduli), {"units": "Pa", "long_name": "shear modulus"}),
              "damping_mass": ("damping_mass", np.array(dms, dtype=object)),
              "case": ("case", np.arange(len(cases))),
              "v0": ("case", np.array([c[0] for c in cases]),
                     {"units": "m/s", "long_name": "initial speed"}),
              "beta": ("case", np.array([c[1] for c in cases]),
                       {"units": "1", "long_name": "critical damping ratio"}),
              "dashpot": ("case", np.array([c[2] for c in cases], dtype=object))}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({"title": "bumpsim stiffness convergence: matched DEM vs event",
                     "fine_output_every": FINE_OUTPUT, "S_grid_step": S_STEP,
                     "fit_moduli": "rates are fitted on the moduli of the brief (1e8..1e13 Pa); "
                                   "1e14 and 1e15 (first case only) are an extension",
                     "description": __doc__.split("\n\n")[0]})
    ds.attrs.update(versions())
    return ds


def rates(res: dict, g_min: float = 1e10) -> list[dict]:
    """Fitted exponents p (difference ∝ G^p), all moduli and G >= g_min."""
    out = []
    for case in res["cases"]:
        for dm in res["damping_masses"]:
            rr = _series(res, case, dm, ext=False)
            v0, beta, dashpot = case
            G = [r["G"] for r in rr]
            hi = [r for r in rr if r["G"] >= g_min]
            d = dict(v0=v0, beta=beta, dashpot=dashpot, damping_mass=dm)
            for k in RATE_KEYS:
                d[k] = fit_rate(G, [abs(r[k]) for r in rr])
                d[k + "_hi"] = fit_rate([r["G"] for r in hi], [abs(r[k]) for r in hi])
            out.append(d)
    return out


def _series(res, case, dm, ext=True):
    return [r for r in res["rows"] if (r["case"], r["damping_mass"]) == (tuple(case), dm)
            and (ext or not r["ext"])]


def markdown(res: dict) -> str:
    lines = ["# Stiffness convergence: DEM (matched e) vs event", "",
             "Generated by `bench/stiffness_convergence.py`; method and discussion in "
             "docs/stiffness_convergence.md. Validation scene (r = 0.3 m on touching r̄ = 0.05 m "
             "discs, Hertz, tangent dashpot stiffness, full dashpot), `dt: auto` "
             "(= 0.005 × contact period ∝ G^-2/5), event with `restitution: matched`.", "",
             "Columns: trough = rest trough DEM/event; ΔS = |S(DEM) − S(event)| for S_stop and "
             "the first turning point S_turn; RMS, L1 = norms of Δv_x(S) on S ∈ [0, min S_turn]; "
             "RMS fix, L1 fix: the same on the fixed range S ∈ [0, S_fix], S_fix = the smallest "
             "S_turn of the series (the first range grows with G where the DEM travels "
             "farther); Δq = max over common discs of "
             "|Δ(collision_vx_after/collision_vx_before)|; Δvx_a = max |Δ collision_vx_after|; "
             "ΔE_m(K) = signed (E_m(DEM) − E_m(event))/E_k0 at the first contact with disc K "
             "(negative: DEM lost more), ΔE_m(last) the same at the last disc both hit; "
             "window = the event's "
             "(−E_k at last crest passed, +m g (crest − turn height))/E_k0: an accumulated ΔE_m "
             "outside it, shifted down by the Hertz sag (3/5) m g (m g/K)^{2/3} (column sag), "
             "changes the rest trough. Rows marked * extend the brief's range.", ""]
    for case in res["cases"]:
        v0, beta, dashpot = case
        for dm in res["damping_masses"]:
            rr = _series(res, case, dm)
            diag = " — diagnostic" if dashpot != "full" else ""
            lines += [f"## v0 = {v0} m/s, β = {beta}, dashpot = {dashpot}, damping_mass = {dm}"
                      f"{diag} "
                      f"(matched e = {rr[0]['e']:.4f}; event S_stop = {rr[0]['S_stop_event']:.4f}"
                      f" m, S_turn = {rr[0]['S_turn_event']:.6f} m, trough "
                      f"{rr[0]['trough_event']}; window = (−{rr[0]['window_down']:.1e}, "
                      f"+{rr[0]['window_up']:.1e}); S_fix = {rr[0]['S_fix']:.2f} m; the window "
                      f"predicts the trough in {sum(r['window_predicts'] for r in rr)}/{len(rr)} "
                      "runs)", "",
                      "| G (Pa) | dt (s) | steps | wall (s) | trough | ΔS_stop (m) | "
                      "S_turn (m) | ΔS_turn (m) | RMS Δv_x (m/s) | L1 Δv_x (m/s) | "
                      "RMS fix (m/s) | L1 fix (m/s) | Δq | Δvx_a (m/s) | "
                      f"ΔE_m(K={rr[0]['K']}) | ΔE_m(last) | sag |",
                      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
            for r in rr:
                star = "*" if r["ext"] else ""
                trough = f"{r['trough_dem']}/{r['trough_event']}"
                if r["status_dem"] != "rest" or r["status_event"] != "rest":
                    trough += f" ({r['status_dem']}/{r['status_event']})"
                lines.append(
                    f"| {r['G']:.0e}{star} | {r['dt']:.2e} | {r['steps']} | {r['wall']:.2f} | "
                    f"{trough} | {r['dS_stop']:.2e} | {r['S_turn_dem']:.6f} | "
                    f"{r['dS_turn']:.2e} | {r['vx_rms']:.2e} | {r['vx_l1']:.2e} | "
                    f"{r['vx_rms_fix']:.2e} | {r['vx_l1_fix']:.2e} | {r['dratio_max']:.2e} | "
                    f"{r['dvx_after_max']:.2e} | {r['dEm_K']:+.2e} | {r['dEm_last']:+.2e} | "
                    f"{r['sag']:.1e} |")
            lines.append("")
    lines += ["## Fitted rates p (|difference| ∝ G^p)", "",
              "Least squares in log-log over the brief's six moduli 1e8–1e13 / over 1e10–1e13 "
              "(nearer the asymptote). ΔS_turn jumps by whole troughs (0.1 m) and ΔE_m(K) can "
              "change sign: read their slopes with the tables.", "",
              "| v0 | β | dashpot | damping_mass | RMS Δv_x | L1 Δv_x | RMS fix | L1 fix | Δq "
              "| Δvx_a | ΔE_m(K) | ΔS_turn |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in rates(res):
        cells = " | ".join(f"{d[k]:.2f} / {d[k + '_hi']:.2f}" for k in RATE_KEYS)
        lines.append(f"| {d['v0']} | {d['beta']} | {d['dashpot']} | {d['damping_mass']} | "
                     f"{cells} |")
    lines.append("")
    return "\n".join(lines)


def figure(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = (("vx_rms", "RMS Δv_x(S) on [0, min S_turn] (m/s)"),
            ("vx_rms_fix", "RMS Δv_x(S) on [0, S_fix] (m/s)"),
            ("dratio_max", "max |Δ(v_x after/before)| per collision"),
            ("dEm_K", "|ΔE_m| at disc K / E_k0 (open: DEM gained)"),
            ("vx_l1_fix", "mean |Δv_x(S)| on [0, S_fix] (m/s)"), ("dS_turn", "|ΔS_turn| (m)"))
    fig, axes = plt.subplots(3, 2, figsize=(11, 11), sharex=True)
    Gall = np.array(sorted({r["G"] for r in res["rows"]}))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (k, label) in zip(axes.flat, keys):
        n = 0
        for case in res["cases"]:
            v0, beta, dashpot = case
            for dm, ls in zip(res["damping_masses"], ("-", "--")):
                rr = _series(res, case, dm)
                G = np.array([r["G"] for r in rr])
                y = np.array([r[k] for r in rr])
                c = colors[n % len(colors)]
                n += 1
                ax.loglog(G, np.where(np.abs(y) > 1e-7, np.abs(y), np.nan), ls, color=c, lw=1,
                          label=f"v0={v0}, β={beta}, {dm}"
                                + ("" if dashpot == "full" else f", {dashpot}"))
                neg = y < 0 if k == "dEm_K" else np.ones_like(y, bool)
                ax.loglog(G[neg], np.abs(y[neg]), "o", color=c, ms=3)
                ax.loglog(G[~neg], np.abs(y[~neg]), "o", mfc="none", color=c, ms=4)
        y_all = np.array([abs(r[k]) for r in res["rows"] if abs(r[k]) > 1e-7])
        if len(y_all):
            ref = float(np.exp(np.mean(np.log(y_all))))
            for p, c in ((-0.4, "k"), (-1 / 3, "0.4"), (-0.2, "0.7")):
                ax.loglog(Gall, ref * (Gall / 1e11) ** p, ":", color=c, lw=1.2,
                          label=f"∝ G^{p:.2f}")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("shear modulus G (Pa)")
    axes[0, 0].legend(fontsize=6.5, ncol=2)
    fig.suptitle("DEM (matched restitution) vs exact event solver: convergence with stiffness\n"
                 "validation scene, dt auto; G ≥ 1e14 only for v0 = 0.5, β = 0.5")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 moduli, one case")
    ap.add_argument("--out", default=str(RESULTS), help="output folder")
    a = ap.parse_args(argv)
    from bumpsim.result import write_netcdf

    if a.quick:
        res = study(moduli=(1e9, 1e11, 1e13), cases=((0.5, 0.5, "full"),), ext_moduli=())
    else:
        res = study()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = "stiffness_convergence" + ("_quick" if a.quick else "")
    write_netcdf(to_dataset(res), out / f"{stem}.nc")
    (out / f"{stem}.md").write_text(markdown(res))
    figure(res, out / f"{stem}.png")
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
