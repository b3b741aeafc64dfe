"""Command line: ``bumpsim run SCENE.yaml -o out.nc [--set key=value ...]`` and friends.

Bad input exits with code 2 and one line on stderr, leaving no output file.
"""
from __future__ import annotations

import argparse
import sys

from .errors import SceneError

EXIT_BAD_INPUT = 2
_IMPORTED = __import__("time").perf_counter()


def _parse_cases(text: str) -> dict:
    """``--cases``: inline JSON/YAML or a YAML/JSON file, ``{name: {scene: PATH|null, set:
    {dotted.key: value}}}`` -> ``{name: (scene, [(key, value), ...])}``."""
    from pathlib import Path

    from .scene import yaml_load

    raw = text if text.lstrip().startswith("{") else None
    if raw is None:
        if not Path(text).is_file():
            raise SceneError(f"--cases {text!r}: no such file (or give an inline mapping)")
        raw = Path(text).read_text()
    try:
        cases = yaml_load(raw)
    except Exception as exc:  # yaml.YAMLError, with the file's position
        raise SceneError(f"--cases: cannot parse: {exc}") from None
    if not isinstance(cases, dict) or not cases:
        raise SceneError("--cases: expected a non-empty mapping {name: {scene: ..., set: {...}}}")
    out = {}
    for name, spec in cases.items():
        spec = {} if spec is None else spec
        if (not isinstance(name, str) or not name or "/" in name or name.startswith(".")
                or not isinstance(spec, dict) or set(spec) - {"scene", "set"}):
            raise SceneError(f"--cases: case {name!r}: expected a file-name-safe name mapped to "
                             "{scene: PATH|null, set: {key: value}}")
        sets = spec.get("set") or {}
        if not isinstance(sets, dict):
            raise SceneError(f"--cases: case {name!r}: 'set' must map dotted keys to values")
        out[name] = (spec.get("scene"), list(sets.items()))
    return out


def _run_one(scene, output, quiet) -> None:
    """Simulate a built scene and write its result (no xarray: result.write_fields)."""
    from .result import result_fields, write_fields
    from .solvers import simulate

    fields = result_fields(scene, simulate(scene))
    write_fields(fields, output)
    a = fields[2]
    if a.get("status_reason"):
        print(f"bumpsim: warning: {output}: run ended {a['status']}: {a['status_reason']}",
              file=sys.stderr)
    if not quiet:
        print(f"{output}: status={a['status']} S_stop={a['S_stop']:.6g} m "
              f"rest_trough={a['rest_trough']} collisions={len(fields[0]['collision_t'][1])} "
              f"energy_residual={a['energy_residual']:.2e} steps={a['steps']} "
              f"wall={a['wall_seconds']:.3f} s")


def _cmd_run(args) -> int:
    # no xarray on this path: the result is written with netCDF4 directly, which keeps the
    # fixed cost of a run process low (issue 11; bench/startup.py)
    from pathlib import Path

    from .scene import load_scene

    if args.cases is None:
        if args.output is None or args.outdir is not None:
            raise SceneError("run: give -o OUTPUT (or --cases CASES --outdir DIR)")
        _run_one(load_scene(args.scene, args.set), args.output, args.quiet)
        return 0
    if args.outdir is None or args.output is not None or args.scene is not None:
        raise SceneError("run --cases: give --outdir DIR (and no SCENE or -o; each case names "
                         "its scene)")
    # every case is validated before anything runs: bad input leaves no output at all
    scenes = {}
    for name, (source, sets) in _parse_cases(args.cases).items():
        try:
            scenes[name] = load_scene(source, list(args.set) + sets)
        except SceneError as exc:
            raise SceneError(f"case {name}: {exc}") from None
    for name, scene in scenes.items():
        _run_one(scene, Path(args.outdir) / f"{name}.nc", args.quiet)
    return 0


