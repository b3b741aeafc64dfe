"""bench/work_precision.py (the workflow's work-precision rule): its timing rule, its cache of
the matched event run, and its table file written without xarray."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parents[1] / "bench"


def _wp():
    sys.path.insert(0, str(BENCH))
    try:
        spec = importlib.util.spec_from_file_location("work_precision", BENCH / "work_precision.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod
    finally:
        sys.path.remove(str(BENCH))


def test_cheap_points_are_timed_more_often():
    """run_timed: up to `repeats` timed runs, stopping once they add up to `timed_seconds`."""
    wp = _wp()
    base, solver = wp.SCENES["validation"], {"method": "paper", "paper_dt": 1e-3}
    ds, wall, n = wp.run_timed(base, solver, repeats=4, timed_seconds=100.0)
    assert n == 4 and wall > 0 and ds.attrs["status"] == "rest"
    assert wp.run_timed(base, solver, repeats=4, timed_seconds=0.0)[2] == 1
    assert wp.run_timed(base, solver, repeats=1, timed_seconds=100.0)[2] == 1


def test_matched_event_run_cached(tmp_path):
    """The matched-event run (the model difference) comes from the cache the second time,
    with the same numbers; a new scene is a new key."""
    wp = _wp()
    base = {"contact": {"damping": 0.5}, "start": {"vx": 0.3}}
    first = wp.matched_event(base, tmp_path)
    again = wp.matched_event(base, tmp_path)
    assert first["cached"] == "" and again["cached"].endswith(".npz")
    assert again["S_stop"] == first["S_stop"]
    assert all(np.array_equal(a, b) for a, b in zip(first["curve"], again["curve"]))
    other = wp.matched_event({**base, "start": {"vx": 0.5}}, tmp_path)
    assert other["cached"] == "" and len(list(tmp_path.glob("*.npz"))) == 2


def test_table_file_without_xarray(tmp_path):
    """table_fields -> result.write_fields: strings, floats, ints and the attributes read
    back (read_table, and xarray as the report readers do)."""
    import xarray as xr

    from bumpsim.result import write_fields

    wp = _wp()
    rows = [{"scene": "validation", "method": m, "dt": dt, "wall_seconds": 0.1, "timed_runs": 2,
             "steps": 10, "status": "rest", "S_stop": 1.0, "err_S_stop": 0.0, "rms_vx": 0.0,
             "energy_residual": 1e-3, "reference": "x"} for m, dt in (("dem", 1e-4),
                                                                      ("event", np.nan))]
    timing = {"repeats": 5, "timed_seconds": 0.1}
    path = tmp_path / "wp.nc"
    write_fields(wp.table_fields(rows, {"validation": {"dt_ref": 5e-7}}, {"cpu": "x"}, timing),
                 path)
    cols, attrs = wp.read_table(path)
    assert list(cols["method"]) == ["dem", "event"] and cols["steps"].dtype == np.int32
    assert attrs["validation_dt_ref"] == 5e-7 and attrs["timing_repeats"] == 5
    with xr.open_dataset(path) as ds:
        assert list(ds["timed_runs"].values) == [2, 2] and np.isnan(ds["dt"].values[1])


def test_dense_runs_cached_and_checked(tmp_path):
    """run_timed with a cache: the dense run (errors, steps, status, first-passage curve) comes
    from the cache the second time with the same numbers, the wall time is measured again; a
    cache file whose steps disagree with the timed run is not used."""
    import json

    wp = _wp()
    base, solver = wp.SCENES["validation"], {"method": "paper", "paper_dt": 1e-3}
    first, _, _ = wp.run_timed(base, solver, repeats=1, cache_dir=tmp_path)
    again, wall, _ = wp.run_timed(base, solver, repeats=1, cache_dir=tmp_path)
    assert first.cached == "" and again.cached.endswith(".npz") and wall > 0
    assert {k: again.attrs[k] for k in first.attrs} == first.attrs
    assert all(np.array_equal(a, b) for a, b in zip(first.curve, again.curve))
    plain = wp.run(wp._cfg(base, solver))
    assert first.attrs["S_stop"] == plain.attrs["S_stop"]
    assert wp.rms_vx(again, first.curve) == 0.0 and wp.rms_vx(plain, first.curve) == 0.0
    # a stale file (steps that the timed run does not take) is run again, not used
    path = wp._cache_path(wp._cfg(base, solver), tmp_path)
    with np.load(path) as z:
        meta, s, vx = json.loads(str(z["meta"])), z["S"], z["vx"]
    wp._cache_save(path, {**meta, "steps": meta["steps"] + 1, "S_stop": -1.0}, (s, vx))
    fresh, _, _ = wp.run_timed(base, solver, repeats=1, cache_dir=tmp_path)
    assert fresh.cached == "" and fresh.attrs == first.attrs
