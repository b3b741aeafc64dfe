"""Stateless normal contact laws (paper §2.2, SPEC §2) and the restitution they produce.

The force law is composed of small sub-models, each a pure function of the contact state, so the
DEM time loop, the restitution helper and the tests all evaluate the same expression:

- elastic spring: Hertz ``F_e = K δ^{3/2}`` with ``K = (4/3) E* √R*`` (PFC2D's Hertz model, with
  ``E* = G/(1-ν)`` for identical materials), or linear ``F_e = k_n δ``;
- dashpot (paper eq. 2 with the printed ``δ̇²`` read as ``δ̇``): ``F_d = 2 β √(m_c k) δ̇`` where
  ``k`` is the tangent stiffness ``dF_e/dδ`` (PFC) or the secant ``F_e/δ``;
- ``m_c`` the reduced mass of eq. 3 (``damping_mass: reduced``, base disc taken with its nominal
  mass) or the body's mass (``damping_mass: body``).

Law and mode codes are small ints so numba kernels can branch on them.
"""
from __future__ import annotations

import functools
import math

import numpy as np

LAW_HERTZ = 0
LAW_LINEAR = 1
DASHPOT_FULL = 0
DASHPOT_NO_TENSION = 1
STIFFNESS_TANGENT = 0
STIFFNESS_SECANT = 1

LAW_CODES = {"hertz": LAW_HERTZ, "linear": LAW_LINEAR}
DASHPOT_CODES = {"full": DASHPOT_FULL, "no_tension": DASHPOT_NO_TENSION}
STIFFNESS_CODES = {"tangent": STIFFNESS_TANGENT, "secant": STIFFNESS_SECANT}


#: the contact sub-models the kernels compile in: plain functions, made ``@numba.njit(cache=True,
#: inline="always")`` dispatchers on first access (PEP 562 ``__getattr__`` below), so that importing
#: this module (``solvers.setup``, ``result``, the CLI) does not import numba (issue 11)
_COMPILED_LAWS: dict = {}


def _compiled_law(fn):
    _COMPILED_LAWS[fn.__name__] = fn
    return fn


def hertz_coefficient(shear_modulus: float, poisson: float, r1: float, r2: float) -> float:
    """Hertz coefficient ``K`` (N/m^1.5) of ``F_e = K δ^{3/2}`` for two discs of one material.

    ``K = (4/3) E* √R*``, ``E* = G/(1-ν)``, ``R* = r1 r2/(r1 + r2)``; identical to PFC2D's
    ``h_n = 2G√(2R̄)/(3(1-ν))`` with ``R̄ = 2 r1 r2/(r1 + r2)`` (SPEC §2). Works elementwise on
    arrays.
    """
    e_star = shear_modulus / (1.0 - poisson)
    r_star = r1 * r2 / (r1 + r2)
    return 4.0 / 3.0 * e_star * np.sqrt(r_star)


@_compiled_law
def elastic_force(law, stiffness, overlap):
    """Elastic normal force ``F_e`` (N) for ``overlap`` δ > 0 (m).

    ``stiffness`` is ``K`` (Hertz, N/m^1.5) or ``k_n`` (linear, N/m).
    """
    if law == LAW_HERTZ:
        return stiffness * overlap * math.sqrt(overlap)
    return stiffness * overlap


@_compiled_law
def dashpot_stiffness(law, stiffness_mode, stiffness, overlap):
    """Stiffness entering the dashpot (N/m): tangent ``dF_e/dδ`` or secant ``F_e/δ``."""
    if law == LAW_HERTZ:
        if stiffness_mode == STIFFNESS_TANGENT:
            return 1.5 * stiffness * math.sqrt(overlap)
        return stiffness * math.sqrt(overlap)
    return stiffness


@_compiled_law
def strain_energy(law, stiffness, overlap):
    """Elastic strain energy ``E_s`` (J) stored at ``overlap`` δ (m): ``(2/5) K δ^{5/2}`` or
    ``½ k_n δ²``."""
    if law == LAW_HERTZ:
        return 0.4 * stiffness * overlap * overlap * math.sqrt(overlap)
    return 0.5 * stiffness * overlap * overlap


@_compiled_law
def dashpot_coefficient(law, stiffness_mode, stiffness, overlap, damping_factor):
    """Viscous coefficient ``c`` (N s/m) of ``F_d = c δ̇``: ``c = 2 β √(m_c k)`` (paper eq. 2).

    ``damping_factor`` is the precomputed ``2 β √m_c`` (kg^½).
    """
    return damping_factor * math.sqrt(dashpot_stiffness(law, stiffness_mode, stiffness, overlap))


# --------------------------------------------------------------------------------------------
# Restitution of one head-on impact (SPEC §2): integrate the dimensionless impact accurately.
# --------------------------------------------------------------------------------------------

