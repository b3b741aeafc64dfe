# Helpers of the bumpsim workflow: config validation, the case tables of every experiment, the
# recordings per case, the targets of `rule all`. No rules here and no physics (the rules call
# the bumpsim CLI; the work-precision one calls bench/work_precision.py).
import itertools
import json
import math
import shlex
import shutil
import sys
from importlib.util import find_spec
from pathlib import Path

import pandas as pd
from snakemake.utils import Paramspace, validate


validate(config, "../schemas/config.schema.yaml")


def _check_scene_sections(node: dict, where: str = "", inherited: dict | None = None) -> None:
    """Every `scene:` section of the config (the global one, each experiment's, the incline
    parts'), merged as the jobs merge them, checked against bumpsim's scene schema (key names,
    types, ranges: `bumpsim.scene.check_overrides`, ~1 ms each) while the workflow is parsed: a
    typo stops snakemake before the first job, with the section, key and value named, instead
    of failing every job with it in its log. Skipped when snakemake's Python has no bumpsim
    (jobs in a conda env): the jobs then report it."""
    if find_spec("bumpsim") is None:
        return
    from bumpsim.scene import SceneError, check_overrides

    scene = {**(inherited or {}), **(node.get("scene") or {})}
    if isinstance(node.get("scene"), dict) and node["scene"]:
        try:
            check_overrides(scene.items())
        except SceneError as exc:
            raise ValueError(f"config {where}scene: {exc}") from None
    for key, value in node.items():
        if isinstance(value, dict) and key != "scene":
            _check_scene_sections(value, f"{where}{key}.", scene)


_check_scene_sections(config)

RES = "results"
LOG = f"{RES}/logs"
BENCH = f"{RES}/benchmarks"
REPO = Path(workflow.basedir)
ENV = "../envs/bumpsim.yaml"


def _cli() -> str:
    """The bumpsim command: config `cli`, else `bumpsim` on PATH, else the one installed next to
    the Python that runs snakemake (a venv that is not activated)."""
    if "cli" in config:
        return config["cli"]
    if shutil.which("bumpsim"):
        return "bumpsim"
    sibling = Path(sys.executable).parent / "bumpsim"
    return shlex.quote(str(sibling)) if sibling.exists() else "bumpsim"


BUMPSIM = _cli()
#: the Python that runs bench/ scripts (config `python`, else the one running snakemake)
PYTHON = config.get("python") or shlex.quote(sys.executable)

# --------------------------------------------------------------------------- case tables
# Short parameter names of the case tables -> dotted scene keys (`bumpsim run --set`).
KEYS = {"method": "solver.method", "v0": "start.vx", "beta": "contact.damping",
        "r": "surface.radius", "eta": "surface.gap_ratio", "mu": "contact.friction",
        "slope": "surface.slope"}


def _grid(**columns) -> pd.DataFrame:
    """The cartesian table of the given columns (one row per case)."""
    return pd.DataFrame(list(itertools.product(*columns.values())), columns=list(columns))


def _overrides(section: str, fixed: dict) -> dict:
    """Global scene overrides < the experiment's fixed settings < its `scene:` section. The DEM
    runs of the experiments in `end_trapped` end as soon as their rest trough is decided
    (`solver.end: trapped`, docs/performance.md §4b)."""
    if section in config["end_trapped"] and fixed.get("solver.method") == "dem":
        fixed = {**fixed, "solver.end": "trapped"}
    return {**config["scene"], **fixed, **config[section]["scene"]}


#: experiment -> {case: recording name}: cases that differ only in the solver share one
#: recording (DEM and event side by side), e.g. ``method~dem_v0~0.5`` -> ``validation_v0~0.5``
RECORDING_OF = {}


def _cases(section: str, table: pd.DataFrame, fixed: dict) -> dict:
    """case name (Paramspace pattern, e.g. ``method~dem_v0~0.5``) -> scene overrides."""
    space = Paramspace(table, filename_params="*", param_sep="~")
    base = _overrides(section, fixed)
    names = list(space.instance_patterns)
    rest = [c for c in table.columns if c != "method"]
    groups = (Paramspace(table[rest], filename_params="*", param_sep="~").instance_patterns
              if rest else itertools.repeat(""))
    RECORDING_OF[section] = {n: f"{section}_{g}" if g else section for n, g in zip(names, groups)}
    return {name: {**base, **{KEYS[k]: v for k, v in row.items()}}
            for name, row in zip(names, table.to_dict("records"))}


