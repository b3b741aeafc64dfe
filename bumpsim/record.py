"""Rerun recordings (``.rrd``) of trajectories (SPEC §8: substrate, moving body with its rotation,
contact force, velocities and energies on a simulation-time timeline).

One recording holds one or more *cases* (e.g. ``{"dem": ds1, "event": ds2}``), each a result
Dataset (SPEC §8.2). Everything is sent in bulk with ``send_columns`` (no per-frame ``log``
loop), decimated to ``fps`` frames per simulated second, so a 10^5-sample run records in well
under a second. Entities (``<case>`` = the case name, sanitised to ``[A-Za-z0-9_-]``)::

    world                    static Transform3D mirroring y (rerun's 2D view has y down)
    world/substrate          static filled circles: the base discs (base_x, 0), radius base_r
    world/<case>/substrate   only if this case's substrate differs from the first case's
    world/<case>/path        static line: the centre's path
    world/<case>/body        filled circle(s): the disc, or every clump sub-disc rotated by theta
                             (with several cases the default view shows only the first case's)
    world/<case>/outline     the same circles as outlines (every case visible where they overlap)
    world/<case>/spoke       line from the centre, at angle theta (shows the rotation)
    world/<case>/force       arrow from the centre: total contact force x force_scale (m per N)
    plots/<q>/<case>         scalars, q in vx vy omega E_k E_s U E_beta E_t (and E_mu E_shear
                             of a run with friction)
    description              markdown: cases, colours, force scale

All time-varying data is on the ``sim_time`` timeline (a duration, seconds of simulated time).
Positions are stored as float32 by rerun: a recording is for looking, NetCDF is the archive.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .result import atomic_output, time_seconds

#: timeline of all time-varying data (a duration: simulated seconds)
TIMELINE = "sim_time"

#: (variable, plot label, unit) of the time series
SERIES = (
    ("vx", "v_x", "m/s"), ("vy", "v_y", "m/s"), ("omega", "ω", "rad/s"),
    ("E_k", "E_k", "J"), ("E_s", "E_s", "J"), ("U", "U", "J"), ("E_beta", "E_β", "J"),
    ("E_mu", "E_μ", "J"), ("E_shear", "E_shear", "J"), ("E_t", "E_t", "J"),
)
#: energies plotted together (E_mu, E_shear exist with friction only, SPEC §9.2)
ENERGIES = ("E_k", "E_s", "U", "E_beta", "E_mu", "E_shear", "E_t")

#: case colours (tab10), RGB
CASE_COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
               (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))
#: energy colours when a recording holds a single case (all energies in one plot)
ENERGY_COLORS = {"E_k": (31, 119, 180), "E_s": (255, 127, 14), "U": (44, 160, 44),
                 "E_beta": (214, 39, 40), "E_mu": (148, 103, 189), "E_shear": (140, 86, 75),
                 "E_t": (40, 40, 40)}
SUBSTRATE_COLOR = (150, 150, 150, 255)

REQUIRED_VARS = ("x", "y", "base_x", "base_r")


def frame_indices(t, fps: float | None) -> np.ndarray:
    """Indices of the samples kept at ``fps`` frames per simulated second: the first sample of
    every 1/fps bin of time since ``t[0]``, plus the final sample (which replaces a kept sample
    at the same time). ``fps=None`` or ``inf`` keeps every sample."""
    t = np.asarray(t, dtype=np.float64)
    n = len(t)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    if fps is None or np.isinf(fps):
        return np.arange(n)
    k = np.floor((t - t[0]) * fps + 1e-9).astype(np.int64)  # 1e-9: t = k/fps lands in bin k
    keep = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    if keep[-1] != n - 1:
        if t[keep[-1]] == t[n - 1]:
            keep[-1] = n - 1
        else:
            keep = np.r_[keep, n - 1]
    return keep


def _entity_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]", "_", str(name)) or "case"


def check_result(name: str, ds) -> None:
    """Raise ValueError unless ``ds`` looks like a bumpsim result (SPEC §8.2)."""
    import xarray as xr

    if not isinstance(ds, xr.Dataset):
        raise ValueError(f"{name}: not an xarray.Dataset ({type(ds).__name__})")
    missing = [v for v in ("time",) + REQUIRED_VARS if v not in ds.variables]
    if "body_radius" not in ds.attrs:
        missing.append("attribute body_radius")
    if missing:
        raise ValueError(f"{name}: not a bumpsim result (missing {', '.join(missing)})")
    t = time_seconds(ds)
    if t.ndim != 1 or len(t) == 0:
        raise ValueError(f"{name}: not a bumpsim result (no time samples)")
    for v in ("time", "x", "y"):
        if ds[v].dims != ds["time"].dims:
            raise ValueError(f"{name}: not a bumpsim result ({v} is not on dimension time)")
        if not np.isfinite(t if v == "time" else ds[v].values).all():
            raise ValueError(f"{name}: {v} has non-finite values")
    if np.any(np.diff(t) < 0):
        raise ValueError(f"{name}: time is not non-decreasing")
    if len(ds["base_x"]) == 0 or len(ds["base_x"]) != len(ds["base_r"]):
        raise ValueError(f"{name}: not a bumpsim result (base_x/base_r empty or unequal)")
    if not float(ds.attrs["body_radius"]) > 0:
        raise ValueError(f"{name}: body_radius must be > 0")


def _values(ds, name, idx, default=0.0):
    if name in ds.variables:
        return np.asarray(ds[name].values, dtype=np.float64)[idx]
    return np.full(len(idx), default)


def _body_discs(ds):
    """(dx, dy, r) of the body's discs in the body frame at theta = 0 (one disc if no clump)."""
    if all(v in ds.variables for v in ("body_disc_dx", "body_disc_dy", "body_disc_r")):
        dx = np.atleast_1d(np.asarray(ds["body_disc_dx"].values, dtype=np.float64))
        dy = np.atleast_1d(np.asarray(ds["body_disc_dy"].values, dtype=np.float64))
        r = np.atleast_1d(np.asarray(ds["body_disc_r"].values, dtype=np.float64))
        if len(dx) and len(dx) == len(dy) == len(r):
            return dx, dy, r
    return np.zeros(1), np.zeros(1), np.array([float(ds.attrs["body_radius"])])


