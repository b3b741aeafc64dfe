"""Per-run metrics of bumpsim.experiments (collision angles, first-disc impact counts)."""
import numpy as np
import pytest

from bumpsim import experiments as ex


@pytest.fixture(scope="module")
def event_run():
    """The validation scene, event solver (fast; forward travel, 19 primary collisions)."""
    from bumpsim.api import run
    from bumpsim.scene import load_scene

    return run(load_scene(None, ["solver.method=event"]))


def test_head_on_angle_follows_the_direction_of_motion():
    a = np.array([0.7, 0.45, 0.55, 0.3]) * np.pi
    vx = np.array([0.5, 0.5, -0.5, -0.5])
    # moving right: gamma^c as measured (a landing beyond a crest stays < pi/2, not head-on);
    # moving left: mirrored, pi - gamma^c
    np.testing.assert_allclose(ex.head_on_angle(a, vx), np.array([0.7, 0.45, 0.45, 0.7]) * np.pi)
    # without velocities: the angle decides (the old behaviour)
    np.testing.assert_allclose(ex.head_on_angle(a), np.array([0.7, 0.55, 0.55, 0.7]) * np.pi)


def test_mean_collision_angle_does_not_mirror_a_forward_glancing_landing(event_run):
    ds = event_run.copy(deep=True)
    ang = ds["collision_angle"].values.copy()
    assert (ds["collision_vx_before"].values > 0).all() and (ang > 0.5 * np.pi).all()
    ang[3] = 0.45 * np.pi   # body moving right first touches disc 5 just beyond its top
    ds["collision_angle"].values[:] = ang
    m, _ = ex.run_metrics(ds)
    assert m["mean_collision_angle"] == pytest.approx(ang.mean())


def test_first_impacts_counted_in_the_direction_of_the_start(event_run):
    """The first discs are those met first (direction of v0), not those on the side where the
    body ends up: a body thrown back behind its start disc still met discs 2, 3, 4 first."""
    _, ragged = ex.run_metrics(event_run)
    first = ragged["first_impacts"]
    assert (first >= 1).all()
    ds = event_run.copy(deep=True)
    ds.attrs["S_stop"] = -0.05   # the same impacts, but an end behind the start
    _, ragged2 = ex.run_metrics(ds)
    np.testing.assert_array_equal(ragged2["first_impacts"], first)


def test_per_disc_loss_is_booked_at_the_disc_hit(event_run):
    """Eq. 39 per base disc (issue 14.3, Fig. 9): the losses add up to E_m(first contact) −
    E_m(end), the first disc hit is included, and on the rigid model at β = 0.9 (e ≈ 0.0015, no
    bounce) each disc's loss is its own primary impact's (booked one disc late it would not be:
    the loss falls along S)."""
    from bumpsim.api import run
    from bumpsim.scene import load_scene

    ds = run(load_scene(None, ["solver.method=event", "contact.damping=0.9"]))
    e_m = ds["collision_E_m"].values
    e_end = float(ds["E_t"].values[-1] - ds["E_beta"].values[-1])
    de = ex.per_disc_loss(e_m, e_end)
    assert len(de) == len(e_m) == 19
    assert de.sum() == pytest.approx(e_m[0] - e_end, rel=1e-12)
    np.testing.assert_allclose(de[:-1], ds["collision_dE"].values[:-1], rtol=1e-3)
    assert np.all(np.diff(de[:-1]) < 0)        # the loss falls with the distance
    # NaN padding of a summary row is ignored
    assert np.array_equal(ex.per_disc_loss(np.append(e_m, np.nan), e_end), de)


def test_fig9_rows_from_an_energy_loss_summary(tmp_path):
    from bumpsim.result import write_netcdf

    summ = ex.run_batch(None, ["solver.method=event", "start.vx=0.5"],
                        [("contact.damping", [0.1, 0.9])], show_progress=False)
    write_netcdf(summ, tmp_path / "el.nc")
    rows = {r.id: r for r in ex.compare({"energy_loss": tmp_path / "el.nc"})}
    assert rows["energy_loss_per_disc_falls"].passed
    share09 = float(rows["energy_loss_primary_share_beta0.9"].ours)
    share01 = float(rows["energy_loss_primary_share_beta0.1"].ours)
    assert share09 > 0.99 and share01 < share09     # rigid e(0.9) ~ 0.0015: no bounces


@pytest.mark.parametrize("overrides,sweeps", [
    # DEM and event on a slope (regime, v_bar, the event solver's fixed point), level
    (["solver.t_max=8.0", "contact.damping=0.9", "surface.count=120",
      "solver.restitution=matched", "contact.damping_mass=body"],
     [("solver.method", ["dem", "event"]), ("surface.slope", [0.0, 2.0])]),
    # mixed rows (ragged surfaces, L_r, the k-th collision), one with friction (E_mu, shares)
    (["surface.kind=mixed", "surface.count=60", "start.disc=21",
      "start.disc_policy=next_on_envelope", "contact.damping=0.9", "solver.t_max=2.0"],
     [("contact.friction", [0.0, 0.3]), ("surface.sample", [0, 1])]),
], ids=["slope", "mixed_friction"])
def test_batch_summary_is_the_summary_of_its_run_files(tmp_path, overrides, sweeps):
    """bumpsim batch computes its runs' metrics from the run's fields (no Dataset, no file):
    its summary is bitwise the summary of the run files it writes (`--runs-dir`), every
    variable, coordinate, dtype and attribute but the time stamp."""
    import xarray as xr

    batch = ex.run_batch(None, overrides, sweeps, runs_dir=tmp_path, collision_index=3,
                         show_progress=False)
    files = [tmp_path / f"{ex.case_name(c)}.nc" for c in ex.expand_sweeps(sweeps)]
    assert all(f.is_file() for f in files)
    again = ex.summarize(files, collision_index=3, show_progress=False).drop_vars("batch")
    assert (again["regime"] == 2).any() or (again["mu_share"] > 0).any()   # steady / friction
    for ds in (batch, again):
        del ds.attrs["history"]
    xr.testing.assert_identical(batch, again)
    for name in batch.variables:
        assert batch[name].dtype == again[name].dtype, name


