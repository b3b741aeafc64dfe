"""Command line and NetCDF output: exit codes, messages, atomic files, the §8.2 contract."""
import os
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from bumpsim.cli import main
from bumpsim.result import open_result

SAMPLE_VARS = ["time", "x", "y", "vx", "vy", "omega", "theta", "E_k", "E_s", "U", "E_beta", "E_t"]
COLLISION_VARS = ["collision_t", "collision_x", "collision_disc", "collision_angle",
                  "collision_vx_before", "collision_vx_after", "collision_E_m", "collision_dE"]


def test_run_writes_contract(tmp_path, capsys):
    out = tmp_path / "r.nc"
    assert main(["run", "-o", str(out), "--set", "contact.damping=0.9"]) == 0
    assert "status=rest" in capsys.readouterr().out
    ds = open_result(out)
    for name in SAMPLE_VARS:
        assert name in ds.variables and ds[name].dims == ("time",)
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    for name in COLLISION_VARS:
        assert ds[name].dims == ("collision",) and ds[name].attrs["units"]
    for key in ("status", "S_stop", "rest_trough", "energy_residual", "steps", "wall_seconds",
                "scene", "bumpsim_version", "numba_version"):
        assert key in ds.attrs
    assert "damping: 0.9" in ds.attrs["scene"]
    assert ds.attrs["rest_trough"] == 19
    assert oct(os.stat(out).st_mode & 0o777) == "0o644"
    assert ds["x"].encoding.get("zlib") or ds["x"].encoding.get("compression") == "zlib"


def test_scene_file_roundtrip(tmp_path):
    """The resolved scene stored in a result reruns to the same numbers."""
    out1, out2, scene = tmp_path / "a.nc", tmp_path / "b.nc", tmp_path / "s.yaml"
    assert main(["run", "-q", "-o", str(out1), "--set", "contact.damping=0.3"]) == 0
    scene.write_text(open_result(out1).attrs["scene"])
    assert main(["run", "-q", str(scene), "-o", str(out2)]) == 0
    a, b = open_result(out1), open_result(out2)
    np.testing.assert_array_equal(a["x"].values, b["x"].values)


