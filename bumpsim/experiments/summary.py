"""Summary datasets: one file per sweep with a dimension ``run`` (``bumpsim summarize``).

Every run's swept parameters are coordinates along ``run`` (read from the run's resolved scene,
see :data:`.metrics.PARAMETERS`), its scalar metrics (:func:`.metrics.run_metrics`) are variables
along it, and its per-collision lists and its surface are NaN-padded 2-D variables
``(run, collision)`` and ``(run, base_disc)``.
"""
from __future__ import annotations

import os
from pathlib import Path

from typing import TYPE_CHECKING

import numpy as np

from .metrics import (METRICS, PARAMETER_ATTRS, PARAMETERS, RAGGED, REGIME_FLAGS, STATUS_FLAGS,
                      run_record)
from .progress import progress

if TYPE_CHECKING:
    import xarray as xr


def summary_dataset(records: list[dict], collision_index: int = 15) -> xr.Dataset:
    """Records of :func:`run_record` -> the summary Dataset (dimension ``run``, NaN padding):
    the Dataset of :func:`summary_fields`."""
    from ..result import fields_dataset

    return fields_dataset(summary_fields(records, collision_index))


def summary_fields(records: list[dict], collision_index: int = 15
                   ) -> tuple[dict, dict, dict]:
    """Records of :func:`run_record` -> the content of their summary as plain numpy,
    ``(data_vars, coords, attrs)`` with variables as ``name -> (dims, array, attrs)``:
    :func:`summary_dataset` makes the Dataset of it, :func:`bumpsim.result.write_fields`
    writes the same file without xarray (``bumpsim batch``: no xarray or pandas import)."""
    from ..result import history_line, versions

    n = len(records)
    data = {}
    coords = {"case": ("run", np.array([r["case"] for r in records], dtype=object),
                       {"long_name": PARAMETER_ATTRS["case"][1]})}
    for name, _ in PARAMETERS:
        vals = [r["params"][name] for r in records]
        units, long_name = PARAMETER_ATTRS[name]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            arr = np.array(vals, dtype=np.float64 if any(isinstance(v, float) for v in vals)
                           else np.int64)
        else:
            arr = np.array(["" if v is None else str(v) for v in vals], dtype=object)
        at = {"long_name": long_name}
        if units:
            at["units"] = units
        coords[name] = ("run", arr, at)
    for name, (units, long_name) in METRICS.items():
        vals = np.array([r["scalars"][name] for r in records], dtype=np.float64)
        at = {"units": units, "long_name": long_name}
        if name in ("status", "regime"):
            flags = STATUS_FLAGS if name == "status" else REGIME_FLAGS
            vals = vals.astype(np.int8)
            at.update(flag_values=np.array(list(flags.values()), dtype=np.int8),
                      flag_meanings=" ".join(flags))
        elif name in ("rest_trough", "start_disc", "discs_passed", "n_collisions", "n_impacts",
                      "steps", "v_bar_pitches"):
            vals = vals.astype(np.int64)
        if name in ("dE_k", "E_dissipated_k"):
            at["collision_index"] = collision_index
        data[name] = ("run", vals, at)
    for name, (dim, units, long_name) in RAGGED.items():
        lists = [np.asarray(r["ragged"][name]) for r in records]
        width = max((len(v) for v in lists), default=0)
        arr = np.full((n, width), np.nan)
        for i, v in enumerate(lists):
            arr[i, :len(v)] = v
        if name == "first_impacts":
            arr[arr < 0] = np.nan
        data[name] = (("run", dim), arr, {"units": units, "long_name": long_name,
                                          "comment": "NaN-padded per-run list"})
    data["row_size_collision"] = ("run", np.array([len(r["ragged"]["collision_S"])
                                                   for r in records], dtype=np.int64),
                                  {"units": "1", "long_name": "number of valid collision entries"})
    data["row_size_base_disc"] = ("run", np.array([len(r["ragged"]["base_r"]) for r in records],
                                                  dtype=np.int64),
                                  {"units": "1", "long_name": "number of valid base_disc entries"})
    attrs = {"Conventions": "CF-1.8", "title": "bumpsim sweep summary",
             "history": history_line(f"summary of {n} runs"),
             "bumpsim_summary": 1, "collision_index": collision_index,
             "references": "Wang et al., Granular Matter 21(2), 2019"}
    attrs.update(versions())
    return data, coords, attrs


def _pad(ds: xr.Dataset, dim: str, size: int) -> xr.Dataset:
    have = ds.sizes.get(dim, 0)
    if have >= size:
        return ds
    return ds.pad({dim: (0, size - have)}, constant_values=np.nan)


def concat_summaries(parts: list[xr.Dataset]) -> xr.Dataset:
    """Concatenate summaries along ``run``, padding their ragged dimensions to a common width."""
    import xarray as xr

    for dim in ("collision", "base_disc", "gap", "first_disc", "pitch"):
        width = max(p.sizes.get(dim, 0) for p in parts)
        parts = [_pad(p, dim, width) for p in parts]
    out = xr.concat(parts, dim="run", data_vars="all", coords="different", compat="equals",
                    combine_attrs="override")
    for name in METRICS:  # pad() turned ints into floats on the padded parts only; restore
        if name in parts[0] and parts[0][name].dtype.kind in "iu":
            out[name] = out[name].astype(parts[0][name].dtype)
    return out


def summarize(paths, collision_index: int = 15, show_progress=True) -> xr.Dataset:
    """One summary from run files (``bumpsim run`` results) and/or summary files (``bumpsim
    batch`` / ``summarize`` outputs), concatenated along ``run`` in the given order."""
    from ..result import open_shared

    seen = {}
    for p in paths:       # the same file twice would count its runs twice
        key = os.path.realpath(p)
        if key in seen:
            raise ValueError(f"summarize: {p} is given twice (also as {seen[key]})")
        seen[key] = p
    parts, records = [], []

    def flush():
        if records:
            parts.append(summary_dataset(list(records), collision_index))
            records.clear()

    it = progress(paths, desc="summarize") if show_progress else paths
    for p in it:
        ds = open_shared(p)   # read once per process (a gather job's figures read it too)
        if ds.attrs.get("bumpsim_summary"):
            flush()
            parts.append(with_batch(ds, Path(p).stem))
        else:
            records.append(run_record(ds, Path(p).stem, collision_index))
    flush()
    if not parts:
        raise ValueError("summarize: no input files")
    parts = [with_batch(p, "") for p in parts]
    # one part may be an input file's shared Dataset itself: a shallow copy is the caller's
    return parts[0].copy() if len(parts) == 1 else concat_summaries(parts)


def with_batch(ds: xr.Dataset, name: str) -> xr.Dataset:
    """The summary with a ``batch`` coordinate along ``run`` (the batch file each run came
    from; kept where it is already there), so parts of one experiment stay apart."""
    if "batch" in ds.coords:
        return ds
    return ds.assign_coords(batch=("run", np.full(ds.sizes["run"], name, dtype=object),
                                   {"long_name": PARAMETER_ATTRS["batch"][1]}))