def set_args(overrides: dict) -> str:
    """``{'a.b': 1}`` -> ``--set=a.b=1`` (shell-quoted)."""
    return " ".join(shlex.quote(f"--set={k}={v}") for k, v in overrides.items())


C = config
#: experiment -> {case: scene overrides} of one-run-per-job experiments (rule simulate)
CASES = {
    "validation": _cases("validation", _grid(method=C["validation"]["methods"],
                                             v0=C["validation"]["v0"]),
                         {"contact.damping": C["validation"]["damping"]}),
    "damping": _cases("damping", _grid(method=C["damping"]["methods"],
                                       beta=C["damping"]["damping"]),
                      {"start.vx": C["damping"]["v0"]}),
    "energy_loss": _cases("energy_loss", _grid(beta=C["energy_loss"]["damping"]),
                          {"start.vx": C["energy_loss"]["v0"], "solver.method": "dem"}),
    "energy_budget": _cases("energy_budget", _grid(method=["dem"]),
                            {"start.vx": C["energy_budget"]["v0"],
                             "contact.damping": C["energy_budget"]["damping"]}),
}


def _friction_cases() -> dict:
    """The friction group: the validation scene at each mu (``mu~0.1``), and the incline at
    each of its mu (``slope~4.0_mu~0.1``: does the steady v-bar depend on mu?)."""
    f = C["friction"]
    level = _cases("friction", _grid(mu=f["friction"]),
                   {"start.vx": f["v0"], "contact.damping": f["damping"],
                    "contact.shear_damping": f["shear_damping"], "solver.method": "dem"})
    recorded = RECORDING_OF["friction"]
    i = f["incline"]
    incline = _cases("friction", _grid(slope=[i["slope"]], mu=i["friction"]),
                     {"start.vx": i["v0"], "contact.damping": i["damping"],
                      "contact.damping_mass": i["damping_mass"],
                      "contact.shear_damping": f["shear_damping"], "surface.count": i["count"],
                      "solver.t_max": i["t_max"], "solver.method": "dem"}) if i["friction"] else {}
    RECORDING_OF["friction"] = recorded      # the level runs are recorded
    return {**level, **incline}


CASES["friction"] = _friction_cases()

# clumps: one run per scene file (another part of the project provides them)
CLUMP_GLOB = C["clumps"]["scenes"]
CLUMP_GLOB = [CLUMP_GLOB] if isinstance(CLUMP_GLOB, str) else CLUMP_GLOB
SCENE_FILES = {"clumps": {Path(p).stem: str(p)
                          for p in sorted({p for g in CLUMP_GLOB for p in REPO.glob(g)})}}
CASES["clumps"] = {name: _overrides("clumps", {}) for name in SCENE_FILES["clumps"]}
RECORDING_OF["clumps"] = {name: f"clumps_{name}" for name in SCENE_FILES["clumps"]}


def _mixed_scene(reading: str) -> dict:
    """The scene overrides of every mixed-surface run of one gap reading (without the sample)."""
    m = C["mixed"]
    return _overrides("mixed", {
        "surface.kind": "mixed", "surface.count": m["count"], "surface.seed": m["seed"],
        "surface.radius_mean": m["radius"]["mean"], "surface.radius_sd": m["radius"]["sd"],
        "surface.gap_reading": reading, "surface.gap_mean": m["gap"][reading]["mean"],
        "surface.gap_sd": m["gap"][reading]["sd"], "start.disc": m["start_disc"],
        "start.disc_policy": "next_on_envelope", "start.vx": m["v0"],
        "contact.damping": m["damping"], "solver.method": "dem"})


def _mixed_batches() -> dict:
    m = C["mixed"]
    out = {}
    for reading in m["gap_readings"]:
        for i, a in enumerate(range(0, m["samples"], m["chunk"])):
            b = min(a + m["chunk"], m["samples"])
            out[f"{reading}_chunk~{i:03d}"] = (_mixed_scene(reading),
                                              [("surface.sample", f"{a}:{b}")])
    return out


