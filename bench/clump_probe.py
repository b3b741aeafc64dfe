"""Probe of the clump experiment (paper §4.8, Figs. 20–23; SPEC §5; issue 14.4).

Which reading of Fig. 20 gives the paper's statements?

- S1 (Fig. 21, rotation restricted): C1B2 travels about one tenth of A1A2's distance
  (ratio in [0.05, 0.2], the paper table's tolerance);
- S2 (Fig. 21 / §4.8 text, restricted): B1B2 travels (much) farther than C1B2;
- S3 (Fig. 23, rotation free): C1B2 travels farther than B1B2.

Readings probed (every combination): the sub-disc radius (``body.sub_radius`` and
``surface.sub_radius``, a fraction of the touching radius R sin(π/n): 1 = neighbours touch, as
SPEC §5 and today's default; 0.75, 0.5, 0.25), the start (at rest in trough 5, the paper's
"placed in the trough of interest", or on the crest of base disc 1 as A1A2), and the
damping-mass convention (``reduced``, ``body``). A1A2 is the plain validation scene at
v0 = 0.5, β = 0.9 from the crest of disc 1 (the paper places only the other three models in a
trough), per damping-mass convention. "Farther" means by more than 5 mm.

    .venv/bin/python bench/clump_probe.py [--sub-radius 1,0.75,0.5,0.25]

Writes bench/results/clump_probe.md and .csv (one row per reading). One process, ~5 min (162 runs).
"""
from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import bumpsim  # noqa: E402
from _common import RESULTS, machine, md_table  # noqa: E402

V0, BETA = 0.5, 0.9
MARK = {"t_max": "†", "off_substrate": "‡", "unstable": "§"}
FARTHER = 5e-3       # m: "farther" = by more than this (two troughs next to each other: 0.1 m)
RATIO = (0.05, 0.2)  # S1 tolerance, as the paper table (bumpsim compare)


#: body orientation at the start (``body.phase`` = polar angle of the first sub-disc): "disc
#: down" = 90° (a sub-disc at the top and one at the bottom, today's default) or "notch down" =
#: 90° + 180°/n (two sub-discs straddle the bottom); the base clumps keep a sub-disc on top
ORIENTATIONS = ("disc down", "notch down")


def scene(body: str, base: str, rotation: str, start: str, damping_mass: str, f: float,
          orientation: str = "disc down") -> dict:
    """The scene of case ``<body>1<base>2`` under one reading (clumps: config/scenes/clumps)."""
    n = {"B": 8, "C": 16}.get(body, 1)
    phase = 90.0 if orientation == "disc down" else 90.0 + 180.0 / n
    b = ({"shape": "disc"} if body == "A" else
         {"shape": "clump", "clump": body, "rotation": rotation, "sub_radius": f,
          "phase": phase})
    s = {"kind": "uniform", "radius": 0.05, "gap_ratio": 0.0, "count": 200}
    if base != "A":
        s.update(clump=base, sub_radius=f)
    # crest: on top of base clump 5 (the trough start's left neighbour), with row behind it; a
    # clump started on the first disc can roll back off the row's end (A1A2: disc 1, §4.3)
    st = ({"trough": 5} if start == "trough"
          else {"disc": 1 if body == "A" and base == "A" else 5})
    return {"body": {**b, "radius": 0.3}, "surface": s, "start": {**st, "vx": V0},
            "contact": {"damping": BETA, "damping_mass": damping_mass}}