def _cmd_scene(args) -> int:
    from .scene import load_scene

    scene = load_scene(args.scene, args.set)
    sys.stdout.write(scene.to_yaml())
    return 0


def _cmd_restitution(args) -> int:
    from .contact import damping_for_restitution, restitution

    kw = dict(law=args.law, dashpot=args.dashpot, dashpot_stiffness_mode=args.dashpot_stiffness,
              mass_ratio=args.mass_ratio)
    if args.inverse:
        for e in args.values:
            print(f"e={e:.6g} beta={damping_for_restitution(e, **kw):.10f}")
    else:
        for b in args.values:
            print(f"beta={b:.6g} e={restitution(b, **kw):.10f}")
    return 0


def _cmd_compile(args) -> int:
    from .precompile import compile_kernels
    from .solvers.kernels import KERNELS

    names = [n.strip() for n in (args.kernels or ",".join(KERNELS)).split(",") if n.strip()]
    unknown = [n for n in names if n not in KERNELS]
    if unknown or not names:
        raise ValueError(f"--kernels {args.kernels!r}: expected names among "
                         f"{', '.join(KERNELS)} (comma-separated)")

    def progress(name, r):
        if r["error"]:
            print(f"bumpsim: warning: kernel {name}: no AOT module ({r['error']}); numba's JIT "
                  "cache is used", file=sys.stderr)
        if not args.quiet:
            how = (f"AOT module, {r['jit_calls']} warm-up call(s) through the JIT" if r["aot"]
                   else "numba's JIT cache")
            print(f"kernel {name}: {how}, {r['seconds']:.2f} s")

    compile_kernels(names, use_aot=not args.jit, progress=progress)
    return 0


def _load_results(files) -> dict:
    """Result files -> {series name (file stem, made unique): Dataset}, each checked."""
    from pathlib import Path

    from .record import check_result
    from .result import open_shared

    datasets = {}
    for name in files:
        f = Path(name)
        ds = open_shared(f)   # a gather job's figures read the same files
        check_result(str(f), ds)
        key, i = f.stem, 2
        while key in datasets:
            key, i = f"{f.stem}_{i}", i + 1
        datasets[key] = ds
    return datasets


def _cmd_record(args) -> int:
    from pathlib import Path

    from .record import record

    if not args.fps >= 0 or (args.plot_fps is not None and not args.plot_fps >= 0):
        raise ValueError("--fps/--plot-fps must be >= 0 (0 = every sample)")
    if args.cases is None:
        if not args.results or args.output is None or args.outdir is not None:
            raise ValueError("record: give RESULT... -o OUTPUT.rrd (or --cases CASES --outdir "
                             "DIR)")
        jobs = {Path(args.output): args.results}
    else:
        if args.results or args.output is not None or args.outdir is None:
            raise ValueError("record --cases: give --outdir DIR (and no RESULT or -o)")
        from .scene import yaml_load

        text = args.cases
        raw = text if text.lstrip().startswith("{") else (
            Path(text).read_text() if Path(text).is_file() else None)
        cases = yaml_load(raw) if raw is not None else None
        if not isinstance(cases, dict) or not cases or not all(
                isinstance(k, str) and k and "/" not in k and isinstance(v, list) and v
                for k, v in cases.items()):
            raise ValueError(f"--cases {text!r}: expected a file or an inline mapping "
                             "{recording name: [result files]}")
        jobs = {Path(args.outdir) / f"{k}.rrd": v for k, v in cases.items()}
    # every input is checked before anything is written
    loaded = {out: _load_results(files) for out, files in jobs.items()}
    for out, datasets in loaded.items():
        out = record(datasets, out, fps=args.fps or float("inf"),
                     plot_fps=None if args.plot_fps is None else (args.plot_fps or float("inf")))
        if not args.quiet:
            print(f"{out}: {len(datasets)} case(s) ({', '.join(datasets)}), "
                  f"{out.stat().st_size} bytes")
    return 0