def default_force_scale(datasets: dict) -> float:
    """Arrow length per newton (m/N): the first case's weight m g is drawn one body radius long
    (so a resting body's arrow reaches from its centre to its top). Without ``body_mass`` and
    ``gravity`` attributes, the median non-zero force of the first case is drawn that long."""
    ds = next(iter(datasets.values()))
    r = float(ds.attrs["body_radius"])
    m, g = ds.attrs.get("body_mass"), ds.attrs.get("gravity")
    try:
        w = float(m) * float(g)
    except (TypeError, ValueError):
        w = 0.0
    if not (np.isfinite(w) and w > 0):
        every = np.arange(ds.sizes["time"])
        f = np.hypot(_values(ds, "contact_force_x", every), _values(ds, "contact_force_y", every))
        f = f[np.isfinite(f) & (f > 0)]
        w = float(np.median(f)) if len(f) else 0.0
    return r / w if w > 0 else 1e-4


def _rate(fps):
    return "every sample" if fps is None or np.isinf(fps) else f"{fps:g} frames per simulated s"


def _rgba(rgb, alpha=255):
    return np.array([*rgb, alpha], dtype=np.uint8)


def record(datasets, path, fps: float | None = 60.0, application_id: str = "bumpsim", *,
           plot_fps: float | None = None, force_scale: float | None = None,
           recording_id: str | None = None) -> Path:
    """Write a rerun recording of one or more trajectories to ``path`` (atomically).

    ``datasets``: a result Dataset (SPEC §8.2) or a dict ``{case name: Dataset}`` (several cases
    share one substrate and one set of plots, one series per case). ``fps``: frames per simulated
    second of the 2D scene (None or inf = every sample); ``plot_fps``: the same for the time
    series (default None: as ``fps``). ``force_scale``: arrow length per newton in m/N (default
    :func:`default_force_scale`). Returns the path. Raises ValueError on bad input, leaving no
    file.
    """
    import xarray as xr

    if isinstance(datasets, xr.Dataset):
        datasets = {str(datasets.attrs.get("method", "run")): datasets}
    if not isinstance(datasets, dict) or not datasets:
        raise ValueError("record needs a Dataset or a non-empty dict of Datasets")
    for name, ds in datasets.items():
        check_result(str(name), ds)
    for label, val in (("fps", fps), ("plot_fps", plot_fps)):
        if val is not None and not val > 0:
            raise ValueError(f"{label} must be > 0 (None or inf: every sample), got {val}")
    if force_scale is None:
        force_scale = default_force_scale(datasets)
    elif not (np.isfinite(force_scale) and force_scale > 0):
        raise ValueError(f"force_scale must be > 0, got {force_scale}")
    plot_fps = fps if plot_fps is None else plot_fps

    # unique entity names
    cases, used = [], set()
    for name, ds in datasets.items():
        ent = base = _entity_name(name)
        i = 2
        while ent in used:
            ent, i = f"{base}_{i}", i + 1
        used.add(ent)
        cases.append((str(name), ent, ds))

    path = Path(path)
    with atomic_output(path) as tmp:
        _write(cases, tmp, fps, plot_fps, float(force_scale), application_id, recording_id)
    return path