@pytest.mark.parametrize("args,message", [
    (["--set", "contact.damping=1.5"], "contact.damping = 1.5"),
    (["--set", "body.radius=-1"], "body.radius = -1"),
    (["--set", "solver.dt=0"], "solver.dt = 0"),
    (["--set", "surface.gap_ratio=-0.2"], "surface.gap_ratio = -0.2"),
    (["--set", "contact.dampng=0.2"], "unknown key contact.dampng"),
    (["--set", "start.vx=fast"], "start.vx = 'fast'"),
    (["--set", "nonsense"], "expected key=value"),
    (["missing.yaml"], "no such file"),
])
def test_bad_input_exit_2_one_line_no_file(tmp_path, capsys, args, message):
    out = tmp_path / "bad.nc"
    assert main(["run", *args, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists() and not list(tmp_path.iterdir())


def test_bad_yaml_file(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("contact: {damping: [\n")
    assert main(["run", str(f), "-o", str(tmp_path / "o.nc")]) == 2
    assert "not valid YAML" in capsys.readouterr().err


def test_console_script_and_help():
    r = subprocess.run([sys.executable, "-m", "bumpsim.cli", "--help"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and "run" in r.stdout


def test_time_step_above_stable_limit_warns_on_stderr(tmp_path):
    """An explicit solver.dt far above the stable limit does not resolve a single contact (here
    the body passes over all 200 discs in 40 steps, status off_substrate): the run is written,
    but stderr says why its numbers mean nothing, in one line naming the key and value."""
    out = tmp_path / "r.nc"
    r = subprocess.run([sys.executable, "-m", "bumpsim.cli", "run", "-q", "-o", str(out),
                        "--set", "solver.dt=1"], capture_output=True, text=True)
    assert r.returncode == 0 and out.exists()
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("bumpsim: warning: solver.dt = 1 exceeds the estimated stable")
    assert "stable limit" in open_result(out).attrs["notes"]
    ok = subprocess.run([sys.executable, "-m", "bumpsim.cli", "run", "-q", "-o", str(out),
                         "--set", "solver.dt=1e-5"], capture_output=True, text=True)
    assert ok.returncode == 0 and ok.stderr == ""


def test_interrupted_write_leaves_no_file(tmp_path, monkeypatch):
    from bumpsim import result

    ds = xr.Dataset({"x": ("time", np.zeros(3))})

    def boom(self, path, **kw):
        open(path, "wb").write(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(KeyboardInterrupt):
        result.write_netcdf(ds, tmp_path / "o.nc")
    assert list(tmp_path.iterdir()) == []


def test_restitution_command(capsys):
    assert main(["restitution", "0.5", "--law", "linear"]) == 0
    assert "e=0.1630" in capsys.readouterr().out
    assert main(["restitution", "--inverse", "0.5"]) == 0


def test_run_cases_equal_single_runs(tmp_path, capsys):
    """`run --cases`: several runs in one process give the files single runs give."""
    import json

    clump = os.path.join(os.path.dirname(__file__), "..", "config", "scenes", "clumps",
                         "C1B2_restricted.yaml")
    cases = {"beta~0.9": {"set": {"contact.damping": 0.9}},
             "clump": {"scene": clump, "set": {"solver.t_max": 0.5}}}
    assert main(["run", "-q", "--cases", json.dumps(cases), "--outdir", str(tmp_path / "d"),
                 "--set", "start.vx=0.4"]) == 0
    assert main(["run", "-q", "-o", str(tmp_path / "a.nc"), "--set", "start.vx=0.4",
                 "--set", "contact.damping=0.9"]) == 0
    assert main(["run", "-q", clump, "-o", str(tmp_path / "b.nc"), "--set", "start.vx=0.4",
                 "--set", "solver.t_max=0.5"]) == 0
    for case, single in (("beta~0.9", "a.nc"), ("clump", "b.nc")):
        x, y = open_result(tmp_path / "d" / f"{case}.nc"), open_result(tmp_path / single)
        assert x.attrs["scene"] == y.attrs["scene"]
        for name in SAMPLE_VARS + COLLISION_VARS:
            np.testing.assert_array_equal(x[name].values, y[name].values)


@pytest.mark.parametrize("cases,message", [
    ('{"a": {"set": {"contact.damping": 0.5}}, "b": {"set": {"contact.damping": 2}}}',
     "case b: contact.damping = 2"),
    ('{"a/b": {}}', "file-name-safe"),
    ('{"a": {"sett": {}}}', "expected a file-name-safe name"),
    ("[1, 2]", "no such file"),
])
def test_run_cases_bad_input_writes_nothing(tmp_path, capsys, cases, message):
    out = tmp_path / "d"
    assert main(["run", "--cases", cases, "--outdir", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_record_cases(tmp_path, capsys):
    a = tmp_path / "a.nc"
    assert main(["run", "-q", "-o", str(a), "--set", "solver.t_max=0.3"]) == 0
    cases = f'{{"one": ["{a}"], "two": ["{a}", "{a}"]}}'
    assert main(["record", "-q", "--cases", cases, "--outdir", str(tmp_path / "r")]) == 0
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == ["one.rrd", "two.rrd"]
    bad = f'{{"one": ["{a}"], "two": ["{tmp_path / "missing.nc"}"]}}'
    assert main(["record", "--cases", bad, "--outdir", str(tmp_path / "s")]) == 2
    assert "no such file" in capsys.readouterr().err and not (tmp_path / "s").exists()


@pytest.mark.parametrize("command", [["summarize", "{f}", "-o", "{out}"],
                                     ["figure", "validation", "{f}", "-o", "{out}"],
                                     ["compare", "--input", "validation={f}", "-o", "{out}",
                                      "--csv", "{out}.csv"]])
@pytest.mark.parametrize("content", ["missing", "not netcdf\n", ""])
def test_unreadable_input_is_one_error_line_no_output(tmp_path, capsys, command, content):
    """A missing, non-NetCDF or empty input file: exit 2, one `bumpsim: error:` line naming the
    file, no output written (was a netCDF4 traceback, exit 1, for summarize and figure)."""
    f = tmp_path / "in.nc"
    if content != "missing":
        f.write_text(content)
    out = tmp_path / "out.any"
    argv = [a.format(f=f, out=out) for a in command]
    assert main(argv) == 2
    errors = [ln for ln in capsys.readouterr().err.splitlines()       # (and tqdm's bar)
              if not ln.startswith("summarize:")]
    assert len(errors) == 1 and errors[0].startswith("bumpsim: error: ") and str(f) in errors[0]
    assert not out.exists()


def test_figure_checks_its_input_kind(tmp_path, capsys):
    """A run-file figure given a summary, or a summary figure given run files, is exit 2 with
    one error line and no PNG (they drew a figure of the wrong data, or crashed with an
    IndexError / a matplotlib error, depending on the figure)."""
    run, batch = tmp_path / "r.nc", tmp_path / "b.nc"
    assert main(["run", "-q", "-o", str(run), "--set", "solver.t_max=0.3"]) == 0
    assert main(["batch", "-q", "-o", str(batch), "--set", "solver.t_max=0.3",
                 "--sweep", "contact.damping=0.5,0.9"]) == 0
    capsys.readouterr()
    for name, given, message in [("energy_budget", batch, "drawn from run files"),
                                 ("validation", batch, "drawn from run files"),
                                 ("gap_ybar", run, "drawn from a summary"),
                                 ("mixed_lr", run, "drawn from a summary")]:
        out = tmp_path / f"{name}.png"
        assert main(["figure", name, str(given), "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"figure {name!r} is {message}" in err and str(given) in err, err
        assert not out.exists()
    assert main(["figure", "-q", "validation", str(run), "-o", str(tmp_path / "v.png")]) == 0
    assert (tmp_path / "v.png").stat().st_size > 0
    assert main(["figure", "--list"]) == 0
    listed = capsys.readouterr().out
    assert "validation       [runs]" in listed and "gap_ybar         [summary]" in listed


def test_summarize_same_file_twice_is_an_error(tmp_path, capsys):
    a = tmp_path / "a.nc"
    assert main(["run", "-q", "-o", str(a), "--set", "solver.t_max=0.3"]) == 0
    out = tmp_path / "s.nc"
    assert main(["summarize", "-q", str(a), str(tmp_path / "." / "a.nc"), "-o", str(out)]) == 2
    assert "is given twice" in capsys.readouterr().err and not out.exists()


def test_compare_unknown_input_name(tmp_path, capsys):
    a = tmp_path / "a.nc"
    assert main(["run", "-q", "-o", str(a), "--set", "solver.t_max=0.3"]) == 0
    out = tmp_path / "t.md"
    assert main(["compare", "--input", f"validaton={a}", "-o", str(out),
                 "--csv", str(tmp_path / "t.csv")]) == 2
    assert "unknown input 'validaton'" in capsys.readouterr().err and not out.exists()


def test_chain_runs_commands_in_one_process(tmp_path, capsys):
    """`bumpsim chain A :: B`: both commands, in order, with the result of running them apart;
    a bad command line anywhere stops the chain before the first command writes anything."""
    a, b, s = tmp_path / "a.nc", tmp_path / "b.nc", tmp_path / "s.nc"
    assert main(["chain", "run", "-q", "-o", str(a), "--set", "contact.damping=0.9", "::",
                 "run", "-q", "-o", str(b), "--set", "start.vx=0.3", "::",
                 "summarize", "-q", str(a), str(b), "-o", str(s)]) == 0
    # --benchmark: the process's own wall time, CPU time and peak memory (Snakemake's columns)
    tsv = tmp_path / "bench" / "b.tsv"
    assert main(["chain", "--benchmark", str(tsv), "restitution", "0.5"]) == 0
    head, row = tsv.read_text().splitlines()
    vals = dict(zip(head.split("\t"), row.split("\t")))
    assert {"s", "h:m:s", "max_rss", "cpu_time"} <= set(vals)
    assert float(vals["s"]) > 0 and float(vals["cpu_time"]) > 0 and float(vals["max_rss"]) > 10
    alone = tmp_path / "alone.nc"
    assert main(["run", "-q", "-o", str(alone), "--set", "start.vx=0.3"]) == 0
    assert open_result(b).attrs["S_stop"] == open_result(alone).attrs["S_stop"]
    assert open_result(s).sizes["run"] == 2
    c = tmp_path / "c.nc"
    with pytest.raises(SystemExit) as e:   # argparse: exit 2
        main(["chain", "run", "-q", "-o", str(c), "::", "run", "--no-such-option"])
    assert e.value.code == 2 and not c.exists()
    capsys.readouterr()
    assert main(["chain", "run", "-q", "-o", str(c), "::"]) == 2
    assert "empty command" in capsys.readouterr().err and not c.exists()
    # a failing command ends the chain with its exit code; the commands after it do not run
    d = tmp_path / "d.nc"
    assert main(["chain", "run", "-q", "-o", str(c), "--set", "contact.damping=7", "::",
                 "run", "-q", "-o", str(d)]) == 2
    assert "contact.damping" in capsys.readouterr().err
    assert not c.exists() and not d.exists()
