"""Probe of the mixed-surface experiment (SPEC §4, §6; paper §4.6–4.7, Figs. 15–19).

With the SPEC's reading (v0 = 0.5, β = 0.9, radii N(40, 10) mm, gaps N(20, 6.5) mm, start on
disc 21) the body crosses a median of 3–4 base discs, while the paper says "more than 20", plots
the energy at the 15th collision for its surfaces and finds L_r = 1 on ~65 % of them. This script
runs ~40 seeded surfaces per alternative reading and reports, per setting: median discs passed,
fraction > 20, fraction with a 15th primary collision, fraction with L_r = 1, fraction thrown back
(S_stop < 0). It also runs the matching uniform surface (r̄ = 0.04, η = 0.5, i.e. the mean radius
and mean gap of the mixed rows) and r̄ = 0.04, η = 0 at the same v0/β, from disc 1.

    .venv/bin/python bench/mixed_probe.py [--samples 40]

Writes bench/results/mixed_probe.md and .csv. One process, ~3–6 min on one core.
"""
from __future__ import annotations

import argparse
import copy
import csv
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import bumpsim  # noqa: E402
from bumpsim import surfaces  # noqa: E402
from bumpsim.experiments import run_metrics  # noqa: E402
from bumpsim.scene import SceneError  # noqa: E402

SEED = 2019          # the workflow's mixed seed (config/config.yaml)
COUNT = 200          # base discs per row: 20 behind the start, 179 ahead (v0 = 2 passes ~30)
K = 15               # Fig. 18: the 15th primary collision


def spec_scene(sample: int) -> dict:
    """The SPEC §6 reading: v0 = 0.5, β = 0.9, N(40, 10) mm radii, N(20, 6.5) mm gaps, disc 21."""
    return {"surface": {"kind": "mixed", "seed": SEED, "sample": sample, "count": COUNT},
            "start": {"disc": 21, "disc_policy": "next_on_envelope", "vx": 0.5},
            "contact": {"damping": 0.9}, "solver": {"method": "dem"}}


def with_(sc: dict, **dotted) -> dict:
    sc = copy.deepcopy(sc)
    for key, val in dotted.items():
        node = sc
        *head, last = key.split("__")
        for part in head:
            node = node.setdefault(part, {})
        if val is None:
            node.pop(last, None)
        else:
            node[last] = val
    return sc


def local_fraction(sc: dict) -> dict:
    """Gaps as a gap coefficient of the *local* radius: η_j ~ N(0.20, 0.065) (resampled ≥ 0, the
    same stream as the 'percent' reading) and gap_j = η_j (r_j + r_{j+1}) / 2."""
    s = sc["surface"]
    radii, g = surfaces.mixed(0.04, 0.01, 20.0, 6.5, COUNT, SEED, s["sample"],
                              gap_reading="percent")
    eta = g / 0.04                       # percent reading gives η/100 · radius_mean
    gaps = eta * 0.5 * (radii[:-1] + radii[1:])
    return with_(sc, surface={"kind": "explicit", "radii": radii.tolist(),
                              "gaps": gaps.tolist()})


def forced_forward(sc: dict) -> dict:
    """'Forced forward' start: the body is lowered into the trough between discs 21 and 22 (to
    its first contact, no settling: a settled start fails to settle within 5 s on most mixed
    rows) and pushed forward with v0, instead of starting on disc 21's crest, where the first
    impact can throw it back over the crest."""
    sc = copy.deepcopy(sc)
    sc["start"] = {"trough": 21, "settle": False, "vx": sc["start"]["vx"]}
    return sc


