"""The Snakemake workflow: lint, the CI configuration end to end through the cluster-generic
executor (local submit script), its outputs, reruns, the report; and the experiment helpers."""
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bumpsim
from bumpsim import experiments as ex
from bumpsim.result import open_result, write_netcdf

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"
CI_CONFIG = ROOT / "config" / "ci.yaml"
PROFILE = ROOT / "profiles" / "local-cluster"


def snakemake(*args, cwd=None, timeout=600):
    env = dict(os.environ, CI="true",
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    cmd = [str(SNAKEMAKE), "-s", str(ROOT / "Snakefile"), *map(str, args)]
    return subprocess.run(cmd, cwd=cwd or ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


def job_counts(stdout: str) -> dict:
    """rule -> jobs from the 'Job stats' table of a (dry) run."""
    block = stdout.split("Job stats:", 1)[1].split("\n\n", 1)[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", block, re.M)
            if m[1] != "total"}


# ----------------------------------------------------------------------------------- lint
@pytest.mark.parametrize("extra", [[], ["--configfile", CI_CONFIG]])
def test_lint_clean(extra):
    r = snakemake("--lint", *extra)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "good condition" in r.stdout + r.stderr


def test_unknown_config_key_rejected(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("mixed: {samplez: 3}\n")
    r = snakemake("-n", "--configfile", bad, "--directory", tmp_path)
    assert r.returncode != 0
    assert "samplez" in r.stdout + r.stderr


@pytest.mark.parametrize("text, message", [
    ("scene: {contact.dampin: 0.5}\n", "config scene: unknown key contact.dampin"),
    ("mixed: {scene: {contact.damping: 1.5}}\n", "config mixed.scene: contact.damping = 1.5"),
    # an incline part's scene is checked merged with incline.scene, as its jobs merge them
    ("incline: {trapping: {scene: {solver.dt_safety: -1}}}\n",
     "config incline.trapping.scene: solver.dt_safety = -1: must be > 0"),
])
def test_bad_scene_override_in_config_stops_before_any_job(tmp_path, text, message):
    """A scene key or value the jobs would refuse stops the parse (no job runs, nothing is
    written), naming the config section, the key and the value."""
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    r = snakemake("-j1", "--configfile", bad, "--directory", tmp_path)
    assert r.returncode != 0
    assert message in r.stdout + r.stderr
    assert not (tmp_path / "results").exists()


def test_scene_sections_checked_merged(tmp_path):
    """A valid override in an experiment's scene passes the parse-time check (dry run)."""
    ok = tmp_path / "ok.yaml"
    ok.write_text("scene: {contact.damping: 0.7}\nmixed: {scene: {solver.dt_safety: 0.005}}\n")
    r = snakemake("-n", "--configfile", ok, "--directory", tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


# ------------------------------------------------------------------- CI config end to end
@pytest.fixture(scope="module")
def ci_run(tmp_path_factory):
    """The CI configuration run once, through the cluster-generic executor whose submit script
    starts each job detached and prints its PID (profiles/local-cluster)."""
    work = tmp_path_factory.mktemp("workflow")
    r = snakemake("--directory", work, "--configfile", CI_CONFIG, "--profile", PROFILE,
                  "--quiet", "progress", timeout=900)
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    return work, r


def test_ci_jobs_went_through_the_cluster_executor(ci_run):
    work, r = ci_run
    text = r.stdout + r.stderr
    assert re.search(r"external jobid '\d+'", text), text[-2000:]
    exits = list((work / ".snakemake" / "local-cluster").glob("*.exit"))
    assert exits and all(p.read_text().strip() == "0" for p in exits)


def expected_outputs(work: Path):
    res = work / "results"
    figs = ["fig07_validation", "fig08_damping", "fig09_energy_loss", "fig10_energy_budget",
            "fig12_gap_ybar", "fig13_gap_var", "fig14_gap_angle", "fig16_mixed_radii",
            "fig17_mixed_gaps", "fig18_mixed_energy", "fig19_mixed_lr",
            "conventions_S_stop_vs_beta"]
    if list((ROOT / "config" / "scenes" / "clumps").glob("*.yaml")):
        figs += ["fig20_clumps_geometry", "fig21_clumps_vx", "fig22_clumps_ebeta",
                 "fig23_clumps_omega"]
    figs += ["work_precision", "incline_regimes", "incline_friction", "incline_phase",
             "incline_trapping", "incline_random", "friction_vx", "friction_budget",
             "friction_incline"]
    sums = ["validation", "damping", "energy_loss", "gap_sweep", "mixed", "conventions",
            "incline", "friction"]
    return res, figs, sums


#: the recordings of the CI configuration -> the series (run file stems) each holds
CI_RECORDINGS = {"validation_v0~0.5": ["method~dem_v0~0.5", "method~event_v0~0.5"],
                 "mixed_sample~001": ["absolute_sample~001", "percent_sample~001"],
                 "incline_regimes": ["steady", "accelerating"],
                 "friction_mu~0.0": ["mu~0.0"], "friction_mu~0.5": ["mu~0.5"]}


def test_ci_outputs_exist_and_open(ci_run):
    work, _ = ci_run
    res, figs, sums = expected_outputs(work)
    from PIL import Image

    for f in figs:
        with Image.open(res / "figures" / f"{f}.png") as im:
            assert im.size[0] > 400 and im.size[1] > 300, f
    for s in sums:
        ds = open_result(res / s / "summary.nc")
        assert ds.attrs["bumpsim_summary"] == 1 and ds.sizes["run"] > 0, s
        for name, var in ds.data_vars.items():
            assert "long_name" in var.attrs, (s, name)
            if var.dtype.kind in "fi":
                assert "units" in var.attrs, (s, name)
    for p in res.glob("*/runs/*.nc"):
        ds = open_result(p)
        assert ds.attrs["status"] in ("rest", "t_max", "off_substrate", "unstable")
    mixed = open_result(res / "mixed" / "summary.nc")
    assert sorted(set(mixed["gap_reading"].values.astype(str))) == ["absolute", "percent"]
    assert mixed.sizes["run"] == 12  # 6 samples x 2 readings, gathered from 4 chunks
    gap = open_result(res / "gap_sweep" / "summary.nc")
    assert gap.sizes["run"] == 4  # 2 radii x 2 gap ratios, one batch per radius
    assert (mixed["status"].values == ex.STATUS_FLAGS["rest"]).all()


def test_ci_incline_group(ci_run):
    """SPEC §9 / issue 12: every part of the incline summary, the tables and their figures."""
    work, _ = ci_run
    res = work / "results"
    s = open_result(res / "incline" / "summary.nc")
    parts = set(s["batch"].values.astype(str))
    assert {"vbar", "level", "independence", "trapping", "random"} <= parts
    assert any(p.startswith("phase_v0~") for p in parts)
    reg = s["regime"].values
    assert set(reg) <= {1, 2, 3, 4} and {1, 2, 3} <= set(reg)   # all three regimes occur
    steady = reg == 2
    assert np.all(np.isfinite(s["v_bar"].values[steady]))
    md = (res / "incline" / "incline.md").read_text()
    for section in ("(a) v̄(θ)", "(b) The friction law", "(c) Independence", "(d) Trapping",
                    "(e) Phase diagram", "(f) Random spacing"):
        assert section in md, section
    tables = open_result(res / "incline" / "incline_tables.nc")
    assert {"v_bar", "regime", "fit_n", "theta_T", "theta_acc"} <= set(tables.data_vars)
    import pandas as pd

    table = pd.read_csv(res / "paper_comparison.csv")
    assert {"incline_three_regimes", "incline_random_like_regular"} <= set(table["id"])


def test_ci_recordings_per_case(ci_run):
    """One .rrd per case, its DEM and event runs (or both gap readings) side by side."""
    from rerun.chunk import RrdReader

    work, _ = ci_run
    rec = work / "results" / "recordings"
    assert sorted(p.stem for p in rec.glob("*.rrd")) == sorted(CI_RECORDINGS)
    for name, series in CI_RECORDINGS.items():
        paths = {c.entity_path for c in RrdReader(str(rec / f"{name}.rrd")).store().stream()
                 .to_chunks()}
        for stem in series:
            ent = re.sub(r"[^A-Za-z0-9_-]", "_", stem)
            assert f"/world/{ent}/body" in paths, (name, stem, sorted(paths)[:20])


def test_ci_recorded_mixed_sample_is_the_summarized_run(ci_run):
    """The single run made for a recording has exactly the scene its batch ran."""
    work, _ = ci_run
    res = work / "results" / "mixed"
    mixed = open_result(res / "summary.nc")
    for reading in ("absolute", "percent"):
        run = open_result(res / "runs" / f"{reading}_sample~001.nc")
        i = np.flatnonzero((mixed["sample"].values == 1)
                           & (mixed["gap_reading"].values.astype(str) == reading))
        assert len(i) == 1
        assert run.attrs["S_stop"] == mixed["S_stop"].values[i[0]]
        assert run.attrs["status"] == "rest"


def test_ci_work_precision(ci_run):
    work, _ = ci_run
    import xarray as xr

    with xr.open_dataset(work / "results" / "work_precision" / "work_precision.nc") as ds:
        methods = ds["method"].values.astype(str)
        dts = ds["dt"].values
        assert set(ds["scene"].values.astype(str)) == {"validation"}
        assert sorted(dts[methods == "dem"]) == [1e-5, 1e-4]
        assert sorted(dts[methods == "paper"]) == [1e-4, 1e-3]
        assert {"dem_auto", "event"} <= set(methods)
        assert ds.attrs["validation_dt_ref"] == 2.5e-6
        assert np.isfinite(ds["err_S_stop"].values).all()
        # the timing rule of config work_precision (repeats 5, timed_seconds 0.1): a point is
        # timed once more only while its timed runs add up to less than 0.1 s, so a point
        # timed once took >= 0.1 s (the median of several may be anything: 0.09 + 0.12 s)
        n, wall = ds["timed_runs"].values, ds["wall_seconds"].values
        assert (ds.attrs["timing_repeats"], ds.attrs["timing_timed_seconds"]) == (5, 0.1)
        assert ((n >= 1) & (n <= 5)).all() and (wall[n == 1] >= 0.1).all()
        assert ds.attrs["validation_event_matched_cached"] == ""   # first run: computed
    assert "| dem |" in (work / "results" / "work_precision" / "work_precision.md").read_text()
    assert list((work / "results" / "cache" / "work_precision").glob("*.npz"))


def test_ci_comparison_table(ci_run):
    work, _ = ci_run
    import pandas as pd

    md = (work / "results" / "paper_comparison.md").read_text()
    table = pd.read_csv(work / "results" / "paper_comparison.csv")
    assert set(table["result"]) <= {"pass", "FAIL", "not run"}
    assert {"paper", "ours", "tolerance"} <= set(table.columns)
    # every row with a verdict has a computed value, and the Markdown mirrors the CSV
    assert (table.loc[table["result"] != "not run", "ours"] != "not run").all()
    assert len(table) >= 30 and f"{(table['result'] == 'pass').sum()} pass" in md
    assert "rest_trough_dem_beta0.9" in set(table["id"])
    # the friction group's mu = 0 run is the validation DEM run (SPEC §9.2)
    rows = table.set_index("id")
    for key in ("friction_mu0_is_frictionless", "friction_incline_vbar_independent_of_mu"):
        assert rows.loc[key, "result"] == "pass", rows.loc[key, "ours"]


def test_ci_benchmarks_and_logs(ci_run):
    work, _ = ci_run
    import pandas as pd

    jobs = pd.read_csv(work / "results" / "benchmarks.csv")
    by_rule = pd.read_csv(work / "results" / "benchmarks_by_rule.csv")
    # compile: the kernels built up front (bumpsim compile, workflow/rules/simulate.smk)
    assert {"compile", "simulate", "batch", "gather", "compare",
            "work_precision"} == set(jobs["rule"])
    assert (jobs["s"] >= 0).all() and by_rule["jobs"].sum() == len(jobs)
    # every job's CPU time is there, measured by the job's process itself (chain --benchmark)
    # or, for the work-precision script, sampled by snakemake
    assert (jobs["cpu_time"] > 0).all() and (jobs["max_rss"] > 10).all(), jobs
    log = next((work / "results" / "logs" / "batch" / "mixed").glob("*.log")).read_text()
    assert "100%" in log  # the tqdm bar, one line per update


def test_ci_nothing_to_rerun_and_one_value_reruns_its_dependents(ci_run):
    work, _ = ci_run
    r = snakemake("-n", "--directory", work, "--configfile", CI_CONFIG)
    assert r.returncode == 0 and "Nothing to be done" in r.stdout + r.stderr, r.stdout[-2000:]
    # change one value: only the energy-budget run and what reads it are planned again
    changed = work / "changed.yaml"
    changed.write_text("energy_budget: {damping: 0.8}\n")
    r = snakemake("-n", "--directory", work, "--configfile", CI_CONFIG, changed)
    assert r.returncode == 0, r.stderr[-2000:]
    counts = job_counts(r.stdout + r.stderr)
    # the job of the trajectory experiments' runs, the one of their summaries and figures, and
    # what reads those summaries (the incline tables beside the level-line law, the table)
    assert counts == {"simulate_trajectories": 1, "gather_trajectories_incline": 1,
                      "compare": 1, "benchmarks": 1, "all": 1}


def test_ci_job_plan(tmp_path):
    """Every job of the CI configuration, and the batches dealt to at most jobs.<exp> of them:
    each batch file made by exactly one job, the trapped end on the DEM sweeps only."""
    r = snakemake("-n", "-p", "--directory", tmp_path, "--configfile", CI_CONFIG)
    assert r.returncode == 0, r.stderr[-2000:]
    text = r.stdout + r.stderr
    counts = job_counts(text)
    gathers = {f"gather_{g}" for g in ("trajectories_incline", "extras", "sweeps")}
    assert set(counts) == ({"simulate_trajectories", "simulate_extras", "batch_gap_sweep_1",
                            "batch_conventions_1", "batch_mixed_1", "batch_mixed_2",
                            "batch_incline_1", "batch_incline_2", "work_precision", "compare",
                            "benchmarks", "all", "compile_dem", "compile_rigid"} | gathers), counts
    made = re.findall(r"batch -o (results/\w+/batches/\S+\.nc)", text)
    assert len(made) == len(set(made)) == 2 + 2 + 4 + 7   # gap, conventions, mixed, incline
    for cmd in re.findall(r"chain (batch .*)", text):
        for step in cmd.split(" :: "):
            trapped = "solver.end=trapped" in step
            assert trapped == ("solver.method=dem" in step and "/incline/" not in step), step


def _priorities(text: str) -> dict:
    """rule -> priority of the jobs of a dry run (Snakemake prints non-zero ones)."""
    out, rule = {}, None
    for line in text.splitlines():
        if m := re.match(r"(?:local)?rule (\w+):", line):
            rule = m[1]
            out[rule] = 0
        elif (m := re.match(r"\s+priority: (-?\d+)", line)) and rule:
            out[rule] = int(m[1])
    return out


def test_ci_job_order(tmp_path):
    """The job order of docs/workflow.md: compile first, then the single runs, the incline
    batches, the mixed batches, the other sweeps; work_precision early while its reference
    cache is empty, last once it holds runs."""
    r = snakemake("-n", "--forceall", "--directory", tmp_path, "--configfile", CI_CONFIG)
    assert r.returncode == 0, r.stderr[-2000:]
    p = _priorities(r.stdout + r.stderr)
    assert p["compile_dem"] == p["compile_rigid"] == 100
    assert p["simulate_trajectories"] == p["simulate_extras"] == 60
    assert p["batch_incline_1"] == 40 and p["batch_mixed_1"] == 30
    assert p["batch_gap_sweep_1"] == p["batch_conventions_1"] == 20
    assert p["work_precision"] == 45
    cache = tmp_path / "results" / "cache" / "work_precision"
    cache.mkdir(parents=True)
    (cache / "0123.npz").write_bytes(b"")
    r = snakemake("-n", "--forceall", "--directory", tmp_path, "--configfile", CI_CONFIG)
    assert r.returncode == 0 and _priorities(r.stdout + r.stderr)["work_precision"] == 0


def test_ci_report_builds(ci_run):
    work, _ = ci_run
    out = work / "results" / "report.html"
    r = snakemake("--directory", work, "--configfile", CI_CONFIG, "--report", out)
    assert r.returncode == 0, (r.stdout + r.stderr)[-2000:]
    html = out.read_text(errors="replace")
    assert "fig07_validation.png" in html and "paper_comparison.csv" in html
    assert "work_precision.png" in html


# ---------------------------------------------------------------------- experiment helpers
def test_parse_sweep_and_cases():
    assert ex.parse_sweep("surface.sample=3:6") == ("surface.sample", [3, 4, 5])
    assert ex.parse_sweep("contact.damping=0.1,0.9") == ("contact.damping", [0.1, 0.9])
    cases = ex.expand_sweeps([("a.b", [1, 2]), ("c.d", ["x"])])
    assert cases == [[("a.b", 1), ("c.d", "x")], [("a.b", 2), ("c.d", "x")]]
    assert ex.case_name(cases[0]) == "b~1_d~x"
    # a key swept twice (also inside a joint sweep) would set two values per case
    for sweeps in ([("a.b", [1, 2]), ("a.b", [3])], [("a.b|c.d", [(1, 2)]), ("c.d", [3])]):
        with pytest.raises(bumpsim.SceneError, match=r"(a\.b|c\.d) is swept more than once"):
            ex.expand_sweeps(sweeps)


def test_trough_of_uniform_row_is_midway():
    x = np.arange(5) * 0.1 + 0.05
    r = np.full(5, 0.05)
    assert ex.trough_x(x, r, 0.3, 2, from_left=True) == pytest.approx(0.2)
    assert ex.trough_x(x, r, 0.3, 2, from_left=False) == pytest.approx(0.3)
    assert ex.head_on_angle(np.array([0.3 * np.pi]))[0] == pytest.approx(0.7 * np.pi)


def test_batch_summary_metrics_and_concat(tmp_path):
    common = ["surface.kind=mixed", "surface.count=60", "start.disc=21",
              "start.disc_policy=next_on_envelope", "contact.damping=0.9"]
    a = ex.run_batch(None, common, [("surface.sample", [0, 1])], show_progress=False)
    b = ex.run_batch(None, common, [("surface.sample", [2])], runs_dir=tmp_path,
                     show_progress=False)
    write_netcdf(a, tmp_path / "a.nc")
    both = ex.summarize([tmp_path / "a.nc", tmp_path / "sample~2.nc"], show_progress=False)
    assert both.sizes["run"] == 3 and list(both["sample"].values) == [0, 1, 2]
    np.testing.assert_allclose(both["S_stop"].values[2], b["S_stop"].values[0])
    n = int(both["row_size_collision"].values[0])
    assert np.isfinite(both["collision_S"].values[0, :n]).all()
    assert np.isnan(both["collision_S"].values[0, n:]).all()
    # L_r from the trough of the largest head-on collision angle (eq. 45)
    i = int(np.nanargmax(ex.head_on_angle(both["collision_angle"].values[0, :n],
                                          both["collision_vx_before"].values[0, :n])))
    assert both["S_gamma_max"].values[0] == pytest.approx(both["collision_trough_S"].values[0, i])
    assert both["L_r"].values[0] == pytest.approx(both["S_gamma_max"].values[0]
                                                  / both["S_stop"].values[0])
    assert both["status"].dtype == np.int8
    # the two readings of "rests at the trough of the maximum collision angle" (issue 14.2)
    at, by, lr = (both[k].values for k in ("rests_at_gamma_max", "rests_by_gamma_max", "L_r"))
    ok = np.isfinite(lr)
    assert np.array_equal(by[ok] == 1, (at[ok] == 1) | (lr[ok] > 1))
    assert np.all(by >= at)


def test_compare_without_inputs_marks_rows_not_run(tmp_path):
    rows = ex.compare({})
    assert rows and all(r.row()["result"] == "not run" for r in rows)
    ex.write_comparison(rows, tmp_path / "t.md", tmp_path / "t.csv")
    assert "0 pass, 0 fail" in (tmp_path / "t.md").read_text()