def stop(sc: dict) -> tuple[float, str]:
    ds = bumpsim.run(sc)
    return float(ds.attrs["S_stop"]), str(ds.attrs["status"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sub-radius", default="1,0.75,0.5,0.25",
                    help="sub-disc radii as fractions of the touching radius")
    args = ap.parse_args()
    fracs = [float(v) for v in args.sub_radius.split(",")]
    t0 = time.perf_counter()
    unfinished = []
    a1a2 = {dm: stop(scene("A", "A", "", "crest", dm, 1.0)) for dm in ("reduced", "body")}
    rows = []
    for dm, start, orient, f in ((dm, st, o, f) for dm in ("reduced", "body")
                                 for st in ("trough", "crest") for o in ORIENTATIONS
                                 for f in fracs):
        S = {}
        status = set()
        stat = {}
        for key, (body, base, rot) in {
                "A1B2": ("A", "B", "restricted"),
                "B1B2_r": ("B", "B", "restricted"), "C1B2_r": ("C", "B", "restricted"),
                "B1B2_f": ("B", "B", "free"), "C1B2_f": ("C", "B", "free")}.items():
            S[key], st = stop(scene(body, base, rot, start, dm, f, orient))
            status.add(st)
            stat[key] = st
            if st != "rest":
                unfinished.append(f"{key} ({dm}, {start}, {orient}, {f:g}): {st}")
        sa = a1a2[dm][0]
        ratio = S["C1B2_r"] / sa
        ok = {k: stat[k] in ("rest", "t_max") for k in stat}   # off the row: no answer
        s1 = (RATIO[0] <= ratio <= RATIO[1]) if ok["C1B2_r"] else None
        s2 = (S["B1B2_r"] > S["C1B2_r"] + FARTHER) if ok["B1B2_r"] and ok["C1B2_r"] \
            else None
        s3 = (S["C1B2_f"] > S["B1B2_f"] + FARTHER) if ok["B1B2_f"] and ok["C1B2_f"] \
            else None
        rows.append({"damping_mass": dm, "start": start, "orientation": orient,
                     "sub_radius": f,
                     "A1A2": sa, "A1B2": S["A1B2"], "B1B2_restricted": S["B1B2_r"],
                     "C1B2_restricted": S["C1B2_r"], "B1B2_free": S["B1B2_f"],
                     "C1B2_free": S["C1B2_f"], "C1B2_over_A1A2": ratio,
                     "S1": s1, "S2": s2, "S3": s3, "all": bool(s1 and s2 and s3),
                     "statuses": "/".join(sorted(status)),
                     "marks": {k: MARK.get(v, "") for k, v in stat.items()}})
        print(f"{dm:8s} {start:6s} {orient:10s} f={f:<5g} " + " ".join(
            f"{k}={v:.3f}" for k, v in S.items()) + f" ratio={ratio:.3f} "
            f"S1={s1} S2={s2} S3={s3}", flush=True)
    wall = time.perf_counter() - t0
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / "clump_probe.csv"
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, [k for k in rows[0] if k != "marks"], extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    yes = {True: "**yes**", False: "no", None: "n/a"}
    header = ["damping mass", "start", "orientation", "sub_radius", "A1A2", "A1B2", "B1B2 r", "C1B2 r",
              "B1B2 f", "C1B2 f", "C1B2/A1A2 r", "S1 ≈ 0.1", "S2 B>C r", "S3 C>B f"]
    table = [[r["damping_mass"], r["start"], r["orientation"], f"{r['sub_radius']:g}",
              f"{r['A1A2']:.3f}",
              f"{r['A1B2']:.3f}{r['marks']['A1B2']}",
              f"{r['B1B2_restricted']:.3f}{r['marks']['B1B2_r']}",
              f"{r['C1B2_restricted']:.3f}{r['marks']['C1B2_r']}",
              f"{r['B1B2_free']:.3f}{r['marks']['B1B2_f']}",
              f"{r['C1B2_free']:.3f}{r['marks']['C1B2_f']}", f"{r['C1B2_over_A1A2']:.3f}",
              yes[r["S1"]], yes[r["S2"]], yes[r["S3"]]] for r in rows]
    m = machine()
    winners = ", ".join(f"{r['damping_mass']}/{r['start']}/{r['orientation']}/"
                        f"{r['sub_radius']:g}" for r in rows if r["all"])
    statuses = sorted(set().union(*(set(r["statuses"].split("/")) for r in rows)))
    text = ("# Clump-geometry probe (bench/clump_probe.py)\n\n"
            f"S_stop (m) at v0 = {V0}, β = {BETA}; r = restricted rotation, f = free. "
            "S1: C1B2/A1A2 restricted in [0.05, 0.2]; S2: B1B2 farther than C1B2 (restricted); "
            "S3: C1B2 farther than B1B2 (free); farther = by more than 5 mm. Crest start: on "
            "base clump 5 (A1A2: disc 1). † still rocking at t_max (counted at its last "
            "position), ‡ left the row (the statement it enters is n/a). Statuses: "
            f"{'/'.join(statuses)}; not at rest: {'; '.join(unfinished) or 'none'}."
            f"\n\n{md_table(header, table)}\n"
            f"Readings satisfying all three: {winners or 'none'}."
            f"\n\n{len(rows) * 5 + 2} runs, {wall:.0f} s wall on {m['cpu']} "
            f"(load {m['load_average'][0]:.1f}), bumpsim {m['bumpsim']}, {m['date']}.\n")
    (RESULTS / "clump_probe.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
