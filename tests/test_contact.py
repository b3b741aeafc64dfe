"""Contact laws and the restitution helper (SPEC §2)."""
import math

import numpy as np
import pytest

import bumpsim
from bumpsim.solvers import setup
from bumpsim.solvers.driver import simulate_disc
from bumpsim.contact import (damping_for_restitution, hertz_coefficient, kawaguchi_restitution,
                             restitution)

BETAS = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]


def hertz_closed_form(b):
    if b >= math.sqrt(5 / 6):
        return 0.0
    return math.exp(-math.pi * math.sqrt(1.2) * b / math.sqrt(1 - 1.2 * b * b))


def test_hertz_coefficient_equals_pfc_form():
    G, nu, r1, r2 = 1e11, 0.3, 0.3, 0.05
    rbar = 2 * r1 * r2 / (r1 + r2)
    pfc = 2 * G * math.sqrt(2 * rbar) / (3 * (1 - nu))
    assert hertz_coefficient(G, nu, r1, r2) == pytest.approx(pfc, rel=1e-14)


@pytest.mark.parametrize("beta", BETAS)
def test_linear_full_recovers_closed_form(beta):
    assert restitution(beta, "linear") == pytest.approx(kawaguchi_restitution(beta), abs=1e-13)


@pytest.mark.parametrize("beta", BETAS)
def test_hertz_tangent_full_recovers_closed_form(beta):
    assert restitution(beta, "hertz") == pytest.approx(hertz_closed_form(beta), abs=2e-13)


def test_no_tension_restitution_exceeds_full():
    # clipping the tensile dashpot force can only help the body leave: e(no_tension) >= e(full)
    for b in (0.1, 0.5, 0.9):
        assert restitution(b, dashpot="no_tension") > restitution(b)


def test_mass_ratio_acts_as_scaled_beta():
    q = 15.7 / (565.5 + 15.7)
    assert restitution(0.9, mass_ratio=q) == pytest.approx(restitution(0.9 * math.sqrt(q)),
                                                           rel=1e-12)


@pytest.mark.parametrize("law", ["hertz", "linear"])
def test_inverse(law):
    for e in (0.9, 0.5, 0.2):
        b = damping_for_restitution(e, law)
        assert restitution(b, law) == pytest.approx(e, abs=1e-9)


def test_restitution_rejects_bad_beta():
    with pytest.raises(ValueError, match="damping"):
        restitution(1.0)


#: the time step of the head-on tests: ``dt_safety`` 0.005 (the default until issue 11), pinned
#: so that these tests measure the kernel against the helper, not the default. At the default
#: 0.01 the single-impact e is off by up to 1.3e-3 (measured: 5e-4-1.3e-3 for the four cases
#: below), inside the accuracy rule the default is chosen by (docs/performance.md).
HEAD_ON_SAFETY = 0.005


def head_on(scene_over, v_in, dt=None):
    """One head-on impact of the validation body on a lone base disc, gravity off.

    ``dt=None``: the auto time step of the validation scene with this contact at
    ``dt_safety = HEAD_ON_SAFETY``."""
    if dt is None:
        dt = setup.time_step(bumpsim.load_scene({"contact": scene_over.get("contact", {}),
                                                 "solver": {"dt_safety": HEAD_ON_SAFETY}}))
    cfg = {"surface": {"kind": "explicit", "radii": [0.05, 0.05], "gaps": [0.5]},
           "gravity": 0.0, "solver": {"dt": dt, "t_max": 0.05}}
    for sec, vals in scene_over.items():
        cfg.setdefault(sec, {}).update(vals)
    scene = bumpsim.load_scene(cfg)
    tr = simulate_disc(scene, x0=scene.base_x[0], y0=scene.y0, vx0=0.0, vy0=-v_in)
    assert tr.status == "t_max"
    return tr.samples["vy"][-1] / v_in, scene


@pytest.mark.parametrize("contact", [
    {"damping": 0.3, "damping_mass": "body"},
    {"damping": 0.9, "damping_mass": "reduced"},
    {"damping": 0.5, "damping_mass": "body", "dashpot": "no_tension"},
    {"damping": 0.5, "damping_mass": "body", "dashpot_stiffness": "secant"},
])
def test_dem_kernel_head_on_matches_helper(contact):
    e_dem, scene = head_on({"contact": contact}, 0.5)
    c = scene.contact
    e_ref = restitution(c["damping"], c["law"], c["dashpot"], c["dashpot_stiffness"],
                        float(setup.mass_ratio(scene)[0]))
    assert e_dem == pytest.approx(e_ref, abs=1e-3)


def test_hertz_restitution_independent_of_speed():
    es = [head_on({"contact": {"damping": 0.3, "damping_mass": "body"}}, v, 2e-6)[0]
          for v in (0.01, 0.1, 1.0)]
    assert np.ptp(es) < 1e-3
    assert es[0] == pytest.approx(hertz_closed_form(0.3), abs=1e-3)


def test_linear_head_on_converges_first_order():
    """The linear dashpot force jumps at contact onset and release, so the kernel's e converges
    as O(Δt) with a phase-dependent constant (measured 1.4e-3, 1.5e-5, 1.5e-5, 1.6e-6 at Δt/1,
    /10, /100, /1000); the Hertz dashpot rises as δ^{1/4} and fares better. Asserted: the
    error stays under the first-order bound 2e-3 · (Δt/Δt_1), Δt_1 the auto step at
    ``dt_safety = HEAD_ON_SAFETY``."""
    contact = {"damping": 0.4, "damping_mass": "body", "law": "linear", "stiffness": 1e9}
    e_ref = restitution(0.4, "linear")
    dt = setup.time_step(bumpsim.load_scene({"contact": contact,
                                             "solver": {"dt_safety": HEAD_ON_SAFETY}}))
    for f in (1, 10, 100, 1000):
        assert abs(head_on({"contact": contact}, 0.5, dt / f)[0] - e_ref) < 2e-3 / f


def test_elastic_head_on_is_second_order():
    """Without damping the force is continuous and velocity Verlet is second order in e."""
    contact = {"damping": 0.0, "law": "linear", "stiffness": 1e9}
    dt = setup.time_step(bumpsim.load_scene({"contact": contact}))
    errs = [abs(head_on({"contact": contact}, 0.5, dt / f)[0] - 1.0) for f in (1, 10)]
    assert errs[1] < errs[0] / 50
