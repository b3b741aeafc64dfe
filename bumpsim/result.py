"""Trajectory -> xarray.Dataset (SPEC §8.2) and atomic NetCDF writing.

Variable names are a contract other tools rely on; every variable carries ``units`` and
``long_name`` (CF conventions), and the dataset carries the resolved scene and the software
versions.
"""
from __future__ import annotations

import contextlib
import functools
import os
import platform
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .scene import Scene
from .trajectory import Trajectory

if TYPE_CHECKING:       # xarray is imported only where a Dataset is made or read (start-up)
    import xarray as xr

#: units of the CF time coordinate ``time`` (SPEC §8.2): CF-1.8 §4.4 needs a reference time;
#: a run has no date, so the epoch is nominal and time 0 is the start of the run
TIME_UNITS = "seconds since 1970-01-01 00:00:00"

#: name -> (units, long_name) of every variable bumpsim writes
VARIABLES = {
    "time": (TIME_UNITS, "simulation time since the start of the run"),
    "x": ("m", "x of the moving body's centre of mass"),
    "y": ("m", "y of the moving body's centre of mass"),
    "vx": ("m s-1", "velocity v_x along the line of base centres (horizontal when level)"),
    "vy": ("m s-1", "velocity v_y normal to the line of base centres"),
    "omega": ("rad s-1", "angular velocity (anticlockwise positive)"),
    "theta": ("rad", "rotation angle (anticlockwise positive)"),
    "E_k": ("J", "kinetic energy (translational + rotational)"),
    "E_s": ("J", "elastic strain energy stored at the contacts"),
    "U": ("J", "gravity potential relative to the start, m g ((y - y0) cos(slope) - "
               "(x - x0) sin(slope)) (SPEC 9.1)"),
    "E_beta": ("J", "cumulative energy dissipated by the dashpots (or at rigid impacts)"),
    "E_t": ("J", "total energy E_k + E_s + U + E_beta (eq. 41)"),
    # with friction (SPEC §9.2, docs/friction.md)
    "E_mu": ("J", "cumulative slip work at the Coulomb limit (friction dissipation)"),
    "E_shear": ("J", "work done on the shear springs (their stored energy, plus what the "
                     "incremental spring law did not return at separation)"),
    "rolling_time": ("s", "cumulative time in contact with no contact sliding (rolling or "
                          "sticking)"),
    "sliding_time": ("s", "cumulative time with at least one contact at the Coulomb limit"),
    "S": ("m", "horizontal displacement from the start, x - x_start"),
    "contact_force_x": ("N", "x of the total contact force on the moving body"),
    "contact_force_y": ("N", "y of the total contact force on the moving body"),
    "collision_t": ("s", "time of the primary collision (first contact with a new base disc)"),
    "collision_x": ("m", "x of the body's centre at the primary collision"),
    "collision_disc": ("1", "1-based index of the base disc hit"),
    "collision_angle": ("rad", "collision angle gamma^c = atan2(y - y_j, x - x_j) (eq. 44)"),
    "collision_vx_before": ("m s-1", "v_x just before the primary collision"),
    "collision_vx_after": ("m s-1", "v_x when the primary impact's restitution phase ends"),
    "collision_E_m": ("J", "mechanical energy E_k + E_s + U at the primary collision (eq. 40)"),
    "collision_dE": ("J", "energy dissipated in the primary impact"),
    "collision_E_s_max": ("J", "peak strain energy E_s from the primary collision until the "
                               "next one (every time step; DEM only)"),
    "impact_t": ("s", "time of a contact onset (primary or secondary impact)"),
    "impact_x": ("m", "x of the body's centre at the impact"),
    "impact_disc": ("1", "1-based index of the base disc of the impact"),
    "impact_vn": ("m s-1", "normal approach speed at the impact"),
    "base_x": ("m", "x of the base disc centres (y = 0)"),
    "base_r": ("m", "base disc radii"),
    "body_disc_dx": ("m", "x of a disc of the moving body relative to its centre of mass, body "
                          "frame at theta = 0"),
    "body_disc_dy": ("m", "y of a disc of the moving body relative to its centre of mass, body "
                          "frame at theta = 0"),
    "body_disc_r": ("m", "radius of a disc of the moving body"),
    "base_clump_dx": ("1", "x of a disc of a base clump relative to its centre, in units of "
                           "the base disc radius base_r"),
    "base_clump_dy": ("1", "y of a disc of a base clump relative to its centre, in units of "
                           "the base disc radius base_r"),
    "base_clump_r": ("1", "radius of a disc of a base clump, in units of base_r"),
}


