"""Rerun recordings (bumpsim.record, `bumpsim record`): entities, frame counts, values read back
without a GUI, several cases in one recording, clump sub-discs, CLI exit codes, atomic files."""
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from rerun.chunk import RrdReader

import bumpsim
from bumpsim.cli import main
from bumpsim.record import (ENERGIES, SERIES, TIMELINE, default_force_scale, frame_indices,
                            record)
from bumpsim.result import time_seconds, write_netcdf

RERUN = Path(sys.executable).parent / "rerun"


def read_rrd(path):
    """{entity: {"static": {component: first row}, "t": seconds, component: [rows]}} of the
    recording store of an .rrd file, time-varying rows sorted by sim_time."""
    out = {}
    for chunk in RrdReader(str(path)).store().stream().to_chunks():
        ent = out.setdefault(chunk.entity_path, {"static": {}, "t": [], "rows": {}})
        rb = chunk.to_record_batch()
        cols = [c for c in rb.schema.names if c not in ("rerun.controls.RowId", TIMELINE)]
        if chunk.is_static:
            for c in cols:
                ent["static"][c] = rb.column(c).to_pylist()[-1]
            continue
        t = rb.column(TIMELINE).to_numpy().astype("timedelta64[ns]").astype(np.int64) / 1e9
        ent["t"].append(t)
        for c in cols:
            ent["rows"].setdefault(c, []).append(rb.column(c).to_pylist())
    for ent in out.values():
        if ent["t"]:
            t = np.concatenate(ent["t"])
            order = np.argsort(t, kind="stable")
            ent["t"] = t[order]
            for c, parts in ent["rows"].items():
                rows = [r for p in parts for r in p]
                ent[c] = [rows[i] for i in order]
        else:
            ent["t"] = np.zeros(0)
        del ent["rows"]
    return out


def synthetic(n=400, dt=1e-3, clump=False, x0=0.05, count=30, base_r=0.05):
    """A Dataset with the result contract's names (SPEC §8.2), no simulation."""
    t = np.arange(n) * dt
    x = x0 + 0.5 * t
    y = 0.35 + 0.01 * np.sin(20 * t)
    theta = 2.0 * t if clump else np.zeros(n)
    time_vars = {"x": x, "y": y, "vx": np.full(n, 0.5), "vy": 0.2 * np.cos(20 * t),
                 "omega": np.gradient(theta, t), "theta": theta, "E_k": 70 - t, "E_s": 0 * t,
                 "U": -t, "E_beta": 2 * t, "E_t": np.full(n, 70.0),
                 "contact_force_x": -100 + 0 * t, "contact_force_y": 5500 + 100 * np.sin(t)}
    data = {k: ("time", v) for k, v in time_vars.items()}
    r = np.full(count, base_r)
    data["base_x"] = ("base_disc", r[0] + 2 * r[0] * np.arange(count))
    data["base_r"] = ("base_disc", r)
    if clump:
        data["body_disc_dx"] = ("body_disc", [0.0, 0.2, -0.1])
        data["body_disc_dy"] = ("body_disc", [0.0, 0.0, 0.15])
        data["body_disc_r"] = ("body_disc", [0.2, 0.1, 0.08])
    return xr.Dataset(data, coords={"time": ("time", t)},
                      attrs={"body_radius": 0.3, "body_mass": 565.0, "gravity": 9.81,
                             "method": "dem", "status": "t_max", "S_stop": float(x[-1] - x0)})


@pytest.fixture(scope="module")
def real():
    """A small real DEM run (30 base discs, 0.5 s)."""
    return bumpsim.run({"surface": {"count": 30}, "solver": {"t_max": 0.5}})


def no_temp_files(folder):
    return not [f for f in os.listdir(folder) if f.endswith(".tmp")]