# (label, scene builder) — every mixed setting is the SPEC reading with one change (or a named
# combination); the samples are the same 40 surfaces (same seed/sample) wherever the generator is
SETTINGS = [
    ("SPEC: v0 0.5, β 0.9, reduced, gap mm, r N(40,10) mm, DEM", lambda s: spec_scene(s)),
    ("v0 = 1.0", lambda s: with_(spec_scene(s), start__vx=1.0)),
    ("v0 = 2.0", lambda s: with_(spec_scene(s), start__vx=2.0)),
    ("β = 0.1", lambda s: with_(spec_scene(s), contact__damping=0.1)),
    ("β = 0.5", lambda s: with_(spec_scene(s), contact__damping=0.5)),
    ("damping_mass = body", lambda s: with_(spec_scene(s), contact__damping_mass="body")),
    ("gap_reading = percent (η·r̄, 8 mm)", lambda s: with_(spec_scene(s),
                                                          surface__gap_reading="percent")),
    ("radii as diameters (r N(20,5) mm), gap mm",
     lambda s: with_(spec_scene(s), surface__radius_mean=0.02, surface__radius_sd=0.005,
                     surface__radius_min=0.0025)),
    ("radii as diameters + gap percent (η·r̄, 4 mm)",
     lambda s: with_(spec_scene(s), surface__radius_mean=0.02, surface__radius_sd=0.005,
                     surface__radius_min=0.0025, surface__gap_reading="percent")),
    ("gap = η·local radius, η N(0.20,0.065)", lambda s: local_fraction(spec_scene(s))),
    ("event solver (rigid)", lambda s: with_(spec_scene(s), solver__method="event")),
    ("forced forward (lowered into trough 21|22)", lambda s: forced_forward(spec_scene(s))),
    ("forced forward, v0 = 1.0", lambda s: forced_forward(with_(spec_scene(s), start__vx=1.0))),
    ("v0 = 1.0, gap percent", lambda s: with_(spec_scene(s), start__vx=1.0,
                                              surface__gap_reading="percent")),
    ("v0 = 1.0, β = 0.1", lambda s: with_(spec_scene(s), start__vx=1.0,
                                          contact__damping=0.1)),
]


def uniform_scene(v0, beta, eta, damping_mass="reduced", radius=0.04) -> dict:
    return {"surface": {"kind": "uniform", "radius": radius, "gap_ratio": eta, "count": COUNT},
            "start": {"disc": 1, "vx": v0},
            "contact": {"damping": beta, "damping_mass": damping_mass},
            "solver": {"method": "dem"}}


UNIFORM = [(v0, beta, eta, dm) for eta in (0.5, 0.0)
           for v0, beta, dm in [(0.5, 0.9, "reduced"), (1.0, 0.9, "reduced"),
                                (2.0, 0.9, "reduced"), (0.5, 0.1, "reduced"),
                                (0.5, 0.5, "reduced"), (0.5, 0.9, "body")]]
# uniform equivalents of the other readings' mean rows, at v0 = 0.5, β = 0.9:
# (r̄, η) = (0.04, 0.2) gap percent; (0.02, 1.0) diameters + gap mm; (0.02, 0.2) diameters + %
UNIFORM_EQ = [(0.04, 0.2), (0.02, 1.0), (0.02, 0.2)]


def one(scene: dict) -> dict | None:
    """Metrics of one run, or None when the scene cannot start (e.g. a trough start that does
    not settle)."""
    try:
        ds = bumpsim.run(scene)
    except SceneError:
        return None
    m, _ = run_metrics(ds, K)
    m["status_name"] = ds.attrs["status"]
    return m


