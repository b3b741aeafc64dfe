"""Stress suite of the DEM kernel (SPEC §7 "numerical stability", issue 4).

Every case must end with a correct result or a clear status (``unstable``, ``off_substrate``,
``t_max``) or a :class:`bumpsim.SceneError` — never NaN in the dataset, never an energy ledger
growing beyond the integrator's error unflagged, never a hang (every case has a ``t_max``).

The quick subset runs in the default test command (~20 s); ``-m slow`` adds the long ones (a run
of 10^8 steps, the full modulus sweep, many random scenes). ``bench/stress_table.py`` runs the
same :data:`CASES` and writes the expected/observed table of docs/performance.md.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import bumpsim
from bumpsim.errors import TimeStepWarning
from bumpsim.solvers import setup
from bumpsim.solvers.common import ENERGY_GROWTH_TOL
from bumpsim.solvers.driver import simulate_disc
from bumpsim.solvers.profile import profile_floor
from bumpsim.result import to_dataset

#: every status a run may end with
STATUSES = {"rest", "off_substrate", "t_max", "unstable"}
#: the validation scene's converged result (bench/results/work_precision.md): rest between base
#: discs 20 and 21 at S = 1.95 m (touching 0.05 m discs: trough centres every 0.1 m)
VALIDATION_TROUGH = 20


# ------------------------------------------------------------------------------------ checks
def energy_growth_limit(scene) -> float:
    """The kernel's growth guard (J): ENERGY_GROWTH_TOL x (E_k(0) + m g (y0 - profile floor))."""
    e_k0 = 0.5 * scene.body_mass * (scene.vx0 ** 2 + scene.vy0 ** 2)
    floor = profile_floor(scene.base_x, scene.body_radius + scene.base_r)
    return ENERGY_GROWTH_TOL * (e_k0 + scene.body_mass * scene.gravity
                                    * max(scene.y0 - floor, 0.0))


def check_sane(ds, scene):
    """The invariants every run must satisfy, whatever its status."""
    assert ds.attrs["status"] in STATUSES
    for name, var in ds.data_vars.items():
        if var.dtype.kind == "f":
            assert np.isfinite(var.values).all(), f"non-finite values in {name}"
    # energy_residual is left out: result.py divides by E_k(0), which a tiny v0 makes inf
    # (test_energy_residual_finite_for_tiny_v0, reported)
    for key in ("S_stop", "wall_seconds"):
        assert math.isfinite(float(ds.attrs[key])), key
    e_t = ds["E_t"].values
    growth = float((e_t - e_t[0]).max()) if len(e_t) else 0.0
    if ds.attrs["status"] != "unstable":
        # the guard stops a run whose ledger grows more than this; the samples must agree
        assert growth <= energy_growth_limit(scene) * (1 + 1e-9), growth
    return growth


def run_case(case):
    """Run one case: returns (observed status or 'SceneError', dataset or None, scene or None)."""
    try:
        scene = bumpsim.load_scene(case["scene"])
    except bumpsim.SceneError as exc:
        return "SceneError", None, str(exc)
    if "state" in case:                 # an initial state other than the scene's start
        traj = simulate_disc(scene, **case["state"](scene))
        ds = to_dataset(scene, traj)
    else:
        ds = bumpsim.run(scene)
    return ds.attrs["status"], ds, scene


def _stable():
    return setup.stable_time_step(bumpsim.load_scene())


# ------------------------------------------------------------------------------------ cases
def _trough(k):
    def check(ds, scene):
        assert ds.attrs["rest_trough"] == k
    return check


def _residual_below(tol):
    def check(ds, scene):
        assert ds.attrs["energy_residual"] <= tol
    return check


def _grazing_state(eps):
    """Gravity off, the body moving horizontally at height R - eps past the tops of base discs
    2 and 3 (R = r + r_j): a first contact of overlap at most eps, normal speed ~0."""
    def state(scene):
        R = scene.body_radius + scene.base_r[1]
        return {"x0": 0.5 * (scene.base_x[0] + scene.base_x[1]), "y0": R - eps, "vx0": 0.5,
                "vy0": 0.0}
    return state


def _grazing_check(eps):
    def check(ds, scene):
        assert ds.attrs["status"] == "off_substrate"
        # a grazing pass barely deflects the body and the ledger stays closed
        assert abs(ds["vx"].values[-1] - 0.5) < 1e-3
        assert abs(ds["vy"].values[-1]) < 1e-3
        assert ds.attrs["energy_residual"] < 1e-6
        if eps > 0:
            assert set(ds["impact_disc"].values.tolist()) <= {2, 3}
    return check


GRAZING_SCENE = {"surface": {"kind": "explicit", "radii": [0.05, 0.05, 0.05], "gaps": 0.5},
                 "gravity": 0.0, "solver": {"t_max": 5.0}}


def _same_as_default_row(ds, scene):
    ref = bumpsim.run({})
    assert ds.attrs["S_stop"] == ref.attrs["S_stop"]
    assert ds.attrs["steps"] == ref.attrs["steps"]
    np.testing.assert_array_equal(ds["x"].values, ref["x"].values)