def _mixed_sample_runs() -> dict:
    """The mixed samples of `recording.mixed_samples` as single runs (rule simulate), with
    exactly the scene the batch gives them: ``absolute_sample~001`` -> scene overrides. Kept
    out of CASES: the summary is gathered from the batches only, so they are not counted twice."""
    out = {}
    for k in C["recording"]["mixed_samples"]:
        for reading in C["mixed"]["gap_readings"]:
            out[f"{reading}_sample~{k:03d}"] = {**_mixed_scene(reading), "surface.sample": k}
    RECORDING_OF["mixed"] = {case: f"mixed_{case.split('_', 1)[1]}" for case in out}
    return out


def _gap_batches() -> dict:
    """The r-bar x eta table (Paramspace), one job per r-bar sweeping eta in one process."""
    g = C["gap_sweep"]
    table = _grid(r=g["radius"], eta=g["gap_ratio"])
    fixed = _overrides("gap_sweep", {"start.vx": g["v0"], "contact.damping": g["damping"],
                                     "solver.method": "dem"})
    out = {}
    for r, rows in table.groupby("r", sort=False):
        name = Paramspace(rows[["r"]].drop_duplicates(), filename_params="*",
                          param_sep="~").instance_patterns
        out[next(iter(name))] = ({**fixed, KEYS["r"]: r},
                                 [(KEYS["eta"], ",".join(str(e) for e in rows["eta"]))])
    return out


def _convention_batches() -> dict:
    """Per v0: one DEM job sweeping damping_mass x dashpot x beta, one rigid (event) job
    sweeping restitution x beta."""
    cv = C["conventions"]
    betas = (KEYS["beta"], ",".join(str(b) for b in cv["damping"]))
    out = {}
    for v0 in cv["v0"]:
        out[f"dem_v0~{v0}"] = (
            _overrides("conventions", {"start.vx": v0, "solver.method": "dem"}),
            [("contact.damping_mass", ",".join(cv["damping_mass"])),
             ("contact.dashpot", ",".join(cv["dashpot"])), betas])
        if cv["rigid"]:
            out[f"event_v0~{v0}"] = (
                _overrides("conventions", {"start.vx": v0, "solver.method": "event"}),
                [("solver.restitution", ",".join(cv["rigid"])), betas])
    return out


def _values(xs) -> str:
    return ",".join(str(x) for x in xs)


def _incline_batches() -> dict:
    """SPEC §9 / issue 12 (docs/incline.md): one batch per part of the incline experiment.
    Base radius = body radius / size ratio and the row length in base discs (`count`) are set
    from the config; a part's own `scene:` overrides come after the group's (`incline.scene`); a sweep over several keys at once is written `key1|key2=a1|a2,b1|b2`."""
    c = C["incline"]
    body_r = c["phase"]["body_radius"]
    base = _overrides("incline", {"contact.damping": c["damping"],
                                  "solver.t_max": c["t_max"],
                                  "solver.restitution": "matched",
                                  "surface.count": int(math.ceil(c["row_length"] / 0.1)) + 2})
    slopes = ("surface.slope", _values(c["slopes"]))
    out = {
        # (a) v-bar(theta) on the validation row: DEM (both conventions) and event (matched e)
        "vbar": ({**base, "start.vx": c["v0"]},
                 [("solver.method", _values(c["methods"])),
                  ("contact.damping_mass", _values(c["conventions"])), slopes]),
        # (c) independence of the material (beta, convention) and of the start (v0)
        "independence": ({**base, "solver.method": "dem", **c["independence"]["scene"]},
                         [("surface.slope", _values(c["independence"]["slopes"])),
                          ("contact.damping_mass", _values(c["conventions"])),
                          ("contact.damping", _values(c["independence"]["damping"])),
                          ("start.vx", _values(c["independence"]["v0"]))]),
        # (b) level runs from faster starts: the horizontal friction law over the speeds of the
        # steady slope runs (beside the Figs. 7-8 runs, v0 <= 1)
        "level": ({**base, "surface.slope": 0.0},
                  [("solver.method", _values(c["methods"])),
                   ("contact.damping_mass", _values(c["conventions"])),
                   ("start.vx", _values(c["level_v0"]))]),
        # (d) trapping distance vs theta and v0 below the steady range
        "trapping": ({**base, "solver.method": "dem", **c["trapping"]["scene"]},
                     [("contact.damping_mass", _values(c["conventions"])),
                      ("surface.slope", _values(c["trapping"]["slopes"])),
                      ("start.vx", _values(c["trapping"]["v0"]))]),
    }
    # (e) the theta x R/r phase diagram, every cell from each v0; base radius and row length
    # per size ratio, swept together
    p = c["phase"]
    pairs = []
    for q in p["size_ratio"]:
        rb = body_r / q
        pairs.append(f"{rb:.12g}|{int(math.ceil(c['row_length'] / (2.0 * rb))) + 2}")
    for v0 in p["v0"]:       # one job per v0: the two halves of every cell run in parallel
        out[f"phase_v0~{v0}"] = ({**base, "solver.method": "dem", "body.radius": body_r,
                                  "contact.damping_mass": p["damping_mass"], "start.vx": v0,
                                  **p["scene"]},
                                 [("surface.radius|surface.count", ",".join(pairs)),
                                  ("surface.slope", _values(p["slopes"]))])
    # (f) random spacing: seeded mixed rows and the uniform row of the same mean pitch
    rnd = c["random"]
    kinds = [f"mixed|{k}" for k in range(rnd["samples"])] + ["uniform|0"]
    pitch = 2.0 * rnd["radius"]["mean"] + rnd["gap"]["mean"]
    out["random"] = ({**base, "solver.method": "dem", "surface.slope": rnd["slope"],
                      "start.vx": c["v0"], "contact.damping_mass": rnd["damping_mass"],
                      "surface.seed": rnd["seed"],
                      "surface.radius": rnd["radius"]["mean"],
                      "surface.gap_ratio": rnd["gap"]["mean"] / rnd["radius"]["mean"],
                      "surface.radius_mean": rnd["radius"]["mean"],
                      "surface.radius_sd": rnd["radius"]["sd"],
                      "surface.gap_mean": rnd["gap"]["mean"], "surface.gap_sd": rnd["gap"]["sd"],
                      "surface.count": int(math.ceil(c["row_length"] / pitch)) + rnd["start_disc"],
                      "start.disc": rnd["start_disc"], "start.disc_policy": "next_on_envelope",
                      **rnd["scene"]},
                     [("surface.kind|surface.sample", ",".join(kinds))])
    return out