def test_frame_indices():
    t = np.arange(2001) * 1e-3                       # 0 .. 2 s at 1 kHz
    idx = frame_indices(t, 60.0)
    assert len(idx) == 121 and idx[0] == 0 and idx[-1] == 2000
    assert np.all(np.diff(t[idx]) > 1 / 60 - 1.01e-3)
    assert len(frame_indices(t, None)) == len(frame_indices(t, np.inf)) == 2001
    assert len(frame_indices(t, 1000.0)) == 2001
    # the final state shares its time with the last regular sample: it replaces it
    t2 = np.r_[t[:1001], t[1000]]
    idx2 = frame_indices(t2, 10.0)
    assert idx2[-1] == len(t2) - 1 and len(idx2) == 11


def test_real_recording(real, tmp_path):
    out = record(real, tmp_path / "case.rrd", fps=60)
    assert out == tmp_path / "case.rrd" and out.stat().st_size > 0
    assert oct(out.stat().st_mode & 0o777) == "0o644" and no_temp_files(tmp_path)
    rec = read_rrd(out)
    for ent in ("/world", "/world/substrate", "/world/dem/body", "/world/dem/spoke",
                "/world/dem/force", "/world/dem/path", "/description"):
        assert ent in rec, ent
    for q, _, _ in SERIES:
        assert (f"/plots/{q}/dem" in rec) == (q in real.variables), q   # E_mu: friction only
    assert RrdReader(str(out)).blueprints(), "default blueprint missing"

    # substrate: static, at (base_x, 0) with radius base_r
    sub = rec["/world/substrate"]["static"]
    np.testing.assert_allclose(np.array(sub["Points2D:positions"])[:, 0], real["base_x"],
                               rtol=1e-6)
    np.testing.assert_array_equal(np.array(sub["Points2D:positions"])[:, 1], 0.0)
    np.testing.assert_allclose(sub["Points2D:radii"], real["base_r"], rtol=1e-6)

    # body: decimated frames on sim_time; last position = the NetCDF's last (x, y)
    t = real["time"].values
    idx = frame_indices(t, 60)
    body = rec["/world/dem/body"]
    assert len(body["t"]) == len(idx) < len(t)
    np.testing.assert_allclose(body["t"], t[idx], atol=1e-9)
    pos = np.array([p[0] for p in body["Points2D:positions"]])
    np.testing.assert_allclose(pos[-1], [real["x"].values[-1], real["y"].values[-1]],
                               rtol=1e-6)
    np.testing.assert_allclose(pos[:, 0], real["x"].values[idx], rtol=1e-6)
    np.testing.assert_allclose(body["static"]["Points2D:radii"], [0.3], rtol=1e-6)

    # force arrow from the centre, scaled by the stated scale (m per N)
    force = rec["/world/dem/force"]
    scale = force["static"]["force_scale_m_per_N"]
    scale = scale[0] if isinstance(scale, list) else scale
    assert scale == pytest.approx(default_force_scale({"dem": real}))
    assert scale == pytest.approx(0.3 / (real.attrs["body_mass"] * real.attrs["gravity"]))
    vec = np.array([v[0] for v in force["Arrows2D:vectors"]])
    np.testing.assert_allclose(vec[-1], scale * np.array([real["contact_force_x"].values[-1],
                                                          real["contact_force_y"].values[-1]]),
                               rtol=1e-5, atol=1e-7)
    # time series: same frames, values as in the Dataset
    vx = rec["/plots/vx/dem"]
    assert len(vx["t"]) == len(idx)
    np.testing.assert_allclose(np.ravel(vx["Scalars:scalars"]), real["vx"].values[idx])
    assert "Scalars:scalars" in rec["/plots/E_t/dem"]


def test_rerun_cli_verifies(real, tmp_path):
    out = record(real, tmp_path / "v.rrd", fps=30)
    env = {**os.environ, "CI": "true"}
    res = subprocess.run([str(RERUN), "rrd", "verify", str(out)], capture_output=True,
                         text=True, env=env, timeout=60)
    assert res.returncode == 0, res.stderr


