"""Run the stress suite's cases (tests/stress/test_stress.py, issue 4) and tabulate expected
against observed.

    .venv/bin/python bench/stress_table.py [--quick]      # --quick: skip the slow cases

Writes ``bench/results/stress.csv`` and ``bench/results/stress.md`` (the table in
docs/performance.md). The pass/fail verdict is the test's own checks.
"""
from __future__ import annotations

import argparse
import csv
import importlib.util
import time

from _common import RESULTS, ROOT, write_text


def load_cases():
    spec = importlib.util.spec_from_file_location("stress_cases",
                                                  ROOT / "tests" / "stress" / "test_stress.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    a = p.parse_args(argv)
    mod = load_cases()
    rows = []
    for case in mod.CASES:
        if a.quick and case.get("slow"):
            continue
        t0 = time.perf_counter()
        status, ds, scene = mod.run_case(case)
        wall = time.perf_counter() - t0
        verdict, detail = "ok", ""
        try:
            assert status in case["expect"], f"status {status}"
            if ds is not None:
                mod.check_sane(ds, scene)
                if "check" in case:
                    case["check"](ds, scene)
        except AssertionError as exc:
            verdict, detail = "FAIL", str(exc).splitlines()[0][:80]
        row = {"case": case["id"], "expected": case["expected"], "observed": status,
               "verdict": verdict, "detail": detail, "wall_s": round(wall, 2)}
        if ds is not None:
            e_t = ds["E_t"].values
            growth = float((e_t - e_t[0]).max())
            row.update(S_stop=float(ds.attrs["S_stop"]), rest_trough=int(ds.attrs["rest_trough"]),
                       steps=int(ds.attrs["steps"]), dt=float(ds.attrs["dt"]),
                       energy_residual=float(ds.attrs["energy_residual"]),
                       growth_over_limit=growth / mod.energy_growth_limit(scene))
        else:
            row["detail"] = scene[:80]
        rows.append(row)
        print(f"{row['case']:34s} {status:13s} {verdict} {row.get('S_stop', '')} "
              f"{row.get('energy_residual', '')} {detail}", flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    keys = ["case", "expected", "observed", "verdict", "S_stop", "rest_trough", "steps", "dt",
            "energy_residual", "growth_over_limit", "wall_s", "detail"]
    with open(RESULTS / "stress.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})

    def fmt(r):
        obs = r["observed"]
        if "S_stop" in r:
            obs += f", S = {r['S_stop']:.4g} m"
            if r["observed"] == "rest":
                obs += f" (trough {r['rest_trough']})"
            obs += f", residual {r['energy_residual']:.1e}, growth/guard {r['growth_over_limit']:.2g}"
        elif r["detail"]:
            obs += f": {r['detail']}"
        return (r["case"], r["expected"], obs, r["verdict"])

    text = ("| case | expected | observed | verdict |\n|---|---|---|---|\n"
            + "".join("| " + " | ".join(fmt(r)) + " |\n" for r in rows))
    path = write_text(text, "stress.md")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