def _blueprint(cases, bounds):
    import rerun.blueprint as rrb

    multi = len(cases) > 1
    # filled bodies hide each other: with several cases only the first is filled by default
    hidden = [f"- world/{ent}/body" for _, ent, _ in cases[1:]]
    scene = rrb.Spatial2DView(
        origin="/", contents=["+ world/**", *hidden], name="scene",
        visual_bounds=rrb.VisualBounds2D(x_range=bounds[0], y_range=bounds[1]))
    left = rrb.Vertical(scene, rrb.TextDocumentView(origin="description", name="about"),
                        row_shares=[3, 1])
    # only the series some case has (E_mu, E_shear: runs with friction)
    series = [(q, label, unit) for q, label, unit in SERIES
              if any(q in ds.variables for _, _, ds in cases)]
    views = [rrb.TimeSeriesView(origin=f"plots/{q}", name=f"{label} ({unit})")
             for q, label, unit in series if q not in ENERGIES]
    if multi:
        views.append(rrb.Tabs(*[rrb.TimeSeriesView(origin=f"plots/{q}", name=f"{label} ({unit})")
                                for q, label, unit in series if q in ENERGIES],
                              name="energies"))
    else:
        views.append(rrb.TimeSeriesView(origin="plots", contents=[f"plots/{q}/**"
                                                                   for q, _, _ in series
                                                                   if q in ENERGIES],
                                        name="energies (J)"))
    right = rrb.Vertical(*views)
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[3, 2]),
                         rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(state="collapsed", timeline=TIMELINE))