def _impact_rhs_factory(law: int, stiffness_mode: int, beta: float):
    # Dimensionless form: Hertz with s = (m v²/K)^{2/5}, T = s/v:  X'' = -X^{3/2} - 2β√(a X^{1/2}) X'
    # (a = 1.5 tangent, 1 secant); linear with T = √(m/k):  X'' = -X - 2β X'.
    if law == LAW_HERTZ:
        a = 1.5 if stiffness_mode == STIFFNESS_TANGENT else 1.0

        def rhs(_t, z):
            x = max(z[0], 0.0)
            return [z[1], -x ** 1.5 - 2.0 * beta * math.sqrt(a * math.sqrt(x)) * z[1]]

        def total_force(z):
            x = max(z[0], 0.0)
            return x ** 1.5 + 2.0 * beta * math.sqrt(a * math.sqrt(x)) * z[1]
    else:
        def rhs(_t, z):
            return [z[1], -z[0] - 2.0 * beta * z[1]]

        def total_force(z):
            return z[0] + 2.0 * beta * z[1]
    return rhs, total_force


@functools.lru_cache(maxsize=4096)
def restitution(damping: float, law: str = "hertz", dashpot: str = "full",
                dashpot_stiffness_mode: str = "tangent", mass_ratio: float = 1.0) -> float:
    """Coefficient of restitution ``e = -v_out/v_in`` of one head-on impact (SPEC §2).

    A body of mass ``m`` hits a fixed disc; the dashpot uses ``m_c = mass_ratio · m``, so it acts
    on the body like a damping ratio ``β √mass_ratio`` (``mass_ratio = m_c/m``: 1 for
    ``damping_mass: body``, ``m_j/(m + m_j)`` for ``reduced``). The impact is integrated in
    dimensionless form with an 8th-order adaptive scheme (DOP853, rtol 1e-14;
    :mod:`bumpsim.ode`, BLAS-free so the bits do not depend on the CPU), so ``e`` depends on the
    law, the modes and ``β √mass_ratio`` only — not on speed, radii or modulus (for Hertz this
    holds because the dashpot scales as ``δ^{1/4}``).

    Closed forms recovered (tests): linear + full: ``exp(-βπ/√(1-β²))``; Hertz + tangent + full:
    ``exp(-π√1.2 β/√(1-1.2β²))`` (0 for β ≥ √(5/6)). ``no_tension`` has no closed form.

    Returns 0 when the body never leaves the contact (overdamped). Remembered per process
    (a pure function of its arguments; one integration costs ~10 ms, and a batch of rigid runs
    asks for the same few values again and again).
    """
    from bumpsim.ode import integrate_to_event

    if not (0.0 <= damping < 1.0):
        raise ValueError(f"damping = {damping!r}: must lie in [0, 1)")
    if not (0.0 < mass_ratio <= 1.0):
        raise ValueError(f"mass_ratio = {mass_ratio!r}: must lie in (0, 1]")
    beta = damping * math.sqrt(mass_ratio)
    law_c = LAW_CODES[law]
    mode_c = STIFFNESS_CODES[dashpot_stiffness_mode]
    no_tension = DASHPOT_CODES[dashpot] == DASHPOT_NO_TENSION
    if beta == 0.0:
        return 1.0
    rhs, total_force = _impact_rhs_factory(law_c, mode_c, beta)

    def separated(z):  # overlap back to zero
        return z[0]

    def force_zero(z):  # total force crosses zero while the overlap shrinks
        return total_force(z) if z[1] < 0 else 1.0

    events = [(separated, -1), (force_zero, -1)] if no_tension else [(separated, -1)]
    if law_c == LAW_HERTZ:
        # X^{1/4} is not smooth at X = 0: start slightly inside the contact on the series
        # solution X' ≈ 1 − 2β√a (4/5) τ^{5/4}, X ≈ τ − 2β√a (16/45) τ^{9/4} (next terms
        # ~τ^{5/2}, below 1e-22 at τ = 1e-9)
        t0 = 1e-9
        c = 2.0 * beta * math.sqrt(1.5 if mode_c == STIFFNESS_TANGENT else 1.0)
        z0 = (t0 - c * (16.0 / 45.0) * t0 ** 2.25, 1.0 - c * 0.8 * t0 ** 1.25)
    else:
        t0, z0 = 0.0, (0.0, 1.0)
    fired, _t, z = integrate_to_event(rhs, t0, z0, 200.0, events, rtol=1e-14, atol=1e-20)
    if fired is not None:
        return float(max(0.0, -z[1]))
    # never separated within 200 dimensionless times: the overdamped creep back to δ = 0
    return 0.0