def _incline_recording_runs() -> dict:
    """The steady and the accelerating run of the incline recording (rule simulate), one
    recording `incline_regimes.rrd` holding both."""
    c = C["incline"]
    out = {}
    for name, rec in c["recording"].items():
        out[name] = _overrides("incline", {
            "contact.damping": c["damping"], "solver.t_max": rec["t_max"],
            "surface.count": int(math.ceil(c["row_length"] / 0.1)) + 2,
            "solver.method": "dem", "start.vx": c["v0"], "surface.slope": rec["slope"],
            "contact.damping_mass": rec["damping_mass"]})
    RECORDING_OF["incline"] = {case: "incline_regimes" for case in out}
    return out


#: experiment -> {case: (scene overrides, [(key, sweep values)])} of batch jobs (rule batch)
BATCHES = {"gap_sweep": _gap_batches(), "mixed": _mixed_batches(),
           "conventions": _convention_batches(), "incline": _incline_batches()}

#: experiment -> {case: scene overrides} of single runs that are not in the experiment's
#: summary (run one per job by the simulate rule): the recorded mixed samples
EXTRA_RUNS = {"mixed": _mixed_sample_runs(), "incline": _incline_recording_runs()}


def _plain(value):
    """numpy scalars of the case tables -> Python scalars (for JSON)."""
    return value.item() if hasattr(value, "item") else value


def run_cases(exp) -> dict:
    """case -> (scene file or None, scene overrides) of every single run of one experiment that
    the targets need (its case table, and the mixed samples that are recorded)."""
    out = {c: (SCENE_FILES.get(exp, {}).get(c), o) for c, o in CASES.get(exp, {}).items()}
    out.update({c: (None, EXTRA_RUNS[exp][c]) for c in recorded_runs(exp)})
    return out


def cases_arg(exp) -> str:
    """The `bumpsim run --cases` mapping of one experiment (inline JSON, shell-quoted)."""
    cases = {c: {"scene": f, "set": {k: _plain(v) for k, v in o.items()}}
             for c, (f, o) in run_cases(exp).items()}
    return shlex.quote(json.dumps(cases, separators=(",", ":")))


#: recording name -> (experiment, [run result files]) of every case that can be recorded
ALL_RECORDINGS = {}
for _exp, _names in RECORDING_OF.items():
    for _case, _name in _names.items():
        ALL_RECORDINGS.setdefault(_name, (_exp, []))[1].append(f"{RES}/{_exp}/runs/{_case}.nc")