#: zlib level of every variable bumpsim writes (shuffle on): :func:`write_fields` and
#: :func:`_cf_encoding` (xarray's path) alike
COMPLEVEL = 1


def versions() -> dict:
    """Software versions recorded in every result (numba's, xarray's and netCDF4's read from
    the installed distributions, so that writing a result imports none of them). Read once per
    process (``importlib.metadata`` parses the distributions' metadata: ~1.5 ms a call)."""
    return dict(_versions())


@functools.cache
def _versions() -> dict:
    from importlib.metadata import version

    from . import __version__

    return {"bumpsim_version": __version__, "numpy_version": np.__version__,
            "numba_version": version("numba"), "xarray_version": version("xarray"),
            "netcdf4_version": version("netCDF4"), "python_version": platform.python_version()}


def history_line(what: str) -> str:
    """One line of the CF global attribute ``history``: UTC time stamp, what was made, by which
    bumpsim version."""
    from datetime import datetime, timezone

    from . import __version__

    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return f"{stamp} bumpsim {__version__}: {what}"


def time_seconds(ds: xr.Dataset) -> np.ndarray:
    """The sample times of a result in seconds since the start of the run (float64), whether
    ``time`` was read as numbers (:func:`open_result`, ``decode_times=False``) or decoded by
    xarray to datetime64 against its nominal epoch."""
    t = ds["time"].values
    if np.issubdtype(t.dtype, np.datetime64):
        return (t - np.datetime64("1970-01-01T00:00:00", "ns")) / np.timedelta64(1, "s")
    return np.asarray(t, dtype=np.float64)


def _var(dim, values, name, dtype=np.float64):
    """``(dims, array, attrs)`` of one variable of :data:`VARIABLES`."""
    units, long_name = VARIABLES[name]
    return ((dim,), np.asarray(values, dtype=dtype), {"units": units, "long_name": long_name})


