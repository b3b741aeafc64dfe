"""What the solvers derive from a scene: contact parameters, time steps, restitution, gravity.

The scene (:class:`bumpsim.scene.Scene`) *describes* the experiment (geometry, materials, the
chosen laws and solver settings); the physics the kernels' set-up needs is derived here, from
it, on the way down (CLI/workflow → scene → solver → Trajectory → Dataset → files). Plain numpy,
no numba; every function takes the scene and returns numbers or arrays in SI units.
"""
from __future__ import annotations

import math

import numpy as np

from ..contact import hertz_coefficient, kawaguchi_restitution, restitution as dem_restitution


def line_gravity(g: float, slope: float) -> tuple[float, float]:
    """Gravity ``(g_x, g_y) = g (sin θ, −cos θ)`` (m/s²) in the frame of the line of base centres
    inclined by ``slope`` = θ degrees (SPEC §9.1; positive drives the body towards +x);
    ``|θ| < 90``. At θ = 0 exactly ``(0.0, −g)``, the level line's vector."""
    slope = float(slope)
    if not abs(slope) < 90.0:
        raise ValueError(f"slope must satisfy |slope| < 90 degrees, got {slope!r}")
    th = math.radians(slope)
    return g * math.sin(th), -(g * math.cos(th))


def gravity_vector(scene) -> tuple[float, float]:
    """Gravity ``(g_x, g_y)`` (m/s²) in the frame of the line of base centres:
    ``g (sin θ, −cos θ)`` with θ = ``surface.slope`` (SPEC §9.1; a positive slope drives the
    body towards +x). At θ = 0 exactly ``(0.0, −g)``, the level line's vector, so a scene with
    ``slope: 0`` runs bitwise as one without the key. The DEM kernels take the vector and write
    ``U = −m (g_x (x − x0) + g_y (y − y0))``."""
    return line_gravity(scene.gravity, scene.slope)


def mass_ratio(scene) -> np.ndarray:
    """``m_c/m`` per base disc: the dashpot mass relative to the body's (SPEC §2, eq. 3)."""
    if scene.contact["damping_mass"] == "body":
        return np.ones_like(scene.base_r)
    return scene.base_mass / (scene.body_mass + scene.base_mass)


def stiffness(scene) -> np.ndarray:
    """Per base disc: Hertz ``K = (4/3) E* √R*`` (N/m^1.5) or linear ``k_n`` (N/m) (SPEC §2)."""
    c = scene.contact
    if c["law"] == "hertz":
        return hertz_coefficient(c["shear_modulus"], c["poisson"], scene.body_radius,
                                 scene.base_r)
    return np.full_like(scene.base_r, c["stiffness"])


def damping_factor(scene, damping: float | None = None) -> np.ndarray:
    """``2 β √m_c`` (kg^½) per base disc, so that the dashpot coefficient is
    ``c = damping_factor · √k_t`` (eq. 2); ``damping`` overrides β (the settling phase)."""
    beta = scene.contact["damping"] if damping is None else damping
    return 2.0 * beta * np.sqrt(mass_ratio(scene) * scene.body_mass)


def shear_damping_factor(scene) -> np.ndarray:
    """``2 β_s √m_c`` (kg^½) per base disc, so that the shear dashpot coefficient is
    ``c_s = shear_damping_factor · √k_s`` (SPEC §9.2; the normal dashpot's ``m_c``)."""
    return 2.0 * scene.contact["shear_damping"] * np.sqrt(mass_ratio(scene) * scene.body_mass)