def test_several_cases_and_clump(tmp_path):
    dem, event = synthetic(), synthetic(clump=True, n=300)
    other = synthetic(count=20, base_r=0.04)
    out = record({"dem": dem, "event": event, "other surface": other}, tmp_path / "m.rrd",
                 fps=100)
    rec = read_rrd(out)
    for case in ("dem", "event", "other_surface"):
        assert f"/world/{case}/body" in rec and f"/plots/vx/{case}" in rec
        assert f"/world/{case}/outline" in rec
        assert f"/plots/E_k/{case}" in rec
    # one shared substrate; only the case on a different surface gets its own
    assert "/world/substrate" in rec and "/world/other_surface/substrate" in rec
    assert "/world/dem/substrate" not in rec and "/world/event/substrate" not in rec
    # distinguishable colours, series named by case
    colors = {c: rec[f"/world/{c}/body"]["static"]["Points2D:colors"][0]
              for c in ("dem", "event", "other_surface")}
    assert len(set(colors.values())) == 3
    assert rec["/plots/vx/event"]["static"]["SeriesLines:names"] == ["event"]
    assert len(rec["/world/event/body"]["t"]) == len(frame_indices(event["time"].values, 100))

    # clump: every sub-disc rotated by theta about the centre
    body = rec["/world/event/body"]
    last = np.array(body["Points2D:positions"][-1])
    assert last.shape == (3, 2)
    th = event["theta"].values[-1]
    c, s = np.cos(th), np.sin(th)
    dx, dy = event["body_disc_dx"].values, event["body_disc_dy"].values
    want = np.c_[event["x"].values[-1] + c * dx - s * dy, event["y"].values[-1] + s * dx + c * dy]
    np.testing.assert_allclose(last, want, rtol=1e-6)
    np.testing.assert_allclose(body["static"]["Points2D:radii"], [0.2, 0.1, 0.08], rtol=1e-6)
    outline = rec["/world/event/outline"]
    np.testing.assert_allclose(np.array(outline["Ellipses2D:centers"][-1]), want, rtol=1e-6)
    spoke = np.array(rec["/world/event/spoke"]["LineStrips2D:strips"][-1][0])
    ext = np.max(np.hypot(dx, dy) + event["body_disc_r"].values)
    np.testing.assert_allclose(spoke[1] - spoke[0], ext * np.array([c, s]), rtol=1e-5)


def test_every_sample_and_plot_rate(tmp_path):
    ds = synthetic(n=500)
    rec = read_rrd(record(ds, tmp_path / "a.rrd", fps=None, plot_fps=50))
    assert len(rec["/world/dem/body"]["t"]) == 500
    assert len(rec["/plots/vx/dem"]["t"]) == len(frame_indices(ds["time"].values, 50))


def test_large_recording_is_fast(tmp_path):
    ds = synthetic(n=100_000, dt=1e-4)
    t0 = time.perf_counter()
    out = record(ds, tmp_path / "big.rrd", fps=None)
    assert time.perf_counter() - t0 < 20.0
    n = sum(c.num_rows for c in RrdReader(str(out)).store().stream().to_chunks()
            if c.entity_path == "/world/dem/body" and not c.is_static)
    assert n == 100_000


@pytest.mark.parametrize("bad, msg", [
    ({}, "non-empty"),
    ({"a": synthetic().drop_vars("x")}, "missing x"),
    ({"a": synthetic().drop_vars(["base_x", "base_r"])}, "missing base_x"),
    ({"a": xr.Dataset({"x": ("time", [1.0])})}, "not a bumpsim result"),
    ({"a": "not a dataset"}, "not an xarray.Dataset"),
])
def test_bad_input_leaves_no_file(tmp_path, bad, msg):
    out = tmp_path / "bad.rrd"
    with pytest.raises(ValueError, match=msg):
        record(bad, out)
    assert not out.exists() and no_temp_files(tmp_path)


def test_bad_rate(tmp_path):
    with pytest.raises(ValueError, match="fps"):
        record(synthetic(), tmp_path / "x.rrd", fps=0)
    assert not list(tmp_path.iterdir())


