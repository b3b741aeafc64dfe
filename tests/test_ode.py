"""The BLAS-free DOP853 of :mod:`bumpsim.ode` (used by :func:`bumpsim.contact.restitution`)."""
import math
import os
import platform
import subprocess
import sys

import pytest

from bumpsim.ode import brentq, integrate_to_event


def harmonic(_t, y):
    return [y[1], -y[0]]


def test_event_of_the_harmonic_oscillator_is_exact():
    # y = sin t: first downward zero at t = π with y' = −1; eighth order at rtol 1e-14
    k, t, y = integrate_to_event(harmonic, 0.0, (0.0, 1.0), 10.0,
                                 [(lambda y: y[0] - 2.0, +1), (lambda y: y[0], -1)],
                                 rtol=1e-14, atol=1e-20)
    assert k == 1
    assert t == pytest.approx(math.pi, abs=1e-13)
    assert y[1] == pytest.approx(-1.0, abs=1e-13)
    assert abs(y[0]) < 1e-15


def test_earliest_of_two_events_in_one_step_wins():
    # y crosses 0.5 upward at π/6 first: both events are watched, the earlier fires
    k, t, y = integrate_to_event(harmonic, 0.0, (0.0, 1.0), 10.0,
                                 [(lambda y: y[0], -1), (lambda y: y[0] - 0.5, +1)],
                                 rtol=1e-12, atol=1e-18)
    assert k == 1 and t == pytest.approx(math.pi / 6, abs=1e-12)


def test_no_event_integrates_to_the_end():
    k, t, y = integrate_to_event(harmonic, 0.0, (1.0, 0.0), 2.0, [(lambda y: y[0] - 2.0, +1)],
                                 rtol=1e-13, atol=1e-18)
    assert k is None and t == 2.0
    assert y[0] == pytest.approx(math.cos(2.0), abs=1e-12)
    assert y[1] == pytest.approx(-math.sin(2.0), abs=1e-12)


def test_error_follows_the_tolerance():
    # cos(10) after ~1.6 periods: the global error shrinks with rtol and stays within 100·rtol
    errs = []
    for rtol in (1e-6, 1e-8, 1e-10, 1e-12):
        _k, _t, y = integrate_to_event(harmonic, 0.0, (1.0, 0.0), 10.0, [], rtol, 1e-30)
        errs.append(abs(y[0] - math.cos(10.0)))
        assert errs[-1] < 100 * rtol
    assert errs == sorted(errs, reverse=True)


_BITS = ("import bumpsim.contact as c; print(' '.join(c.restitution(b, law, d, m, mr).hex() "
         "for b in (0.05, 0.3, 0.7) for law in ('hertz', 'linear') "
         "for d in ('full', 'no_tension') for m in ('tangent', 'secant') for mr in (1.0, 0.4)))")


@pytest.mark.skipif(platform.machine() != "x86_64", reason="OpenBLAS core types of x86-64")
def test_restitution_bits_do_not_depend_on_the_blas_kernels():
    # OpenBLAS picks its kernels per CPU; Prescott (SSE3) and Nehalem (SSE4.2) run on any
    # x86-64 machine and sum dot products in different orders (scipy's solve_ivp, used here
    # before, gave different last bits under the two: 0x1.aef36476bc8c1p-1 vs ...b85d7p-1)
    out = {}
    for core in ("Prescott", "Nehalem"):
        env = {"OPENBLAS_CORETYPE": core, "PATH": "/usr/bin:/bin"}
        env.update({k: v for k, v in os.environ.items()
                    if k.startswith(("PYTHON", "NUMBA", "VIRTUAL_ENV", "HOME"))})
        out[core] = subprocess.run([sys.executable, "-c", _BITS], env=env, check=True,
                                   capture_output=True, text=True).stdout
    assert out["Prescott"] and out["Prescott"] == out["Nehalem"]


@pytest.mark.parametrize("f, a, b", [
    (lambda x: x ** 3 - 2.0 * x - 5.0, 2.0, 3.0),
    (lambda x: math.cos(x) - x, 0.0, 1.0),
    (lambda x: math.exp(x) - 1e6, 0.0, 20.0),
    (lambda x: (x - 0.3) ** 9, -1.0, 2.0),            # flat: many bisections
    (lambda x: math.tanh(50.0 * (x - 0.123)), -3.0, 5.0),
    (lambda x: x, -1.0, 0.0),                         # root at an end
    (lambda x: 1.0 / (x - 0.5) if x != 0.5 else 0.0, 0.1, 0.7),  # a pole, not a root
])
@pytest.mark.parametrize("xtol, rtol", [(2e-12, 8.9e-16), (1e-6, 1e-10), (1e-15, 8.9e-16)])
def test_brentq_is_scipys_to_the_bit(f, a, b, xtol, rtol):
    from scipy.optimize import brentq as scipy_brentq

    try:
        want = scipy_brentq(f, a, b, xtol=xtol, rtol=rtol)
    except RuntimeError:  # scipy's 100 iterations not enough (the flat ninth power): ours too
        with pytest.raises(RuntimeError, match="no convergence"):
            brentq(f, a, b, xtol, rtol)
        return
    assert brentq(f, a, b, xtol, rtol).hex() == float(want).hex()


def test_brentq_rejects_a_bracket_without_sign_change():
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0, 1e-12, 1e-12)


def test_restitution_does_not_import_scipy():
    code = ("import sys, bumpsim.contact as c; c.restitution(0.3, 'hertz', 'no_tension'); "
            "print(sorted(m for m in sys.modules if m.startswith('scipy')))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout.strip()
    assert out == "[]"