def result_fields(scene: Scene, traj: Trajectory, provenance: bool = True
                  ) -> tuple[dict, dict, dict]:
    """The content of one run's result (SPEC §8.2) as plain numpy: ``(data_vars, coords,
    attrs)``, variables as ``name -> (dims, array, attrs)``. :func:`to_dataset` and
    :func:`write_result` both build on it, so the Dataset and the file hold the same thing.

    ``provenance=False`` leaves out the attributes that only say where a result came from
    (``history``, the resolved scene as YAML in ``scene``, the software versions): what a
    batch needs to compute a run's metrics (:class:`RunFields`) without the ~6 ms YAML dump of
    the scene per run. Every other variable and attribute is the same."""
    from .solvers.setup import gravity_vector

    s = traj.samples
    gx, gy = gravity_vector(scene)
    data = {}
    for name in ("x", "y", "vx", "vy", "omega", "theta", "E_k", "E_s", "U", "E_beta",
                 "contact_force_x", "contact_force_y"):
        data[name] = _var("time", s[name], name)
    e_t = s["E_k"] + s["E_s"] + s["U"] + s["E_beta"]
    if "E_mu" in s:               # friction: the slip work and the shear springs' work
        for name in ("E_mu", "E_shear", "rolling_time", "sliding_time"):
            data[name] = _var("time", s[name], name)
        e_t = e_t + s["E_mu"] + s["E_shear"]
    data["E_t"] = _var("time", e_t, "E_t")
    if "E_mu" in s:
        data["E_t"][2]["long_name"] = "total energy E_k + E_s + U + E_beta + E_mu + E_shear"
    x_start = float(traj.extra_attrs.get("x_start", scene.x0))   # a settled start may move
    data["S"] = _var("time", s["x"] - x_start, "S")
    for name, values in traj.collisions.items():
        dtype = np.int32 if name == "collision_disc" else np.float64
        data[name] = _var("collision", values, name, dtype)
    for name, values in traj.impacts.items():
        dtype = np.int32 if name == "impact_disc" else np.float64
        data[name] = _var("impact", values, name, dtype)
    data["base_x"] = _var("base_disc", scene.base_x, "base_x")
    data["base_r"] = _var("base_disc", scene.base_r, "base_r")
    body = getattr(scene, "body_clump", None)
    if body is not None:
        bdx, bdy, bdr = body.x, body.y, body.r
    else:
        bdx, bdy, bdr = [0.0], [0.0], [scene.body_radius]
    data["body_disc_dx"] = _var("body_disc", bdx, "body_disc_dx")
    data["body_disc_dy"] = _var("body_disc", bdy, "body_disc_dy")
    data["body_disc_r"] = _var("body_disc", bdr, "body_disc_r")
    base = getattr(scene, "base_clump", None)
    if base is not None:     # each base disc j is this template scaled by base_r[j]
        for name, vals in (("base_clump_dx", base.x), ("base_clump_dy", base.y),
                           ("base_clump_r", base.r)):
            data[name] = _var("base_clump_disc", vals / base.equivalent_radius, name)
    time = _var("time", s["time"], "time")
    time[2].update(standard_name="time", axis="T", calendar="standard",
                   comment="simulation time; the epoch in the units is nominal (CF needs "
                           "one): time 0 is the start of the run. bumpsim.open_result reads "
                           "it as float seconds (xarray's decode_times=False)")
    coords = {"time": time}

    e_t = data["E_t"][1]
    e_k0 = 0.5 * scene.body_mass * (scene.vx0 ** 2 + scene.vy0 ** 2)
    if scene.omega0:              # a start spinning (start.omega): E_k(0) includes ½ I ω0²
        e_k0 += 0.5 * float(traj.extra_attrs["body_inertia"]) * scene.omega0 ** 2
    dev = float(np.max(np.abs(e_t - e_t[0]))) if len(e_t) else 0.0
    # relative to E_k(0) (SPEC §8.2) unless E_k(0) is negligible against the potential energy
    # the body can exchange (m g y0): then a ratio would be meaningless (v0 = 1e-6 gives 1e5)
    if e_k0 > 0 and e_k0 >= 1e-9 * scene.body_mass * scene.gravity * scene.y0:
        residual, residual_kind = dev / e_k0, "relative to the initial kinetic energy"
    else:
        residual, residual_kind = dev, ("absolute (J): the initial kinetic energy is zero or "
                                        "below 1e-9 m g y0")
    x_end = float(s["x"][-1])
    k = int(np.searchsorted(scene.base_x, x_end, side="right"))  # x_k <= x < x_{k+1}, 1-based
    attrs = {
        "Conventions": "CF-1.8",
        "title": "bumpsim run",
        "history": history_line(f"{scene.solver['method']} run of the scene in attribute "
                                "'scene'") if provenance else None,
        "source": f"bumpsim {scene.solver['method']} solver",
        "references": "Wang et al., Granular Matter 21(2), 2019, doi:10.1007/s10035-019-0879-5",
        "method": scene.solver["method"],
        "status": traj.status,
        "S_stop": x_end - x_start,
        "rest_trough": k,
        "energy_residual": residual,
        "energy_residual_kind": residual_kind,
        "steps": traj.steps,
        "wall_seconds": traj.wall_seconds,
        "body_radius": scene.body_radius,
        "body_mass": scene.body_mass,
        "body_shape": scene.config["body"]["shape"],
        "start_disc": scene.start_index + 1,
        "x_start": scene.x0,
        "y_start": scene.y0,
        "gravity": scene.gravity,
        "slope": scene.slope,
        "gravity_x": gx,
        "gravity_y": gy,
        "scene": scene.to_yaml() if provenance else None,
        "notes": "; ".join(scene.notes),
    }
    if provenance:
        attrs.update(versions())
    else:
        del attrs["history"], attrs["scene"]
    attrs.update(traj.extra_attrs)
    attrs.update(regime_attrs(scene, traj, x_start))
    return data, coords, attrs


def to_dataset(scene: Scene, traj: Trajectory) -> xr.Dataset:
    """Build the result :class:`xarray.Dataset` (SPEC §8.2) of one run."""
    return fields_dataset(result_fields(scene, traj))


def fields_dataset(fields: tuple[dict, dict, dict]) -> xr.Dataset:
    """The :class:`xarray.Dataset` of ``(data_vars, coords, attrs)`` (:func:`result_fields`, a
    summary's fields): what :func:`write_fields` writes is what :func:`write_netcdf` writes
    for it."""
    import xarray as xr

    data, coords, attrs = fields
    ds = xr.Dataset({k: xr.Variable(*v) for k, v in data.items()},
                    coords={k: xr.Variable(*v) for k, v in coords.items()})
    ds.attrs.update(attrs)
    return ds


class Var(NamedTuple):
    """One variable of :func:`result_fields`: ``(dims, values, attrs)`` (``.values`` as on an
    xarray variable)."""

    dims: tuple
    values: np.ndarray
    attrs: dict