def test_failure_midway_is_atomic(tmp_path, monkeypatch):
    import bumpsim.record as rec_mod

    out = tmp_path / "keep.rrd"
    out.write_bytes(b"old")

    def boom(*a, **k):
        raise RuntimeError("interrupted")

    monkeypatch.setattr(rec_mod, "_send_case", boom)
    with pytest.raises(RuntimeError):
        record(synthetic(), out)
    assert out.read_bytes() == b"old" and no_temp_files(tmp_path)


def test_cli_record(real, tmp_path, capsys):
    a, b = tmp_path / "dem.nc", tmp_path / "other.nc"
    write_netcdf(real, a)
    write_netcdf(real, b)
    out = tmp_path / "case.rrd"
    assert main(["record", str(a), str(b), "-o", str(out), "--fps", "30"]) == 0
    assert "case.rrd" in capsys.readouterr().out
    rec = read_rrd(out)
    assert "/world/dem/body" in rec and "/world/other/body" in rec
    assert rec["/plots/vx/other"]["static"]["SeriesLines:names"] == ["other"]
    assert len(rec["/world/dem/body"]["t"]) == len(frame_indices(real["time"].values, 30))
    # --fps 0: every sample
    assert main(["record", str(a), "-o", str(out), "--fps", "0", "-q"]) == 0
    assert len(read_rrd(out)["/world/dem/body"]["t"]) == real.sizes["time"]


def test_cli_bad_input(real, tmp_path, capsys):
    out = tmp_path / "x.rrd"
    notnc = tmp_path / "notnc.nc"
    notnc.write_text("hello")
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("z", [1.0, 2.0])}).to_netcdf(foreign, engine="netcdf4")
    good = tmp_path / "good.nc"
    write_netcdf(real, good)
    cases = [([str(tmp_path / "missing.nc")], "no such file"),
             ([str(notnc)], "not a NetCDF file"),
             ([str(good), str(foreign)], "not a bumpsim result"),
             ([str(good), "--fps", "-1"], "fps")]
    for args, msg in cases:
        assert main(["record", *args, "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, err
        assert not out.exists() and no_temp_files(tmp_path)


def test_cli_entry_point_exit_code(tmp_path):
    out = tmp_path / "x.rrd"
    res = subprocess.run([sys.executable, "-m", "bumpsim.cli", "record",
                          str(tmp_path / "missing.nc"), "-o", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "no such file" in res.stderr
    assert not out.exists()


def test_energy_names_single_case(tmp_path):
    rec = read_rrd(record(synthetic(n=50), tmp_path / "e.rrd"))
    names = {q: rec[f"/plots/{q}/dem"]["static"]["SeriesLines:names"][0] for q in ENERGIES
             if f"/plots/{q}/dem" in rec}
    assert names["E_beta"] == "E_β" and len(set(names.values())) == 5
    assert "/plots/E_mu/dem" not in rec          # frictionless: no slip-work series


def test_friction_recording_shows_the_spin(tmp_path):
    """A disc with friction rolls: the spoke turns with θ (clockwise rolling to +x) and the
    slip work and shear spring energies are plotted (SPEC §9.2)."""
    ds = bumpsim.run({"surface": {"count": 30}, "contact": {"friction": 0.5},
                      "solver": {"t_max": 0.5}})
    rec = read_rrd(record(ds, tmp_path / "f.rrd", fps=50))
    assert "/plots/E_mu/dem" in rec and "/plots/E_shear/dem" in rec
    strips = rec["/world/dem/spoke"]["LineStrips2D:strips"]
    angles = [np.arctan2(*(np.array(st[0][1]) - np.array(st[0][0]))[::-1]) for st in strips]
    t = time_seconds(ds)
    th = ds["theta"].values[frame_indices(t, 50)]
    np.testing.assert_allclose(np.unwrap(angles), th, atol=1e-5)
    assert th[-1] < -0.5                         # turned clockwise by more than 0.5 rad
