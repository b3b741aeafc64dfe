"""Work–precision of the solvers (issue 7, SPEC §7): error against wall time.

    .venv/bin/python bench/work_precision.py [--quick]
    .venv/bin/python bench/work_precision.py --plot-only [--nc F.nc --png F.png]   # redraw
    .venv/bin/python bench/work_precision.py --dem-dt 1e-4 1e-5 --paper-dt 1e-3 1e-4 \
        --dt-ref 2.5e-7 --scenes validation --nc F.nc --png F.png --md F.md   # workflow rule

Scenes: the validation scene (uniform touching 0.05 m discs, β = 0.5, v0 = 0.5 m/s) and one mixed
surface (the mixed experiment's settings: seed 2019, sample 4, 80 discs, start on disc 21,
β = 0.9, v0 = 0.5 m/s; sample 4 is the first of that seed that travels over more than a few
discs).

Methods and references
- ``dem`` at Δt = 1e-4 … 1e-7 s and at the ``dt: auto`` default; reference: a converged DEM run
  at ``DT_REF`` = 2.5e-8 s (its own error is estimated from a second run at 2·DT_REF,
  Richardson: |ref(2Δt) − ref(Δt)|/3, and written to the file; the run at 2·DT_REF is the
  ladder's own when the ladder has that step).
- ``paper`` (the paper's time-stepped rigid algorithm) at Δt = 1e-3 … 1e-6 s, and ``event``
  (exact event-driven rigid solver); reference: ``event`` with the same restitution
  (``kawaguchi``). The paper's algorithm ends at the first turning point while sliding, so its
  S_stop is compared with the event solver's ``x_first_turn``.
- the distance between the converged DEM and ``event`` with ``restitution: matched`` is recorded
  as the *model* difference (not a numerical error: it shrinks only as the stiffness grows).

Errors: ``err_S_stop = |S_stop − S_stop_ref|`` (m); ``rms_vx`` = RMS over S of
``v_x(S) − v_x,ref(S)`` (m/s), both curves taken at *first passage* (the samples where S exceeds
its running maximum, i.e. the forward sweep of Fig. 7; the rocking in the last trough is left out)
and linearly interpolated on 20 000 points of [0, min(max S, max S_ref)], from samples every
2e-5 s (the interpolation floor is then ~1e-7 m/s); ``energy_residual`` = the run's
``max |E_t − E_t(0)| / E_k(0)``. Wall time = time in the solver (kernel) of more runs with the
default output (every 1e-3 s): the median of up to ``--repeats`` timed runs (default 3), fewer
once the timed runs of the point add up to ``--timed-seconds`` (default 1 s): a cheap point is
timed more often than a costly one, whose timing is steadier (the workflow: 5 and 0.1 s,
config ``work_precision``). The runs are made without an xarray Dataset (the package's
``result_fields``, the numbers a Dataset would hold).

``--cache DIR`` keeps the runs whose numbers cannot change while the package's run-making
sources, the versions and the CPU stay the same — the converged DEM reference, the event
run with matched restitution (the model difference; ~1 s of scipy integrations of the
restitution per mixed surface) and every point's dense-output run (its errors, steps, status:
what the table shows of it besides the wall time) — in ``DIR/<key>.npz``. The wall times are
always measured (the timed runs), and each timed run's steps and status are checked against
its dense run's.

Writes ``bench/results/work_precision.nc``, ``work_precision.png`` (see
:func:`plot_work_precision`, usable by a workflow rule), ``work_precision.md``.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from _common import RESULTS, bumpsim, machine, md_table, write_text
from bumpsim.solvers import setup

DT_REF = 2.5e-8
DEM_DTS = [1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6, 5e-7, 2e-7, 1e-7]
PAPER_DTS = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6]
OUTPUT_EVERY = 2e-5        # dense samples for the error measures
TIMED_OUTPUT_EVERY = 1e-3  # the default, for the timed runs
PNG_DPI = 120
#: zlib level of the PNG (as bumpsim.plots.common: ~2x faster to encode than 6, ~5 % larger)
PNG_COMPRESS_LEVEL = 1

SCENES = {
    "validation": {"contact": {"damping": 0.5}, "start": {"vx": 0.5}},
    "mixed": {"surface": {"kind": "mixed", "count": 80, "seed": 2019, "sample": 4,
                          "radius_mean": 0.04, "radius_sd": 0.01, "gap_mean": 0.02,
                          "gap_sd": 0.0065},
              "start": {"disc": 21, "disc_policy": "next_on_envelope", "vx": 0.5},
              "contact": {"damping": 0.9}},
}


def _cfg(base, solver, output_every=OUTPUT_EVERY):
    cfg = {k: dict(v) for k, v in base.items()}
    cfg["solver"] = {"t_max": 60.0, "output_every": output_every, **solver}
    return cfg


def run(cfg):
    """One run of a scene configuration, read as its Dataset would be (``r["S"].values``,
    ``r.attrs``): :class:`bumpsim.result.RunFields` of its ``result_fields``, no xarray."""
    from bumpsim.result import RunFields, result_fields
    from bumpsim.solvers import simulate

    scene = bumpsim.load_scene(cfg)
    return RunFields(result_fields(scene, simulate(scene), provenance=False))


class DenseRun:
    """What the table needs of a dense-output run: ``attrs`` (:data:`DENSE_ATTRS` of the run's
    attributes) and ``curve``, its first-passage ``(S, v_x)`` (:func:`first_passage`);
    ``cached``: the cache file it came from ("" if it was run here)."""

    def __init__(self, attrs: dict, curve, cached: str = ""):
        self.attrs, self.curve, self.cached = attrs, curve, cached


#: the attributes of a dense run the table reads (x_first_turn: event runs only)
DENSE_ATTRS = ("S_stop", "steps", "status", "energy_residual", "x_first_turn", "x_start")


def dense_run(cfg: dict, cache_dir=None) -> DenseRun:
    """The run of ``cfg`` with dense output (the errors are measured on it), kept in the cache
    like the references (:func:`run_key`: the scene with its solver, Δt and output interval,
    the run-making sources, versions, CPU): a dense run's numbers cannot change while the key
    holds; only its wall time would, and the table's wall times come from the timed runs."""
    path = _cache_path(cfg, cache_dir)
    hit = _cache_load(path)
    if hit is not None:
        return DenseRun(hit[0], hit[1], str(path))
    ds = run(cfg)
    attrs = {}
    for k in DENSE_ATTRS:
        if k in ds.attrs:
            v = ds.attrs[k]
            attrs[k] = str(v) if isinstance(v, str) else int(v) if k == "steps" else float(v)
    out = DenseRun(attrs, first_passage(ds["S"].values, ds["vx"].values))
    _cache_save(path, {**attrs, "computed": time.strftime("%Y-%m-%d %H:%M:%S")}, out.curve)
    return out