def _v0_zero(ds, scene):
    assert ds.attrs["S_stop"] == 0.0       # balanced on the crest of disc 1: never moves


CASES = [
    # --- time step against the velocity-Verlet stable limit 2/ω_max (setup.stable_time_step)
    dict(id="dt=0.5x stable limit", scene={"solver": {"dt": 0.5 * _stable()}},
         expect={"rest"}, check=_trough(VALIDATION_TROUGH),
         expected="rest in trough 20 (coarse but correct), residual reported"),
    dict(id="dt=1x stable limit", scene={"solver": {"dt": 1.0 * _stable()}},
         expect={"rest", "unstable"},
         expected="rest in trough 20 with a large residual, or unstable"),
    dict(id="dt=2x stable limit", scene={"solver": {"dt": 2.0 * _stable()}},
         expect={"unstable"}, expected="unstable (energy growth guard)"),
    # --- damping ratio
    dict(id="beta=0", scene={"contact": {"damping": 0.0}, "solver": {"t_max": 5.0}},
         expect={"t_max"}, check=_residual_below(1e-4),
         expected="t_max (never rests), ledger closed"),
    dict(id="beta=1e-6", scene={"contact": {"damping": 1e-6}, "solver": {"t_max": 5.0}},
         expect={"t_max"}, check=_residual_below(1e-4), expected="t_max, ledger closed"),
    dict(id="beta=0.999 reduced", scene={"contact": {"damping": 0.999}},
         expect={"rest"}, check=_residual_below(1e-4), expected="rest"),
    dict(id="beta=0.999 body", scene={"contact": {"damping": 0.999, "damping_mass": "body"}},
         expect={"rest"}, check=_residual_below(1e-4), expected="rest (overdamped contacts)"),
    dict(id="beta=0.999 body no_tension",
         scene={"contact": {"damping": 0.999, "damping_mass": "body", "dashpot": "no_tension"}},
         expect={"rest"}, check=_residual_below(1e-4), expected="rest"),
    # --- shear modulus (auto dt follows the stiffness)
    dict(id="G=1e6 Pa", scene={"contact": {"shear_modulus": 1e6}},
         expect={"unstable", "SceneError"},
         expected="unstable or SceneError: the weight alone sinks the body deeper than half "
                  "a base radius"),
    dict(id="G=1e7 Pa", scene={"contact": {"shear_modulus": 1e7}}, slow=True,
         expect={"rest", "t_max"}, expected="rest or t_max (soft, travels further)"),
    dict(id="G=1e8 Pa", scene={"contact": {"shear_modulus": 1e8}},
         expect={"rest", "t_max"}, expected="rest or t_max"),
    dict(id="G=1e9 Pa", scene={"contact": {"shear_modulus": 1e9}}, slow=True,
         expect={"rest", "t_max"}, expected="rest or t_max"),
    dict(id="G=1e10 Pa", scene={"contact": {"shear_modulus": 1e10}}, slow=True,
         expect={"rest", "t_max"}, expected="rest or t_max"),
    dict(id="G=1e12 Pa", scene={"contact": {"shear_modulus": 1e12}}, slow=True,
         expect={"rest"}, expected="rest"),
    dict(id="G=1e13 Pa", scene={"contact": {"shear_modulus": 1e13}},
         expect={"rest"}, check=_residual_below(1e-4),
         expected="rest (stiff: dt ~1.7e-6 s, 1e7 steps)"),
    # --- initial speed
    dict(id="v0=0", scene={"start": {"vx": 0.0}, "solver": {"t_max": 5.0}},
         expect={"t_max"}, check=_v0_zero,
         expected="t_max at S = 0 (balanced on a crest; not counted as rest)"),
    dict(id="v0=1e-6", scene={"start": {"vx": 1e-6}},
         expect={"rest"}, check=_trough(1),
         expected="rolls off the crest, rest in trough 1"),
    dict(id="v0=10", scene={"start": {"vx": 10.0}}, expect={"off_substrate"},
         expected="off_substrate at the far end"),
    dict(id="v0=50", scene={"start": {"vx": 50.0}}, expect={"off_substrate"},
         expected="off_substrate at the far end"),
    dict(id="v0=-0.5 (backwards)", scene={"start": {"vx": -0.5}}, expect={"off_substrate"},
         expected="off_substrate at the near end"),
    # --- grazing first contact (gravity off, overlap at most eps)
    *[dict(id=f"grazing eps={eps:g} m", scene=GRAZING_SCENE, state=_grazing_state(eps),
           expect={"off_substrate"}, check=_grazing_check(eps),
           expected="passes, Δv < 1e-3 m/s, residual < 1e-6, off_substrate")
      for eps in (0.0, 1e-15, 1e-12, 1e-9, 1e-6)],
    # --- a body centre exactly on a base centre (0/0 in the normal): must not give NaN
    dict(id="centre on a base centre", scene=GRAZING_SCENE,
         state=lambda s: {"x0": s.base_x[1], "y0": 0.0, "vx0": 0.0, "vy0": 0.0},
         expect={"unstable"}, expected="unstable (overlap far beyond the model), no NaN"),
    # --- long substrate, long run
    dict(id="1e6 base discs", scene={"surface": {"count": 1_000_000}}, expect={"rest"},
         check=_same_as_default_row, expected="rest, bitwise the 200-disc result"),
    dict(id="1e8 steps (beta=0, t_max=1000 s)", slow=True,
         scene={"contact": {"damping": 0.0}, "surface": {"count": 20_000},
                "start": {"disc": 10_000},     # 1000 m of row on either side
                "solver": {"dt": 1e-5, "t_max": 1000.0, "output_every": 0.01}},
         expect={"t_max"}, check=_residual_below(1e-4),
         expected="t_max after 1e8 steps, residual bounded (no drift)"),
    dict(id="output every step, long run", slow=True,
         scene={"contact": {"damping": 0.9}, "solver": {"output_every": 1e-9}},
         expect={"rest"}, expected="rest; samples grow with the run, not with t_max/output_every"),
]


