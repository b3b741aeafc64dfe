"""Experiments of the paper (SPEC §6): batch runs, per-run metrics, sweep summaries, the
paper-vs-ours comparison table and the benchmark summary.

Everything here works on result files (:mod:`bumpsim.result`); nothing here is physics. The
workflow (``Snakefile``) calls it through the CLI: ``bumpsim batch``, ``bumpsim summarize``,
``bumpsim compare``, ``bumpsim benchmarks``.

Summary files (one per sweep) have a dimension ``run``; every run's swept parameters are
coordinates along it (read from the run's resolved scene, see :data:`PARAMETERS`), its scalar
metrics (:func:`run_metrics`) are variables along it, and its per-collision lists and its surface
are NaN-padded 2-D variables ``(run, collision)`` and ``(run, base_disc)``.
"""
from __future__ import annotations

import itertools
import re
import sys
from pathlib import Path

import numpy as np
import xarray as xr

#: summary coordinate -> dotted scene key; recorded for every run of every summary
PARAMETERS = (
    ("method", "solver.method"),
    ("v0", "start.vx"),
    ("beta", "contact.damping"),
    ("damping_mass", "contact.damping_mass"),
    ("dashpot", "contact.dashpot"),
    ("restitution", "solver.restitution"),
    ("body_shape", "body.shape"),
    ("surface_kind", "surface.kind"),
    ("surface_radius", "surface.radius"),
    ("gap_ratio", "surface.gap_ratio"),
    ("seed", "surface.seed"),
    ("sample", "surface.sample"),
    ("gap_reading", "surface.gap_reading"),
    ("body_clump", "body.clump"),
    ("surface_clump", "surface.clump"),
    ("rotation", "body.rotation"),
)

PARAMETER_ATTRS = {
    "method": ("", "solver (solver.method)"),
    "v0": ("m s-1", "initial horizontal velocity v0 (start.vx)"),
    "beta": ("1", "critical damping ratio beta (contact.damping)"),
    "damping_mass": ("", "dashpot mass convention (contact.damping_mass)"),
    "dashpot": ("", "dashpot mode (contact.dashpot)"),
    "restitution": ("", "restitution of the rigid solvers (solver.restitution)"),
    "body_shape": ("", "moving body shape (body.shape)"),
    "surface_kind": ("", "substrate kind (surface.kind)"),
    "surface_radius": ("m", "uniform base disc radius r-bar (surface.radius)"),
    "gap_ratio": ("1", "gap coefficient eta, gap = eta r-bar (surface.gap_ratio)"),
    "seed": ("1", "mixed-surface seed (surface.seed)"),
    "sample": ("1", "mixed-surface sample index (surface.sample)"),
    "gap_reading": ("", "reading of the mixed gap distribution (surface.gap_reading)"),
    "body_clump": ("", "clump type of the moving body (body.clump; empty for a disc)"),
    "surface_clump": ("", "clump type of the base discs (surface.clump; empty for discs)"),
    "rotation": ("", "rotation of the moving clump (body.rotation)"),
    "case": ("", "case name (run file stem)"),
}

#: status codes of the summary's ``status`` variable (CF flags)
STATUS_FLAGS = {"rest": 1, "off_substrate": 2, "t_max": 3, "unstable": 4}

#: scalar metrics: name -> (units, long_name)
METRICS = {
    "status": ("1", "run status"),
    "S_stop": ("m", "final displacement S_stop = x_end - x_start"),
    "rest_trough": ("1", "k with x_k <= x_end < x_k+1 (1-based): rest between base discs k, k+1"),
    "start_disc": ("1", "1-based base disc the body started on"),
    "discs_passed": ("1", "base discs passed, counting the start disc (paper §4.1 convention)"),
    "n_collisions": ("1", "number of primary collisions"),
    "n_impacts": ("1", "number of contact onsets (primary and secondary)"),
    "energy_residual": ("1", "max |E_t - E_t(0)| / E_k(0)"),
    "E_0": ("J", "initial total energy E_t(0)"),
    "E_dissipated": ("J", "total energy dissipated E_beta at the end"),
    "t_end": ("s", "simulated time at the end of the run"),
    "wall_seconds": ("s", "wall time in the solver kernel"),
    "steps": ("1", "time steps (DEM, paper) or events (event solver)"),
    "mean_collision_angle": ("rad", "mean head-on collision angle over all primary collisions"),
    "max_collision_angle": ("rad", "maximum head-on collision angle"),
    "S_gamma_max": ("m", "displacement of the trough of the maximum collision angle (eq. 45)"),
    "L_r": ("1", "normalised distance L_r = S_gamma_max / S_stop (eq. 45)"),
    "rests_at_gamma_max": ("1", "1 if the body rests in the trough of the maximum collision "
                                "angle (|S_stop - S_gamma_max| < 5 mm)"),
    "dE_k": ("J", "energy dissipated in the k-th primary collision (k = collision_index)"),
    "E_dissipated_k": ("J", "cumulative energy dissipated up to the end of the k-th primary "
                            "collision"),
    "y_mean": ("m", "mean surface height y-bar over [x_1, x_N] (SPEC §4, eq. 42 fixed)"),
    "y_var": ("m2", "variance of the surface height Var(y) (SPEC §4, eq. 43 fixed)"),
    "gamma_c_uniform": ("rad", "geometric collision angle of a uniform row (eq. 44, SPEC §4)"),
}