# ------------------------------------------------------------- experiments (the workflow's CLI)
def _cmd_batch(args) -> int:
    # no xarray on this path: the summary is written with netCDF4 directly (the file
    # write_netcdf writes for its Dataset), which keeps a batch job's fixed cost low (issue 11)
    from .experiments.batch import batch_fields, parse_sweep
    from .result import write_fields

    fields = batch_fields(args.scene, args.set, [parse_sweep(t) for t in args.sweep],
                          runs_dir=args.runs_dir, collision_index=args.collision_index,
                          show_progress=not args.quiet)
    write_fields(fields, args.output)
    if not args.quiet:
        data = fields[0]
        st = data["status"][1]
        print(f"{args.output}: {len(st)} runs, {int((st == 1).sum())} at rest, "
              f"kernel {float(data['wall_seconds'][1].sum()):.2f} s")
    return 0


def _cmd_summarize(args) -> int:
    from .experiments import summarize
    from .result import write_netcdf

    ds = summarize(args.inputs, collision_index=args.collision_index,
                   show_progress=not args.quiet)
    write_netcdf(ds, args.output)
    if not args.quiet:
        print(f"{args.output}: {ds.sizes['run']} runs")
    return 0


def _cmd_figure(args) -> int:
    from .plots import FIGURES, make_figure

    if args.list:
        for name, (_, desc, needs) in sorted(FIGURES.items()):
            print(f"{name:16s} [{needs}] {desc}")
        return 0
    names = [n for n in (args.name or "").split(",") if n]
    if not names or len(args.output) != len(names):
        raise ValueError("figure: give NAME[,NAME...], input files and one -o OUTPUT.png per "
                         "name (or --list)")
    for name, output in zip(names, args.output):  # one process draws them all
        out = make_figure(name, args.inputs, output)
        if not args.quiet:
            print(f"{out}: figure {name}")
    return 0


def _cmd_compare(args) -> int:
    import os

    from .experiments import compare, write_comparison

    inputs = {}
    for item in args.input:
        if "=" not in item:
            raise ValueError(f"--input {item!r}: expected NAME=PATH")
        name, path = item.split("=", 1)
        if not os.path.isfile(path):    # a row is "not run" when its input is not given
            raise ValueError(f"--input {item}: no such file")
        inputs[name] = path
    rows = compare(inputs)
    write_comparison(rows, args.output, args.csv, sources=inputs)
    if not args.quiet:
        verdicts = [r.row()["result"] for r in rows]
        print(f"{args.output}: {verdicts.count('pass')} pass, {verdicts.count('FAIL')} fail, "
              f"{verdicts.count('not run')} not run")
    return 0


def _cmd_benchmarks(args) -> int:
    from .experiments import collect_benchmarks

    from .result import atomic_output

    jobs, by_rule = collect_benchmarks(args.inputs, root=args.root)
    with atomic_output(args.output) as tmp:
        jobs.to_csv(tmp, index=False)
    if args.by_rule:
        with atomic_output(args.by_rule) as tmp:
            by_rule.to_csv(tmp, index=False)
    if not args.quiet:
        print(by_rule.to_string(index=False))
    return 0


def _cmd_incline_report(args) -> int:
    from pathlib import Path

    from .experiments.incline import report
    from .result import atomic_output, open_shared, write_netcdf

    for f in [args.summary, *args.horizontal]:
        if not Path(f).is_file():
            raise ValueError(f"{f}: no such file")
    ds = open_shared(args.summary)   # the incline figures of the same job read them again
    if not ds.attrs.get("bumpsim_summary"):
        raise ValueError(f"{args.summary}: not a bumpsim summary")
    md, tables = report(ds, [open_shared(h) for h in args.horizontal])
    with atomic_output(args.output) as tmp:
        Path(tmp).write_text(md)
    if args.nc:
        write_netcdf(tables, args.nc)
    if not args.quiet:
        print(f"{args.output}: incline tables from {ds.sizes['run']} runs")
    return 0