def batch_args(exp, case) -> str:
    overrides, sweeps = BATCHES[exp][case]
    sweep = " ".join(shlex.quote(f"--sweep={k}={v}") for k, v in sweeps)
    extra = f"--collision-index {C['mixed']['collision_index']}"
    return f"{set_args(overrides)} {sweep} {extra}"


# ----------------------------------------------------------------------- switches, targets
def _switch(value, available: bool, what: str) -> bool:
    if value == "auto":
        return available
    if value and not available:
        raise ValueError(f"{what} is switched on but not available")
    return bool(value)


def _module_available(name: str) -> bool:
    """Does the installed bumpsim have module `name`? (checked without importing it)"""
    spec = find_spec("bumpsim")
    return bool(spec and spec.submodule_search_locations and any(
        (Path(p) / f"{name}.py").exists() for p in spec.submodule_search_locations))


ENABLED = {exp: bool(on) for exp, on in C["experiments"].items() if exp != "clumps"}
ENABLED["clumps"] = _switch(C["experiments"]["clumps"], bool(SCENE_FILES["clumps"]),
                            f"experiments.clumps (no scene files match {CLUMP_GLOB!r})")
RECORD = _switch(C["recordings"], _module_available("record"), "recordings (bumpsim record)")
COMPILE = _switch(C["compile"], _module_available("precompile"), "compile (bumpsim compile)")
#: compile job -> kernels (`bumpsim compile --kernels`): the two cores compile different kernels
#: (cold JIT CPU, bench/results/compile_cost.md: disc 16.7 + body 14.5 s, event 18.9 + paper
#: 3.7 s), where several jobs started together each compiled the same ones
COMPILE_PARTS = {"dem": "disc,body", "rigid": "event,paper"} if COMPILE else {}
RECORDED = [e for e in C["recording"]["experiments"] if ENABLED.get(e) and CASES.get(e)]
if RECORD and ENABLED.get("incline") and EXTRA_RUNS["incline"]:
    RECORDED.append("incline")
if RECORD and ENABLED["mixed"] and EXTRA_RUNS["mixed"]:
    RECORDED.append("mixed")
    if bad := [k for k in C["recording"]["mixed_samples"] if k >= C["mixed"]["samples"]]:
        raise ValueError(f"recording.mixed_samples {bad}: not among the {C['mixed']['samples']} "
                         "samples the mixed batches run (mixed.samples); the recording would "
                         "show a run the summary does not count")


def recordings(exp) -> list:
    """The recordings of one experiment that `rule all` builds (results/recordings/<name>.rrd)."""
    if not RECORD or exp not in RECORDED:
        return []
    return [f"{RES}/recordings/{n}.rrd" for n, (e, _) in ALL_RECORDINGS.items() if e == exp]


def recorded_runs(exp) -> list:
    """Case names of the single runs made only for a recording (the mixed samples)."""
    return list(EXTRA_RUNS.get(exp, {})) if RECORD and exp in RECORDED else []


WORK_PRECISION = {"nc": f"{RES}/work_precision/work_precision.nc",
                  "md": f"{RES}/work_precision/work_precision.md",
                  "png": f"{RES}/figures/work_precision.png"}


def work_precision_priority() -> int:
    """Early (``work_precision_cold``) while its reference cache holds no run yet (it then
    computes the 5e-7 s DEM references, ~10 s), else last (``work_precision``: ~5 s that fill
    the cores at the end). A stale cache (changed sources) only costs a longer tail."""
    cache = Path(RES) / "cache" / "work_precision"
    warm = cache.is_dir() and any(cache.glob("*.npz"))
    return PRIORITY["work_precision" if warm else "work_precision_cold"]


def work_precision_args() -> str:
    w = C["work_precision"]
    if w["dt_ref"] >= min(w["dem_dt"]):
        raise ValueError(f"work_precision.dt_ref = {w['dt_ref']} must be below every dem_dt")
    return " ".join([f"--dem-dt {' '.join(map(str, w['dem_dt']))}",
                     f"--paper-dt {' '.join(map(str, w['paper_dt']))}",
                     f"--dt-ref {w['dt_ref']}", f"--scenes {' '.join(w['scenes'])}",
                     f"--repeats {w['repeats']}", f"--timed-seconds {w['timed_seconds']}",
                     f"--cache {RES}/cache/work_precision"])


def runs(exp) -> list:
    return [f"{RES}/{exp}/runs/{c}.nc" for c in CASES.get(exp, {})]


