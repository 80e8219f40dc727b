"""The ideal induced power of Eq. M-7 at the case's flight condition (issue 20, item 3).

Target: Glauert's uniformly loaded actuator disc, T = 2ρAv·|V_a − v t̂| (the disc and balance of the
solve, Eq. M-2 with F = 1), P_ideal = T·v; its hover limit is Rankine–Froude's T^{3/2}/√(2ρA) and its
fast-flight limit T²/(2ρAV) (Glauert 1926; Johnson, Helicopter Theory, §4.1). Tolerances: 1e-12
relative where a closed form exists (the bisection halves its bracket to round-off), 1e-6 for the
V → 0 limit at V = 1e-6 m/s (the correction is of order (V/v_h)²). The k ≥ 1 check is physical:
the aerodynamic power of a wing cannot be below the ideal induced power of its own disc (§6b).
"""
import math

import numpy as np
import pytest

from taichi_flap import model
from taichi_flap.engine import reference_momentum as momentum, reference
from conftest import HAWKMOTH, random_kinematics, table_4_1

RHO = model.AIR_DENSITY
T = np.array([0.005, 0.016, 0.03])
A = np.array([0.003, 0.005, 0.004])


def test_hover_is_rankine_froude():
    assert np.allclose(momentum.ideal_induced_power(T, A, RHO), T**1.5 / np.sqrt(2 * RHO * A), rtol=1e-12)


def test_v_to_zero_is_the_hover_value():
    hover = T**1.5 / np.sqrt(2 * RHO * A)
    for a in (0.0, -1e-6, 1e-6):  # V_a.t = -V sin(beta), any tilt
        np.testing.assert_allclose(momentum.ideal_induced_power(T, A, RHO, 1e-12, a), hover, rtol=1e-6)


@pytest.mark.parametrize("V", [0.5, 2.0, 5.0])
def test_level_disc_is_glauert_closed_form(V):
    """V_a normal to t̂ (vertical t̂, level flight): v² = (−V² + √(V⁴ + 4v_h⁴))/2."""
    vh2 = T / (2 * RHO * A)
    v = np.sqrt(0.5 * (-V**2 + np.sqrt(V**4 + 4 * vh2**2)))
    np.testing.assert_allclose(momentum.ideal_induced_power(T, A, RHO, V**2, 0.0), T * v, rtol=1e-12)
    assert np.all(momentum.ideal_induced_power(T, A, RHO, V**2, 0.0) < T**1.5 / np.sqrt(2 * RHO * A))


def test_fast_flight_limit():
    V = 200.0
    np.testing.assert_allclose(momentum.ideal_induced_power(T, A, RHO, V**2, 0.0), T**2 / (2 * RHO * A * V),
                               rtol=1e-6)


def test_no_thrust_no_ideal_power():
    assert np.all(momentum.ideal_induced_power(np.array([0.0, -1.0]), A[:2], RHO, 4.0, -1.0) == 0.0)


@pytest.mark.parametrize("induced", ["momentum", "thesis", "off"])
def test_forward_flight_k_at_least_one(induced):
    """Random forward-flight kinematics (Table 3-7 ranges) at 2, 4, 6 m/s and the Table 4-1
    kinematics at 3, 4, 5 m/s: k = P_aero / P_ideal(V) >= 1 wherever it is defined, against the
    forward-flight ideal, which is below the hover value (measured: min k 3.2 at 6 m/s, momentum)."""
    grid = model.Resolution(8, 60)
    opts = model.ModelOptions(induced_flow=induced)
    rng = np.random.default_rng(20)
    for V in (2.0, 4.0, 6.0):
        r = reference.evaluate(random_kinematics(rng, 8, forward=True), HAWKMOTH, model.FlightCondition(V), opts, grid)
        k = r["induced_power_factor"]
        assert np.all(k[np.isfinite(k)] >= 1.0), (V, k)
    for V in (3, 4, 5):
        r = reference.evaluate(table_4_1(V)[None], HAWKMOTH, model.FlightCondition(float(V)), opts, grid)
        assert r["induced_power_factor"][0] >= 1.0