def _add_experiment_commands(sub) -> None:
    b = sub.add_parser("batch", help="run many scenes (a cartesian --sweep) in one process and "
                                     "write their summary NetCDF (tqdm progress on stderr)")
    b.add_argument("scene", nargs="?", default=None, help="base scene YAML (default: validation)")
    b.add_argument("-o", "--output", required=True, help="summary NetCDF file")
    b.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a key for every case (repeatable)")
    b.add_argument("--sweep", action="append", default=[], metavar="KEY=V1,V2|KEY=A:B",
                   help="values of a key (integers A:B = range(A, B)); several --sweep form "
                        "their cartesian product")
    b.add_argument("--runs-dir", default=None, help="also write every run's result here")
    b.add_argument("--collision-index", type=int, default=15,
                   help="k of the 'energy at the k-th primary collision' metrics (default 15)")
    b.add_argument("-q", "--quiet", action="store_true")
    b.set_defaults(func=_cmd_batch)

    s = sub.add_parser("summarize", help="gather run results and/or summaries into one summary")
    s.add_argument("inputs", nargs="+", help="result or summary NetCDF files")
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--collision-index", type=int, default=15)
    s.add_argument("-q", "--quiet", action="store_true")
    s.set_defaults(func=_cmd_summarize)

    f = sub.add_parser("figure", help="draw a figure of the paper from results (PNG)")
    f.add_argument("name", nargs="?", help="figure name, or several separated by commas "
                                            "(see --list)")
    f.add_argument("inputs", nargs="*", help="result and/or summary NetCDF files")
    f.add_argument("-o", "--output", action="append", default=[],
                   help="output PNG (once per figure name, in order)")
    f.add_argument("--list", action="store_true", help="list the figures")
    f.add_argument("-q", "--quiet", action="store_true")
    f.set_defaults(func=_cmd_figure)

    c = sub.add_parser("compare", help="table of the paper's numbers vs ours (Markdown + CSV)")
    c.add_argument("--input", action="append", default=[], metavar="NAME=PATH",
                   help="validation, damping, energy_budget (a run), energy_loss, gap_sweep, "
                        "mixed, conventions, clumps (summaries)")
    c.add_argument("-o", "--output", required=True, help="Markdown file")
    c.add_argument("--csv", required=True, help="CSV file")
    c.add_argument("-q", "--quiet", action="store_true")
    c.set_defaults(func=_cmd_compare)

    n = sub.add_parser("incline-report", help="the incline tables (SPEC §9, docs/incline.md): "
                                              "v-bar(theta), friction law, independence, "
                                              "trapping, phase boundaries, random spacing")
    n.add_argument("summary", help="the incline summary (results/incline/summary.nc)")
    n.add_argument("--horizontal", action="append", default=[], metavar="SUMMARY",
                   help="summaries of level runs for the horizontal friction law (Figs. 7-8: "
                        "validation, damping); repeatable")
    n.add_argument("-o", "--output", required=True, help="Markdown file")
    n.add_argument("--nc", default=None, help="also the tables as NetCDF")
    n.add_argument("-q", "--quiet", action="store_true")
    n.set_defaults(func=_cmd_incline_report)

    m = sub.add_parser("benchmarks", help="one CSV from Snakemake benchmark TSVs")
    m.add_argument("inputs", nargs="+", help="benchmark TSV files <root>/<rule>/<job>.tsv")
    m.add_argument("-o", "--output", required=True, help="CSV, one row per job")
    m.add_argument("--by-rule", default=None, help="CSV, one row per rule")
    m.add_argument("--root", default=None, help="folder the rule/job names are relative to "
                                                "(default: the last folder named benchmarks)")
    m.add_argument("-q", "--quiet", action="store_true")
    m.set_defaults(func=_cmd_benchmarks)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="bumpsim",
        description="Simulate a disc travelling over a row of fixed discs (DEM or exact rigid "
                    "model) and write the result as NetCDF.")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="simulate a scene and write a NetCDF result")
    r.add_argument("scene", nargs="?", default=None,
                   help="scene YAML file (default: the paper's validation scene)")
    r.add_argument("-o", "--output", help="output NetCDF file")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key, e.g. --set contact.damping=0.9 (repeatable; "
                        "with --cases: applied to every case before its own keys)")
    r.add_argument("--cases", metavar="CASES",
                   help="several runs in one process (one numba load): a YAML/JSON file or "
                        "an inline mapping {name: {scene: PATH|null, set: {key: value}}}; "
                        "writes OUTDIR/<name>.nc for each; all are validated first")
    r.add_argument("--outdir", help="output folder of --cases")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    r.set_defaults(func=_cmd_run)

    s = sub.add_parser("scene", help="print the resolved scene (all defaults filled) as YAML")
    s.add_argument("scene", nargs="?", default=None)
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    s.set_defaults(func=_cmd_scene)

    e = sub.add_parser("restitution", help="restitution e of a head-on impact for damping β "
                                           "(or β for e with --inverse)")
    e.add_argument("values", nargs="+", type=float)
    e.add_argument("--law", choices=["hertz", "linear"], default="hertz")
    e.add_argument("--dashpot", choices=["full", "no_tension"], default="full")
    e.add_argument("--dashpot-stiffness", choices=["tangent", "secant"], default="tangent")
    e.add_argument("--mass-ratio", type=float, default=1.0,
                   help="m_c/m of the dashpot (1 for damping_mass body)")
    e.add_argument("--inverse", action="store_true", help="values are e; print β")
    e.set_defaults(func=_cmd_restitution)

    k = sub.add_parser("compile", help="compile the kernels ahead of time (numba.pycc, into "
                                       "numba's cache folder) and warm numba's JIT cache: "
                                       "cheap when all is built")
    k.add_argument("--kernels", default=None, metavar="NAME[,NAME...]",
                   help="kernels to compile: disc, body, event, paper (default: all); one "
                        "process per kernel compiles them in parallel")
    k.add_argument("--jit", action="store_true",
                   help="fill numba's JIT cache only (no ahead-of-time module)")
    k.add_argument("-q", "--quiet", action="store_true")
    k.set_defaults(func=_cmd_compile)

    c = sub.add_parser("record", help="write a rerun recording (.rrd) of one or more results "
                                      "(open it with `rerun FILE.rrd`)")
    c.add_argument("results", nargs="*", help="result NetCDF file(s); series are named by "
                                              "the file stems")
    c.add_argument("-o", "--output", help="output .rrd file")
    c.add_argument("--cases", metavar="CASES",
                   help="several recordings in one process: a YAML/JSON file or an inline "
                        "mapping {name: [result files]}; writes OUTDIR/<name>.rrd for each "
                        "(all inputs are checked first)")
    c.add_argument("--outdir", help="output folder of --cases")
    c.add_argument("--fps", type=float, default=60.0,
                   help="frames per simulated second of the 2D scene (0 = every sample; "
                        "default 60)")
    c.add_argument("--plot-fps", type=float, default=None,
                   help="samples per simulated second of the plots (default: --fps)")
    c.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    c.set_defaults(func=_cmd_record)

    _add_experiment_commands(sub)
    ch = sub.add_parser("chain", help=f"several bumpsim commands in one process: CMD ARGS "
                                      f"{CHAIN_SEP} CMD ARGS ... (run in order; stops at the "
                                      "first that fails)")
    ch.add_argument("--benchmark", metavar="TSV", default=None,
                    help="write this process's wall time, CPU time and peak memory here at the "
                         "end (the columns of a Snakemake benchmark file)")
    ch.add_argument("commands", nargs=argparse.REMAINDER,
                    help=f"bumpsim command lines separated by {CHAIN_SEP!r}")
    ch.set_defaults(func=_cmd_chain)
    return p