def batches(exp) -> list:
    return [f"{RES}/{exp}/batches/{c}.nc" for c in BATCHES.get(exp, {})]


def summary(exp) -> str:
    return f"{RES}/{exp}/summary.nc"


#: experiments with a summary file (all but the single-run energy budget)
SUMMARIZED = ["validation", "damping", "energy_loss", "gap_sweep", "mixed", "conventions",
              "clumps", "incline", "friction"]

#: experiment -> (inputs: "runs" or "summary", {figure file stem: bumpsim figure name})
FIGURES = {
    "validation": ("runs", {"fig07_validation": "validation"}),
    "damping": ("runs", {"fig08_damping": "damping"}),
    "energy_loss": ("runs", {"fig09_energy_loss": "energy_loss"}),
    "energy_budget": ("runs", {"fig10_energy_budget": "energy_budget"}),
    "gap_sweep": ("summary", {"fig12_gap_ybar": "gap_ybar", "fig13_gap_var": "gap_var",
                              "fig14_gap_angle": "gap_angle"}),
    "mixed": ("summary", {"fig16_mixed_radii": "mixed_radii", "fig17_mixed_gaps": "mixed_gaps",
                          "fig18_mixed_energy": "mixed_energy", "fig19_mixed_lr": "mixed_lr"}),
    "conventions": ("summary", {"conventions_S_stop_vs_beta": "conventions"}),
    "clumps": ("runs", {"fig20_clumps_geometry": "clumps_geometry",
                        "fig21_clumps_vx": "clumps_vx", "fig22_clumps_ebeta": "clumps_ebeta",
                        "fig23_clumps_omega": "clumps_omega"}),
    "incline": ("summary", {"incline_regimes": "incline_regimes",
                            "incline_friction": "incline_friction",
                            "incline_phase": "incline_phase",
                            "incline_trapping": "incline_trapping",
                            "incline_random": "incline_random"}),
    "friction": ("runs", {"friction_vx": "friction_vx", "friction_budget": "friction_budget",
                          "friction_incline": "friction_incline"}),
}


def incline_horizontal_inputs() -> list:
    """The level-line runs of Figs. 7-8 whose deceleration gives the horizontal friction law
    beside the incline's (issue 12.3 b): the validation and damping summaries, when enabled."""
    return [summary(e) for e in ("validation", "damping") if ENABLED.get(e)]


def figure_inputs(exp) -> list:
    if exp == "incline":
        return [summary(exp)] + incline_horizontal_inputs()
    return runs(exp) if FIGURES[exp][0] == "runs" else [summary(exp)]


def figure_files(exp) -> list:
    return [f"{RES}/figures/{f}.png" for f in FIGURES[exp][1]]


def figure_outputs(exp) -> dict:
    """The figures of one experiment as named outputs, flagged for the report."""
    return {f: report(f"{RES}/figures/{f}.png", caption=f"../report/{exp}.rst",
                      category="Figures", subcategory=exp)
            for f in FIGURES[exp][1]}


def figure_args(exp) -> str:
    names = ",".join(FIGURES[exp][1].values())
    outs = " ".join(f"-o {f}" for f in figure_files(exp))
    return f"{names} {' '.join(figure_inputs(exp))} {outs}"


def enabled_figures() -> list:
    return [f for exp in FIGURES if ENABLED.get(exp) for f in figure_files(exp)]


def compare_inputs() -> dict:
    out = {exp: summary(exp) for exp in SUMMARIZED if ENABLED.get(exp)}
    if ENABLED.get("energy_budget"):
        out["energy_budget"] = runs("energy_budget")[0]
    return out


# ------------------------------------------------------------------------------ the job plan
# Every job is one `bumpsim chain` process (CMD :: CMD ...: one interpreter start, one set of
# imports and numba cache loads for all its commands; docs/workflow.md "Jobs"). A simulation job
# makes run or batch files; a gather job turns the files of a group of experiments into their
# summaries, figures, recordings (and the incline tables). Any output can be requested alone:
# its job (a few seconds) reruns.

#: group -> experiments whose single runs one job makes (rule simulate_<group>); incline and
#: mixed have single runs only for their recordings
RUN_GROUPS = {"trajectories": ["validation", "damping", "energy_loss", "energy_budget"],
              "extras": ["clumps", "friction", "incline", "mixed"]}