class RunFields:
    """One run's :func:`result_fields` read the way its Dataset is read by the metrics
    (:func:`bumpsim.experiments.metrics.run_metrics`): ``f[name].values``, ``f.attrs``,
    ``f.sizes``, ``name in f``, ``f.variables``. No xarray: a batch computes its runs'
    metrics from this (the ~3 ms of building a Dataset per run saved), ``bumpsim summarize``
    from the files, with the one implementation."""

    def __init__(self, fields: tuple[dict, dict, dict]):
        data, coords, attrs = fields
        self.variables = {k: Var(*v) for k, v in {**data, **coords}.items()}
        self.attrs = attrs
        self.sizes = {}
        for v in self.variables.values():
            for d, n in zip(v.dims, v.values.shape):
                self.sizes.setdefault(d, n)

    def __getitem__(self, name: str) -> Var:
        return self.variables[name]

    def __contains__(self, name: str) -> bool:
        return name in self.variables


def regime_attrs(scene: Scene, traj: Trajectory, x_start: float) -> dict:
    """The run's regime of motion and its mean velocity (:func:`bumpsim.regimes.classify`,
    SPEC §9.1), as Dataset attributes: ``regime``, ``regime_reason``, ``v_bar`` (m/s) with
    ``v_bar_error``, the span it was measured on (``v_bar_t_start``, ``v_bar_t_end``,
    ``v_bar_pitches``), ``v_bar_drift``, ``v_bar_scatter`` and ``mu_eff`` = tan θ of a steady
    run (NaN otherwise). A solver that knows v̄ better (``v_bar_fixed_point`` of the event
    solver's pitch map) supplies it in its ``extra_attrs``; for a steady run it then replaces the
    window mean (kept as ``v_bar_window``), when the fixed point is stable and in the same
    direction."""
    from .regimes import classify

    s = traj.samples
    th = scene.slope
    downhill = 1.0 if th > 0 else -1.0 if th < 0 else (-1.0 if scene.vx0 < 0 else 1.0)
    speed = np.hypot(s["vx"], s["vy"])
    x_end = float(s["x"][-1])
    left = traj.status == "off_substrate" and downhill * (x_end - x_start) > 0
    r = classify(traj.collisions["collision_t"], traj.collisions["collision_x"], traj.status,
                 downhill, float(speed[0]), float(speed[-1]), left)
    fixed = traj.extra_attrs.get("v_bar_fixed_point")
    stable = traj.extra_attrs.get("pitch_stable", True)
    # the fixed point sharpens v̄ of a run that *is* steady; it says nothing about a run from
    # this start that traps or accelerates instead (two regimes can coexist, docs/incline.md)
    if (r["regime"] == "steady" and fixed is not None and np.isfinite(fixed) and stable
            and np.sign(fixed) == np.sign(r["v_bar"])):
        r["v_bar_window"] = r["v_bar"]
        r["v_bar"] = float(fixed)
        r["regime_reason"] += "; v_bar: the stable fixed point of the pitch map"
    r["mu_eff"] = float(np.tan(np.radians(th))) if r["regime"] == "steady" else float("nan")
    return r


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path in ``path``'s folder; on success it is renamed to ``path`` (mode
    0644), on any error it is removed. Every file bumpsim writes goes through this, so an
    interrupted write never leaves a partial file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _cf_encoding(ds: xr.Dataset) -> dict:
    """zlib on every variable; CF-1.8 on the way out: no ``_FillValue`` on a coordinate variable
    (§2.5.1), no 64-bit integers (§2.2: written as int32, or as double if a value does not
    fit)."""
    enc = {}
    for name, var in ds.variables.items():
        e = {"zlib": True, "complevel": COMPLEVEL, "shuffle": True}
        if name in ds.dims:
            e["_FillValue"] = None
        if var.dtype.kind in "iu" and var.dtype.itemsize > 4:
            v = var.values
            fits = v.size == 0 or (v.min() >= np.iinfo(np.int32).min
                                   and v.max() <= np.iinfo(np.int32).max)
            e["dtype"] = np.int32 if fits else np.float64
        enc[name] = e
    return enc