#: padded per-run lists: name -> (dim, units, long_name)
RAGGED = {
    "collision_S": ("collision", "m", "displacement at the primary collision"),
    "collision_disc": ("collision", "1", "1-based base disc of the primary collision"),
    "collision_angle": ("collision", "rad", "collision angle gamma^c (eq. 44)"),
    "collision_dE": ("collision", "J", "energy dissipated in the primary impact"),
    "collision_E_m": ("collision", "J", "mechanical energy at the primary collision (eq. 40)"),
    "collision_vx_before": ("collision", "m s-1", "v_x just before the primary collision"),
    "collision_trough_S": ("collision", "m", "displacement of the trough the collision is at"),
    "first_impacts": ("first_disc", "1", "contact onsets on the n-th base disc after the start "
                                         "disc (collision + bounces)"),
    "base_r": ("base_disc", "m", "base disc radii"),
    "base_gap": ("gap", "m", "gap between base discs j and j+1"),
}

FIRST_DISCS = 3
#: m: "rests in the trough of the maximum collision angle" when the rest point is this close to
#: it (next to a nearly hidden base disc two troughs can be only ~2 mm apart)
REST_TOL = 5e-3


# --------------------------------------------------------------------------------- sweeps
def parse_sweep(text: str) -> tuple[str, list]:
    """``'contact.damping=0.1,0.5'`` -> ``('contact.damping', [0.1, 0.5])``;
    ``'surface.sample=0:25'`` (integers start:stop[:step]) -> ``('surface.sample', [0, …, 24])``.
    """
    from .scene import SceneError, yaml_load

    if "=" not in text:
        raise SceneError(f"--sweep {text!r}: expected key=v1,v2,... or key=start:stop")
    key, raw = (s.strip() for s in text.split("=", 1))
    m = re.fullmatch(r"(-?\d+):(-?\d+)(?::(\d+))?", raw)
    if m:
        a, b, step = int(m[1]), int(m[2]), int(m[3] or 1)
        values = list(range(a, b, step))
    else:
        values = [yaml_load(v) for v in raw.split(",") if v.strip()]
    if not values:
        raise SceneError(f"--sweep {text!r}: no values")
    return key, values


def expand_sweeps(sweeps) -> list[list[tuple[str, object]]]:
    """Cartesian product of ``[(key, values), ...]`` -> list of cases ``[(key, value), ...]``."""
    if not sweeps:
        return [[]]
    keys = [k for k, _ in sweeps]
    return [list(zip(keys, combo)) for combo in itertools.product(*(v for _, v in sweeps))]


def case_name(case) -> str:
    """File-name-safe case name ``key~value_key~value`` (last component of each dotted key)."""
    if not case:
        return "case"
    return "_".join(f"{k.rsplit('.', 1)[-1]}~{v}" for k, v in case)