#: group -> experiments whose summaries, figures and recordings one job makes (gather_<group>).
#: Three jobs, not one per experiment: a gather process costs ~1.2 s of imports (xarray,
#: matplotlib, rerun) before its first step (bench/gather.py). The incline's tables read the
#: validation and damping summaries, so it is gathered with them; the sweeps' batches end
#: together.
GATHER_GROUPS = {"trajectories_incline": ["validation", "damping", "energy_loss",
                                          "energy_budget", "incline"],
                 "extras": ["clumps", "friction"],
                 "sweeps": ["gap_sweep", "conventions", "mixed"]}


def _chain(steps, bench) -> str:
    """One bumpsim process running the given command lines in order (`bumpsim chain`), writing
    its own wall time, CPU time and peak memory to `bench` (a TSV with the columns of a
    Snakemake benchmark file: measured by the process itself, exact and free, where the
    `benchmark:` directive samples the job from outside twice a second)."""
    return f"{BUMPSIM} chain --benchmark {bench} " + " :: ".join(steps)


def _batch_size(exp, case) -> int:
    """Runs in one batch (the product of its sweep lengths; a sample range a:b has b - a)."""
    n = 1
    for _, values in BATCHES[exp][case][1]:
        if ":" in values and "," not in values:
            a, b = values.split(":")
            n *= int(b) - int(a)
        else:
            n *= len(values.split(","))
    return n


def _deal(exp) -> list:
    """The batches of one experiment dealt to at most `jobs.<exp>` jobs: largest first, each to
    the job with the fewest runs so far (run counts as the cost; the order kept within a job)."""
    cases = list(BATCHES[exp])
    n = max(1, min(C["jobs"][exp], len(cases)))
    load, parts = [0] * n, [[] for _ in range(n)]
    for case in sorted(cases, key=lambda c: -_batch_size(exp, c)):
        k = load.index(min(load))
        parts[k].append(case)
        load[k] += _batch_size(exp, case)
    return [sorted(p, key=cases.index) for p in parts if p]


#: Snakemake starts the ready job of highest priority whenever a core is free (among equal
#: priorities its solver picks any). The order below puts the heads of the longest chains of
#: jobs first (bench/job_plan.py replays the plan with measured costs, docs/workflow.md "Job
#: order"): the compile jobs; the single runs, whose gather jobs feed the incline's gather job
#: and the paper table; the incline batches (their gather is the deepest); the mixed batches;
#: the shorter sweeps. work_precision (report.smk) fills the cores at the end when its
#: reference cache holds runs, and starts early when it must compute them (~10 s more).
PRIORITY = {"compile": 100, "simulate": 60, "batch_incline": 40, "batch_mixed": 30,
            "batch": 20, "work_precision": 0, "work_precision_cold": 45}


def _sim_jobs() -> dict:
    """job (rule) name -> {runs: [experiments], batches: [(experiment, case)], log, bench,
    priority}."""
    jobs = {}
    for group, exps in RUN_GROUPS.items():
        exps = [e for e in exps if ENABLED.get(e) and run_cases(e)]
        if exps:
            jobs[f"simulate_{group}"] = {"runs": exps, "batches": [],
                                         "log": f"{LOG}/simulate/{group}.log",
                                         "bench": f"{BENCH}/simulate/{group}.tsv",
                                         "priority": PRIORITY["simulate"]}
    for exp in BATCHES:
        if not ENABLED.get(exp):
            continue
        for k, part in enumerate(_deal(exp), 1):
            jobs[f"batch_{exp}_{k}"] = {"runs": [], "batches": [(exp, c) for c in part],
                                        "log": f"{LOG}/batch/{exp}/{k}.log",
                                        "bench": f"{BENCH}/batch/{exp}/{k}.tsv",
                                        "priority": PRIORITY.get(f"batch_{exp}",
                                                                 PRIORITY["batch"])}
    return jobs


def sim_outputs(job) -> list:
    return ([f for e in job["runs"] for f in run_files(e)]
            + [f"{RES}/{e}/batches/{c}.nc" for e, c in job["batches"]])


def sim_inputs(job) -> list:
    """Scene files the job's runs read (the clump scenes)."""
    return sorted({f for e in job["runs"] for f, _ in run_cases(e).values() if f})


def sim_command(job) -> str:
    steps = [f"run --cases {cases_arg(e)} --outdir {RES}/{e}/runs" for e in job["runs"]]
    steps += [f"batch -o {RES}/{e}/batches/{c}.nc {batch_args(e, c)}" for e, c in job["batches"]]
    return _chain(steps, job["bench"])