def write_netcdf(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` to ``path`` atomically (:func:`atomic_output`), zlib compression on every
    variable, CF-1.8 encoding (:func:`_cf_encoding`)."""
    enc = _cf_encoding(ds)
    with atomic_output(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=enc)
    return Path(path)


def write_result(scene: Scene, traj: Trajectory, path) -> Path:
    """Write one run's result to ``path`` with the netCDF4 library alone: the file
    :func:`write_netcdf` writes for :func:`to_dataset` (same variables, attributes, fill values,
    compression and CF encoding; ``tests/test_result.py`` compares the two), without importing
    xarray and pandas (~0.3 s of every ``bumpsim run`` process, issue 11)."""
    return write_fields(result_fields(scene, traj), path)


def write_fields(fields: tuple[dict, dict, dict], path) -> Path:
    """Write ``(data_vars, coords, attrs)`` of :func:`result_fields` (or of a summary,
    :func:`bumpsim.experiments.summary.summary_fields`) atomically to ``path`` (see
    :func:`write_result`), encoded as :func:`write_netcdf` writes the Dataset of the same fields
    (:func:`_cf_encoding`): zlib on every variable, a NaN ``_FillValue`` on floats as xarray
    writes them but none on a coordinate variable, no 64-bit integers, strings as
    variable-length strings, non-dimension coordinates named in ``coordinates`` attributes."""
    import netCDF4

    data, coords, attrs = fields
    variables = {name: ((d,) if isinstance(d, str) else tuple(d), np.asarray(v), a)
                 for name, (d, v, a) in {**data, **coords}.items()}
    dims = {}
    for dim_names, values, _ in variables.values():
        for d, n in zip(dim_names, values.shape):
            dims.setdefault(d, n)
    # non-dimension coordinates as xarray encodes them (CF): every data variable lists, sorted,
    # the coordinates whose dimensions it has in its `coordinates` attribute; any other goes to
    # a global `coordinates` attribute
    aux = [c for c in coords if c not in dims]
    listed = {name: sorted(c for c in aux if set(variables[c][0]) <= set(variables[name][0]))
              for name in data if name not in variables[name][0]}
    unlisted = sorted(set(aux).difference(*listed.values()))
    with atomic_output(path) as tmp:
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as nc:
            for d, n in dims.items():
                nc.createDimension(d, n)
            # every variable and attribute defined before the first value is written: one
            # switch out of define mode (a put after a define rewrites the file's metadata and
            # flushes every dataset: O(variables^2), ~15 % of a run file's writing)
            puts = []
            for name, (dim_names, values, var_attrs) in variables.items():
                if values.dtype.kind in "OUS":     # strings: variable-length, as xarray
                    datatype, fill = str, None
                    values = np.array([str(x) for x in values.ravel()],
                                      dtype=object).reshape(values.shape)
                else:
                    if values.dtype.kind in "iu" and values.dtype.itemsize > 4:
                        fits = values.size == 0 or (values.min() >= np.iinfo(np.int32).min
                                                    and values.max() <= np.iinfo(np.int32).max)
                        values = values.astype(np.int32 if fits else np.float64)
                    datatype = values.dtype
                    fill = np.nan if values.dtype.kind == "f" and name not in dims else None
                v = nc.createVariable(name, datatype, dim_names, fill_value=fill,
                                      zlib=True, complevel=COMPLEVEL, shuffle=True)
                v.set_auto_maskandscale(False)
                for k, a in var_attrs.items():
                    v.setncattr(k, a)
                if listed.get(name):
                    v.setncattr("coordinates", " ".join(listed[name]))
                puts.append((v, values))
            for k, a in attrs.items():
                nc.setncattr(k, a)
            if unlisted:
                nc.setncattr("coordinates", " ".join(unlisted))
            for v, values in puts:
                v[...] = values
    return Path(path)


def open_result(path) -> xr.Dataset:
    """Load a result file fully into memory and close it (safe to overwrite afterwards); ``time``
    stays float seconds (``decode_times=False``, see :data:`TIME_UNITS`).

    The file is read with netCDF4 and the Dataset built directly (:func:`_read_dataset`): the
    Dataset ``xr.open_dataset(path, engine="netcdf4", decode_times=False).load()`` gives for
    the files bumpsim writes (same variables in the same order, coordinates, dtypes, values,
    attributes, ``coordinates`` encoding; ``tests/test_result.py``), ~25 % less CPU (no lazy
    array wrappers, file manager, locks or CF coder pipeline). A file with an encoding this
    does not decode (packed data, a non-NaN ``_FillValue``, char arrays, enums, groups) is
    read through xarray. A missing or non-NetCDF file raises a ValueError naming it."""
    import xarray as xr

    if not Path(path).is_file():
        raise ValueError(f"{path}: no such file")
    try:
        ds = _read_dataset(path)
        if ds is not None:
            return ds
        with xr.open_dataset(path, engine="netcdf4", decode_times=False) as ds:
            return ds.load()
    except OSError as exc:           # netCDF4: not NetCDF/HDF5, truncated, unreadable
        raise ValueError(f"{path}: not a NetCDF file bumpsim can read "
                         f"({exc.strerror or exc})") from None


#: variable attributes that make xarray's CF decoding do more than what :func:`_read_dataset`
#: does (it then returns None: the file is read through xarray)
_CF_CODED = frozenset({"scale_factor", "add_offset", "missing_value", "_Unsigned", "dtype",
                       "_Encoding", "least_significant_digit"})


def _read_dataset(path):
    """The Dataset ``xr.open_dataset(path, decode_times=False).load()`` returns, built from a
    netCDF4 read; None if the file holds something only xarray's decoding handles. What
    xarray does for these files and is done here: values read without netCDF4's masking,
    variable-length strings as fixed-width numpy strings, ``_FillValue`` (NaN on floats: a
    no-op mask) and ``coordinates`` moved to the encoding, the variables named there made
    coordinates (the dimension variables are index coordinates), the encoding xarray records
    (dtype, filters, chunking, source, original shape; a string variable's dtype only)."""
    import netCDF4
    import xarray as xr

    path = os.path.abspath(os.path.expanduser(os.fspath(path)))   # as xarray names the source
    with netCDF4.Dataset(path) as nc:
        if nc.groups:
            return None
        source = nc.filepath()
        unlimited = {k for k, d in nc.dimensions.items() if d.isunlimited()}
        attrs = {k: nc.getncattr(k) for k in nc.ncattrs()}
        variables, coord_names = {}, set()
        for name, v in nc.variables.items():
            v_attrs = {k: v.getncattr(k) for k in v.ncattrs()}
            if _CF_CODED.intersection(v_attrs):
                return None
            if v.dtype is str:
                v.set_auto_maskandscale(False)
                data = np.asarray(v[...], dtype=object).astype(str)
            elif isinstance(v.dtype, np.dtype) and v.dtype.kind in "fiu":
                v.set_auto_maskandscale(False)
                data = v[...]
            else:
                return None
            encoding = {"dtype": data.dtype if v.dtype is str else v.dtype}
            if v.dtype is not str:     # xarray keeps only the dtype of a string variable
                encoding.update(v.filters() or {})
                chunking = v.chunking()
                if chunking == "contiguous":
                    encoding.update(contiguous=True, chunksizes=None)
                elif chunking is not None:
                    encoding.update(contiguous=False, chunksizes=tuple(chunking),
                                    preferred_chunks=dict(zip(v.dimensions, chunking)))
                encoding.update(source=source, original_shape=data.shape)
            if "_FillValue" in v_attrs:
                fill = v_attrs.pop("_FillValue")
                if data.dtype.kind != "f" or not np.isnan(fill):
                    return None     # xarray would mask: leave it to xarray
                encoding["_FillValue"] = fill
            if "coordinates" in v_attrs:
                encoding["coordinates"] = v_attrs.pop("coordinates")
                coord_names.update(encoding["coordinates"].split())
            variables[name] = xr.Variable(v.dimensions, data, v_attrs, encoding=encoding)
    if "coordinates" in attrs:
        coord_names.update(attrs.pop("coordinates").split())
    ds = xr.Dataset(variables, attrs=attrs).set_coords(sorted(coord_names & variables.keys()))
    ds.encoding = {"unlimited_dims": unlimited, "source": source}
    return ds


#: (resolved path, mtime, size) -> Dataset: the files :func:`open_shared` has read so far
_SHARED: dict = {}


def open_shared(path) -> xr.Dataset:
    """:func:`open_result`, read once per process: the commands of one ``bumpsim chain`` (a
    gather job's summaries, figures, tables and recordings) read the same run files, ~40 ms
    each. The Dataset is cached by path, modification time and size (a rewritten file is read
    again) and shared: callers must not modify it (``ds.copy()`` first)."""
    if not Path(path).is_file():
        return open_result(path)        # the ValueError naming the missing file
    st = Path(path).stat()
    key = (str(Path(path).resolve()), st.st_mtime_ns, st.st_size)
    if key not in _SHARED:
        _SHARED[key] = open_result(path)
    return _SHARED[key]