def run_timed(base, solver, repeats=3, timed_seconds=1.0, cache_dir=None):
    """Run a scene with dense output (for the errors; :func:`dense_run`, from ``cache_dir``
    when it holds the run) and time it with the default output (the solver's own wall time):
    the median of up to ``repeats`` timed runs, stopping once they add up to
    ``timed_seconds`` (at least one). The output does not feed back into the dynamics: the
    timed runs take the dense run's steps to its status, which is checked (a cached run that
    does not agree is run again)."""
    from bumpsim.solvers import simulate

    cfg = _cfg(base, solver)
    ds = dense_run(cfg, cache_dir)
    timed = bumpsim.load_scene(_cfg(base, solver, TIMED_OUTPUT_EVERY))
    first = simulate(timed)
    if (first.steps, first.status) != (ds.attrs["steps"], ds.attrs["status"]):
        if ds.cached:
            ds = dense_run(cfg)           # a stale cache file: run it here (not saved)
        if (first.steps, first.status) != (ds.attrs["steps"], ds.attrs["status"]):
            raise RuntimeError(f"{cfg}: the timed run ({first.steps} steps, {first.status}) "
                               f"differs from the dense run ({ds.attrs['steps']}, "
                               f"{ds.attrs['status']})")
    walls = [float(first.wall_seconds)]
    while len(walls) < repeats and sum(walls) < timed_seconds:
        walls.append(float(simulate(timed).wall_seconds))
    return ds, float(np.median(walls)), len(walls)


def first_passage(S, vx):
    """The forward sweep of a trajectory: samples where S exceeds its running maximum."""
    S = np.asarray(S)
    vx = np.asarray(vx)
    keep = np.ones(len(S), dtype=bool)
    if len(S) > 1:
        prev_max = np.maximum.accumulate(S)[:-1]
        keep[1:] = S[1:] > prev_max
    return S[keep], vx[keep]


