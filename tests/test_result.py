"""Result files: the xarray-free writer of ``bumpsim run`` (result.write_result) writes the file
that write_netcdf(to_dataset(...)) writes — same dimensions, variables, dtypes, values, fill
values, compression, chunking and attributes — for the DEM disc and body kernels, the rigid
solvers and a run without collisions; and the fast CLI does not import xarray."""
import os
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

import bumpsim
from bumpsim.result import open_result, to_dataset, write_netcdf, write_result
from bumpsim.solvers import simulate
from conftest import assert_same_netcdf

ROOT = Path(__file__).resolve().parents[1]

SCENES = {
    "dem": {"solver": {"t_max": 2.0}},
    "event": {"solver": {"method": "event"}},
    "paper": {"solver": {"method": "paper", "t_max": 1.0}},
    "clump": str(ROOT / "config" / "scenes" / "clumps" / "C1B2_restricted.yaml"),
    "no_collision": {"start": {"vx": -0.5}, "solver": {"t_max": 0.01}},
    "friction": {"contact": {"friction": 0.3}, "solver": {"t_max": 0.5}},
}


@pytest.mark.parametrize("name", list(SCENES))
def test_direct_writer_matches_xarray_writer(name, tmp_path):
    scene = bumpsim.load_scene(SCENES[name])
    traj = simulate(scene)
    direct, via = tmp_path / "direct.nc", tmp_path / "xarray.nc"
    write_result(scene, traj, direct)
    write_netcdf(to_dataset(scene, traj), via)
    assert_same_netcdf(direct, via)
    if name == "no_collision":
        assert open_result(direct).sizes["collision"] == 0
    da, db = open_result(direct), open_result(via)
    da.attrs.pop("history"), db.attrs.pop("history")
    assert da.identical(db)
    assert xr.open_dataset(direct).attrs["xarray_version"] == xr.__version__


def test_run_command_imports_no_xarray(tmp_path):
    """`bumpsim run` writes its result without importing xarray or pandas (start-up cost)."""
    out = tmp_path / "o.nc"
    code = ("import sys; from bumpsim.cli import main; "
            f"rc = main(['run', '-q', '-o', {str(out)!r}, '--set', 'solver.t_max=0.2']); "
            "heavy = sorted(m for m in ('xarray', 'pandas', 'matplotlib', 'rerun') "
            "if m in sys.modules); print(rc, heavy)")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       check=True)
    assert r.stdout.split() == ["0", "[]"], r.stdout + r.stderr
    assert open_result(out).attrs["status"] == "t_max"


def test_every_variable_at_the_one_zlib_level(tmp_path):
    """write_fields and the xarray path (_cf_encoding) compress every variable with
    result.COMPLEVEL and shuffle (the test above checks that their filters agree)."""
    import netCDF4

    from bumpsim import result

    scene = bumpsim.load_scene(SCENES["dem"])
    path = tmp_path / "r.nc"
    write_result(scene, simulate(scene), path)
    with netCDF4.Dataset(path) as nc:
        for name, v in nc.variables.items():
            f = v.filters()
            assert f["zlib"] and f["shuffle"] and f["complevel"] == result.COMPLEVEL, name
    enc = result._cf_encoding(to_dataset(scene, simulate(scene)))
    assert {e["complevel"] for e in enc.values()} == {result.COMPLEVEL}


def test_trajectory_columns_are_the_kernel_buffer_columns():
    """driver._trajectory copies the kernel's (rows, fields) buffers to one contiguous array
    per field in blocks of rows: bitwise the columns, over more rows than one block."""
    import numpy as np

    from bumpsim.solvers import driver, kernels, setup

    scene = bumpsim.load_scene({"solver": {"t_max": 1.0, "output_every": 1e-4}})
    a = driver.disc_arrays(scene)
    out = kernels.run_disc(*driver.disc_kernel_args(scene, a, setup.time_step(scene), scene.x0,
                                                    scene.y0, scene.vx0, scene.vy0))
    samples, n_s, colls, n_c = out[:4]
    assert n_s > 2 * 4096 and n_c > 0
    traj = driver._trajectory(scene, out, 0.0, setup.time_step(scene), 1.0, 10)
    for k, name in enumerate(driver.SAMPLE_FIELDS):
        col = traj.samples[name]
        assert col.flags.c_contiguous and col.dtype == np.float64
        assert np.array_equal(col, samples[:n_s, k]), name
    for k, name in enumerate(driver.DEM_COLLISION_FIELDS):
        assert np.array_equal(traj.collisions[name], colls[:n_c, k]), name