class _LineWriter:
    """A file for tqdm that ends every redraw with a newline, so a log file gets one progress
    line per update instead of one long line of carriage returns."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, s):
        s = s.replace("\r", "")
        if s.strip():
            self.stream.write(s.rstrip("\n") + "\n")

    def flush(self):
        self.stream.flush()


def progress(iterable, total=None, desc=None):
    """tqdm progress bar on stderr: redrawn in place on a terminal, one line per update (at most
    every 2 s) in a log file."""
    from tqdm import tqdm

    tty = sys.stderr.isatty()
    out = sys.stderr if tty else _LineWriter(sys.stderr)
    return tqdm(iterable, total=total, desc=desc, file=out,
                mininterval=0.2 if tty else 2.0, ascii=not tty, dynamic_ncols=tty,
                ncols=None if tty else 90)


def run_batch(scene=None, overrides=(), sweeps=(), runs_dir=None, collision_index=15,
              show_progress=True) -> xr.Dataset:
    """Run every case of the cartesian ``sweeps`` over ``scene`` + ``overrides`` in this process
    and return their summary (one numba load for all; a tqdm bar on stderr).

    ``runs_dir``: also write each run's full result there as ``<case>.nc``.
    """
    from .api import run
    from .result import write_netcdf
    from .scene import SceneError, load_scene

    cases = expand_sweeps(list(sweeps))
    it = progress(cases, desc="batch") if show_progress else cases
    records = []
    for case in it:
        name = case_name(case)
        try:
            sc = load_scene(scene, list(overrides) + list(case))
        except SceneError as exc:
            raise SceneError(f"case {name}: {exc}") from None
        ds = run(sc)
        if runs_dir is not None:
            write_netcdf(ds, Path(runs_dir) / f"{name}.nc")
        records.append(run_record(ds, name, collision_index, sc.config))
    return summary_dataset(records, collision_index)


# --------------------------------------------------------------------------------- metrics
def head_on_angle(angle: np.ndarray, vx=None) -> np.ndarray:
    """Collision angle as seen by a body arriving from the left, so larger = more head-on:
    ``γ^c`` for a body moving right (``vx > 0``), ``π − γ^c`` for one moving left (thrown
    back). ``vx``: v_x just before each collision; where it is 0 or not given, the angle decides
    (``γ^c < π/2`` taken as an arrival from the right). A body moving right that first touches a
    disc beyond its top (``γ^c < π/2``, a glancing landing) keeps ``γ^c < π/2``; mirroring it
    would make it look head-on."""
    angle = np.asarray(angle, dtype=np.float64)
    by_angle = np.where(angle >= 0.5 * np.pi, angle, np.pi - angle)
    if vx is None:
        return by_angle
    vx = np.broadcast_to(np.asarray(vx, dtype=np.float64), angle.shape)
    return np.where(vx > 0, angle, np.where(vx < 0, np.pi - angle, by_angle))


def trough_x(base_x: np.ndarray, base_r: np.ndarray, body_radius: float, disc: int,
             from_left: bool) -> float:
    """x of the trough (corner of the centroid profile) at which a body arriving from the left
    (right) first touches base disc ``disc`` (0-based).

    Circle ``j`` (radius ``R_j = r + r_j``) beats circle ``k`` right of their power-line crossing
    ``x*_kj = (x_k + x_j)/2 + (R_k² − R_j²)/(2(x_j − x_k))`` (``h² + x²`` is linear in x), so the
    corner on disc j's left side is ``max_{k<j} x*_kj`` (and ``min_{k>j} x*_jk`` on its right).
    A trough may be formed by non-adjacent discs (a small disc hidden below the envelope).
    """
    reach = body_radius + base_r
    j = disc
    if from_left:
        k = np.arange(max(0, j - 64), j)
        if len(k) == 0:
            return float(base_x[j] - reach[j])
        xs = 0.5 * (base_x[k] + base_x[j]) + (reach[k] ** 2 - reach[j] ** 2) / (
            2.0 * (base_x[j] - base_x[k]))
        return float(xs.max())
    k = np.arange(j + 1, min(len(base_x), j + 65))
    if len(k) == 0:
        return float(base_x[j] + reach[j])
    xs = 0.5 * (base_x[j] + base_x[k]) + (reach[j] ** 2 - reach[k] ** 2) / (
        2.0 * (base_x[k] - base_x[j]))
    return float(xs.min())


def _scene_value(config: dict, dotted: str):
    node = config
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def run_metrics(ds: xr.Dataset, collision_index: int = 15, config: dict | None = None
                ) -> tuple[dict, dict]:
    """Scalar metrics (:data:`METRICS`) and padded lists (:data:`RAGGED`) of one run result.

    - ``discs_passed``: forward (S_stop ≥ 0), ``rest_trough − start_disc + 1`` (from disc 1 to a
      rest between discs 19 and 20 is 19, the paper's count); backward, ``start_disc −
      rest_trough``.
    - collision angles are taken head-on (:func:`head_on_angle`, by the sign of v_x before
      each collision); ``S_gamma_max`` is the
      displacement of the trough of the largest one (:func:`trough_x`), ``L_r = S_gamma_max /
      S_stop`` (eq. 45, both from the start).
    - ``dE_k``/``E_dissipated_k``: the k-th primary collision (``collision_index``, 1-based),
      NaN when the run has fewer; the cumulative value is ``E_t(0) − E_m,k + ΔE_k``.

    ``config``: the run's resolved scene, if at hand (else parsed from the ``scene`` attribute).
    """
    from . import surfaces
    from .scene import yaml_load

    a = ds.attrs
    if config is None:
        config = yaml_load(a["scene"])
    base_x, base_r = ds["base_x"].values, ds["base_r"].values
    body_r = float(a["body_radius"])
    x0 = float(a["x_start"])
    s_stop = float(a["S_stop"])
    start = int(a["start_disc"])
    k_rest = int(a["rest_trough"])
    e_t = ds["E_t"].values
    coll_angle = ds["collision_angle"].values
    n_c = len(coll_angle)
    coll_disc = ds["collision_disc"].values.astype(int)
    coll_x = ds["collision_x"].values
    head = head_on_angle(coll_angle, ds["collision_vx_before"].values)
    troughs = np.array([trough_x(base_x, base_r, body_r, int(d) - 1, bool(g >= 0.5 * np.pi))
                        for d, g in zip(coll_disc, coll_angle)]) - x0
    m = dict.fromkeys(METRICS, np.nan)
    m.update(
        status=STATUS_FLAGS[a["status"]], S_stop=s_stop, rest_trough=k_rest, start_disc=start,
        discs_passed=(k_rest - start + 1) if s_stop >= 0 else (start - k_rest),
        n_collisions=n_c, n_impacts=ds.sizes.get("impact", 0),
        energy_residual=float(a["energy_residual"]), E_0=float(e_t[0]),
        E_dissipated=float(ds["E_beta"].values[-1]), t_end=float(ds["t"].values[-1]),
        wall_seconds=float(a["wall_seconds"]), steps=int(a["steps"]),
    )
    if n_c:
        i = int(np.argmax(head))
        m.update(mean_collision_angle=float(head.mean()), max_collision_angle=float(head[i]),
                 S_gamma_max=float(troughs[i]))
        m["rests_at_gamma_max"] = float(abs(s_stop - troughs[i]) < REST_TOL)
        if abs(s_stop) > REST_TOL:
            m["L_r"] = float(troughs[i] / s_stop)
    if n_c >= collision_index:
        k = collision_index - 1
        de = float(ds["collision_dE"].values[k])
        m["dE_k"] = de
        m["E_dissipated_k"] = float(e_t[0] - ds["collision_E_m"].values[k] + de)
    m["y_mean"], m["y_var"] = surfaces.statistics(base_x, base_r)
    surf = config["surface"]
    if surf["kind"] == "uniform":
        m["gamma_c_uniform"] = surfaces.uniform_collision_angle(body_r, surf["radius"],
                                                                surf["gap_ratio"])
    # impacts on the first discs after the start (in the direction of travel), before the next
    imp_disc = ds["impact_disc"].values.astype(int) if "impact_disc" in ds else np.array([], int)
    imp_t = ds["impact_t"].values if "impact_t" in ds else np.array([])
    first = np.full(FIRST_DISCS, -1, dtype=np.int64)
    # the direction the body set off in (v0), not the side where it ended up
    vx0 = float(ds["vx"].values[0]) if ds.sizes.get("time", 0) else 0.0
    step = 1 if (vx0 > 0 or (vx0 == 0 and s_stop >= 0)) else -1
    for n in range(FIRST_DISCS):
        disc = start + step * (n + 1)
        nxt = np.nonzero(coll_disc == disc + step)[0]
        t_next = ds["collision_t"].values[nxt[0]] if len(nxt) else np.inf
        if disc in coll_disc:
            first[n] = int(np.sum((imp_disc == disc) & (imp_t < t_next)))
    gaps = np.diff(base_x) - base_r[:-1] - base_r[1:]
    ragged = {
        "collision_S": coll_x - x0, "collision_disc": coll_disc, "collision_angle": coll_angle,
        "collision_dE": ds["collision_dE"].values, "collision_E_m": ds["collision_E_m"].values,
        "collision_vx_before": ds["collision_vx_before"].values, "collision_trough_S": troughs,
        "first_impacts": first, "base_r": base_r, "base_gap": gaps,
    }
    params = {name: _scene_value(config, key) for name, key in PARAMETERS}
    return m, ragged | {"__params__": params}


def run_record(ds: xr.Dataset, name: str, collision_index: int = 15, config=None) -> dict:
    scalars, ragged = run_metrics(ds, collision_index, config)
    params = ragged.pop("__params__")
    return {"case": name, "params": params, "scalars": scalars, "ragged": ragged}


def summary_dataset(records: list[dict], collision_index: int = 15) -> xr.Dataset:
    """Records of :func:`run_record` -> the summary Dataset (dimension ``run``, NaN padding)."""
    from .result import versions

    n = len(records)
    data = {}
    coords = {"case": ("run", np.array([r["case"] for r in records], dtype=object),
                       {"long_name": PARAMETER_ATTRS["case"][1]})}
    for name, _ in PARAMETERS:
        vals = [r["params"][name] for r in records]
        units, long_name = PARAMETER_ATTRS[name]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            arr = np.array(vals, dtype=np.float64 if any(isinstance(v, float) for v in vals)
                           else np.int64)
        else:
            arr = np.array(["" if v is None else str(v) for v in vals], dtype=object)
        at = {"long_name": long_name}
        if units:
            at["units"] = units
        coords[name] = ("run", arr, at)
    for name, (units, long_name) in METRICS.items():
        vals = np.array([r["scalars"][name] for r in records], dtype=np.float64)
        at = {"units": units, "long_name": long_name}
        if name == "status":
            vals = vals.astype(np.int8)
            at.update(flag_values=np.array(list(STATUS_FLAGS.values()), dtype=np.int8),
                      flag_meanings=" ".join(STATUS_FLAGS))
        elif name in ("rest_trough", "start_disc", "discs_passed", "n_collisions", "n_impacts",
                      "steps"):
            vals = vals.astype(np.int64)
        if name in ("dE_k", "E_dissipated_k"):
            at["collision_index"] = collision_index
        data[name] = ("run", vals, at)
    for name, (dim, units, long_name) in RAGGED.items():
        lists = [np.asarray(r["ragged"][name]) for r in records]
        width = max((len(v) for v in lists), default=0)
        arr = np.full((n, width), np.nan)
        for i, v in enumerate(lists):
            arr[i, :len(v)] = v
        if name == "first_impacts":
            arr[arr < 0] = np.nan
        data[name] = (("run", dim), arr, {"units": units, "long_name": long_name,
                                          "comment": "NaN-padded per-run list"})
    data["row_size_collision"] = ("run", np.array([len(r["ragged"]["collision_S"])
                                                   for r in records], dtype=np.int64),
                                  {"units": "1", "long_name": "number of valid collision entries"})
    data["row_size_base_disc"] = ("run", np.array([len(r["ragged"]["base_r"]) for r in records],
                                                  dtype=np.int64),
                                  {"units": "1", "long_name": "number of valid base_disc entries"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({"Conventions": "CF-1.8", "title": "bumpsim sweep summary",
                     "bumpsim_summary": 1, "collision_index": collision_index,
                     "references": "Wang et al., Granular Matter 21(2), 2019"})
    ds.attrs.update(versions())
    return ds


def _pad(ds: xr.Dataset, dim: str, size: int) -> xr.Dataset:
    have = ds.sizes.get(dim, 0)
    if have >= size:
        return ds
    return ds.pad({dim: (0, size - have)}, constant_values=np.nan)


def concat_summaries(parts: list[xr.Dataset]) -> xr.Dataset:
    """Concatenate summaries along ``run``, padding their ragged dimensions to a common width."""
    for dim in ("collision", "base_disc", "gap", "first_disc"):
        width = max(p.sizes.get(dim, 0) for p in parts)
        parts = [_pad(p, dim, width) for p in parts]
    out = xr.concat(parts, dim="run", data_vars="all", coords="different", compat="equals",
                    combine_attrs="override")
    for name in METRICS:  # pad() turned ints into floats on the padded parts only; restore
        if name in parts[0] and parts[0][name].dtype.kind in "iu":
            out[name] = out[name].astype(parts[0][name].dtype)
    return out


def summarize(paths, collision_index: int = 15, show_progress=True) -> xr.Dataset:
    """One summary from run files (``bumpsim run`` results) and/or summary files (``bumpsim
    batch`` / ``summarize`` outputs), concatenated along ``run`` in the given order."""
    from .result import open_result

    parts, records = [], []

    def flush():
        if records:
            parts.append(summary_dataset(list(records), collision_index))
            records.clear()

    it = progress(paths, desc="summarize") if show_progress else paths
    for p in it:
        ds = open_result(p)
        if ds.attrs.get("bumpsim_summary"):
            flush()
            parts.append(ds)
        else:
            records.append(run_record(ds, Path(p).stem, collision_index))
    flush()
    if not parts:
        raise ValueError("summarize: no input files")
    return parts[0] if len(parts) == 1 else concat_summaries(parts)


# --------------------------------------------------------------------------- the paper table
class Check:
    """One row of the paper-vs-ours table."""

    def __init__(self, id, figure, statement, paper, tolerance):
        self.id, self.figure, self.statement = id, figure, statement
        self.paper, self.tolerance = paper, tolerance
        self.ours, self.passed, self.note = "not run", None, ""

    def set(self, ours, passed, note=""):
        self.ours, self.passed, self.note = ours, bool(passed), note
        return self

    def row(self) -> dict:
        verdict = {True: "pass", False: "FAIL", None: "not run"}[self.passed]
        return {"id": self.id, "figure": self.figure, "statement": self.statement,
                "paper": self.paper, "ours": self.ours, "tolerance": self.tolerance,
                "result": verdict, "note": self.note}


def _fmt(x, digits=3):
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if x is None or not np.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g}"


def _spearman(a, b) -> float:
    from scipy.stats import spearmanr

    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3:
        return np.nan
    return float(spearmanr(a[ok], b[ok]).statistic)


def _select(ds: xr.Dataset, **kw) -> xr.Dataset:
    mask = np.ones(ds.sizes["run"], dtype=bool)
    for k, v in kw.items():
        vals = ds[k].values
        if isinstance(v, float):
            mask &= np.isclose(vals.astype(float), v)
        else:
            mask &= vals == v
    return ds.isel(run=np.nonzero(mask)[0])


def _run_path(summary_path: Path, case: str) -> Path:
    return Path(summary_path).parent / "runs" / f"{case}.nc"


def _vx_rms(a: xr.Dataset, b: xr.Dataset) -> float:
    """RMS difference of v_x(S) of two runs over the common S range (S increasing part)."""
    sa, va = a["S"].values, a["vx"].values
    sb, vb = b["S"].values, b["vx"].values
    hi = min(np.nanmax(sa), np.nanmax(sb))
    grid = np.linspace(0.0, hi, 2000)

    def on_grid(s, v):  # first passage: S is monotonic while vx > 0
        keep = np.concatenate(([True], np.diff(np.maximum.accumulate(s)) > 0))
        return np.interp(grid, s[keep], v[keep])

    return float(np.sqrt(np.mean((on_grid(sa, va) - on_grid(sb, vb)) ** 2)))


def _sawtooth_teeth(ds: xr.Dataset) -> int:
    """Teeth of the v_x(S) saw: local maxima of v_x on the first forward passage, resampled on a
    grid of 1/20 of the median disc pitch, at least half a pitch apart and standing out by at
    least 1 % of v0 (so contact chatter and rounding do not count)."""
    from scipy.signal import find_peaks

    s, vx = ds["S"].values, ds["vx"].values
    keep = np.concatenate(([True], np.diff(np.maximum.accumulate(s)) > 0))
    s, vx = s[keep], vx[keep]
    pitch = float(np.median(np.diff(ds["base_x"].values)))
    if len(s) < 3 or s[-1] <= 0:
        return 0
    step = pitch / 20.0
    grid = np.arange(0.0, s[-1], step)
    v = np.interp(grid, s, vx)
    v0 = abs(float(vx[0])) or 1.0
    peaks, _ = find_peaks(v, distance=10, prominence=0.01 * v0)
    return int(len(peaks))


def compare(inputs: dict) -> list[Check]:
    """The paper-vs-ours table of SPEC §6 from the workflow's outputs.

    ``inputs``: name -> path, names ``validation``, ``damping``, ``energy_budget`` (a run file),
    ``gap_sweep``, ``mixed``, ``conventions``, ``clumps`` (summaries). A missing input gives
    rows marked "not run". Every value is computed from the results.
    """
    from .result import open_result

    get = {k: open_result(v) for k, v in inputs.items() if v and Path(v).exists()}
    rows: list[Check] = []

    # Figs. 7-8: rest trough 19 at v0 = 0.5 ---------------------------------------------
    for beta, src in ((0.5, "validation"), (0.1, "damping"), (0.9, "damping")):
        for method in ("dem", "event"):
            c = Check(f"rest_trough_{method}_beta{beta}", "Figs. 7-8",
                      f"v0 = 0.5, beta = {beta}, {method}: stops in the trough between base "
                      "discs 19 and 20", "19", "exact")
            if src in get:
                sel = _select(get[src], method=method, v0=0.5, beta=beta)
                if sel.sizes["run"]:
                    k = int(sel["rest_trough"].values[0])
                    c.set(f"{k} (S_stop = {_fmt(float(sel['S_stop'].values[0]), 4)} m)", k == 19)
            rows.append(c)
    # DEM vs analytical agreement (Fig. 7), saw-tooth ---------------------------------------
    if "validation" in get:
        val = get["validation"]
        v0s = sorted(set(np.round(val["v0"].values.astype(float), 6)))
    else:
        val, v0s = None, [0.3, 0.5, 1.0]
    for v0 in v0s:
        c = Check(f"dem_vs_event_S_stop_v{v0}", "Fig. 7",
                  f"v0 = {v0}, beta = 0.5: DEM and analytical final distances agree",
                  "agree", "|dS|/S_event <= 5 %")
        c2 = Check(f"dem_vs_event_vx_v{v0}", "Fig. 7",
                   f"v0 = {v0}: DEM and analytical v_x(S) curves agree", "agree",
                   "RMS(dv_x)/v0 <= 10 %")
        c3 = Check(f"sawtooth_v{v0}", "Fig. 7", f"v0 = {v0}: the v_x-S curve is a saw-tooth "
                   "(one tooth per base disc passed)", "saw-tooth", "|teeth - discs| <= 2")
        if val is not None:
            d, e = _select(val, method="dem", v0=v0), _select(val, method="event", v0=v0)
            if d.sizes["run"] and e.sizes["run"]:
                sd, se = float(d["S_stop"].values[0]), float(e["S_stop"].values[0])
                rel = abs(sd - se) / abs(se)
                c.set(f"DEM {_fmt(sd, 4)} m, event {_fmt(se, 4)} m ({100 * rel:.1f} %)",
                      rel <= 0.05)
                rd = open_result(_run_path(inputs["validation"], str(d["case"].values[0])))
                re_ = open_result(_run_path(inputs["validation"], str(e["case"].values[0])))
                rms = _vx_rms(rd, re_) / v0
                c2.set(f"{100 * rms:.1f} %", rms <= 0.10)
            if d.sizes["run"]:
                rd = open_result(_run_path(inputs["validation"], str(d["case"].values[0])))
                teeth, discs = _sawtooth_teeth(rd), int(d["discs_passed"].values[0])
                c3.set(f"{teeth} teeth over {discs} discs", abs(teeth - discs) <= 2)
        rows += [c, c2, c3]
    # Fig. 8: collisions and bounces on the first disc ---------------------------------------
    for beta, n_coll in ((0.1, 2), (0.9, 1)):
        c = Check(f"first_disc_collisions_beta{beta}", "Fig. 8",
                  f"beta = {beta}: collisions (and bounces) on the first disc",
                  f"{n_coll} collision(s), {n_coll - 1} bounce(s)", "exact (DEM)")
        if "damping" in get:
            sel = _select(get["damping"], method="dem", beta=beta)
            if sel.sizes["run"]:
                k = sel["first_impacts"].values[0, 0]
                if np.isfinite(k):
                    c.set(f"{int(k)} collision(s), {int(k) - 1} bounce(s)", int(k) == n_coll)
        rows.append(c)
    # Fig. 10 ---------------------------------------------------------------------------------
    c1 = Check("strain_energy_after_0.5m", "Fig. 10", "v0 = 1.0, beta = 0.9: strain energy ~0 "
               "after S = 0.5 m", "~0", "max E_s(S > 0.5 m) <= 1 % of E_t(0)")
    c2 = Check("total_energy_constant", "Fig. 10", "E_t constant", "constant",
               "max|E_t - E_t(0)|/E_t(0) <= 1e-3")
    if "energy_budget" in get:
        eb = get["energy_budget"]
        e0 = float(eb["E_t"].values[0])
        late = eb["E_s"].values[eb["S"].values > 0.5]
        frac = float(late.max() / e0) if len(late) else 0.0
        early = eb["E_s"].values[eb["S"].values <= 0.5]
        c1.set(f"{100 * frac:.3g} %", frac <= 0.01,
               f"max for S <= 0.5 m: {100 * early.max() / e0:.3g} %; mean for S > 0.5 m: "
               f"{100 * (late.mean() if len(late) else 0) / e0:.2g} % (E_s peaks at impacts)")
        res = float(eb.attrs["energy_residual"])
        c2.set(f"{res:.2g}", res <= 1e-3)
    rows += [c1, c2]
    # Figs. 12-14 -------------------------------------------------------------------------------
    g = get.get("gap_sweep")
    cs = [Check("gap_falls_with_radius", "Fig. 12", "S_stop falls as r-bar grows (fixed eta)",
                "falls", "all steps <= +1 mm"),
          Check("gap_falls_with_eta", "Fig. 12", "S_stop falls as eta grows (fixed r-bar)",
                "falls", "all steps <= +1 mm"),
          Check("gap_not_function_of_ybar", "Fig. 12", "S_stop is not a function of y-bar alone: "
                "the largest S_stop is at an intermediate y-bar (r-bar = 0.04, eta = 0)",
                "max at r-bar = 0.04, eta = 0, y-bar not extreme", "exact"),
          Check("gap_var_orders_better", "Fig. 13", "Var(y) orders S_stop better than y-bar",
                "better", "|rho_s(Var)| > |rho_s(y-bar)|"),
          Check("gap_monotonic_gamma", "Fig. 14", "S_stop is monotonic in gamma^c "
                "(smaller angle, farther)", "monotonic", "rank order violations = 0 (1 mm)")]
    if g is not None:
        r = g["surface_radius"].values.astype(float)
        eta = g["gap_ratio"].values.astype(float)
        S = g["S_stop"].values
        ups_r, ups_e, n_r, n_e = 0, 0, 0, 0
        for e_ in np.unique(eta):
            m = np.isclose(eta, e_)
            o = np.argsort(r[m])
            d = np.diff(S[m][o])
            ups_r += int(np.sum(d > 1e-3))
            n_r += len(d)
        for r_ in np.unique(r):
            m = np.isclose(r, r_)
            o = np.argsort(eta[m])
            d = np.diff(S[m][o])
            ups_e += int(np.sum(d > 1e-3))
            n_e += len(d)
        cs[0].set(f"{n_r - ups_r}/{n_r} steps fall", ups_r == 0)
        cs[1].set(f"{n_e - ups_e}/{n_e} steps fall", ups_e == 0)
        ybar = g["y_mean"].values
        i = int(np.argmax(S))
        inner = (ybar[i] > ybar.min()) and (ybar[i] < ybar.max())
        at = np.isclose(r[i], 0.04) and np.isclose(eta[i], 0.0)
        cs[2].set(f"max S_stop {_fmt(S[i], 4)} m at r-bar = {_fmt(r[i])}, eta = {_fmt(eta[i])}; "
                  f"y-bar {'intermediate' if inner else 'extreme'}", inner and at)
        rho_y = _spearman(S, ybar)
        rho_v = _spearman(S, g["y_var"].values)
        cs[3].set(f"rho_s(Var) = {_fmt(rho_v)}, rho_s(y-bar) = {_fmt(rho_y)}",
                  abs(rho_v) > abs(rho_y))
        gam = g["gamma_c_uniform"].values
        o = np.argsort(gam, kind="stable")
        viol = int(np.sum(np.diff(S[o]) > 1e-3))
        cs[4].set(f"{viol} violations, rho_s = {_fmt(_spearman(S, gam))}", viol == 0)
    rows += cs
    # Figs. 16-19 per gap reading ------------------------------------------------------------
    mx = get.get("mixed")
    readings = (sorted(set(mx["gap_reading"].values.astype(str))) if mx is not None
                else ["absolute", "percent"])
    for reading in readings:
        sub = _select(mx, gap_reading=reading) if mx is not None else None
        n = sub.sizes["run"] if sub is not None else 0
        tag = f"mixed_{reading}"
        k_idx = int(mx.attrs.get("collision_index", 15)) if mx is not None else 15
        cr = [Check(f"{tag}_on_row", "§4.6", f"gap reading {reading}: no run leaves the row",
                    "-", "0 runs off the substrate / unfinished"),
              Check(f"{tag}_passes_20", "§4.6", f"gap reading {reading}: the disc passes over "
                    "more than 20 base discs", "> 20", "median discs passed > 20"),
              Check(f"{tag}_has_15th", "Fig. 18", f"gap reading {reading}: a {k_idx}th primary "
                    "collision exists", "all 250", ">= 90 % of runs"),
              Check(f"{tag}_dE15_linear", "Fig. 18", f"gap reading {reading}: energy dissipated "
                    f"at the {k_idx}th collision grows ~linearly with the mean collision angle",
                    "linear, increasing", "Pearson r >= 0.5, slope > 0, >= 10 runs"),
              Check(f"{tag}_Lr1_fraction", "Fig. 19", f"gap reading {reading}: fraction of "
                    "surfaces stopping at the trough of the maximum collision angle (L_r = 1)",
                    "0.65", "+-0.10"),
              Check(f"{tag}_Lr_uniform", "Fig. 19", f"gap reading {reading}: the other L_r "
                    "spread evenly over 0 ... 0.9", "even", "KS test vs U(0, 1): p >= 0.05")]
        if n:
            st = sub["status"].values
            bad = int(np.sum(st != STATUS_FLAGS["rest"]))
            cr[0].set(f"{bad} of {n}", bad == 0)
            dp = sub["discs_passed"].values
            med = float(np.median(dp))
            cr[1].set(f"median {_fmt(med)}, {100 * np.mean(dp > 20):.0f} % > 20 "
                      f"(backwards: {int(np.sum(sub['S_stop'].values < 0))})", med > 20)
            dE = sub["dE_k"].values
            has = np.isfinite(dE)
            cr[2].set(f"{int(has.sum())} of {n} ({100 * has.mean():.0f} %)", has.mean() >= 0.9)
            ang = sub["mean_collision_angle"].values
            if has.sum() >= 10:
                rr = float(np.corrcoef(ang[has], dE[has])[0, 1])
                slope = float(np.polyfit(ang[has], dE[has], 1)[0])
                cr[3].set(f"r = {_fmt(rr)}, slope {_fmt(slope)} J/rad (n = {int(has.sum())})",
                          rr >= 0.5 and slope > 0)
            else:
                cr[3].set(f"only {int(has.sum())} runs have a {k_idx}th collision", False)
            at = sub["rests_at_gamma_max"].values
            ok = np.isfinite(at)
            frac = float(np.mean(at[ok])) if ok.any() else np.nan
            cr[4].set(f"{_fmt(frac)} ({int(np.nansum(at))} of {int(ok.sum())})",
                      np.isfinite(frac) and abs(frac - 0.65) <= 0.10)
            lr = sub["L_r"].values
            rest = lr[np.isfinite(lr) & (at == 0)]
            rest = rest[(rest >= 0) & (rest <= 1)]
            if len(rest) >= 5:
                from scipy.stats import kstest

                p = float(kstest(rest, "uniform").pvalue)
                cr[5].set(f"p = {_fmt(p)} (n = {len(rest)})", p >= 0.05)
            else:
                cr[5].set(f"only {len(rest)} runs with L_r in [0, 1) (needs 5)", False)
        rows += cr
    # convention study: which combination reproduces the paper --------------------------------
    cv = get.get("conventions")
    for dm in ("reduced", "body"):
        for dp in ("full", "no_tension"):
            c = Check(f"convention_{dm}_{dp}", "SPEC §2", f"DEM {dm}/{dp}: v0 = 0.5 stops between "
                      "discs 19 and 20 for beta = 0.1 and 0.9", "19, 19", "exact")
            if cv is not None:
                ks = []
                for beta in (0.1, 0.9):
                    sel = _select(cv, method="dem", damping_mass=dm, dashpot=dp, v0=0.5,
                                  beta=beta)
                    ks.append(int(sel["rest_trough"].values[0]) if sel.sizes["run"] else None)
                if None not in ks:
                    c.set(", ".join(map(str, ks)), ks == [19, 19])
            rows.append(c)
            c = Check(f"convention_{dm}_{dp}_first_disc", "SPEC §2 / Fig. 8",
                      f"DEM {dm}/{dp}: collisions on the first disc at v0 = 0.5 for beta = 0.1 "
                      "and 0.9", "2, 1", "exact")
            if cv is not None:
                ks = []
                for beta in (0.1, 0.9):
                    sel = _select(cv, method="dem", damping_mass=dm, dashpot=dp, v0=0.5,
                                  beta=beta)
                    k = sel["first_impacts"].values[0, 0] if sel.sizes["run"] else np.nan
                    ks.append(int(k) if np.isfinite(k) else None)
                if None not in ks:
                    c.set(", ".join(map(str, ks)), ks == [2, 1])
            rows.append(c)
    # Fig. 21 -----------------------------------------------------------------------------------
    c = Check("clump_C1B2_over_A1A2", "Fig. 21", "C1B2 travels about one tenth of A1A2's "
              "distance (rotation restricted)", "0.1", "0.05 ... 0.2")
    ck = get.get("clumps")
    if ck is not None:
        def pick(label):
            b, s_ = label[0], label[2]
            for i in range(ck.sizes["run"]):
                bc = str(ck["body_clump"].values[i]) or "A"
                if str(ck["body_shape"].values[i]) != "clump":
                    bc = "A"
                sc_ = str(ck["surface_clump"].values[i]) or "A"
                rot = str(ck["rotation"].values[i]) or "free"
                if bc == b and sc_ == s_ and (rot == "restricted" or bc == "A"):
                    return float(ck["S_stop"].values[i])
            return None
        sa, sc = pick("A1A2"), pick("C1B2")
        if sa and sc is not None:
            ratio = sc / sa
            c.set(f"{_fmt(ratio)} (C1B2 {_fmt(sc)} m, A1A2 {_fmt(sa)} m)", 0.05 <= ratio <= 0.2)
    rows.append(c)
    return rows


def write_comparison(rows: list[Check], md_path, csv_path, sources: dict | None = None) -> None:
    """Write the table as Markdown and CSV, each atomically."""
    import csv

    from .result import atomic_output

    recs = [r.row() for r in rows]
    cols = ["id", "figure", "statement", "paper", "ours", "tolerance", "result", "note"]
    with atomic_output(csv_path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(recs)
    n_pass = sum(r["result"] == "pass" for r in recs)
    n_fail = sum(r["result"] == "FAIL" for r in recs)
    n_none = sum(r["result"] == "not run" for r in recs)
    lines = ["# Paper numbers vs bumpsim", "",
             "Generated by `bumpsim compare` from the workflow's results (SPEC §6); every value "
             "in the column *ours* is computed from the result files, never typed in.", "",
             f"**{n_pass} pass, {n_fail} fail, {n_none} not run.**", ""]
    if sources:
        lines += ["Sources: " + ", ".join(f"`{k}` = `{v}`" for k, v in sources.items()), ""]
    lines += ["| " + " | ".join(cols[1:]) + " |", "|" + "---|" * (len(cols) - 1)]
    for r in recs:
        lines.append("| " + " | ".join(str(r[c]).replace("|", "\\|") for c in cols[1:]) + " |")
    with atomic_output(md_path) as tmp:
        Path(tmp).write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------------------- benchmarks
def collect_benchmarks(paths, root=None):
    """Snakemake ``benchmark:`` TSVs -> one table (pandas DataFrame): a row per job with its rule
    and job name taken from the path ``<root>/<rule>/<job>.tsv`` (``root`` default: the last
    folder named ``benchmarks``), plus a per-rule breakdown (jobs, summed s and cpu_time,
    largest max_rss)."""
    import pandas as pd

    frames = []
    for p in paths:
        p = Path(p)
        df = pd.read_csv(p, sep="\t")
        if root:
            parts = p.relative_to(root).with_suffix("").parts
        else:  # .../benchmarks/<rule>/<job>.tsv
            whole = p.with_suffix("").parts
            idx = max((i for i, x in enumerate(whole[:-1]) if x == "benchmarks"), default=-1)
            parts = whole[idx + 1:]
        df.insert(0, "job", "/".join(parts[1:]) if len(parts) > 1 else parts[0])
        df.insert(0, "rule", parts[0] if len(parts) > 1 else "")
        frames.append(df)
    if not frames:
        raise ValueError("benchmarks: no input files")
    jobs = pd.concat(frames, ignore_index=True)
    num = [c for c in ("s", "cpu_time", "max_rss") if c in jobs]
    agg = {c: "sum" for c in num}
    if "max_rss" in agg:
        agg["max_rss"] = "max"
    by_rule = jobs.groupby("rule").agg(agg)
    by_rule.insert(0, "jobs", jobs.groupby("rule").size())
    by_rule = by_rule.sort_values("s", ascending=False).reset_index().round(3)
    return jobs, by_rule


__all__ = ["parse_sweep", "expand_sweeps", "case_name", "run_batch", "run_metrics", "summarize",
           "summary_dataset", "concat_summaries", "compare", "write_comparison",
           "collect_benchmarks", "trough_x", "head_on_angle"]
