"""Write the golden regression arrays (tests/golden/golden.npz) from the current code.

Run from the repository root: ``PYTHONPATH=$PWD python tests/golden/make_golden.py``.
:mod:`tests.test_golden` re-runs the same scenes and asserts every array bitwise equal (same
bytes, so even the sign of a zero counts). Regenerate only on purpose, after a change that is
*meant* to change numbers, and say so in the commit message.

Every default another change might move (``solver.dt_safety``, ``paper_dt``, the rest rule, the
contact defaults, ``gravity``) is pinned explicitly in :data:`SCENES`, so the golden files
describe these scenes and not whatever the defaults are on a given day.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE / "golden.npz"

_PINNED_SOLVER = {"dt": "auto", "dt_safety": 0.005, "paper_dt": 1.0e-4, "rest_speed": 1.0e-4,
                  "rest_time": 0.02, "restitution": "kawaguchi"}
_PINNED_CONTACT = {"law": "hertz", "shear_modulus": 1.0e11, "poisson": 0.3,
                   "dashpot": "full", "damping_mass": "reduced", "dashpot_stiffness": "tangent"}


def _scene(body=None, surface=None, contact=None, start=None, solver=None):
    return {
        "body": {"shape": "disc", "radius": 0.3, "density": 2000.0, **(body or {})},
        "surface": {"kind": "uniform", "radius": 0.05, "gap_ratio": 0.0, "count": 200,
                    "density": 2000.0, **(surface or {})},
        "contact": {**_PINNED_CONTACT, "damping": 0.5, **(contact or {})},
        "start": {"vx": 0.5, **(start or {})},
        "solver": {**_PINNED_SOLVER, "method": "dem", "t_max": 60.0, "output_every": 1.0e-2,
                   **(solver or {})},
        "gravity": 9.81,
    }


#: name -> scene dict (every key the result depends on written out)
SCENES = {
    # validation scene (Fig. 7), DEM, default contact
    "validation_dem": _scene(start={"disc": 1}),
    # the other dashpot conventions of SPEC §2 on the disc kernel
    "linear_no_tension_body": _scene(
        contact={"law": "linear", "stiffness": 1.0e7, "dashpot": "no_tension",
                 "damping_mass": "body", "damping": 0.9, "dashpot_stiffness": "secant"},
        start={"disc": 1, "vx": 1.0}, solver={"t_max": 3.0}),
    # a mixed surface (§4.6), started on disc 21
    "mixed_dem": _scene(
        surface={"kind": "mixed", "radius_mean": 0.04, "radius_sd": 0.01, "gap_mean": 0.02,
                 "gap_sd": 0.0065, "radius_min": 0.005, "gap_reading": "absolute",
                 "count": 120, "seed": 7, "sample": 3},
        contact={"damping": 0.9}, start={"disc": 21, "disc_policy": "next_on_envelope"},
        solver={"t_max": 4.0}),
    # clumps (§4.8): restricted C1B2 (trough start, settling) and free B1B2
    "clump_C1B2_restricted": _scene(
        body={"shape": "clump", "clump": "C", "rotation": "restricted"},
        surface={"clump": "B"}, contact={"damping": 0.9}, start={"trough": 5},
        solver={"t_max": 1.5, "output_every": 5.0e-3}),
    "clump_B1B2_free": _scene(
        body={"shape": "clump", "clump": "B", "rotation": "free"},
        surface={"clump": "B"}, contact={"damping": 0.9}, start={"trough": 5},
        solver={"t_max": 1.5, "output_every": 5.0e-3}),
    # the rigid solvers on the validation scene
    "validation_event": _scene(start={"disc": 1}, solver={"method": "event"}),
    "validation_paper": _scene(start={"disc": 1}, solver={"method": "paper"}),
    "mixed_event_matched": _scene(
        surface={"kind": "mixed", "radius_mean": 0.04, "radius_sd": 0.01, "gap_mean": 0.02,
                 "gap_sd": 0.0065, "radius_min": 0.005, "gap_reading": "absolute",
                 "count": 120, "seed": 7, "sample": 3},
        contact={"damping": 0.9}, start={"disc": 21, "disc_policy": "next_on_envelope"},
        solver={"method": "event", "restitution": "matched", "t_max": 20.0}),
}

#: Trajectory.extra_attrs not compared (timings)
_SKIP_ATTRS = {"wall_seconds"}


def arrays_of(name: str, traj) -> dict:
    """Flatten one Trajectory into ``{"<scene>/<group>/<field>": ndarray}``."""
    out = {}
    for group in ("samples", "collisions", "impacts"):
        for field, values in getattr(traj, group).items():
            out[f"{name}/{group}/{field}"] = np.asarray(values)
    out[f"{name}/attr/status"] = np.array(traj.status)
    out[f"{name}/attr/steps"] = np.array(traj.steps)
    for key, value in sorted(traj.extra_attrs.items()):
        if key not in _SKIP_ATTRS:
            out[f"{name}/attr/{key}"] = np.array(value)
    return out


def simulate_all() -> dict:
    import bumpsim

    arrays = {}
    for name, cfg in SCENES.items():
        scene = bumpsim.load_scene(cfg)
        arrays.update(arrays_of(name, bumpsim.simulate(scene)))
    return arrays


def main() -> int:
    arrays = simulate_all()
    np.savez_compressed(OUT, **arrays)
    print(f"wrote {OUT} ({OUT.stat().st_size / 1e3:.0f} kB, {len(arrays)} arrays)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
