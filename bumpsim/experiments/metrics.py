"""Per-run metrics of the experiments (SPEC §6): what one result file says about the paper's
quantities (stop distance, rest trough, collision angles, energy at the n-th collision, L_r),
and the names, units and long names of every summary variable.

Works on result Datasets (:mod:`bumpsim.result`); nothing here is physics.
"""
from __future__ import annotations


from typing import TYPE_CHECKING

import numpy as np

#: regime codes of the summary's ``regime`` variable (CF flags)
from ..regimes import REGIMES as REGIME_FLAGS

if TYPE_CHECKING:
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
    ("slope", "surface.slope"),
    ("body_radius", "body.radius"),
    ("surface_count", "surface.count"),
    ("radius_sd", "surface.radius_sd"),
    ("mu", "contact.friction"),
    ("beta_s", "contact.shear_damping"),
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
    "slope": ("degree", "inclination of the line of base centres (surface.slope, SPEC 9.1)"),
    "body_radius": ("m", "radius of the moving body r (body.radius)"),
    "surface_count": ("1", "number of base discs (surface.count)"),
    "radius_sd": ("m", "standard deviation of the mixed base radii (surface.radius_sd)"),
    "mu": ("1", "Coulomb friction coefficient mu (contact.friction)"),
    "beta_s": ("1", "shear damping ratio beta_s (contact.shear_damping)"),
    "case": ("", "case name (run file stem)"),
    "batch": ("", "batch (or summary) file the run came from; empty for single runs"),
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
                                "angle (|S_stop - S_gamma_max| < 5 mm): L_r = 1"),
    "rests_by_gamma_max": ("1", "1 if the body rests in the trough of the maximum collision "
                                "angle or short of it, on its side of the start: L_r >= 1"),
    "E_m_end": ("J", "mechanical energy E_k + E_s + U at the end of the run (eq. 40)"),
    "dE_k": ("J", "energy dissipated in the k-th primary collision (k = collision_index)"),
    "E_dissipated_k": ("J", "cumulative energy dissipated up to the end of the k-th primary "
                            "collision"),
    "y_mean": ("m", "mean surface height y-bar over [x_1, x_N] (SPEC §4, eq. 42 fixed)"),
    "y_var": ("m2", "variance of the surface height Var(y) (SPEC §4, eq. 43 fixed)"),
    "gamma_c_uniform": ("rad", "geometric collision angle of a uniform row (eq. 44, SPEC §4)"),
    "regime": ("1", "regime of motion (SPEC 9.1, docs/incline.md)"),
    "v_bar": ("m s-1", "pitch-synchronous mean velocity on the second half of the run (0 when "
                       "trapped, NaN unless steady)"),
    "v_bar_error": ("m s-1", "standard error of v_bar from the scatter of its windows"),
    "v_bar_t_start": ("s", "start of the span v_bar was measured on"),
    "v_bar_t_end": ("s", "end of the span v_bar was measured on"),
    "v_bar_pitches": ("1", "pitches (primary collisions) in the span of v_bar"),
    "v_bar_drift": ("1", "relative drift of the window means over the span of v_bar"),
    "v_bar_scatter": ("1", "relative scatter of the window means over the span of v_bar"),
    "mu_eff": ("1", "effective friction coefficient tan(slope) of a steady run"),
    # friction (SPEC §9.2, docs/friction.md); 0 / NaN for frictionless runs
    "E_mu": ("J", "slip work E_mu at the end (Coulomb friction dissipation)"),
    "E_shear": ("J", "work done on the shear springs at the end"),
    "mu_share": ("1", "share of the dissipation that is slip work, E_mu / (E_beta + E_mu)"),
    "travel_time": ("s", "time of the last primary collision (the body reaches its final "
                         "trough)"),
    "rolling_share_travel": ("1", "share of [0, travel_time] in contact with no contact sliding "
                                  "(NaN without friction: every contact slides)"),
    "sliding_share_travel": ("1", "share of [0, travel_time] with a contact sliding (NaN "
                                  "without friction)"),
    "rolling_share": ("1", "share of the whole run in contact with no contact sliding"),
    "sliding_share": ("1", "share of the whole run with a contact sliding"),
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
    "collision_t": ("collision", "s", "time of the primary collision"),
    "pitch_v": ("pitch", "m s-1", "mean speed between primary collisions k and k+1 "
                                      "(pitch-synchronous)"),
    "pitch_mu": ("pitch", "1", "energy lost between primary collisions k and k+1 over "
                                   "m |g_y| times the distance (the friction law, docs/incline.md)"),
}