@pytest.mark.parametrize("overrides,sweeps", [
    # DEM and event on a slope: regime flags, strings, ints, the event solver's fixed point
    (["solver.t_max=4.0", "contact.damping=0.9", "surface.count=120",
      "solver.restitution=matched", "contact.damping_mass=body"],
     [("solver.method", ["dem", "event"]), ("surface.slope", [0.0, 2.0])]),
    # mixed rows: ragged surfaces and collision lists of different lengths, friction
    (["surface.kind=mixed", "surface.count=60", "start.disc=21",
      "start.disc_policy=next_on_envelope", "contact.damping=0.9", "solver.t_max=2.0"],
     [("contact.friction", [0.0, 0.3]), ("surface.sample", [0, 1])]),
], ids=["slope", "mixed_friction"])
def test_batch_file_without_xarray_is_the_xarray_file(tmp_path, overrides, sweeps):
    """`bumpsim batch` writes its summary with netCDF4 alone (result.write_fields): the file
    write_netcdf writes for the summary Dataset of the same fields (dimensions, variables,
    dtypes, fill values, compression, attributes, `coordinates`), read back identical."""
    import xarray as xr

    from bumpsim.result import fields_dataset, open_result, write_fields, write_netcdf
    from conftest import assert_same_netcdf

    fields = ex.batch_fields(None, overrides, sweeps, collision_index=3, show_progress=False)
    direct, via = tmp_path / "direct.nc", tmp_path / "xarray.nc"
    write_fields(fields, direct)
    write_netcdf(fields_dataset(fields), via)
    assert_same_netcdf(direct, via)
    a, b = open_result(direct), open_result(via)
    assert "case" in a.coords and "method" in a.coords and a["case"].dtype.kind in "OU"
    xr.testing.assert_identical(a, b)


def test_batch_command_imports_no_xarray(tmp_path):
    """`bumpsim batch` (the workflow's batch jobs) runs without importing xarray or pandas."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    out = tmp_path / "b.nc"
    code = ("import sys; from bumpsim.cli import main; "
            f"rc = main(['batch', '-q', '-o', {str(out)!r}, '--set', 'solver.t_max=0.3', "
            "'--sweep', 'start.vx=0.3,0.5']); "
            "heavy = sorted(m for m in ('xarray', 'pandas', 'matplotlib', 'rerun') "
            "if m in sys.modules); print(rc, heavy)")
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       check=True)
    assert r.stdout.split() == ["0", "[]"], r.stdout + r.stderr
    s = ex.summarize([out], show_progress=False)
    assert list(s["v0"].values) == [0.3, 0.5] and s["case"].values[0] == "vx~0.3"


@pytest.mark.parametrize("n", [1, 2, 5, 80, 200])
def test_trough_xs_is_trough_x_of_every_disc(n):
    """metrics.trough_xs (many discs at once, used by run_metrics) is bitwise trough_x."""
    from bumpsim.scene import load_scene

    sc = load_scene({"surface": {"kind": "mixed", "count": max(n, 2), "seed": 7, "sample": 3,
                                 "radius_mean": 0.04, "radius_sd": 0.015, "gap_mean": 0.02,
                                 "gap_sd": 0.01},
                    "start": {"disc_policy": "next_on_envelope"}})
    base_x, base_r = sc.base_x[:n], sc.base_r[:n]
    js = np.concatenate([np.arange(n), np.arange(n)])
    side = np.arange(2 * n) < n
    got = ex.metrics.trough_xs(base_x, base_r, 0.3, js, side)
    assert got.shape == (2 * n,)
    for j, left, x in zip(js, side, got):
        assert x == ex.trough_x(base_x, base_r, 0.3, int(j), bool(left)), (j, left)
    assert ex.metrics.trough_xs(base_x, base_r, 0.3, [], []).shape == (0,)


def test_surface_statistics_remembered_per_row():
    """surfaces.statistics / uncovered_span remember their value per row: the same numbers
    as the computation itself, a new row is computed anew."""
    from bumpsim import surfaces
    from bumpsim.scene import load_scene

    for sample in (0, 1):
        sc = load_scene({"surface": {"kind": "mixed", "count": 60, "seed": 3, "sample": sample},
                         "start": {"disc_policy": "next_on_envelope"}})
        for _ in range(2):
            assert (surfaces.statistics(sc.base_x, sc.base_r)
                    == surfaces.statistics.uncached(sc.base_x, sc.base_r))
            assert (surfaces.uncovered_span(sc.base_x, sc.base_r, 0.3)
                    == surfaces.uncovered_span.uncached(sc.base_x, sc.base_r, 0.3))
    assert (surfaces.uncovered_span([0.0, 1.0], [0.05, 0.05], 0.1) == 0
            and surfaces.statistics([0.0, 0.1], [0.05, 0.05])[0] > 0)