def rms_vx(ds, ref_curve, n=20000):
    """RMS of v_x(S) − v_x,ref(S) over the common forward range (first passage); ``ds`` a run
    (:func:`run`) or a :class:`DenseRun`."""
    curve = ds.curve if isinstance(ds, DenseRun) else first_passage(ds["S"].values,
                                                                    ds["vx"].values)
    return rms_curves(curve, ref_curve, n)


def rms_curves(curve, ref_curve, n=20000):
    """:func:`rms_vx` of two first-passage curves ``(S, v_x)``."""
    s, v = curve
    s_ref, v_ref = ref_curve
    hi = min(s.max(), s_ref.max())
    if hi <= 0:
        return float("nan")
    grid = np.linspace(0.0, hi, n)
    return float(np.sqrt(np.mean((np.interp(grid, s, v) - np.interp(grid, s_ref, v_ref)) ** 2)))


def record(rows, scene, method, dt, ds, wall, ref_name, ref_S, ref_curve, timed=1):
    S = float(ds.attrs["S_stop"])
    rows.append({"scene": scene, "method": method, "dt": dt, "wall_seconds": wall,
                 "timed_runs": int(timed),
                 "steps": int(ds.attrs["steps"]), "status": ds.attrs["status"], "S_stop": S,
                 "err_S_stop": abs(S - ref_S), "rms_vx": rms_vx(ds, ref_curve),
                 "energy_residual": float(ds.attrs["energy_residual"]), "reference": ref_name})
    r = rows[-1]
    print(f"  {scene:10s} {method:6s} dt={dt:9.3g} wall={wall:8.4f}s (x{timed}) S={S:.9f} "
          f"errS={r['err_S_stop']:.2e} rms_vx={r['rms_vx']:.2e} eres={r['energy_residual']:.2e} "
          f"{r['status']}", flush=True)


#: package files that cannot change a run's numbers (left out of the cache key)
_NOT_IN_KEY = ("plots/", "experiments/", "record.py", "cli.py")


def run_key(cfg: dict) -> str:
    """Cache key of a run: SHA-256 of its scene configuration (solver, Δt, output interval
    included), the sources of the package that make a run (every ``bumpsim/**/*.py`` and the
    scene schema except plots, experiments, recordings and the CLI), the
    numpy/numba/llvmlite/Python versions and the CPU model (numba compiles for the host CPU).
    Any change of these invalidates the cached run."""
    import hashlib
    import json
    import platform
    from importlib.metadata import version
    from pathlib import Path

    pkg = Path(bumpsim.__file__).resolve().parent
    h = hashlib.sha256()
    cpu = machine()["cpu"]
    h.update(json.dumps({"scene": cfg, "numpy": np.__version__,
                         "numba": version("numba"), "llvmlite": version("llvmlite"),
                         "python": platform.python_version(), "cpu": cpu},
                        sort_keys=True).encode())
    files = sorted(p for p in [*pkg.rglob("*.py"), pkg / "schemas" / "scene.schema.yaml"]
                   if not any(p.relative_to(pkg).as_posix().startswith(x) for x in _NOT_IN_KEY))
    for f in files:
        h.update(f.relative_to(pkg).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:20]


def reference_key(base: dict, dt_ref: float) -> str:
    """:func:`run_key` of the DEM reference of a scene at ``dt_ref``."""
    return run_key(_cfg(base, {"dt": dt_ref}))


def _cache_path(cfg, cache_dir):
    from pathlib import Path

    return Path(cache_dir) / f"{run_key(cfg)}.npz" if cache_dir else None


def _cache_load(path):
    """``(meta dict, (S, v_x) curve)`` of a cached run, or None."""
    import json

    if path is None or not path.is_file():
        return None
    with np.load(path) as z:
        return json.loads(str(z["meta"])), (z["S"], z["vx"])


def _cache_save(path, meta, curve):
    import json

    from bumpsim.result import atomic_output

    if path is not None:
        with atomic_output(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, S=curve[0], vx=curve[1], meta=json.dumps(meta))