def _write(cases, tmp, fps, plot_fps, force_scale, application_id, recording_id):
    import rerun as rr

    multi = len(cases) > 1
    first = cases[0][2]
    base_x0 = np.asarray(first["base_x"].values, dtype=np.float64)
    base_r0 = np.asarray(first["base_r"].values, dtype=np.float64)

    # view bounds: the region the bodies travelled, in view coordinates (y mirrored)
    xs_lo, xs_hi, ys_hi, pad = [], [], [], 0.0
    for _, _, ds in cases:
        dx, dy, r = _body_discs(ds)
        ext = float(np.max(np.hypot(dx, dy) + r))
        pad = max(pad, ext)
        x, y = ds["x"].values, ds["y"].values
        xs_lo.append(float(np.min(x)) - ext)
        xs_hi.append(float(np.max(x)) + ext)
        ys_hi.append(float(np.max(y)) + ext)
    x_lo, x_hi = min(xs_lo) - 0.5 * pad, max(xs_hi) + 0.5 * pad
    y_lo, y_hi = -float(np.max(base_r0)) - 0.5 * pad, max(ys_hi) + 0.5 * pad
    bounds = ([x_lo, x_hi], [-y_hi, -y_lo])

    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    rec.save(tmp, default_blueprint=_blueprint(cases, bounds))
    try:
        rec.send_recording_name(" vs ".join(name for name, _, _ in cases))
        rec.log("world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
        rec.log("world/substrate", rr.Points2D(np.c_[base_x0, np.zeros_like(base_x0)],
                                               radii=base_r0, colors=SUBSTRATE_COLOR,
                                               draw_order=10.0), static=True)
        lines = [f"# bumpsim recording ({len(cases)} case{'s' if multi else ''})", "",
                 f"Timeline `{TIMELINE}`: simulated time (s). 2D scene: {_rate(fps)}; "
                 f"plots: {_rate(plot_fps)}.", "",
                 f"**Force arrow scale: {force_scale:.4g} m per N** "
                 f"(1 m of arrow = {1.0 / force_scale:.4g} N), drawn from the centre.", ""]
        if multi:
            lines += ["Only the first case's body is filled; every body has an outline "
                      "(`world/<case>/outline`). Add `world/<case>/body` to the scene view to "
                      "fill another.", ""]
        for i, (name, ent, ds) in enumerate(cases):
            color = CASE_COLORS[i % len(CASE_COLORS)]
            lines.append(_send_case(rec, name, ent, ds, color, fps, plot_fps, force_scale,
                                    multi, base_x0, base_r0))
        rec.log("description", rr.TextDocument("\n".join(lines), media_type="text/markdown"),
                static=True)
        rec.flush()
    finally:
        rec.disconnect()


def _send_case(rec, name, ent, ds, color, fps, plot_fps, force_scale, multi, base_x0, base_r0):
    import rerun as rr

    t_all = time_seconds(ds)
    idx = frame_indices(t_all, fps)
    t = t_all[idx]
    n = len(idx)
    time_col = [rr.TimeColumn(TIMELINE, duration=t)]
    x, y = _values(ds, "x", idx), _values(ds, "y", idx)
    theta = _values(ds, "theta", idx)
    c, s = np.cos(theta), np.sin(theta)
    root = f"world/{ent}"
    r_body = float(ds.attrs["body_radius"])

    # own substrate if it differs from the first case's
    bx = np.asarray(ds["base_x"].values, dtype=np.float64)
    br = np.asarray(ds["base_r"].values, dtype=np.float64)
    if bx.shape != base_x0.shape or not (np.allclose(bx, base_x0) and np.allclose(br, base_r0)):
        rec.log(f"{root}/substrate", rr.Points2D(np.c_[bx, np.zeros_like(bx)], radii=br,
                                                 colors=(*color, 90), draw_order=11.0),
                static=True)

    # path of the centre
    rec.log(f"{root}/path", rr.LineStrips2D([np.c_[x, y]], radii=0.01 * r_body,
                                            colors=_rgba(color, 200), draw_order=15.0),
            static=True)

    # body: every disc, rotated by theta about the centre
    dx, dy, r = _body_discs(ds)
    m = len(r)
    px = x[:, None] + c[:, None] * dx[None, :] - s[:, None] * dy[None, :]
    py = y[:, None] + s[:, None] * dx[None, :] + c[:, None] * dy[None, :]
    centres = np.stack([px, py], axis=-1).reshape(n * m, 2)
    rec.log(f"{root}/body", rr.Points2D.from_fields(radii=r, colors=_rgba(color),
                                                    draw_order=20.0), static=True)
    rec.send_columns(f"{root}/body", indexes=time_col,
                     columns=rr.Points2D.columns(positions=centres).partition(np.full(n, m)))
    rec.log(f"{root}/outline", rr.Ellipses2D.from_fields(half_sizes=np.c_[r, r],
                                                         colors=_rgba(color),
                                                         line_radii=0.015 * r_body,
                                                         draw_order=25.0), static=True)
    rec.send_columns(f"{root}/outline", indexes=time_col,
                     columns=rr.Ellipses2D.columns(centers=centres).partition(np.full(n, m)))

    # spoke: centre -> rim at angle theta
    ext = float(np.max(np.hypot(dx, dy) + r))
    strips = np.stack([np.stack([x, y], axis=-1),
                       np.stack([x + ext * c, y + ext * s], axis=-1)], axis=1)
    rec.log(f"{root}/spoke", rr.LineStrips2D.from_fields(radii=0.03 * r_body,
                                                         colors=(20, 20, 20, 255),
                                                         draw_order=30.0), static=True)
    rec.send_columns(f"{root}/spoke", indexes=time_col,
                     columns=rr.LineStrips2D.columns(strips=strips))

    # contact force arrow from the centre
    if "contact_force_x" in ds.variables and "contact_force_y" in ds.variables:
        fx, fy = _values(ds, "contact_force_x", idx), _values(ds, "contact_force_y", idx)
        fx, fy = np.nan_to_num(fx), np.nan_to_num(fy)
        rec.log(f"{root}/force", rr.Arrows2D.from_fields(radii=0.03 * r_body,
                                                         colors=(200, 0, 0, 255),
                                                         draw_order=40.0), static=True)
        rec.log(f"{root}/force", rr.AnyValues(force_scale_m_per_N=force_scale,
                                              unit="arrow length = force (N) x scale (m/N)"),
                static=True)
        rec.send_columns(f"{root}/force", indexes=time_col,
                         columns=rr.Arrows2D.columns(vectors=np.c_[fx, fy] * force_scale,
                                                     origins=np.c_[x, y]))

    # time series
    pidx = frame_indices(t_all, plot_fps)
    ptime = [rr.TimeColumn(TIMELINE, duration=t_all[pidx])]
    for q, label, _unit in SERIES:
        if q not in ds.variables:
            continue
        if not multi and q in ENERGIES:
            scolor, sname = ENERGY_COLORS[q], label
        else:
            scolor, sname = color, (name if multi else label)
        rec.log(f"plots/{q}/{ent}", rr.SeriesLines(colors=scolor, names=sname, widths=1.5),
                static=True)
        rec.send_columns(f"plots/{q}/{ent}", indexes=ptime,
                         columns=rr.Scalars.columns(scalars=_values(ds, q, pidx)))

    a = ds.attrs
    info = ", ".join(f"{k}={a[k]:.6g}" if isinstance(a[k], (float, np.floating)) else
                     f"{k}={a[k]}" for k in ("method", "status", "S_stop", "rest_trough")
                     if k in a)
    return (f"- **{name}** (`{root}`), colour rgb{tuple(color)}: {len(t_all)} samples, "
            f"{n} frames, t = {t_all[0]:.4g} … {t_all[-1]:.4g} s; {info}")