#: the word that separates the commands of ``bumpsim chain``
CHAIN_SEP = "::"


def _cmd_chain(args) -> int:
    """``bumpsim chain CMD ARGS :: CMD ARGS ...``: several bumpsim commands in one process, in
    order (one interpreter start, one set of imports and numba cache loads for all of them: the
    workflow's fused jobs, docs/workflow.md). Every command line is parsed before the first
    runs; the first that fails ends the chain with its exit code."""
    steps, cur = [], []
    for word in args.commands:
        if word == CHAIN_SEP:
            steps.append(cur)
            cur = []
        else:
            cur.append(word)
    steps.append(cur)
    if any(not s for s in steps):
        raise ValueError(f"chain: an empty command (commands are separated by {CHAIN_SEP!r})")
    if any(s[0] == "chain" for s in steps):
        raise ValueError("chain: a chain cannot contain a chain")
    parser = build_parser()
    parsed = [parser.parse_args(s) for s in steps]  # bad arguments: exit 2 before any runs
    for a in parsed:
        rc = _dispatch(a)
        if rc:
            return rc
    if args.benchmark:
        _write_benchmark(args.benchmark)
    return 0


def _process_seconds() -> float:
    """Wall time since this process started (Linux: /proc; elsewhere since bumpsim.cli was
    imported)."""
    import os
    import time

    try:
        with open("/proc/self/stat") as f:
            start = float(f.read().rsplit(")", 1)[1].split()[19]) / os.sysconf("SC_CLK_TCK")
        with open("/proc/uptime") as f:
            return float(f.read().split()[0]) - start
    except (OSError, ValueError, IndexError):
        return time.perf_counter() - _IMPORTED