def contact_period(scene) -> float:
    """Shortest natural period (s) of the body on its contacts, used by ``dt: auto``.

    The fastest possible normal approach is ``v_max = √(v0² + 2 g y0)`` (all potential energy
    above the base line turned into speed). For Hertz the tangent stiffness at the overlap of a
    head-on impact at ``v_max`` is ``k = 1.5 K δ_max^{1/2}`` with
    ``δ_max = (5 m v_max²/(4K))^{2/5}``; for linear, ``k = k_n``. Two contacts can act at once (a
    trough), so ``T = 2π √(m/(2 k_max))``.
    """
    m = scene.body_mass
    k = stiffness(scene)
    if scene.contact["law"] == "hertz":
        v_max = math.sqrt(scene.vx0 ** 2 + scene.vy0 ** 2 + 2.0 * scene.gravity * scene.y0)
        v_max = max(v_max, 1e-3)
        delta = (1.25 * m * v_max ** 2 / k) ** 0.4
        k_t = 1.5 * k * np.sqrt(delta)
    else:
        k_t = k
    return float(2.0 * math.pi * math.sqrt(m / (2.0 * k_t.max())))


def time_step(scene, mass_factor: float = 1.0) -> float:
    """The DEM time step (s): ``solver.dt``, or for ``auto``
    ``dt_safety × contact_period × mass_factor`` (``mass_factor = √(m_eff/m) ≤ 1`` shortens it
    for a rotating body, :func:`bumpsim.solvers.driver.rotation_mass_factor`)."""
    dt = scene.solver["dt"]
    if dt == "auto":
        return scene.solver["dt_safety"] * contact_period(scene) * mass_factor
    return float(dt)


def stable_time_step(scene, mass_factor: float = 1.0) -> float:
    """Velocity-Verlet stability bound ``2/ω_max = contact_period/π`` (s), times
    ``mass_factor`` for a rotating body."""
    return contact_period(scene) / math.pi * mass_factor


def restitution(scene) -> np.ndarray:
    """Normal restitution per base disc for the rigid solvers (SPEC §3).

    ``kawaguchi``: ``exp(-βπ/√(1-β²))`` for every disc (the paper's choice). ``matched``: the
    restitution the scene's DEM law and modes really give for a head-on impact of this body on
    each base disc (:func:`bumpsim.contact.restitution`), with the same ``damping_mass``
    convention.
    """
    c = scene.contact
    if scene.solver["restitution"] == "kawaguchi":
        return np.full_like(scene.base_r, kawaguchi_restitution(c["damping"]))
    cache: dict[float, float] = {}
    out = np.empty_like(scene.base_r)
    for j, q in enumerate(mass_ratio(scene)):
        if q not in cache:
            cache[q] = dem_restitution(c["damping"], c["law"], c["dashpot"],
                                       c["dashpot_stiffness"], float(q))
        out[j] = cache[q]
    return out


def time_step_note(scene) -> str:
    """A note (or "") when an explicit ``solver.dt`` exceeds the estimated stable limit."""
    dt = scene.solver["dt"]
    if dt == "auto" or scene.solver["method"] != "dem":
        return ""
    limit = stable_time_step(scene)
    if dt > limit:
        return f"solver.dt = {dt} exceeds the estimated stable limit {limit:.3g} s"
    return ""


def unstable_reason(scene, dt: float, dt_stable: float) -> str:
    """A likely cause, in words, of a DEM run that ended ``unstable`` (for the user); ``dt`` and
    ``dt_stable`` are the run's time step and its estimated stable limit (s)."""
    k = stiffness(scene)[scene.start_index]
    weight = scene.body_mass * scene.gravity
    sag = (weight / k) ** (2.0 / 3.0) if scene.contact["law"] == "hertz" else weight / k
    limit = 0.5 * min(scene.body_radius, float(scene.base_r[scene.start_index]))
    if sag > limit:
        key = "contact.shear_modulus" if scene.contact["law"] == "hertz" else "contact.stiffness"
        return (f"contact too soft: the body's weight alone overlaps {sag:.3g} m, more than half "
                f"the smaller radius ({limit:.3g} m); raise {key}")
    if dt > dt_stable:
        return (f"time step {dt:.3g} s exceeds the estimated stable limit "
                f"{dt_stable:.3g} s; lower solver.dt")
    return ("the energy ledger grew beyond 1 % of the exchangeable energy, or the state became "
            "non-finite: lower solver.dt (or solver.dt_safety)")
