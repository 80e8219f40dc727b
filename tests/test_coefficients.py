"""Steady coefficient models (`coefficients`, docs/MODEL.md section 8) against their published forms.

Target: the formulas as published, written out here independently of taichi_flap/model/options.py;
tolerance 1e-12 relative (round-off of the same formula in another order)."""
import math

import numpy as np
import pytest

from taichi_flap import model
from taichi_flap.engine import reference

WING = model.Wing(span=0.05, mean_chord=0.018, mass=4.7e-5)  # C_D0 0.07, C_D90 3.06 (defaults)
DEG = math.pi / 180.0


def coefficients(name, alpha_deg, table=model.CoefficientTable()):
    opts = model.ModelOptions(coefficients=name, coefficient_table=table)
    return reference.force_coefficients(np.asarray(alpha_deg, float) * DEG, 1.63, WING, opts)


def test_dickinson_1999_fit_values():
    """Dickinson, Lehmann & Sane 1999 (Science 284:1954, their Fig. 3): C_L = 0.225 + 1.58 sin(2.13a - 7.20),
    C_D = 1.92 - 1.55 cos(2.04a - 9.82), a in degrees, at 0 <= a <= 90; odd / even for negative a."""
    alphas = np.array([0.5, 10.0, 20.0, 30.0, 45.0, 60.0, 75.0, 90.0 - 1e-9])
    lift, drag = coefficients("dickinson_1999", alphas)
    for a, cl, cd in zip(alphas, lift, drag):
        assert cl == pytest.approx(0.225 + 1.58 * math.sin(math.radians(2.13 * a - 7.20)), rel=1e-12)
        assert cd == pytest.approx(1.92 - 1.55 * math.cos(math.radians(2.04 * a - 9.82)), rel=1e-12)
    neg_lift, neg_drag = coefficients("dickinson_1999", -alphas)
    np.testing.assert_allclose(neg_lift, -lift, rtol=1e-12)
    np.testing.assert_allclose(neg_drag, drag, rtol=1e-12)
    # landmarks of the fit (the reading of it): C_L peaks at 1.805 near a = 45.6 deg, where
    # the thesis form C_t sin 2a gives 1.63 for the hawk moth; C_D runs from 0.39 to 3.46
    fine = np.linspace(0.0, 90.0, 9001)[1:]
    fine_lift, fine_drag = coefficients("dickinson_1999", fine)
    assert fine_lift.max() == pytest.approx(0.225 + 1.58, rel=1e-6)
    assert fine[np.argmax(fine_lift)] == pytest.approx((90.0 + 7.20) / 2.13, abs=0.01)
    assert fine_drag[0] == pytest.approx(0.393, abs=0.001) and fine_drag[-1] == pytest.approx(3.461, abs=0.001)
    assert coefficients("dickinson_1999", [0.0])[0][0] == 0.0  # the odd extension is 0 at a = 0


def test_thesis_and_sinusoidal_forms():
    alphas = np.array([-80.0, -30.0, 0.0, 15.0, 45.0, 89.0])
    lift, drag = coefficients("thesis", alphas)
    np.testing.assert_allclose(lift, 1.63 * np.sin(2 * alphas * DEG), rtol=1e-12, atol=1e-15)  # Eq. 3-33
    np.testing.assert_allclose(drag, 0.07 * np.cos(alphas * DEG) ** 2 + 3.06 * np.sin(alphas * DEG) ** 2,
                               rtol=1e-12)  # Eq. 3-34
    lift, drag = coefficients("sinusoidal", alphas)  # the peer's forms, ../shared/validation/README.md
    np.testing.assert_allclose(lift, 1.2 * np.sin(2 * alphas * DEG), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(drag, 0.4 + 2.0 * np.sin(alphas * DEG) ** 2, rtol=1e-12)


def test_table_interpolates_and_extends():
    """Linear between the rows; C_L odd, C_D even for negative alpha; the rows themselves exactly."""
    table = model.CoefficientTable(alpha_deg=(0.0, 30.0, 90.0), lift=(0.1, 1.3, 0.2), drag=(0.2, 1.0, 3.2))
    lift, drag = coefficients("table", [0.0, 15.0, 30.0, 60.0, -15.0, -60.0], table)
    np.testing.assert_allclose(lift, [0.0, 0.7, 1.3, 0.75, -0.7, -0.75], rtol=1e-12)
    np.testing.assert_allclose(drag, [0.2, 0.6, 1.0, 2.1, 0.6, 2.1], rtol=1e-12)
    with pytest.raises(ValueError, match="coefficient_table"):
        model.ModelOptions(coefficients="table")


def test_case_table_of_the_thesis_forms_reproduces_the_thesis_model(tmp_path, engine):
    """A case whose `coefficient_table` samples the thesis forms (Eqs. 3-33, 3-34) every 0.5 deg gives
    the thesis model's L/W and P/W within 1e-3 relative (the table's linear interpolation error,
    (0.5 deg)^2/8 x |C_L''| = 8e-5 in C_L, is below that), through the case file and the kernels."""
    import yaml

    from taichi_flap.case import load_case
    from conftest import CASES

    data = yaml.safe_load((CASES / "hawkmoth_table_4_1_V4.yaml").read_text())
    data["resolution"] = {"span_elements": 10, "time_steps": 80}
    case = load_case(_write(tmp_path, "thesis.yaml", data))
    wing = case.insect.wing
    alphas = np.linspace(0.0, 90.0, 181)
    C_t = model.translational_coefficient(wing)
    data["model"] = {**data.get("model", {}), "coefficients": "table", "coefficient_table": {
        "alpha_deg": alphas.tolist(), "lift": (C_t * np.sin(2 * alphas * DEG)).tolist(),
        "drag": (wing.drag_coefficient_0 * np.cos(alphas * DEG) ** 2
                 + wing.drag_coefficient_90 * np.sin(alphas * DEG) ** 2).tolist()}}
    tabled = load_case(_write(tmp_path, "table.yaml", data))
    results = [engine.evaluate(c.parameters[None, :], c.insect, c.flight, c.options, c.resolution)
               for c in (case, tabled)]
    for key in ("lift_to_weight", "power_total_per_kg"):
        assert results[1][key][0] == pytest.approx(results[0][key][0], rel=1e-3), key
    assert results[1]["lift_to_weight"][0] != results[0]["lift_to_weight"][0]  # the table path was taken


def _write(tmp_path, name, data):
    import yaml

    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path