def _write_benchmark(path) -> None:
    """This process's own wall time, CPU time (user + system of all its threads and of the
    child processes it waited for) and peak memory as a one-row TSV with the columns of a
    Snakemake ``benchmark:`` file (s, h:m:s, max_rss in MiB, cpu_time in s; ``bumpsim
    benchmarks`` reads it): measured by the process itself, so exact and free, where Snakemake
    samples the job's processes from outside."""
    import resource

    from .result import atomic_output

    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)   # e.g. the AOT builds of compile
    user, system = me.ru_utime + kids.ru_utime, me.ru_stime + kids.ru_stime
    s = _process_seconds()
    hms = f"{int(s // 3600)}:{int(s % 3600 // 60):02d}:{int(s % 60):02d}"
    rss = max(me.ru_maxrss, kids.ru_maxrss) / (1024.0 if sys.platform != "darwin" else 2.0 ** 20)
    with atomic_output(path) as tmp, open(tmp, "w") as f:
        f.write("s\th:m:s\tmax_rss\tcpu_time\tuser\tsystem\n")
        f.write(f"{s:.4f}\t{hms}\t{rss:.2f}\t{user + system:.4f}\t{user:.4f}\t{system:.4f}\n")


def _dispatch(args) -> int:
    try:
        return args.func(args)
    except (SceneError, ValueError) as exc:
        print(f"bumpsim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _format_warning(message, category, filename, lineno, line=None) -> str:
    """bumpsim's own warnings (:class:`bumpsim.errors.TimeStepWarning`) as one line
    ``bumpsim: warning: …`` on stderr; any other warning as Python formats it."""
    from .errors import TimeStepWarning

    if issubclass(category, TimeStepWarning):
        return f"bumpsim: warning: {message}\n"
    return _PYTHON_FORMATWARNING(message, category, filename, lineno, line)


_PYTHON_FORMATWARNING = None


def main(argv=None) -> int:
    import warnings

    global _PYTHON_FORMATWARNING
    if warnings.formatwarning is not _format_warning:
        _PYTHON_FORMATWARNING = warnings.formatwarning
        warnings.formatwarning = _format_warning
    parser = build_parser()
    return _dispatch(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
