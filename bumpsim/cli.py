"""Command line: ``bumpsim run SCENE.yaml -o out.nc [--set key=value ...]`` and friends.

Bad input exits with code 2 and one line on stderr, leaving no output file.
"""
from __future__ import annotations

import argparse
import sys

from .scene import SceneError

EXIT_BAD_INPUT = 2


def _cmd_run(args) -> int:
    from .api import run
    from .result import write_netcdf
    from .scene import load_scene

    scene = load_scene(args.scene, args.set)
    ds = run(scene)
    write_netcdf(ds, args.output)
    if not args.quiet:
        a = ds.attrs
        print(f"{args.output}: status={a['status']} S_stop={a['S_stop']:.6g} m "
              f"rest_trough={a['rest_trough']} collisions={ds.sizes['collision']} "
              f"energy_residual={a['energy_residual']:.2e} steps={a['steps']} "
              f"wall={a['wall_seconds']:.3f} s")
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


def _cmd_record(args) -> int:
    from pathlib import Path

    from .record import check_result, record
    from .result import open_result

    datasets = {}
    for name in args.results:
        f = Path(name)
        if not f.is_file():
            raise ValueError(f"{f}: no such file")
        try:
            ds = open_result(f)
        except Exception as exc:  # netCDF4/xarray raise OSError, ValueError, ...
            raise ValueError(f"{f}: not a NetCDF file ({type(exc).__name__})") from None
        check_result(str(f), ds)
        key, i = f.stem, 2
        while key in datasets:
            key, i = f"{f.stem}_{i}", i + 1
        datasets[key] = ds
    if not args.fps >= 0 or (args.plot_fps is not None and not args.plot_fps >= 0):
        raise ValueError("--fps/--plot-fps must be >= 0 (0 = every sample)")
    out = record(datasets, args.output, fps=args.fps or float("inf"),
                 plot_fps=None if args.plot_fps is None else (args.plot_fps or float("inf")))
    if not args.quiet:
        print(f"{out}: {len(datasets)} case(s) ({', '.join(datasets)}), "
              f"{out.stat().st_size} bytes")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="bumpsim",
        description="Simulate a disc travelling over a row of fixed discs (DEM or exact rigid "
                    "model) and write the result as NetCDF.")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="simulate a scene and write a NetCDF result")
    r.add_argument("scene", nargs="?", default=None,
                   help="scene YAML file (default: the paper's validation scene)")
    r.add_argument("-o", "--output", required=True, help="output NetCDF file")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key, e.g. --set contact.damping=0.9 (repeatable)")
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

    c = sub.add_parser("record", help="write a rerun recording (.rrd) of one or more results "
                                      "(open it with `rerun FILE.rrd`)")
    c.add_argument("results", nargs="+", help="result NetCDF file(s); series are named by "
                                              "the file stems")
    c.add_argument("-o", "--output", required=True, help="output .rrd file")
    c.add_argument("--fps", type=float, default=60.0,
                   help="frames per simulated second of the 2D scene (0 = every sample; "
                        "default 60)")
    c.add_argument("--plot-fps", type=float, default=None,
                   help="samples per simulated second of the plots (default: --fps)")
    c.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    c.set_defaults(func=_cmd_record)

    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (SceneError, ValueError) as exc:
        print(f"bumpsim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
