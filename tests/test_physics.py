"""Physical checks that the model must satisfy whatever the thesis's numbers (issue 2)."""
from dataclasses import replace

import numpy as np
import pytest

from taichi_flap import model
from taichi_flap.engine import reference
from taichi_flap.model.parameters import (I_FLAPPING_AMPLITUDE, I_FLAPPING_OFFSET, I_PITCHING_AMPLITUDE,
    I_PITCHING_OFFSET)
from conftest import HAWKMOTH, random_kinematics, table_4_1

GRID = model.Resolution(30, 300)


def test_doubling_air_density_doubles_aerodynamic_forces(engine):
    """Without induced flow every aerodynamic term is proportional to rho (Eqs. 3-13..3-18, 3-22):
    with a massless wing, L/W, T/W and P_aero double exactly (round-off: 1e-12)."""
    insect = replace(HAWKMOTH, wing=replace(HAWKMOTH.wing, mass=0.0))
    params = np.stack([table_4_1(0), table_4_1(5)])
    opts = model.ModelOptions(induced_flow="off")
    for speed in (0.0, 5.0):
        one = engine.evaluate(params, insect, model.FlightCondition(speed), opts, GRID)
        two = engine.evaluate(params, insect, model.FlightCondition(speed, air_density=2 * model.AIR_DENSITY),
                              opts, GRID)
        for key in ("lift_to_weight", "thrust_to_weight", "power_aero_per_kg"):
            np.testing.assert_allclose(two[key], 2.0 * one[key], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("inertia,pairing", [("eq_3_15", "thesis"), ("dalembert", "thesis"),
                                              ("dalembert", "rigid_body")])
def test_massless_wing_has_no_inertial_power(engine, inertia, pairing):
    """m_wing = 0 -> P_iner = 0 exactly, with either inertia model; with mass it is not zero."""
    params = table_4_1(0)[None, :]
    opts = model.ModelOptions(wing_inertia=inertia, power_pairing=pairing)
    massless = replace(HAWKMOTH, wing=replace(HAWKMOTH.wing, mass=0.0))
    assert engine.evaluate(params, massless, model.FlightCondition(), opts, GRID)["power_inertial_per_kg"][0] == 0.0
    assert engine.evaluate(params, HAWKMOTH, model.FlightCondition(), opts, GRID)["power_inertial_per_kg"][0] > 1.0


def test_eq_3_15_inertia_does_no_work(engine):
    """Eq. 3-15's force m'(v eta_dot, -u eta_dot) is perpendicular to the element velocity, so its
    exact (rigid-body) power is zero to round-off: why `dalembert` is the physical default."""
    params = np.stack([table_4_1(0), table_4_1(5)])
    opts = model.ModelOptions(wing_inertia="eq_3_15", power_pairing="rigid_body", derivatives="analytic")
    res = engine.evaluate(params, HAWKMOTH, model.FlightCondition(5.0), opts, GRID)
    assert np.all(res["power_inertial_per_kg"] < 1e-9)


@pytest.mark.parametrize("induced", ["off", "thesis", "momentum"])
def test_time_shift_of_all_phases_leaves_cycle_means_unchanged(engine, induced):
    """Shifting every phase by the same time offset (here m whole grid steps, with exact
    derivatives) permutes the samples of a periodic motion: the cycle means must not change.
    Tolerance 1e-9: only round-off in the shifted phases separates the two evaluations."""
    rng = np.random.default_rng(3)
    params = random_kinematics(rng, 4)
    n_t = GRID.time_steps
    m = 37
    shifted = params.copy()
    w = 2 * np.pi * m / (n_t - 1)
    shifted[:, 8] += w  # Phi_phi
    shifted[:, 9] += w * params[:, 12]  # Phi_theta (N f)
    shifted[:, 10] += w  # Phi_eta (pitch_phase_sign = +1)
    opts = model.ModelOptions(derivatives="analytic", induced_flow=induced)
    a = engine.evaluate(params, HAWKMOTH, model.FlightCondition(), opts, GRID)
    b = engine.evaluate(shifted, HAWKMOTH, model.FlightCondition(), opts, GRID)
    for key in ("lift_to_weight", "thrust_to_weight", "power_aero_per_kg", "power_inertial_per_kg"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("frame_order", ["eq_3_21", "printed"])
def test_rigid_body_power_equals_work_of_element_forces(engine, frame_order):
    """With exact derivatives the rigid-body power from moments about the root (M . omega) equals
    the work rate of the element forces at their points, -N sum F.v (+ the pitching torque term),
    computed element by element in the reference: round-off agreement (1e-9 relative to the peak)."""
    params = np.stack([table_4_1(3), table_4_1(5)])
    flight = model.FlightCondition(speed=4.0)
    opts = model.ModelOptions(derivatives="analytic", power_pairing="rigid_body", frame_order=frame_order)
    ours = engine.evaluate(params[:1], HAWKMOTH, flight, opts, GRID, histories=True)
    ref = reference.evaluate(params[:1], HAWKMOTH, flight, opts, GRID, histories=True, diagnostics=True)
    work = ref["power_aero_work_rate_t"][0]
    scale = np.max(np.abs(work))
    assert np.max(np.abs(ours["power_aero_t"][0] - work)) <= 1e-9 * scale
    # and the thesis pairing is a different quantity (otherwise this test could not fail)
    thesis = engine.evaluate(params[:1], HAWKMOTH, flight, replace(opts, power_pairing="thesis"), GRID,
                             histories=True)
    assert np.max(np.abs(thesis["power_aero_t"][0] - work)) > 0.01 * scale


def test_every_evaluation_finishes_finite_and_reports_convergence(engine):
    """Random kinematics across the bounds, hover and forward flight: finite numbers and a report."""
    rng = np.random.default_rng(11)
    for speed in (0.0, 3.0, 5.0):
        params = random_kinematics(rng, 40, forward=speed > 0)
        res = engine.evaluate(params, HAWKMOTH, model.FlightCondition(speed), model.ModelOptions(), GRID)
        for key, val in res.items():
            if key == "induced_power_factor":  # NaN where the wings push no air along t̂ (docs/MODEL.md 6b)
                assert np.all(np.isfinite(val) | (res["ideal_induced_power_per_kg"] == 0)), key
                continue
            assert np.all(np.isfinite(val)), key
        assert np.all(res["induction_mean_iterations"] >= 1.0)
        assert np.all((res["induction_not_converged_fraction"] >= 0) & (res["induction_not_converged_fraction"] <= 1))
        assert np.all(res["induction_max_iterations"] <= model.InductionSettings().max_iterations)


@pytest.mark.parametrize("negative_power", ["abs", "positive_part"])
def test_elastic_storage_limits_are_ordered(engine, negative_power):
    """Perfect storage (cycle mean of the signed total) <= zero storage (the total treated per step)
    <= today's total (each component treated): mean(x) <= mean(T(x)) for T = |.| or max(., 0), and
    T(a + b) <= T(a) + T(b) (docs/MODEL.md section 10). Slack 1e-12 relative: round-off of the sums.
    A flapping wing with mass does negative work somewhere, so the first inequality is strict."""
    rng = np.random.default_rng(11)
    params = np.concatenate([random_kinematics(rng, 6), random_kinematics(rng, 6, forward=True)])
    opts = model.ModelOptions(negative_power=negative_power)
    res = engine.evaluate(params, HAWKMOTH, model.FlightCondition(3.0), opts, model.Resolution(10, 80))
    perfect, zero = res["power_total_perfect_storage_per_kg"], res["power_total_zero_storage_per_kg"]
    total = res["power_total_per_kg"]
    assert np.all(perfect < zero) and np.all(zero <= total * (1 + 1e-12))


def test_elastic_storage_limits_agree_when_power_never_negative(engine):
    """A massless wing of zero thickness on a planar stroke at zero angle of attack (eta = 0, no
    pitching rotation) in hover, induced flow off: no lift, no added mass (v = 0, m11 = 0), no
    rotational force or torque power, so the only power is the drag times the element speed, >= 0
    at every step; the limits then coincide (with the component total too) in the engine and in the
    reference; 1e-12 relative: round-off of two summation orders."""
    insect = replace(HAWKMOTH, wing=replace(HAWKMOTH.wing, mass=0.0, thickness=0.0))
    params = table_4_1(0)[None, :].copy()
    params[0, [I_FLAPPING_AMPLITUDE, I_FLAPPING_OFFSET]] = 0.0  # planar stroke
    params[0, [I_PITCHING_AMPLITUDE, I_PITCHING_OFFSET]] = 0.0  # chord along the stroke: alpha = 0
    opts = model.ModelOptions(induced_flow="off")
    grid = model.Resolution(10, 80)
    for res in (engine.evaluate(params, insect, model.FlightCondition(0.0), opts, grid, histories=True),
                reference.evaluate(params, insect, model.FlightCondition(0.0), opts, grid, histories=True)):
        assert np.min(res["power_aero_t"] + res["power_inertial_t"]) >= 0.0  # the premise
        for key in ("power_total_zero_storage_per_kg", "power_total_per_kg"):
            np.testing.assert_allclose(res[key], res["power_total_perfect_storage_per_kg"], rtol=1e-12)
        assert res["power_total_perfect_storage_per_kg"][0] > 0.0


def _second_difference_spike(values):
    """max |Δ²| / median |Δ²| of equally spaced values: near 1 for a smooth function on a short
    sweep; of order 1/h where the slope jumps (a kink's Δ² is the jump × h, a curve's f'' h²)."""
    d2 = np.abs(np.diff(values, 2))
    return float(d2.max() / np.median(d2))


@pytest.mark.parametrize("negative_power", ["abs", "positive_part"])
def test_treated_power_mean_has_a_continuous_slope(engine, negative_power):
    """power_quadrature (docs/MODEL.md section 11): shifting the flapping phase by one time step of
    a coarse grid (10 x 80, hover, Table 4-1's V = 0 kinematics) carries every zero crossing of the
    summed power past a sample. The trapezoid on |P| (or max(P, 0)) then has a slope jump, the
    interpolant's exact mean does not: over 41 phases the largest |Δ²| of the zero-storage total
    is within 3x its median with the interpolant (measured 1.1), and above 10x with the trapezoid
    (measured 93 at 101 phases; a kink's spike grows as 1/h)."""
    from taichi_flap.model.parameters import I_FLAPPING_PHASE
    grid = model.Resolution(10, 80)
    params = np.repeat(table_4_1(0)[None], 41, axis=0)
    params[:, I_FLAPPING_PHASE] += np.radians(360.0 / (grid.time_steps - 1)) * np.linspace(0.0, 1.0, 41)
    spike = {}
    for quadrature in ("interpolant", "trapezoid"):
        opts = model.ModelOptions(negative_power=negative_power, power_quadrature=quadrature)
        res = engine.evaluate(params, HAWKMOTH, model.FlightCondition(0.0), opts, grid)
        spike[quadrature] = _second_difference_spike(res["power_total_zero_storage_per_kg"])
    assert spike["interpolant"] < 3.0, spike
    assert spike["trapezoid"] > 10.0, spike


def test_treated_power_mean_of_the_interpolant():
    """cycle_means.treated_cycle_mean: (1) where no sample changes sign the interpolant's mean is the
    trapezoid's (round-off); (2) across a crossing it is the exact mean of the treated straight line:
    samples (1, -1) on one interval give |P| 1/2, max(P, 0) 1/4, where the trapezoid gives 1 and
    1/2; (3) its slope in one sample is continuous through zero (one-sided differences agree to
    O(h): 1e-6 at h = 1e-6), the trapezoid's jumps by the treatment's (2 for |P|, 1 for max(P, 0))
    times the sample's weight 1 / (n - 1)."""
    from taichi_flap.model.cycle_means import cycle_mean, treated_cycle_mean
    rng = np.random.default_rng(3)
    positive = rng.uniform(0.5, 2.0, (3, 17))
    for rule in ("abs", "positive_part"):
        np.testing.assert_allclose(treated_cycle_mean(positive, rule, "interpolant"), cycle_mean(positive),
                                   rtol=1e-14)
    line = np.array([[1.0, -1.0]])
    assert treated_cycle_mean(line, "abs", "interpolant")[0] == pytest.approx(0.5, rel=1e-15)
    assert treated_cycle_mean(line, "positive_part", "interpolant")[0] == pytest.approx(0.25, rel=1e-15)
    assert treated_cycle_mean(line, "abs", "trapezoid")[0] == pytest.approx(1.0, rel=1e-15)
    assert treated_cycle_mean(line, "positive_part", "trapezoid")[0] == pytest.approx(0.5, rel=1e-15)
    h, k = 1e-6, 8
    row = np.sin(np.linspace(0.0, 2.0 * np.pi, 17) + 0.3)[None] + 0.2
    for rule in ("abs", "positive_part"):
        for quadrature, jump in (("interpolant", 0.0), ("trapezoid", (2.0 if rule == "abs" else 1.0) / 16)):
            rows = np.repeat(row, 3, axis=0)
            rows[:, k] = (-h, 0.0, h)
            f = treated_cycle_mean(rows, rule, quadrature)
            left, right = (f[1] - f[0]) / h, (f[2] - f[1]) / h
            assert abs(right - left) == pytest.approx(jump, abs=1e-5), (rule, quadrature, left, right)
