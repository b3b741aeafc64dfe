"""result.open_result reads a file with netCDF4 and builds the Dataset itself
(result._read_dataset): it must be the Dataset xarray's ``open_dataset(decode_times=False)
.load()`` gives — variables in the same order, the same coordinates and indexes, dtypes
(fixed-width strings, int8 flags, int32), raw values, attributes with their types and the
encodings (write_netcdf reuses ``coordinates`` when a Dataset read is written again) — for
run results, summaries and batch files; files with an encoding it does not decode go through
xarray."""
import numpy as np
import pytest
import xarray as xr

import bumpsim
from bumpsim.experiments.summary import summarize, summary_fields
from bumpsim.experiments.metrics import run_record
from bumpsim.result import (RunFields, _read_dataset, open_result, result_fields, write_fields,
                            write_netcdf, write_result)
from bumpsim.solvers import simulate


def _xarray(path):
    with xr.open_dataset(path, engine="netcdf4", decode_times=False) as ds:
        return ds.load()


def assert_same_dataset(a, b):
    xr.testing.assert_identical(a, b)
    assert list(a.variables) == list(b.variables)
    assert list(a.coords) == list(b.coords) and list(a.data_vars) == list(b.data_vars)
    assert list(a.indexes) == list(b.indexes)
    assert list(a.attrs) == list(b.attrs)
    for k in a.attrs:
        assert type(a.attrs[k]) is type(b.attrs[k]), k
    for k in a.variables:
        va, vb = a.variables[k], b.variables[k]
        assert type(va) is type(vb) and va.dtype == vb.dtype and va.dims == vb.dims, k
        if va.dtype.kind in "OU":
            assert va.values.tolist() == vb.values.tolist(), k
        else:
            assert va.values.tobytes() == vb.values.tobytes(), k
        assert list(va.attrs) == list(vb.attrs), k
        for q in va.attrs:
            assert type(va.attrs[q]) is type(vb.attrs[q]), (k, q)
            assert np.array_equal(va.attrs[q], vb.attrs[q]), (k, q)
        assert list(va.encoding) == list(vb.encoding), (k, va.encoding, vb.encoding)
        for q, x in va.encoding.items():   # _FillValue: NaN
            y = vb.encoding[q]
            assert type(x) is type(y) and (x == y or x != x and y != y), (k, q, x, y)
    assert a.encoding == b.encoding


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("read")
    out = {}
    for name, over in {"dem": {"solver": {"t_max": 1.0}},
                       "event": {"solver": {"method": "event"}},
                       "no_collision": {"start": {"vx": -0.5}, "solver": {"t_max": 0.01}}
                       }.items():
        scene = bumpsim.load_scene(over)
        traj = simulate(scene)
        out[name] = write_result(scene, traj, d / f"{name}.nc")
        if name == "dem":
            fields = result_fields(scene, traj)
    # a batch file (write_fields of summary_fields: strings, int8 flags, int32, NaN padding)
    recs = [run_record(RunFields(fields), f"case{i}", 15) for i in range(2)]
    out["batch"] = write_fields(summary_fields(recs), d / "batch.nc")
    batch2 = write_fields(summary_fields(recs), d / "batch2.nc")     # (summarize refuses a
                                                                    # file given twice)
    # a summary of runs and of a batch (write_netcdf: the batch coordinate, concatenation)
    out["summary_runs"] = write_netcdf(summarize([out["dem"], out["event"]],
                                                 show_progress=False), d / "sum_runs.nc")
    out["summary_batches"] = write_netcdf(summarize([out["batch"], batch2],
                                                    show_progress=False), d / "sum_b.nc")
    return out


@pytest.mark.parametrize("name", ["dem", "event", "no_collision", "batch", "summary_runs",
                                  "summary_batches"])
def test_read_equals_xarray(files, name):
    ds = _read_dataset(files[name])
    assert ds is not None
    assert_same_dataset(_xarray(files[name]), ds)
    assert_same_dataset(_xarray(files[name]), open_result(files[name]))


def test_summary_of_read_files_written_alike(files, tmp_path):
    """A summary of files read the new way is written as the one of xarray-read files."""
    from conftest import assert_same_netcdf
    from bumpsim.experiments import summary

    a = write_netcdf(summarize([files["summary_batches"], files["batch"]], show_progress=False),
                     tmp_path / "a.nc")
    parts = [summary.with_batch(_xarray(p), p.stem) for p in (files["summary_batches"],
                                                              files["batch"])]
    b = write_netcdf(summary.concat_summaries(parts), tmp_path / "b.nc")
    assert_same_netcdf(a, b)


def test_other_encodings_go_through_xarray(tmp_path):
    """Packed values and non-NaN fill values are left to xarray (which masks and scales)."""
    ds = xr.Dataset({"a": ("t", np.array([1.0, 2.0, -1.0])),
                     "b": ("t", np.array([1, 2, 3], dtype=np.int32))})
    p = tmp_path / "packed.nc"
    ds.to_netcdf(p, encoding={"a": {"scale_factor": 0.5, "dtype": "int16", "_FillValue": -9},
                              "b": {"_FillValue": 2}})
    assert _read_dataset(p) is None
    assert_same_dataset(_xarray(p), open_result(p))
    assert np.isnan(open_result(p)["b"].values[1])
