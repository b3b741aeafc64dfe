"""DEM kernel physics: energy ledger, convergence order, paper §4.1 result, determinism."""
import math

import numpy as np
import pytest

import bumpsim
from bumpsim.errors import TimeStepWarning
from bumpsim.surfaces import uniform_collision_angle
from conftest import assert_no_nan


def run(**sections):
    return bumpsim.run({k: v for k, v in sections.items()})


def test_elastic_run_conserves_energy_second_order():
    """A 60 s elastic run (β = 0, ~25 impacts and rocking): the ledger closes to O(Δt²). At
    dt_safety 0.005 (measured 4.0e-5) below 1e-4; at the default 0.01 (measured 2.1e-4) below
    the 1e-3 the default is chosen by (docs/performance.md); the ratio is that of a
    second-order error (4 for halving Δt; first order would give 2)."""
    fine = run(contact={"damping": 0.0}, solver={"t_max": 60.0, "dt_safety": 0.005})
    ds = run(contact={"damping": 0.0}, solver={"t_max": 60.0})
    assert ds.attrs["status"] == fine.attrs["status"] == "t_max"   # β = 0 never comes to rest
    assert fine.attrs["energy_residual"] <= 1e-4
    assert ds.attrs["energy_residual"] <= 1e-3
    assert 3 < ds.attrs["energy_residual"] / fine.attrs["energy_residual"] < 7
    assert_no_nan(ds)


def test_elastic_run_conserves_energy_at_small_dt():
    ds = run(contact={"damping": 0.0}, solver={"dt": 1e-6, "t_max": 5.0})
    assert ds.attrs["energy_residual"] <= 1e-6


@pytest.mark.parametrize("mode", [{"dashpot": "full"}, {"dashpot": "no_tension"},
                                  {"damping_mass": "body"}, {"dashpot_stiffness": "secant"}])
def test_ledger_closes_and_is_second_order(mode):
    contact = {"damping": 0.5, **mode}
    coarse = run(contact=contact)
    assert coarse.attrs["status"] == "rest"
    assert coarse.attrs["energy_residual"] <= 1e-4
    dt = coarse.attrs["dt"]
    fine = run(contact=contact, solver={"dt": dt / 10})
    ratio = coarse.attrs["energy_residual"] / fine.attrs["energy_residual"]
    assert 40 < ratio < 250, ratio         # second order: ~100x for 10x smaller dt


def test_dissipation_is_monotone_and_positive():
    ds = run(contact={"damping": 0.9})
    e_b = ds["E_beta"].values
    assert (np.diff(e_b) >= -1e-12).all()
    assert e_b[-1] > 0


def test_paper_validation_beta09_stops_between_discs_19_and_20():
    ds = run(contact={"damping": 0.9}, start={"vx": 0.5})
    assert ds.attrs["status"] == "rest"
    assert ds.attrs["rest_trough"] == 19
    x = ds["x"].values[-1]
    bx = ds["base_x"].values
    assert bx[18] <= x < bx[19]
    # at rest in the trough, the centre sits above the trough's corner
    assert x == pytest.approx(0.5 * (bx[18] + bx[19]), abs=1e-4)


def test_collision_records():
    ds = run(contact={"damping": 0.9}, start={"vx": 0.5})
    discs = ds["collision_disc"].values
    # primary collisions: each base disc once, in travel order, starting with disc 2
    assert discs[0] == 2 and (np.diff(discs) == 1).all()
    gamma = uniform_collision_angle(0.3, 0.05, 0.0)
    assert ds["collision_angle"].values[0] == pytest.approx(gamma, abs=2e-3)
    assert ((ds["collision_angle"] > math.pi / 2) & (ds["collision_angle"] <= math.pi)).all()
    assert (ds["collision_dE"].values >= 0).all()
    assert ds.sizes["impact"] >= ds.sizes["collision"]
    assert (ds["impact_vn"].values > 0).all()


def test_rest_is_symmetric_under_mirroring():
    """A body launched leftwards from the mirrored start of a symmetric row stops mirrored."""
    n = 60
    right = run(surface={"count": n}, start={"disc": 20, "vx": 0.5}, contact={"damping": 0.9})
    left = run(surface={"count": n}, start={"disc": n - 19, "vx": -0.5},
               contact={"damping": 0.9})
    # mirrored centres differ from the originals by round-off (x_j are sums of radii), which the
    # ~10^6 steps amplify to ~1e-9 m: far below the trough spacing (0.1 m)
    assert left.attrs["rest_trough"] == 60 - right.attrs["rest_trough"]
    assert left.attrs["S_stop"] == pytest.approx(-right.attrs["S_stop"], abs=1e-7)


def test_off_substrate_status():
    ds = run(start={"vx": -0.5})
    assert ds.attrs["status"] == "off_substrate"
    ds = run(surface={"count": 10}, start={"vx": 2.0}, contact={"damping": 0.1})
    assert ds.attrs["status"] == "off_substrate"
    assert_no_nan(ds)


def test_rerun_is_bitwise_identical():
    a = run(contact={"damping": 0.3})
    b = run(contact={"damping": 0.3})
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values)


def test_result_independent_of_substrate_length():
    """Contact search only looks near the body: 100 or 20 000 base discs, identical numbers."""
    a = run(surface={"count": 100})
    b = run(surface={"count": 20000})
    for name in ("x", "y", "vx", "E_beta"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def test_too_large_time_step_is_reported_not_nan():
    scene = bumpsim.load_scene({"solver": {"dt": 2e-3}})
    with pytest.warns(TimeStepWarning, match=r"solver.dt = 0.002 exceeds the estimated stable"):
        ds = bumpsim.run(scene)
    assert "exceeds the estimated stable limit" in ds.attrs["notes"]
    assert ds.attrs["status"] == "unstable"
    assert "stable limit" in ds.attrs["status_reason"]
    assert_no_nan(ds)


def test_too_soft_contact_is_reported():
    ds = run(contact={"law": "linear", "stiffness": 1e3})
    assert ds.attrs["status"] == "unstable"
    assert "too soft" in ds.attrs["status_reason"] and "contact.stiffness" in \
        ds.attrs["status_reason"]
    assert_no_nan(ds)
    assert run().attrs["status_reason"] == ""




def test_peak_strain_energy_is_from_the_kernel_not_the_samples():
    """collision_E_s_max (issue 14.3, Fig. 10) is the largest E_s of every step from a primary
    collision to the next: the same for any output_every, never below what the samples see in
    that interval; the decimated samples miss most of the peaks."""
    runs = [bumpsim.run({"start": {"vx": 1.0}, "contact": {"damping": 0.9},
                         "surface": {"count": 60}, "solver": {"output_every": oe}})
            for oe in (1e-3, 2e-2)]
    fine, coarse = runs
    np.testing.assert_array_equal(fine["collision_E_s_max"].values,
                                  coarse["collision_E_s_max"].values)
    t_c = np.append(fine["collision_t"].values, np.inf)
    t, e_s = fine["time"].values, fine["E_s"].values
    for k in range(fine.sizes["collision"]):
        inside = (t >= t_c[k]) & (t < t_c[k + 1])
        if inside.any():
            assert fine["collision_E_s_max"].values[k] >= e_s[inside].max()
    # the decimated samples miss most peaks: the coarse samples see less than the kernel
    late = fine["collision_x"].values - fine.attrs["x_start"] > 0.5
    assert coarse["E_s"].values[coarse["S"].values > 0.5].max() < \
        0.5 * fine["collision_E_s_max"].values[late].max()
