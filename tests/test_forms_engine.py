"""The kinematics forms in the kernels and the reference (docs/MODEL.md section 3, other forms).

- Reference only: the 14-parameter motion written as its Fourier series gives the 14-parameter
  results (the Fourier path of the reference is the same physics).
- Engine against reference on the Wang & Russell measured-kinematics case (both pairs Fourier, 4
  harmonics: the hindwing's columns start after the forewing's 29), both derivative readings, at
  RTOL 1e-9 of test_engine_vs_reference (the same formulas in float64, differing by round-off).
  One compiled kernel variant (tandem, Fourier x Fourier); the run test of the case reuses it.
"""
from dataclasses import replace

import numpy as np
import pytest

from taichi_flap import model
from taichi_flap.engine import reference
from taichi_flap.case import load_case
from taichi_flap.model.kinematic_forms import fit_fourier, thesis_angles_deg
from taichi_flap.model.parameters import PairLayout, to_case_units
from conftest import CASES, HAWKMOTH, table_4_1
from test_engine_vs_reference import assert_agree

GRID = model.Resolution(span_elements=10, time_steps=48)


def test_reference_fourier_series_of_the_thesis_motion_is_the_thesis_motion():
    """Table 4-1 at 4 m/s as 40 harmonics per angle (fitted on 400 phases; the series of Eqs. 3-4..3-6
    with K = 0.39, C_eta = 0.36 converge geometrically, truncation < 1e-13 rad): with exact rates
    the cycle means agree to 1e-9 relative."""
    x = table_4_1(4)
    values = to_case_units(x)
    s = np.arange(400) / 400
    coefficients = [fit_fourier(s, a, 40) for a in thesis_angles_deg(values, s)]
    layout = PairLayout("fourier", (40, 40, 40), "cos_sin")
    series = layout.to_kernel(np.concatenate([[values["frequency_hz"], values["stroke_plane_angle_deg"]],
                                              *coefficients]))
    options = replace(model.ModelOptions(), derivatives="analytic")
    flight = model.FlightCondition(speed=4.0)
    a = reference.evaluate(x[None], HAWKMOTH, flight, options, GRID)
    b = reference.evaluate(series[None], HAWKMOTH, flight, options, GRID, layouts=[layout])
    for key in ("lift_to_weight", "thrust_to_weight", "power_total_per_kg", "mean_lift_coefficient"):
        assert b[key][0] == pytest.approx(a[key][0], rel=1e-9), key


@pytest.mark.parametrize("derivatives", ["finite_difference", "analytic"])
def test_engine_agrees_with_reference_on_fourier_pairs(engine, derivatives):
    case = load_case(CASES / "wang_russell_2007_measured.yaml")
    rng = np.random.default_rng(5)
    params = case.parameters[None, :] * (1.0 + 0.05 * rng.standard_normal((3, case.parameters.size)))
    options = replace(case.options, derivatives=derivatives)
    a = engine.evaluate(params, case.insect, case.flight, options, GRID, histories=True, layouts=case.layouts)
    b = reference.evaluate(params, case.insect, case.flight, options, GRID, histories=True, layouts=case.layouts)
    assert_agree(a, b, keys=reference.OUTPUT_KEYS + reference.PAIR_OUTPUT_KEYS, where=derivatives)
    per_step = ("power_aero_t_by_pair", "power_inertial_t_by_pair", "lift_to_weight_t_by_pair")  # every particle
    assert_agree(a, b, keys=per_step, where=derivatives + " per-step")
    first = {k: b[k][:1] for k in reference.PAIR_HISTORY_KEYS if k not in per_step}  # histories of particle 0
    assert_agree({k: a[k][:1] for k in first}, first, keys=tuple(first), where=derivatives + " histories")


def test_engine_refuses_a_wrong_width(engine):
    case = load_case(CASES / "wang_russell_2007_measured.yaml")
    with pytest.raises(ValueError, match="29, 29"):
        engine.evaluate(case.parameters[None, :-1], case.insect, case.flight, case.options, GRID,
                        layouts=case.layouts)
