"""Snakemake ``benchmark:`` TSVs collected into one table (``bumpsim benchmarks``)."""
from __future__ import annotations

from pathlib import Path


# ------------------------------------------------------------------------------- benchmarks
def collect_benchmarks(paths, root=None):
    """Snakemake ``benchmark:`` TSVs -> one table (pandas DataFrame): a row per job with its rule
    and job name taken from the path ``<root>/<rule>/<job>.tsv`` (``root`` default: the last
    folder named ``benchmarks``), plus a per-rule breakdown (jobs, summed s and cpu_time,
    largest max_rss)."""
    import pandas as pd

    frames = []
    for p in paths:
        p = Path(p)
        df = pd.read_csv(p, sep="\t")
        if root:
            parts = p.relative_to(root).with_suffix("").parts
        else:  # .../benchmarks/<rule>/<job>.tsv
            whole = p.with_suffix("").parts
            idx = max((i for i, x in enumerate(whole[:-1]) if x == "benchmarks"), default=-1)
            parts = whole[idx + 1:]
        df.insert(0, "job", "/".join(parts[1:]) if len(parts) > 1 else parts[0])
        df.insert(0, "rule", parts[0] if len(parts) > 1 else "")
        frames.append(df)
    if not frames:
        raise ValueError("benchmarks: no input files")
    jobs = pd.concat(frames, ignore_index=True)
    num = [c for c in ("s", "cpu_time", "max_rss") if c in jobs]
    agg = {c: "sum" for c in num}
    if "max_rss" in agg:
        agg["max_rss"] = "max"
    by_rule = jobs.groupby("rule").agg(agg)
    by_rule.insert(0, "jobs", jobs.groupby("rule").size())
    by_rule = by_rule.sort_values("s", ascending=False).reset_index().round(3)
    return jobs, by_rule
