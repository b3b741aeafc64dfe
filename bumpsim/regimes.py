"""Regimes of motion on an inclined bumpy line (SPEC §9, §9.1; issue 12.2).

A run is classified from its primary collisions (the first touch of each new base disc), so its
mean velocity is measured *pitch-synchronously*, between first touches of new base discs, never
between arbitrary sample times (SPEC §9.1). Plain numpy: no scene, no xarray.

The test (docs/incline.md):

- the primary collisions of the run's second half (by count; the first half is the transient)
  are cut into :data:`N_WINDOWS` = 8 successive windows of equal pitch count (at least
  :data:`MIN_PITCHES` each); ``v_k`` = distance / time between a window's first and last
  collision and ``V`` the same over the whole second half, both signed along the downhill
  direction (the sign of the slope; on a level line the sign of v0);
- a straight line fitted to ``v_k / V`` against k gives the *drift* ``D`` (its change from the
  first window to the last) and its standard error ``σ_D``; ``s`` is the scatter (standard
  deviation) of ``v_k / V``;
- **trapped**: the run ended at rest (``status = rest``); v̄ = 0;
- **steady**: ``V > 0``, ``|D| ≤ max(DRIFT_TOL, 2 σ_D)`` (no drift beyond 5 %, or none that the
  scatter makes significant) and ``s ≤ SCATTER_TOL`` (15 %); v̄ = V on the second half, with
  the standard error ``V s / √N_WINDOWS``;
- **accelerating**: ``V > 0``, ``D > DRIFT_TOL`` and ``D > 2 σ_D`` (the speed grows, significantly)
  — or the run left the row at its downhill end faster than it started before enough pitches
  for the window test;
- **undetermined**: anything else (too few pitches, still relaxing or decelerating at
  ``t_max``, scatter too large, moving uphill, unstable), with the reason.

Why these numbers (measured, docs/incline.md): on uniform rows DEM with ``damping_mass: body``
settles to a one-pitch orbit (scatter 1e-5); with ``reduced`` the trajectory is chaotic (SPEC
§9.1) and the windows scatter by 1–2 %; on random rows the quenched disorder makes 4–10 %;
accelerating runs grow by 10–100 % over the second half.
"""
from __future__ import annotations

import math

import numpy as np

N_WINDOWS = 8
MIN_PITCHES = 3
DRIFT_TOL = 0.05
SCATTER_TOL = 0.15
#: regime name -> flag value (CF flags in the summaries)
REGIMES = {"trapped": 1, "steady": 2, "accelerating": 3, "undetermined": 4}


def window_means(t, x, downhill: float):
    """Pitch-synchronous window means of the second half of a primary-collision sequence.

    Returns ``(bounds, v, V)``: the collision indices bounding the :data:`N_WINDOWS` windows, the
    window means and the mean over the whole second half (m/s, signed along ``downhill`` = ±1);
    ``(None, None, None)`` with fewer than ``N_WINDOWS × MIN_PITCHES`` pitches there.
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    n = len(t)
    h = n // 2
    if n - 1 - h < N_WINDOWS * MIN_PITCHES:
        return None, None, None
    b = np.round(np.linspace(h, n - 1, N_WINDOWS + 1)).astype(np.int64)
    v = downhill * (x[b[1:]] - x[b[:-1]]) / (t[b[1:]] - t[b[:-1]])
    V = downhill * (x[b[-1]] - x[b[0]]) / (t[b[-1]] - t[b[0]])
    return b, v, float(V)


def drift(v, V):
    """Drift ``D`` of the window means (relative change from the first window to the last, from
    a least-squares line through ``v_k / V``), its standard error, and the scatter of
    ``v_k / V``."""
    w = np.asarray(v, dtype=np.float64) / V
    k = np.arange(len(w)) - 0.5 * (len(w) - 1)
    slope = float(np.sum(k * (w - w.mean())) / np.sum(k * k))
    resid = w - w.mean() - slope * k
    se = math.sqrt(float(np.sum(resid ** 2)) / (len(w) - 2) / float(np.sum(k * k)))
    span = len(w) - 1
    return slope * span, se * span, float(np.std(w, ddof=1))


def classify(collision_t, collision_x, status: str, downhill: float, v_start: float,
             v_end: float, left_downhill: bool = False) -> dict:
    """Regime of one run (module doc) and its v̄.

    Parameters
    ----------
    collision_t, collision_x : times (s) and body-centre x (m) of the primary collisions, in
        order.
    status : the run's end status (``rest``, ``off_substrate``, ``t_max``, ``unstable``).
    downhill : +1 or −1, the direction gravity drives the body along the line.
    v_start, v_end : speed (m/s) at the start and at the end of the run.
    left_downhill : the run ended off the row at its downhill end.

    Returns
    -------
    dict with ``regime`` (a key of :data:`REGIMES`), ``regime_reason`` (words), ``v_bar`` (m/s,
    along +x: 0 when trapped, NaN unless steady), ``v_bar_error`` (its standard error, m/s),
    ``v_bar_t_start``, ``v_bar_t_end`` (s) and ``v_bar_pitches`` (the span it was measured on),
    ``v_bar_drift``, ``v_bar_scatter`` (1; see the module doc). The window values are reported
    whenever the window test ran, whatever the verdict.
    """
    t = np.asarray(collision_t, dtype=np.float64)
    x = np.asarray(collision_x, dtype=np.float64)
    out = {"regime": "undetermined", "regime_reason": "", "v_bar": math.nan,
           "v_bar_error": math.nan, "v_bar_t_start": math.nan, "v_bar_t_end": math.nan,
           "v_bar_pitches": 0, "v_bar_drift": math.nan, "v_bar_scatter": math.nan}
    if status == "rest":
        out.update(regime="trapped", regime_reason="came to rest", v_bar=0.0, v_bar_error=0.0)
        return out
    if status == "unstable":
        out["regime_reason"] = "the run ended unstable"
        return out
    b, v, V = window_means(t, x, downhill)
    if b is None:
        if left_downhill and v_end > v_start:
            out.update(regime="accelerating",
                       regime_reason=f"left the row downhill faster than it started "
                                     f"({v_end:.3g} > {v_start:.3g} m/s) after {len(t)} "
                                     "primary collisions")
        else:
            out["regime_reason"] = (f"{len(t)} primary collisions: too few for {N_WINDOWS} "
                                    f"windows of {MIN_PITCHES} pitches in the second half")
        return out
    i0, i1 = int(b[0]), int(b[-1])
    out.update(v_bar_t_start=float(t[i0]), v_bar_t_end=float(t[i1]), v_bar_pitches=i1 - i0)
    if not V > 0:
        out["regime_reason"] = f"mean velocity {downhill * V:.3g} m/s is not downhill"
        return out
    d, se, s = drift(v, V)
    out.update(v_bar_drift=d, v_bar_scatter=s)
    words = f"drift {d:+.1%} (± {se:.1%}), scatter {s:.1%}"
    if abs(d) <= max(DRIFT_TOL, 2.0 * se) and s <= SCATTER_TOL:
        out.update(regime="steady", v_bar=float(downhill * V),
                   v_bar_error=float(V * s / math.sqrt(N_WINDOWS)),
                   regime_reason=f"settled: {words}")
    elif d > DRIFT_TOL and d > 2.0 * se:
        out.update(regime="accelerating", regime_reason=f"speeding up: {words}")
    else:
        out["regime_reason"] = f"neither settled nor speeding up: {words}"
    return out
