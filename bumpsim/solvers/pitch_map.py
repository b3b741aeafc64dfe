"""Steady motion down a uniform inclined row as the fixed point of the pitch map (SPEC §9, §9.1;
issue 12.2), with the exact event solver.

On a uniform row (pitch ``P = 2 r̄ + gap``) inclined by θ the dynamics are invariant under a
shift by one pitch (the potential drops by ``m g P sin θ``). The **pitch map** ``F`` takes the
state of the body at the first touch of a base disc ahead -- the contact angle φ on that disc
and the velocity ``(v_x, v_y)`` just before the impact -- to the state at the first touch of the
next new disc ahead (``k`` pitches further, usually 1), and the time ``T`` it took. A steady
orbit is a fixed point ``F(s) = s``; its mean velocity is ``v̄ = k P / T`` exactly, the sharpest
value there is (no averaging window). It is stable when the spectral radius of the map's
Jacobian is below 1 (finite differences).

The fixed point is found by iterating the map from a start on a crest (the physical transient:
a stable orbit attracts it), then polished by Newton's method on ``F(s) - s``; from an orbit
that is not approached (trapping, acceleration, no convergence) the function returns ``None``.
Lengths in m, times in s, velocities in m/s, angles in rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..trajectory import T_MAX
from . import kernels
from .event import STOP_NEW_DISC, kernel_arrays
from .profile import CentroidProfile
from .setup import line_gravity

#: base discs of the row the map is evaluated on, and the start disc (0-based) per direction
_ROW = 41
_START = {1: 10, -1: 30}


@dataclass(frozen=True)
class SteadyState:
    """A steady orbit of the pitch map (see the module docstring)."""

    v_mean: float        #: k P / T (m/s), signed like the slope
    period: float        #: T, time between first touches of successive new discs (s)
    pitches: int         #: k, discs advanced per period (1: a one-pitch orbit)
    pitch: float         #: P (m)
    stable: bool         #: spectral radius of the Jacobian < 1
    multiplier: float    #: spectral radius of the map's Jacobian at the fixed point
    phi: float           #: contact angle on the new disc at the first touch (rad)
    vx: float            #: velocity just before that impact (m/s)
    vy: float
    residual: float      #: |F(s) - s| (scaled: rad and units of sqrt(g R))
    iterations: int      #: map evaluations of the transient


class PitchMap:
    """The pitch map of a uniform row (radius ``base_radius``, ``gap`` between discs) under a
    body of radius ``body_radius`` with restitution ``restitution``, on a slope of ``slope``
    degrees (``gravity`` m/s²)."""

    def __init__(self, base_radius, gap, body_radius, restitution, slope, gravity=9.81,
                 rest_speed=1e-4, t_max=100.0, max_events=200_000):
        if not slope:
            raise ValueError("a steady state needs a slope (slope = 0: the body decelerates)")
        self.dir = 1 if slope > 0 else -1
        self.pitch = 2.0 * base_radius + gap
        x = base_radius + self.pitch * np.arange(_ROW)
        r = np.full(_ROW, float(base_radius))
        prof = CentroidProfile(x, r, body_radius)
        if prof.n_arcs != _ROW:
            raise ValueError("every base disc of a uniform row is on the centroid profile")
        self.g = float(gravity)
        self.gx, self.gy = line_gravity(self.g, slope)
        self._static = kernel_arrays(prof, np.full(_ROW, float(restitution)),
                                     math.radians(slope))
        # the map calls the event kernel thousands of times on these arrays: their part of the
        # kernel's dispatch (kernels.py) is done once
        self._kernel = kernels.kernel("event").bind(*self._static)
        self.R = float(prof.reach[0])
        self.cx = prof.base_x
        self.phi_lo, self.phi_hi = float(prof.phi_lo[1]), float(prof.phi_hi[1])
        self.rest_speed, self.t_max, self.max_events = rest_speed, t_max, max_events
        self.start = _START[self.dir]

    def _run(self, x, y, vx, vy):
        out = self._kernel(1.0, self.gx, self.gy, x, y, vx, vy, self.start, self.t_max, 1e9,
                           self.rest_speed, self.max_events, self.dir)
        samp, status, stop, k = out[0], int(out[3]), int(out[5]), int(out[9])
        if status != T_MAX or stop != STOP_NEW_DISC:
            return None                       # trapped, left the row, ... : no next touch
        t, xf, yf, vxf, vyf = (float(v) for v in samp[-1, :5])
        return math.atan2(yf, xf - self.cx[k]), vxf, vyf, t, (k - self.start) * self.dir

    def from_crest(self, v0):
        """The first touch of a new disc down the slope after starting on the crest of the
        start disc with velocity ``v0`` along the line (m/s, signed): ``(phi, vx, vy, T, k)``
        or None."""
        return self._run(self.cx[self.start], self.R, float(v0), 0.0)

    def __call__(self, phi, vx, vy):
        """One pitch: ``(phi', vx', vy', T, k)`` from the first touch ``(phi, vx, vy)``, or
        None (no next touch: the body came to rest or left the row)."""
        c = self.cx[self.start]
        return self._run(c + self.R * math.cos(phi), self.R * math.sin(phi), vx, vy)

    def scale(self):
        return math.sqrt(self.g * self.R)


def _dist(a, b, vs):
    return abs(a[0] - b[0]) + (abs(a[1] - b[1]) + abs(a[2] - b[2])) / vs


def _jacobian(F, s, h, inward):
    """Finite-difference Jacobian of the map at ``s`` (φ one-sided towards the arc's interior,
    velocities central), or None where a perturbed state has no next touch."""
    J = np.empty((3, 3))
    for j in range(3):
        if j == 0:
            sp = list(s)
            sp[0] += inward * h
            fp, f0 = F(*sp), F(*s)
            if fp is None or f0 is None:
                return None
            J[:, 0] = (np.array(fp[:3]) - np.array(f0[:3])) / (inward * h)
        else:
            sp, sm = list(s), list(s)
            sp[j] += h
            sm[j] -= h
            fp, fm = F(*sp), F(*sm)
            if fp is None or fm is None:
                return None
            J[:, j] = (np.array(fp[:3]) - np.array(fm[:3])) / (2.0 * h)
    return J


#: speeds beyond this many ``sqrt(g R)`` count as "keeps accelerating" (steady orbits on a row
#: of discs are far slower: ~1 here)
_RUNAWAY = 30.0


def _newton(F, s, vs, tol, inward):
    """Newton's method on ``F(s) - s`` from ``s`` (finite-difference Jacobian, the contact angle
    kept on the arc): the fixed point, or None."""
    lo, hi = F.phi_lo, F.phi_hi
    for _ in range(10):
        f = F(*s)
        if f is None:
            return None
        g = np.array(f[:3]) - s
        if abs(g[0]) + (abs(g[1]) + abs(g[2])) / vs <= tol:
            return s
        J = _jacobian(F, s, 1e-7, inward)
        if J is None:
            return None
        try:
            s = s + np.linalg.solve(J - np.eye(3), -g)
        except np.linalg.LinAlgError:
            return None
        s[0] = min(max(s[0], lo), hi)
    return None


def steady_state(base_radius, gap, body_radius, restitution, slope, gravity=9.81, v0=None,
                 max_iter=1000, tol=1e-12, rest_speed=1e-4):
    """The steady orbit of the pitch map reached from a start on a crest with velocity ``v0``
    along the line (m/s, signed; default 0.5 m/s down the slope), see the module docstring; or
    None. Lengths in m (``gap`` between neighbouring discs), ``slope`` in degrees.

    The map is iterated from the first touch after the start (the physical transient) until
    successive first touches agree to ``tol`` (angles in rad, velocities in units of
    ``sqrt(g R)``): a stable orbit attracts it. If that does not happen within ``max_iter``
    pitches, Newton's method is tried from the last state (it can find an orbit the motion does
    not settle on: ``stable`` is then False, or a slowly attracting one). None when the body comes
    to rest (trapped), keeps accelerating (faster than 30 ``sqrt(g R)``, or it leaves the map's
    41-disc row in one flight), or no fixed point is found. ``multiplier``: spectral radius of
    the map's Jacobian at the fixed point (finite differences; the contact angle perturbed
    towards the arc's interior).
    """
    F = PitchMap(base_radius, gap, body_radius, restitution, slope, gravity, rest_speed)
    vs = F.scale()
    cur = F.from_crest(0.5 * F.dir if v0 is None else v0)
    if cur is None:
        return None
    inward = -F.dir                        # towards the arc's interior from its near end
    n = 0
    s = None
    while n < max_iter:
        nxt = F(*cur[:3])
        n += 1
        if nxt is None or math.hypot(nxt[1], nxt[2]) > _RUNAWAY * vs:
            return None
        if _dist(nxt, cur, vs) <= tol:
            s = np.array(nxt[:3])
            break
        cur = nxt
    if s is None:
        s = _newton(F, np.array(cur[:3]), vs, tol, inward)
        if s is None:
            return None
    f = F(*s)
    if f is None:
        return None
    res = abs(f[0] - s[0]) + (abs(f[1] - s[1]) + abs(f[2] - s[2])) / vs
    J = _jacobian(F, s, 1e-6, inward)
    rho = float(np.max(np.abs(np.linalg.eigvals(J)))) if J is not None else math.nan
    T, k = float(f[3]), int(f[4])
    return SteadyState(v_mean=F.dir * k * F.pitch / T, period=T, pitches=k, pitch=F.pitch,
                       stable=bool(rho < 1.0), multiplier=rho, phi=float(s[0]),
                       vx=float(s[1]), vy=float(s[2]), residual=float(res), iterations=n)


def steady_state_of_scene(scene, **options):
    """:func:`steady_state` of a scene on a uniform inclined row (equal radii, equal gaps, one
    restitution, ``surface.slope != 0``), from its start speed; None for any other scene (a
    level line, a mixed or explicit row, a clump) or when there is no steady orbit. The start
    disc's crest start is the run's own start, so the orbit is the one the run settles on (on
    a row long enough)."""
    from . import setup

    if scene.slope == 0 or scene.body_clump is not None or scene.base_clump is not None:
        return None
    r = scene.base_r
    gaps = np.diff(scene.base_x) - r[:-1] - r[1:]
    e = np.asarray(setup.restitution(scene), dtype=np.float64)
    if (len(r) < 3 or np.ptp(r) > 1e-12 * r[0] or np.ptp(gaps) > 1e-12 * r[0]
            or np.ptp(e) > 0 or scene.vy0 != 0.0):
        return None
    return steady_state(float(r[0]), max(float(np.mean(gaps)), 0.0), scene.body_radius,
                        float(e[0]), scene.slope, scene.gravity, v0=scene.vx0,
                        rest_speed=float(scene.solver["rest_speed"]), **options)