def reference(base: dict, dt_ref: float, ladder: dict, cache_dir=None) -> dict:
    """The converged DEM reference of a scene at ``dt_ref`` and its own error (Richardson,
    from the run at ``2 dt_ref``: the ladder's own when it has that step): what the table needs
    of them, ``{"curve": (S, v_x) first passage, "S_stop", "status", "wall", "energy_residual",
    "err_S_stop", "rms_vx", "cached"}``. With ``cache_dir`` the result is kept in
    ``<cache_dir>/<key>.npz`` (:func:`reference_key`: scene, Δt, the run-making sources,
    versions, CPU) and reused while the key holds: the same numbers without the 5e-7 s runs."""
    path = _cache_path(_cfg(base, {"dt": dt_ref}), cache_dir)
    twice = [dt for dt in ladder if abs(dt - 2 * dt_ref) <= 1e-12 * dt]
    hit = _cache_load(path)
    if hit is not None:
        ref, ref["curve"] = hit
        if twice:       # the partner is a ladder run (not cached): its numbers from it
            ref2 = ladder[twice[0]][0]
            ref["err_S_stop"] = abs(float(ref2.attrs["S_stop"]) - ref["S_stop"]) / 3
            ref["rms_vx"] = rms_vx(ref2, ref["curve"]) / 3
        ref["cached"] = str(path)
        return ref
    ds = run(_cfg(base, {"dt": dt_ref}))
    curve = first_passage(ds["S"].values, ds["vx"].values)
    ref2 = ladder[twice[0]][0] if twice else run(_cfg(base, {"dt": 2 * dt_ref}))
    ref = {"S_stop": float(ds.attrs["S_stop"]), "status": str(ds.attrs["status"]),
           "wall": float(ds.attrs["wall_seconds"]),
           "energy_residual": float(ds.attrs["energy_residual"]),
           "err_S_stop": abs(float(ref2.attrs["S_stop"]) - float(ds.attrs["S_stop"])) / 3,
           "rms_vx": rms_vx(ref2, curve) / 3,
           "computed": time.strftime("%Y-%m-%d %H:%M:%S"), "dt_ref": dt_ref}
    _cache_save(path, ref, curve)
    ref["curve"] = curve
    ref["cached"] = ""
    return ref


def matched_event(base: dict, cache_dir=None) -> dict:
    """The event run with matched restitution (the model difference to the converged DEM):
    ``{"S_stop", "curve", "cached"}``, kept in the cache like :func:`reference` (its
    restitution per base disc is a scipy integration each: ~1 s on a mixed surface, whose
    base discs differ)."""
    cfg = _cfg(base, {"method": "event", "restitution": "matched"})
    path = _cache_path(cfg, cache_dir)
    hit = _cache_load(path)
    if hit is not None:
        meta, curve = hit
        return {**meta, "curve": curve, "cached": str(path)}
    ds = run(cfg)
    curve = first_passage(ds["S"].values, ds["vx"].values)
    meta = {"S_stop": float(ds.attrs["S_stop"]), "computed": time.strftime("%Y-%m-%d %H:%M:%S")}
    _cache_save(path, meta, curve)
    return {**meta, "curve": curve, "cached": ""}


