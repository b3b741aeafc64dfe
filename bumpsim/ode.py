"""A small explicit Runge–Kutta integrator of order 8 (Dormand–Prince DOP853) with terminal events,
in plain Python floats.

Why not ``scipy.integrate.solve_ivp``: scipy combines the stages with ``np.dot`` and measures the
error with ``np.linalg.norm``, i.e. through OpenBLAS, whose kernels are picked per CPU at run time
(Haswell, Zen, SkylakeX, …) and sum in different orders. The impact integral of
:func:`bumpsim.contact.restitution` then differed in its last bits between an AVX2 and an AVX-512
machine, and with it every rigid run using ``restitution: matched`` (1e-12 m on the golden mixed
surface). Here every sum is a Python loop in a fixed order and every function is correctly
rounded or glibc's, so the same inputs give the same bits on every x86-64 machine.

The method and its step-size control are those of Hairer, Nørsett & Wanner, *Solving Ordinary
Differential Equations I*, §II.5 and §II.10 (the coefficients of their DOP853 code, as scipy uses
them): 12 stages, a 5th- and a 3rd-order error estimate combined, safety 0.9, step factor within
[0.2, 10], error exponent −1/8. An event ``g(y) = 0`` crossed inside an accepted step is located by
re-taking the step from its start with a shorter step ``τ`` and solving ``g(y(τ)) = 0`` for ``τ``
(Brent's method, to rounding: :func:`brentq`, scipy's C routine transcribed so that a process
computing restitutions does not import ``scipy.optimize``, ~0.4 s): the state at the event is an 8th-order step itself, no dense output
is needed.
"""
from __future__ import annotations

import math

# Butcher tableau of DOP853 (Hairer's dop853.f; scipy.integrate._ivp.dop853_coefficients).
_C = (0.0,
      0.526001519587677318785587544488e-01,
      0.789002279381515978178381316732e-01,
      0.118350341907227396726757197510,
      0.281649658092772603273242802490,
      0.333333333333333333333333333333,
      0.25,
      0.307692307692307692307692307692,
      0.651282051282051282051282051282,
      0.6,
      0.857142857142857142857142857142,
      1.0)

# _A[s] = the coefficients a_{s,j} (j < s) of stage s, as (j, a) pairs (zeros left out).
_A = (
    (),
    ((0, 5.26001519587677318785587544488e-2),),
    ((0, 1.97250569845378994544595329183e-2), (1, 5.91751709536136983633785987549e-2)),
    ((0, 2.95875854768068491816892993775e-2), (2, 8.87627564304205475450678981324e-2)),
    ((0, 2.41365134159266685502369798665e-1), (2, -8.84549479328286085344864962717e-1),
     (3, 9.24834003261792003115737966543e-1)),
    ((0, 3.7037037037037037037037037037e-2), (3, 1.70828608729473871279604482173e-1),
     (4, 1.25467687566822425016691814123e-1)),
    ((0, 3.7109375e-2), (3, 1.70252211019544039314978060272e-1),
     (4, 6.02165389804559606850219397283e-2), (5, -1.7578125e-2)),
    ((0, 3.70920001185047927108779319836e-2), (3, 1.70383925712239993810214054705e-1),
     (4, 1.07262030446373284651809199168e-1), (5, -1.53194377486244017527936158236e-2),
     (6, 8.27378916381402288758473766002e-3)),
    ((0, 6.24110958716075717114429577812e-1), (3, -3.36089262944694129406857109825),
     (4, -8.68219346841726006818189891453e-1), (5, 2.75920996994467083049415600797e1),
     (6, 2.01540675504778934086186788979e1), (7, -4.34898841810699588477366255144e1)),
    ((0, 4.77662536438264365890433908527e-1), (3, -2.48811461997166764192642586468),
     (4, -5.90290826836842996371446475743e-1), (5, 2.12300514481811942347288949897e1),
     (6, 1.52792336328824235832596922938e1), (7, -3.32882109689848629194453265587e1),
     (8, -2.03312017085086261358222928593e-2)),
    ((0, -9.3714243008598732571704021658e-1), (3, 5.18637242884406370830023853209),
     (4, 1.09143734899672957818500254654), (5, -8.14978701074692612513997267357),
     (6, -1.85200656599969598641566180701e1), (7, 2.27394870993505042818970056734e1),
     (8, 2.49360555267965238987089396762), (9, -3.0467644718982195003823669022)),
    ((0, 2.27331014751653820792359768449), (3, -1.05344954667372501984066689879e1),
     (4, -2.00087205822486249909675718444), (5, -1.79589318631187989172765950534e1),
     (6, 2.79488845294199600508499808837e1), (7, -2.85899827713502369474065508674),
     (8, -8.87285693353062954433549289258), (9, 1.23605671757943030647266201528e1),
     (10, 6.43392746015763530355970484046e-1)),
)

# 8th-order weights b_j (stages 0..11), as (j, b) pairs.
_B = ((0, 5.42937341165687622380535766363e-2), (5, 4.45031289275240888144113950566),
      (6, 1.89151789931450038304281599044), (7, -5.8012039600105847814672114227),
      (8, 3.1116436695781989440891606237e-1), (9, -1.52160949662516078556178806805e-1),
      (10, 2.01365400804030348374776537501e-1), (11, 4.47106157277725905176885569043e-2))

# Error estimators over the stages 0..11 (the new point's f has weight 0 in both): E3 = b - b̂3, E5.
_E3 = tuple((j, b - {0: 0.244094488188976377952755905512, 8: 0.733846688281611857341361741547,
                     11: 0.220588235294117647058823529412e-1}.get(j, 0.0)) for j, b in _B)