def damping_for_restitution(e: float, law: str = "hertz", dashpot: str = "full",
                            dashpot_stiffness_mode: str = "tangent",
                            mass_ratio: float = 1.0) -> float:
    """Inverse of :func:`restitution`: the damping ratio β that gives restitution ``e``."""
    from bumpsim.ode import brentq

    if not (0.0 < e <= 1.0):
        raise ValueError(f"restitution = {e!r}: must lie in (0, 1]")
    if e == 1.0:
        return 0.0

    def f(b):
        return restitution(b, law, dashpot, dashpot_stiffness_mode, mass_ratio) - e

    hi = 1.0 - 1e-9
    if f(hi) > 0:
        raise ValueError(f"restitution = {e!r} is below what β < 1 reaches for this law/mode")
    return float(brentq(f, 0.0, hi, xtol=1e-13, rtol=1e-13))


def kawaguchi_restitution(damping: float) -> float:
    """The restitution the paper's analytical model uses (eq. 21, sign typo fixed, SPEC §3):
    ``e = exp(-βπ/√(1-β²))``."""
    return math.exp(-damping * math.pi / math.sqrt(1.0 - damping * damping))


# --------------------------------------------------------------------------------------------
# Tangential sub-model (SPEC §9.2, paper Fig. 2: PFC2D's Hertz shear spring, Coulomb slider,
# shear dashpot). Stateless: the kernel keeps each contact's spring force as its history.
# --------------------------------------------------------------------------------------------

def shear_ratio(poisson: float) -> float:
    """``κ = k_s/k_n = 2(1−ν)/(2−ν)``: Hertz–Mindlin's ratio of the tangential to the normal
    tangent stiffness (``8 G* a`` over ``2 E* a``, one material); the linear law's shear
    stiffness is ``κ k_n`` (docs/friction.md)."""
    return 2.0 * (1.0 - poisson) / (2.0 - poisson)


def shear_coefficient(law: str, shear_modulus: float, poisson: float, r1, r2, stiffness=None):
    """Coefficient of :func:`shear_stiffness` for two discs of one material (elementwise).

    Hertz: ``4 G √R*/(2−ν)`` (N/m^1.5), so that ``k_s = coef √δ`` equals PFC's
    ``2 (3 G² (1−ν) R̄)^{1/3}/(2−ν) · F_n^{1/3}`` at ``F_n = K δ^{3/2}``, ``R̄ = 2R*`` (and
    Mindlin's ``8 G* a``, ``G* = G/(2(2−ν))``, ``a = √(R* δ)``). Linear: ``κ k_n`` (N/m) with
    :func:`shear_ratio`; ``stiffness`` = k_n.
    """
    if law == "hertz":
        r_star = r1 * r2 / (r1 + r2)
        return 4.0 * shear_modulus * np.sqrt(r_star) / (2.0 - poisson)
    return shear_ratio(poisson) * stiffness * np.ones(np.broadcast(r1, r2).shape)


@_compiled_law
def shear_stiffness(law, coef, overlap):
    """Tangential stiffness ``k_s`` (N/m) at ``overlap`` δ: ``coef √δ`` (Hertz–Mindlin, PFC's
    Hertz shear stiffness, :func:`shear_coefficient`) or ``coef`` (linear)."""
    if law == LAW_HERTZ:
        return coef * math.sqrt(overlap)
    return coef


@_compiled_law
def coulomb_spring(f_old, k_s, slip, f_limit):
    """Incremental shear spring with the Coulomb limit (SPEC §9.2, PFC's form).

    Trial force ``f_old − k_s·slip`` (``slip`` = tangential displacement of the contact point
    over the step, m), capped at ``|f| <= f_limit = μ F_n^h``. Returns ``(f, sliding,
    slip_work)``: beyond the cap the contact slides by ``(f − f_trial)/k_s`` more than its
    spring, dissipating ``f_limit (|f_trial| − f_limit)/k_s ≥ 0`` (J).
    """
    f = f_old - k_s * slip
    if f > f_limit or f < -f_limit:
        capped = f_limit if f > 0.0 else -f_limit
        work = f_limit * (abs(f) - f_limit) / k_s if f_limit > 0.0 else 0.0
        return capped, True, work
    return f, False, 0.0


# the names of the jitted sub-models resolve through __getattr__ (the plain functions leave the
# module namespace; the dispatchers take their place on first access)
for _name in _COMPILED_LAWS:
    del globals()[_name]


def __getattr__(name):
    if name not in _COMPILED_LAWS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import numba

    namespace = globals()
    for law, fn in _COMPILED_LAWS.items():     # all at once: dashpot_coefficient calls another
        if law not in namespace:
            namespace[law] = numba.njit(cache=True, inline="always")(fn)
    return namespace[name]