def measure(quick=False, dem_dts=None, paper_dts=None, dt_ref=None, scenes=None,
            cache_dir=None, repeats=3, timed_seconds=1.0):
    """Run the benchmark. ``dem_dts``, ``paper_dts``, ``dt_ref``, ``scenes`` (names of
    :data:`SCENES`) override the defaults (those of ``quick`` when it is set); ``cache_dir``:
    keep the DEM references and the matched event runs there (:func:`reference`,
    :func:`matched_event`); ``repeats``, ``timed_seconds``: the timing rule of
    :func:`run_timed`."""
    if dem_dts is None:
        dem_dts = [1e-4, 1e-5, 1e-6] if quick else DEM_DTS
    if paper_dts is None:
        paper_dts = [1e-3, 1e-4, 1e-5] if quick else PAPER_DTS
    if dt_ref is None:
        dt_ref = 2.5e-7 if quick else DT_REF
    dem_dts, paper_dts = list(dem_dts), list(paper_dts)
    timing = {"repeats": repeats, "timed_seconds": timed_seconds, "cache_dir": cache_dir}
    for solver in ({"dt": 1e-4}, {"method": "paper"}, {"method": "event"}):
        # kernel load (AOT module or JIT) before the first timed run: 0.1 s of simulated time
        run(_cfg(SCENES["validation"], {**solver, "t_max": 0.1}, TIMED_OUTPUT_EVERY))
    rows, refs = [], {}
    for scene in scenes or list(SCENES):
        base = SCENES[scene]
        print(f"{scene}: DEM reference at dt = {dt_ref:g} s", flush=True)
        t0 = time.perf_counter()
        auto = setup.time_step(bumpsim.load_scene(_cfg(base, {})))
        dem = {dt: run_timed(base, {"dt": dt}, **timing) for dt in dem_dts + [auto]}
        dense = [d for d, _, _ in dem.values()]
        ref = reference(base, dt_ref, {dt: dem[dt] for dt in dem_dts}, cache_dir)
        curve, ref_S = ref["curve"], ref["S_stop"]
        info = {"dt_ref": dt_ref, "S_stop_ref": ref_S, "status_ref": ref["status"],
                "wall_ref": ref["wall"],
                "ref_err_S_stop_richardson": ref["err_S_stop"],
                "ref_rms_vx_richardson": ref["rms_vx"],
                "ref_energy_residual": ref["energy_residual"],
                "ref_cached": ref["cached"]}
        print(f"  reference and DEM runs done in {time.perf_counter() - t0:.0f} s: {info}",
              flush=True)
        for dt, (ds, wall, n) in dem.items():
            record(rows, scene, "dem_auto" if dt == auto else "dem", dt, ds, wall,
                   f"dem dt={dt_ref:g}", ref_S, curve, n)
        # rigid: event (kawaguchi) is the reference of paper
        ev, wall_ev, n = run_timed(base, {"method": "event"}, **timing)
        ev_curve = ev.curve
        dense.append(ev)
        ev_turn = float(ev.attrs["x_first_turn"]) - float(ev.attrs["x_start"])
        record(rows, scene, "event", float("nan"), ev, wall_ev, "event (itself)",
               float(ev.attrs["S_stop"]), ev_curve, n)
        for dt in paper_dts:
            ds, wall, n = run_timed(base, {"method": "paper", "paper_dt": dt}, **timing)
            dense.append(ds)
            record(rows, scene, "paper", dt, ds, wall, "event x_first_turn", ev_turn, ev_curve,
                   n)
        # model difference: converged DEM against event with matched restitution
        evm = matched_event(base, cache_dir)
        info.update({"event_S_stop": float(ev.attrs["S_stop"]), "event_x_first_turn_S": ev_turn,
                     "event_matched_S_stop": evm["S_stop"],
                     "event_matched_cached": evm["cached"],
                     "model_diff_S_stop_dem_vs_event_matched": abs(ref_S - evm["S_stop"]),
                     "model_diff_rms_vx_dem_vs_event_matched": rms_curves(curve, evm["curve"]),
                     "dt_auto": auto,
                     "dense_runs": len(dense),
                     "dense_runs_cached": sum(bool(d.cached) for d in dense)})
        refs[scene] = info
    return rows, refs


def table_fields(rows, refs, meta, timing):
    """The rows, the references and the machine as ``(data_vars, coords, attrs)``
    (``bumpsim.result.write_fields`` writes them: the file xarray wrote before, without
    xarray): dimension ``run``, a variable per column."""
    rule = (f"median of up to {timing['repeats']} timed runs, fewer once they add up to "
            f"{timing['timed_seconds']:g} s")
    units = {"dt": ("s", "time step (NaN: event-driven)"),
             "wall_seconds": ("s", f"wall time in the solver ({rule})"),
             "timed_runs": ("1", "timed runs behind wall_seconds"),
             "steps": ("1", "time steps (dem, paper) or events (event)"),
             "S_stop": ("m", "final displacement from the start"),
             "err_S_stop": ("m", "|S_stop - S_stop of the reference|"),
             "rms_vx": ("m s-1", "RMS of v_x(S) - v_x,ref(S), first passage, common S range"),
             "energy_residual": ("1", "max |E_t - E_t(0)| / E_k(0) of the run")}
    data = {}
    for key in ("scene", "method", "status", "reference"):
        data[key] = (("run",), np.array([r[key] for r in rows], dtype=object),
                     {"long_name": key})
    for key, (u, ln) in units.items():
        dtype = np.int64 if key in ("steps", "timed_runs") else np.float64
        data[key] = (("run",), np.array([r[key] for r in rows], dtype=dtype),
                     {"units": u, "long_name": ln})
    attrs = {"title": "bumpsim work-precision benchmark (bench/work_precision.py)",
             "description": __doc__, "timing_repeats": timing["repeats"],
             "timing_timed_seconds": timing["timed_seconds"]}
    for scene, info in refs.items():
        for k, v in info.items():
            attrs[f"{scene}_{k}"] = v
    for k, v in meta.items():
        attrs[f"machine_{k}"] = str(v)
    return data, {}, attrs