def run_files(exp) -> list:
    """Every single-run file of one experiment: its cases and the runs made for recordings."""
    return [f"{RES}/{exp}/runs/{c}.nc" for c in run_cases(exp)]


def _gather_jobs() -> dict:
    """job (rule) name -> {experiments, inputs, outputs (unnamed, named), command, log, bench}."""
    jobs = {}
    for group, exps in GATHER_GROUPS.items():
        exps = [e for e in exps if ENABLED.get(e)]
        summed = [e for e in exps if e in SUMMARIZED]
        figs = [e for e in exps if e in FIGURES]
        recs = {n: fs for n, (e, fs) in ALL_RECORDINGS.items()
                if e in exps and RECORD and e in RECORDED}
        if not (summed or figs or recs):
            continue
        steps = [f"summarize {' '.join(runs(e) + batches(e))} -o {summary(e)} "
                 f"--collision-index {C['mixed']['collision_index']}" for e in summed]
        named, unnamed = {}, [summary(e) for e in summed]
        inputs = [f for e in summed for f in runs(e) + batches(e)]
        if "incline" in exps:
            hz = " ".join(f"--horizontal {p}" for p in incline_horizontal_inputs())
            steps.append(f"incline-report {summary('incline')} {hz} "
                         f"-o {RES}/incline/incline.md --nc {RES}/incline/incline_tables.nc")
            named["incline_md"] = report(f"{RES}/incline/incline.md",
                                         caption="../report/incline.rst", category="Incline")
            unnamed.append(f"{RES}/incline/incline_tables.nc")
        for e in figs:
            steps.append(f"figure {figure_args(e)}")
            named.update(figure_outputs(e))
            inputs += figure_inputs(e)
        if recs:
            steps.append(f"record --cases {shlex.quote(json.dumps(recs, separators=(',', ':')))}"
                         f" --outdir {RES}/recordings --fps {C['recording']['fps']}")
            unnamed += [f"{RES}/recordings/{n}.rrd" for n in recs]
            inputs += [f for fs in recs.values() for f in fs]
        own = set(unnamed) | {str(v) for v in named.values()}
        bench = f"{BENCH}/gather/{group}.tsv"
        jobs[f"gather_{group}"] = {
            "experiments": exps, "inputs": sorted(set(inputs) - own), "unnamed": unnamed,
            "named": named, "command": ("CI=true " if recs else "") + _chain(steps, bench),
            "log": f"{LOG}/gather/{group}.log", "bench": bench}
    return jobs


SIM_JOBS = _sim_jobs()
GATHER_JOBS = _gather_jobs()


def compiled() -> list:
    """The compile jobs' outputs, inputs of every simulation job (`ancient`: they order the
    jobs of one invocation; a recompile does not make the results out of date)."""
    return [ancient(f"{RES}/compiled/{p}.txt") for p in COMPILE_PARTS]


def benchmark_files() -> list:
    """The benchmark TSV of every job `rule all` runs (inputs of rule benchmarks)."""
    out = [f"{BENCH}/compile/{p}.tsv" for p in COMPILE_PARTS]
    out += [j["bench"] for j in SIM_JOBS.values()] + [j["bench"] for j in GATHER_JOBS.values()]
    if C["comparison"]:
        out.append(f"{BENCH}/compare/paper_comparison.tsv")
    if ENABLED.get("work_precision"):
        out.append(f"{BENCH}/work_precision/work_precision.tsv")
    return out

def all_targets() -> list:
    t = [summary(e) for e in SUMMARIZED if ENABLED.get(e)]
    if ENABLED.get("energy_budget"):
        t += runs("energy_budget")
    t += enabled_figures()
    if C["comparison"]:
        t += [f"{RES}/paper_comparison.md", f"{RES}/paper_comparison.csv"]
    t += [r for e in RECORDED for r in recordings(e)]
    if ENABLED.get("work_precision"):
        t += [WORK_PRECISION["nc"], WORK_PRECISION["png"]]
    if ENABLED.get("incline"):
        t += [f"{RES}/incline/incline.md", f"{RES}/incline/incline_tables.nc"]
    if C["benchmarks"]:
        t += [f"{RES}/benchmarks.csv", f"{RES}/benchmarks_by_rule.csv"]
    return t