FIRST_DISCS = 3
#: m: "rests in the trough of the maximum collision angle" when the rest point is this close to
#: it (next to a nearly hidden base disc two troughs can be only ~2 mm apart)
REST_TOL = 5e-3


# --------------------------------------------------------------------------------- metrics
def pitch_friction(t, x, e_m, mass: float, g_normal: float):
    """Per pitch between successive primary collisions k, k+1 (docs/incline.md): the mean speed
    ``|x_k+1 − x_k| / (t_k+1 − t_k)`` (m/s) and the effective friction coefficient
    ``−(E_m,k+1 − E_m,k) / (m g_n |x_k+1 − x_k|)`` (1), ``E_m = E_k + E_s + U`` at the first
    contact (with the tilted U on a slope) and ``g_n = |g_y| = g cos θ`` the normal load per unit
    mass: a steady slope run gives tan θ on average, a level run its deceleration law (the
    energy lost per unit distance over m g, SPEC §9.1). Both arrays have one entry per pitch
    (NaN where a pitch has no length or duration)."""
    t, x, e_m = (np.asarray(v, dtype=np.float64) for v in (t, x, e_m))
    dx = np.abs(np.diff(x))
    dt = np.diff(t)
    ok = (dx > 0) & (dt > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(ok, dx / dt, np.nan)
        mu = np.where(ok, -np.diff(e_m) / (mass * g_normal * dx), np.nan)
    return v, mu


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


def trough_xs(base_x: np.ndarray, base_r: np.ndarray, body_radius: float, discs,
              from_left) -> np.ndarray:
    """:func:`trough_x` of many (disc, side) pairs at once: ``discs`` 0-based, ``from_left``
    a bool per disc. The same arithmetic element by element and the max / min over the same
    window of 64 discs: bitwise :func:`trough_x` (tests/test_experiments.py), without a
    Python call per collision (a long incline run has hundreds)."""
    base_x = np.asarray(base_x, dtype=np.float64)
    reach = body_radius + np.asarray(base_r, dtype=np.float64)
    j = np.asarray(discs, dtype=np.int64).reshape(-1)
    left = np.broadcast_to(np.asarray(from_left, dtype=bool), j.shape)
    step = np.where(left, -1, 1)[:, None] * np.arange(1, 65)[None, :]
    k = j[:, None] + step
    valid = (k >= 0) & (k < len(base_x))
    k = np.where(valid, k, j[:, None])
    a = np.where(left[:, None], k, j[:, None])      # the left disc of each pair
    b = np.where(left[:, None], j[:, None], k)
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = 0.5 * (base_x[a] + base_x[b]) + (reach[a] ** 2 - reach[b] ** 2) / (
            2.0 * (base_x[b] - base_x[a]))
    lo = np.where(valid, xs, -np.inf).max(axis=1, initial=-np.inf)
    hi = np.where(valid, xs, np.inf).min(axis=1, initial=np.inf)
    edge = np.where(left, base_x[j] - reach[j], base_x[j] + reach[j])
    return np.where(valid.any(axis=1), np.where(left, lo, hi), edge)


def per_disc_loss(collision_E_m, E_m_end: float) -> np.ndarray:
    """Energy dissipated at each base disc hit (eq. 39), ``ΔE_j = E_m,j − E_m,j+1``: E_m at the
    first contact with disc j minus E_m at the first contact with the next disc hit (for the
    last one: E_m at the end of the run), so the loss of all of disc j's impacts (primary and
    bounces) is booked at disc j, beside its primary-collision loss, and ΔE_1 (the first disc
    hit) is included. Eq. 39 with E_m read at first contacts books the same numbers one disc
    later and has no ΔE_1 (docs/workflow.md)."""
    e_m = np.asarray(collision_E_m, dtype=np.float64)
    e_m = e_m[np.isfinite(e_m)]
    return e_m - np.append(e_m[1:], E_m_end)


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
    from .. import surfaces
    from ..result import time_seconds
    from ..scene import yaml_load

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
    troughs = trough_xs(base_x, base_r, body_r, coll_disc - 1, coll_angle >= 0.5 * np.pi) - x0
    m = dict.fromkeys(METRICS, np.nan)
    m.update(
        status=STATUS_FLAGS[a["status"]], S_stop=s_stop, rest_trough=k_rest, start_disc=start,
        discs_passed=(k_rest - start + 1) if s_stop >= 0 else (start - k_rest),
        n_collisions=n_c, n_impacts=ds.sizes.get("impact", 0),
        energy_residual=float(a["energy_residual"]), E_0=float(e_t[0]),
        E_dissipated=float(ds["E_beta"].values[-1]),
        E_m_end=float(e_t[-1] - ds["E_beta"].values[-1]), t_end=float(time_seconds(ds)[-1]),
        wall_seconds=float(a["wall_seconds"]), steps=int(a["steps"]),
    )
    if n_c:
        i = int(np.argmax(head))
        m.update(mean_collision_angle=float(head.mean()), max_collision_angle=float(head[i]),
                 S_gamma_max=float(troughs[i]))
        at = abs(s_stop - troughs[i]) < REST_TOL
        m["rests_at_gamma_max"] = float(at)
        # L_r >= 1: at the trough, or short of it (|S_stop| < |S_gamma_max|, same side)
        m["rests_by_gamma_max"] = float(at or (s_stop * troughs[i] >= 0
                                               and abs(s_stop) < abs(troughs[i])))
        if abs(s_stop) > REST_TOL:
            m["L_r"] = float(troughs[i] / s_stop)
    if n_c >= collision_index:
        k = collision_index - 1
        de = float(ds["collision_dE"].values[k])
        m["dE_k"] = de
        m["E_dissipated_k"] = float(e_t[0] - ds["collision_E_m"].values[k] + de)
    m["y_mean"], m["y_var"] = surfaces.statistics(base_x, base_r)
    m.update(friction_metrics(ds))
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
    # regime of motion (SPEC §9.1): from the run's attributes (older files: undetermined)
    m["regime"] = REGIME_FLAGS.get(a.get("regime", "undetermined"), REGIME_FLAGS["undetermined"])
    for key in ("v_bar", "v_bar_error", "v_bar_t_start", "v_bar_t_end", "v_bar_pitches",
                "v_bar_drift", "v_bar_scatter", "mu_eff"):
        m[key] = float(a.get(key, np.nan))
    coll_t = ds["collision_t"].values
    g_n = abs(float(a.get("gravity_y", -float(a["gravity"]))))
    pitch_v, pitch_mu = pitch_friction(coll_t, coll_x, ds["collision_E_m"].values,
                                       float(a["body_mass"]), g_n)
    gaps = np.diff(base_x) - base_r[:-1] - base_r[1:]
    ragged = {
        "collision_S": coll_x - x0, "collision_disc": coll_disc, "collision_angle": coll_angle,
        "collision_dE": ds["collision_dE"].values, "collision_E_m": ds["collision_E_m"].values,
        "collision_vx_before": ds["collision_vx_before"].values, "collision_trough_S": troughs,
        "first_impacts": first, "base_r": base_r, "base_gap": gaps,
        "collision_t": coll_t, "pitch_v": pitch_v, "pitch_mu": pitch_mu,
    }
    params = {name: _scene_value(config, key) for name, key in PARAMETERS}
    return m, ragged | {"__params__": params}


def friction_metrics(ds: xr.Dataset) -> dict:
    """Slip work, shear spring work, dissipation split and the rolling/sliding shares of one
    run (SPEC §9.2). The shares come from the cumulative ``rolling_time``/``sliding_time``
    samples (exact step sums, read at the sample times); "travel" ends at the last primary
    collision, when the body first touches the far disc of its final trough — after it, a
    body rocking in that trough is counted too in the whole-run shares."""
    from ..result import time_seconds

    t = time_seconds(ds)
    e_beta = float(ds["E_beta"].values[-1])
    n_c = ds.sizes.get("collision", 0)
    t_travel = float(ds["collision_t"].values[-1]) if n_c else float(t[-1])
    out = {"E_mu": 0.0, "E_shear": 0.0, "mu_share": 0.0, "travel_time": t_travel}
    if "E_mu" not in ds.variables:
        return out
    e_mu = float(ds["E_mu"].values[-1])
    out.update(E_mu=e_mu, E_shear=float(ds["E_shear"].values[-1]),
               mu_share=e_mu / (e_beta + e_mu) if e_beta + e_mu > 0 else np.nan)
    roll, slide = ds["rolling_time"].values, ds["sliding_time"].values
    t_end = float(t[-1])
    if t_end > 0:
        out.update(rolling_share=float(roll[-1]) / t_end, sliding_share=float(slide[-1]) / t_end)
    if t_travel > 0:
        out.update(rolling_share_travel=float(np.interp(t_travel, t, roll)) / t_travel,
                   sliding_share_travel=float(np.interp(t_travel, t, slide)) / t_travel)
    return out


def run_record(ds: xr.Dataset, name: str, collision_index: int = 15, config=None) -> dict:
    scalars, ragged = run_metrics(ds, collision_index, config)
    params = ragged.pop("__params__")
    return {"case": name, "params": params, "scalars": scalars, "ragged": ragged}