def read_table(nc_path):
    """``(columns, attrs)`` of ``work_precision.nc``: name -> numpy array, global attributes."""
    import netCDF4

    with netCDF4.Dataset(nc_path) as nc:
        nc.set_auto_mask(False)
        cols = {k: np.asarray(v[...]) for k, v in nc.variables.items()}
        return cols, {k: nc.getncattr(k) for k in nc.ncattrs()}


def plot_work_precision(nc_path, png_path):
    """Draw the work–precision figure from ``work_precision.nc``: one row per scene, columns
    |ΔS_stop|, RMS Δv_x(S), energy residual against wall time (log–log); DEM points labelled by
    Δt, the ``dt: auto`` default starred, ``event`` as a vertical line (its wall time), the DEM–
    event model difference as a dashed horizontal line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols, attrs = read_table(nc_path)
    scenes = list(dict.fromkeys(cols["scene"].tolist()))
    panels = [("err_S_stop", "|S_stop − S_ref| (m)", "model_diff_S_stop_dem_vs_event_matched"),
              ("rms_vx", "RMS v_x(S) error (m/s)", "model_diff_rms_vx_dem_vs_event_matched"),
              ("energy_residual", "energy residual (rel.)", None)]
    # made at the dpi it is saved at: tight_layout and savefig measure every label with one
    # renderer (matplotlib caches text extents per renderer and dpi), once instead of twice
    fig, axes = plt.subplots(len(scenes), 3, figsize=(14, 4.2 * len(scenes)), squeeze=False,
                             dpi=PNG_DPI)
    floor = 1e-16
    for i, scene in enumerate(scenes):
        sel = cols["scene"] == scene
        for j, (var, label, model_key) in enumerate(panels):
            ax = axes[i, j]
            for method, style in (("dem", "o-"), ("paper", "s-")):
                m = sel & (cols["method"] == method)
                if m.any():
                    x = cols["wall_seconds"][m]
                    y = np.maximum(cols[var][m], floor)
                    ax.loglog(x, y, style, label=method)
                    if method == "dem":
                        for xx, yy, dt in zip(x, y, cols["dt"][m]):
                            ax.annotate(f"{dt:.0e}", (xx, yy), fontsize=7,
                                        textcoords="offset points", xytext=(3, 3))
            m = sel & (cols["method"] == "dem_auto")
            if m.any():
                ax.loglog(cols["wall_seconds"][m], np.maximum(cols[var][m], floor),
                          "k*", ms=12, label="dem, dt: auto (default)")
            m = sel & (cols["method"] == "event")
            if m.any():
                ax.axvline(float(cols["wall_seconds"][m][0]), color="C2", ls=":",
                           label="event (reference of paper)")
            if model_key and f"{scene}_{model_key}" in attrs:
                v = float(attrs[f"{scene}_{model_key}"])
                if v > 0:
                    ax.axhline(v, color="C3", ls="--", lw=1,
                               label="DEM vs event (matched e): model difference")
            ax.set_xlabel("wall time in solver (s)")
            ax.set_ylabel(label)
            ax.set_title(f"{scene}: {label.split(' (')[0]}")
            ax.grid(True, which="both", alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    fig.suptitle("Work–precision: DEM against converged DEM (Δt = "
                 f"{float(attrs.get(f'{scenes[0]}_dt_ref', DT_REF)):g} s), paper against event "
                 f"(values below {floor:g} drawn at {floor:g})")
    fig.tight_layout()
    fig.savefig(png_path, dpi=PNG_DPI, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    plt.close(fig)
    return png_path


def markdown(rows, refs, timing) -> str:
    out = ["# Work–precision (bench/work_precision.py)\n"]
    for scene, info in refs.items():
        out.append(f"\n## {scene}\n\nDEM reference Δt = {info['dt_ref']:g} s: S_stop = "
                   f"{info['S_stop_ref']:.9f} m (its own error, Richardson: S "
                   f"{info['ref_err_S_stop_richardson']:.1e} m, v_x "
                   f"{info['ref_rms_vx_richardson']:.1e} m/s"
                   + (f"; cached run, {info['ref_cached'].rsplit('/', 1)[-1]}, key: "
                      "scene, Δt, run-making sources, versions, CPU" if info.get("ref_cached")
                      else "") + "); event S_stop = "
                   f"{info['event_S_stop']:.6f} m; model difference DEM vs event (matched e): "
                   f"ΔS_stop = {info['model_diff_S_stop_dem_vs_event_matched']:.3g} m, RMS Δv_x "
                   f"= {info['model_diff_rms_vx_dem_vs_event_matched']:.3g} m/s. "
                   f"`dt: auto` = {info['dt_auto']:.3g} s."
                   + (f" Errors, steps and status from the dense-output runs, "
                      f"{info['dense_runs_cached']} of {info['dense_runs']} from the cache (same "
                      "key); wall times measured here." if "dense_runs" in info else "")
                   + "\n")
        table = [(r["method"], f"{r['dt']:.3g}", f"{r['wall_seconds']:.4g}", r["timed_runs"],
                  f"{r['steps']:,}", f"{r['err_S_stop']:.2e}", f"{r['rms_vx']:.2e}",
                  f"{r['energy_residual']:.2e}", r["status"])
                 for r in rows if r["scene"] == scene]
        out.append(md_table(["method", "Δt (s)", "wall (s)", "timed runs", "steps",
                             "error S_stop (m)", "RMS Δv_x (m/s)", "energy residual", "status"],
                            table))
    out.append(f"\nwall: time in the solver, the median of up to {timing['repeats']} runs with "
               f"the default output, fewer once they add up to {timing['timed_seconds']:g} s "
               "(timed runs: how many).\n")
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="3 Δt per method, coarse reference")
    p.add_argument("--plot-only", action="store_true",
                   help="only redraw the figure from the NetCDF (e.g. in a workflow rule)")
    p.add_argument("--dem-dt", type=float, nargs="+", metavar="DT",
                   help=f"DEM time steps in s (default {DEM_DTS[0]:g} ... {DEM_DTS[-1]:g}; "
                        "--quick: 1e-4 1e-5 1e-6); the dt: auto point is always added")
    p.add_argument("--paper-dt", type=float, nargs="+", metavar="DT",
                   help=f"time steps of the paper's algorithm in s (default {PAPER_DTS[0]:g} "
                        f"... {PAPER_DTS[-1]:g}; --quick: 1e-3 1e-4 1e-5)")
    p.add_argument("--dt-ref", type=float, metavar="DT",
                   help=f"time step of the converged DEM reference in s (default {DT_REF:g}; "
                        "--quick: 2.5e-7)")
    p.add_argument("--scenes", nargs="+", choices=list(SCENES), metavar="SCENE",
                   help=f"scenes to run (default all: {' '.join(SCENES)})")
    p.add_argument("--cache", metavar="DIR",
                   help="keep the DEM reference runs, the matched event runs and the dense-"
                        "output runs of the points in DIR and reuse them while their key "
                        "(scene, Δt, the sources that make a run, versions, CPU) holds (the "
                        "wall times are measured every time)")
    p.add_argument("--repeats", type=int, default=3, metavar="N",
                   help="time each point up to N times (the median; default 3) ...")
    p.add_argument("--timed-seconds", type=float, default=1.0, metavar="S",
                   help="... stopping once its timed runs add up to S seconds (default 1)")
    p.add_argument("--nc", default=str(RESULTS / "work_precision.nc"))
    p.add_argument("--png", default=str(RESULTS / "work_precision.png"))
    p.add_argument("--md", help="Markdown table (default bench/results/work_precision.md)")
    a = p.parse_args(argv)
    if a.repeats < 1 or not a.timed_seconds >= 0:
        p.error(f"--repeats {a.repeats} / --timed-seconds {a.timed_seconds}: need N >= 1, "
                "S >= 0")
    nc, png = a.nc, a.png
    if not a.plot_only:
        from pathlib import Path

        from bumpsim.result import atomic_output, write_fields

        timing = {"repeats": a.repeats, "timed_seconds": a.timed_seconds}
        rows, refs = measure(a.quick, a.dem_dt, a.paper_dt, a.dt_ref, a.scenes, a.cache,
                             **timing)
        write_fields(table_fields(rows, refs, machine(), timing), nc)
        if a.md:
            with atomic_output(a.md) as tmp:
                Path(tmp).write_text(markdown(rows, refs, timing))
        else:
            write_text(markdown(rows, refs, timing), "work_precision.md")
    plot_work_precision(nc, png)
    print(f"wrote {nc}, {png}")


if __name__ == "__main__":
    main()