@pytest.mark.parametrize(
    "case", [pytest.param(c, id=c["id"], marks=[pytest.mark.slow] if c.get("slow") else [])
             for c in CASES])
def test_stress_case(case):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        status, ds, scene = run_case(case)
    assert status in case["expect"], (status, None if ds is None else ds.attrs)
    if ds is None:
        return
    # an explicit solver.dt above the stable limit warns (TimeStepWarning), any other does not
    dt = case["scene"].get("solver", {}).get("dt", "auto")
    above = dt != "auto" and dt > setup.stable_time_step(scene)
    assert any(issubclass(w.category, TimeStepWarning) for w in caught) == above
    check_sane(ds, scene)
    if "check" in case:
        case["check"](ds, scene)


def test_output_buffer_does_not_scale_with_t_max():
    """t_max / output_every = 1e13 samples requested: the kernel allocates what the run uses
    (the first version allocated all of it up front: a MemoryError)."""
    ds = bumpsim.run({"contact": {"damping": 0.9},
                      "solver": {"t_max": 1e9, "output_every": 1e-4}})
    assert ds.attrs["status"] == "rest"
    assert ds.sizes["time"] <= ds.attrs["steps"] * ds.attrs["dt"] / 1e-4 + 3


def test_energy_residual_finite_for_tiny_v0():
    ds = bumpsim.run({"body": {"radius": 0.5}, "start": {"vx": 7.8e-157},
                      "contact": {"law": "linear", "stiffness": 1e5, "damping": 0.0},
                      "surface": {"radius": 0.0625, "count": 10},
                      "solver": {"dt_safety": 0.02, "t_max": 1.0}})
    assert math.isfinite(ds.attrs["energy_residual"])
    assert ds.attrs["energy_residual_kind"].startswith("absolute")


# ------------------------------------------------------------------------ random valid scenes
hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@st.composite
def scenes(draw):
    """Random scenes within the schema: any body size, surface kind, law, mode, speed and time
    step (dt_safety up to 1, i.e. up to π times the stable limit)."""
    cfg = {"body": {"radius": draw(st.floats(0.05, 0.5))}}
    kind = draw(st.sampled_from(["uniform", "mixed"]))
    if kind == "uniform":
        count = draw(st.integers(10, 120))
        cfg["surface"] = {"kind": "uniform", "radius": draw(st.floats(0.01, 0.1)),
                          "gap_ratio": draw(st.floats(0.0, 1.0)), "count": count}
    else:
        count = draw(st.integers(40, 120))
        cfg["surface"] = {"kind": "mixed", "seed": draw(st.integers(0, 2 ** 31)),
                          "sample": draw(st.integers(0, 20)), "count": count}
    if draw(st.booleans()):
        contact = {"law": "hertz", "shear_modulus": 10 ** draw(st.floats(7.0, 13.0))}
    else:
        contact = {"law": "linear", "stiffness": 10 ** draw(st.floats(5.0, 10.0))}
    contact.update(damping=draw(st.floats(0.0, 0.99)),
                   dashpot=draw(st.sampled_from(["full", "no_tension"])),
                   dashpot_stiffness=draw(st.sampled_from(["tangent", "secant"])),
                   damping_mass=draw(st.sampled_from(["reduced", "body"])))
    cfg["contact"] = contact
    cfg["start"] = {"disc": draw(st.integers(1, max(1, count // 2))),
                    "disc_policy": "next_on_envelope", "vx": draw(st.floats(-3.0, 3.0))}
    cfg["solver"] = {"dt_safety": draw(st.sampled_from([0.002, 0.005, 0.02, 0.1, 0.3, 1.0])),
                     "t_max": draw(st.floats(0.05, 1.5))}
    return cfg


def _random_scene_property(cfg):
    status, ds, scene = run_case({"scene": cfg})
    if status == "SceneError":
        return
    check_sane(ds, scene)


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_random_valid_scenes_quick(cfg):
    _random_scene_property(cfg)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_random_valid_scenes_many(cfg):
    _random_scene_property(cfg)