def summarize(label: str, ms: list, wall: float) -> dict:
    skipped = sum(m is None for m in ms)
    ms = [m for m in ms if m is not None]
    dp = np.array([m["discs_passed"] for m in ms], float)
    s = np.array([m["S_stop"] for m in ms], float)
    back = s < 0
    signed = np.where(back, -dp, dp)
    at = np.array([m["rests_at_gamma_max"] for m in ms], float)
    has15 = np.array([np.isfinite(m["dE_k"]) for m in ms])
    ok = np.array([m["status_name"] == "rest" for m in ms])
    return {"setting": label, "n": len(ms),
            "median_discs_passed": float(np.median(dp)),
            "median_discs_forward_signed": float(np.median(signed)),
            "max_discs_passed": int(dp.max()),
            "frac_gt20": float(np.mean(signed > 20)),
            "frac_15th": float(has15.mean()),
            "frac_Lr1": float(np.nanmean(at)) if np.isfinite(at).any() else float("nan"),
            "frac_thrown_back": float(back.mean()),
            "median_S_stop_m": float(np.median(s)),
            "not_at_rest": int((~ok).sum()),
            "statuses": ";".join(f"{k}:{v}" for k, v in sorted(
                {n: sum(m["status_name"] == n for m in ms)
                 for n in {m["status_name"] for m in ms}}.items())),
            "skipped": skipped,
            "wall_s": round(wall, 1)}


def pct(x: float) -> str:
    return "n/a" if x != x else f"{100 * x:.0f} %"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=40)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "mixed_probe"))
    args = ap.parse_args()
    rows = []
    for label, build in SETTINGS:
        t0 = time.perf_counter()
        ms = [one(build(k)) for k in range(args.samples)]
        rows.append(summarize(label, ms, time.perf_counter() - t0))
        print(rows[-1], flush=True)
    for v0, beta, eta, dm in UNIFORM:
        t0 = time.perf_counter()
        m = one(uniform_scene(v0, beta, eta, dm))
        label = (f"uniform r̄ 0.04, η {eta}, from disc 1: v0 {v0}, β {beta}"
                 + (", body mass" if dm == "body" else ""))
        rows.append(summarize(label, [m], time.perf_counter() - t0))
        print(rows[-1], flush=True)
    for rad, eta in UNIFORM_EQ:
        t0 = time.perf_counter()
        m = one(uniform_scene(0.5, 0.9, eta, radius=rad))
        rows.append(summarize(f"uniform r̄ {rad}, η {eta}, from disc 1: v0 0.5, β 0.9", [m],
                              time.perf_counter() - t0))
        print(rows[-1], flush=True)
    for r in rows:
        if r["setting"].startswith("uniform"):
            r["frac_Lr1"] = float("nan")  # all γ^c equal on a uniform row: L_r undefined
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    with open(out.with_suffix(".csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(rows)
    with open(out.with_suffix(".md"), "w") as fh:
        fh.write(f"# Mixed-surface probe (bench/mixed_probe.py)\n\n"
                 f"{args.samples} mixed surfaces per setting (seed {SEED}, samples 0–"
                 f"{args.samples - 1}, {COUNT} discs, start on disc 21 or the next on the "
                 f"envelope); each setting changes the SPEC reading in the named way. Uniform "
                 f"rows: one deterministic run from disc 1. 'discs' = the workflow's "
                 f"`discs_passed` (backward runs count discs passed backwards); '> 20' counts "
                 f"forward runs only; 'L_r = 1' = rest in the trough of the maximum collision "
                 f"angle; 'back' = S_stop < 0. Paper: > 20 discs, 15th collision on (all) 250, "
                 f"L_r = 1 on ~65 %.\n\n")
        fh.write("| setting | n | median discs | max | > 20 | 15th coll. | L_r = 1 | back "
                 "| median S_stop (m) |\n|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            fh.write(f"| {r['setting']} | {r['n']} | {r['median_discs_passed']:g} | "
                     f"{r['max_discs_passed']} | {100 * r['frac_gt20']:.0f} % | "
                     f"{100 * r['frac_15th']:.0f} % | {pct(r['frac_Lr1'])} | "
                     f"{100 * r['frac_thrown_back']:.0f} % | {r['median_S_stop_m']:.3f} |\n")
        fh.write("\nEnd statuses / surfaces skipped (no valid start):\n\n")
        for r in rows:
            if r["not_at_rest"] or r["skipped"]:
                fh.write(f"- {r['setting']}: {r['statuses']}; skipped {r['skipped']}\n")


if __name__ == "__main__":
    main()