_E5 = ((0, 0.1312004499419488073250102996e-1), (5, -0.1225156446376204440720569753e+1),
       (6, -0.4957589496572501915214079952), (7, 0.1664377182454986536961530415e+1),
       (8, -0.3503288487499736816886487290), (9, 0.3341791187130174790297318841),
       (10, 0.8192320648511571246570742613e-1), (11, -0.2235530786388629525884427845e-1))

_SAFETY = 0.9
_MIN_FACTOR = 0.2
_MAX_FACTOR = 10.0
_ERROR_EXPONENT = -1.0 / 8.0
_EPS = 2.220446049250313e-16


def _combine(y, h, K, coefs):
    """``y + h Σ_j c_j K_j`` per component, summed in the tableau's order."""
    out = []
    for i in range(len(y)):
        s = 0.0
        for j, c in coefs:
            s += c * K[j][i]
        out.append(y[i] + h * s)
    return out


def _stages(rhs, t, y, f, h):
    """The 12 stages of one step from ``(t, y)`` (``f = rhs(t, y)``) and the 8th-order state."""
    K = [f]
    for s in range(1, 12):
        K.append(rhs(t + _C[s] * h, _combine(y, h, K, _A[s])))
    return K, _combine(y, h, K, _B)


def _error_norm(K, h, scale):
    """Hairer's combined error measure (dop853.f): ``|h| e5² / √((e5² + 0.01 e3²) n)``."""
    e5 = e3 = 0.0
    for i in range(len(scale)):
        a5 = a3 = 0.0
        for j, c in _E5:
            a5 += c * K[j][i]
        for j, c in _E3:
            a3 += c * K[j][i]
        e5 += (a5 / scale[i]) ** 2
        e3 += (a3 / scale[i]) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * len(scale))


def _rms(v):
    return math.sqrt(sum(x * x for x in v) / len(v))


def _initial_step(rhs, t0, y0, f0, rtol, atol, t_span):
    """Hairer's starting step (§II.4, as scipy's ``select_initial_step``), order 8."""
    scale = [atol + abs(v) * rtol for v in y0]
    d0 = _rms([v / s for v, s in zip(y0, scale)])
    d1 = _rms([v / s for v, s in zip(f0, scale)])
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, t_span)
    y1 = [v + h0 * d for v, d in zip(y0, f0)]
    f1 = rhs(t0 + h0, y1)
    d2 = _rms([(a - b) / s for a, b, s in zip(f1, f0, scale)]) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, t_span)


def brentq(f, xa: float, xb: float, xtol: float, rtol: float, maxiter: int = 100) -> float:
    """A root of ``f`` in ``[xa, xb]`` (signs of ``f(xa)``, ``f(xb)`` differ) by Brent's method:
    scipy's ``scipy/optimize/Zeros/brentq.c`` line for line (same operations in the same order,
    hence the same bits as ``scipy.optimize.brentq(f, xa, xb, xtol, rtol)``: tested)."""
    xpre, xcur = float(xa), float(xb)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = f(xpre), f(xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("brentq: f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # good short step
                spre, scur = scur, stry
            else:  # bisect
                spre = scur = sbis
        else:  # bisect
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = f(xcur)
    raise RuntimeError(f"brentq: no convergence in {maxiter} iterations")


def integrate_to_event(rhs, t0, y0, t_end, events, rtol, atol):
    """Integrate ``y' = rhs(t, y)`` from ``t0`` until the first of ``events`` fires or ``t_end``.

    ``rhs(t, y)`` takes and returns sequences of floats. ``events`` is a sequence of
    ``(g, direction)``: ``g(y) -> float``; the event fires where ``g`` crosses zero in the given
    direction (−1: from positive to non-positive, +1: the reverse). Returns ``(index, t, y)`` of
    the earliest event, or ``(None, t_end, y(t_end))`` when none fired. Deterministic to the bit.
    """
    t = float(t0)
    y = [float(v) for v in y0]
    f = rhs(t, y)
    h_abs = _initial_step(rhs, t, y, f, rtol, atol, t_end - t0)
    g_old = [g(y) for g, _ in events]
    while t < t_end:
        min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            if h_abs < min_step:
                raise RuntimeError(f"DOP853: step size below {min_step:g} at t = {t!r}")
            t_new = min(t + h_abs, t_end)
            h = t_new - t
            K, y_new = _stages(rhs, t, y, f, h)
            scale = [atol + max(abs(a), abs(b)) * rtol for a, b in zip(y, y_new)]
            err = _error_norm(K, h, scale)
            if err < 1.0:
                factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR,
                                                            _SAFETY * err ** _ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                f_new = rhs(t_new, y_new)
                break
            h_abs *= max(_MIN_FACTOR, _SAFETY * err ** _ERROR_EXPONENT)
            rejected = True
        g_new = [g(y_new) for g, _ in events]
        fired = []
        for k, ((g, direction), a, b) in enumerate(zip(events, g_old, g_new)):
            if (direction < 0 and a >= 0.0 >= b) or (direction > 0 and a <= 0.0 <= b):
                if b == 0.0:
                    tau = h
                else:
                    def along(tau_, g=g):
                        return g(_stages(rhs, t, y, f, tau_)[1]) if tau_ > 0.0 else a
                    tau = brentq(along, 0.0, h, xtol=4.0 * _EPS * max(abs(t), 1.0),
                                 rtol=4.0 * _EPS)
                fired.append((tau, k))
        if fired:
            tau, k = min(fired)
            return k, t + tau, (y_new if tau == h else _stages(rhs, t, y, f, tau)[1])
        t, y, f, g_old = t_new, y_new, f_new, g_new
    return None, t, y
