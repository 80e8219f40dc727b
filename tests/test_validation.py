"""Validation against the thesis: each test names its target, its source and why its tolerance."""
from dataclasses import replace

import pytest

from taichi_flap import model
from taichi_flap.case import load_case
from taichi_flap.drivers.evaluation import evaluate_case, figures_of
from conftest import CASES, HAWKMOTH, table_4_1

FULL = model.Resolution(100, 1000)


def test_translational_coefficient_table_3_9():
    """Table 3-9: C_t = 1.631 for the hawk-moth tear-drop wing (Eq. 3-19); ±0.001 = the table's last digit."""
    assert model.translational_coefficient(HAWKMOTH.wing) == pytest.approx(1.631, abs=0.001)


def test_sun_du_hover_table_3_6(engine):
    """Table 3-6 (present result): L/W = 1.03, P/W = 47.44 W/kg, within 5 % (the issue's tolerance).

    The unstated K and C_eta are written in the case file (C_eta was chosen to approach P/W, so
    P/W is a fit of one parameter; L/W is not fitted: it moves by < 1 % over C_eta in 3.5..5)."""
    case = load_case(CASES / "hawkmoth_hover_sun_du.yaml")
    on, off = evaluate_case(case, engine, histories=False)
    f = figures_of(on)
    assert f["lift_to_weight"] == pytest.approx(1.03, rel=0.05)
    assert f["power_to_weight_W_per_kg"]["total"] == pytest.approx(47.44, rel=0.05)
    # a planar hover stroke has v_z = 0 everywhere: induction is degenerate and changes nothing (NOTES 15)
    assert f["induction"]["degenerate_fraction"] == 1.0
    assert figures_of(off)["lift_to_weight"] == f["lift_to_weight"]


@pytest.mark.parametrize("speed", [0, 5])
def test_grid_convergence_figure_3_7(engine, speed):
    """Figure 3-7: L/W and P/W change by < 0.5 % from 100 to 200 span elements and from 1000 to
    2000 time steps (the issue's criterion), with induced flow on."""
    flight = model.FlightCondition(speed=float(speed))
    params = table_4_1(speed)[None, :]
    opts = model.ModelOptions()
    base = engine.evaluate(params, HAWKMOTH, flight, opts, FULL)
    for grid in (model.Resolution(200, 1000), model.Resolution(100, 2000)):
        fine = engine.evaluate(params, HAWKMOTH, flight, opts, grid)
        for key in ("lift_to_weight", "power_total_per_kg"):
            assert abs(fine[key][0] / base[key][0] - 1.0) < 0.005, (grid, key)


# Our own numbers for the Table 4-1 kinematics at 100 x 1000 with the default options: regression
# pins (L/W, P_iner/W, P_aero/W in W/kg, T/W). The thesis's Table 4-3 / 4-4 values are NOT
# reproduced (see docs/VALIDATION.md); rel 1e-6 catches any change to the model while allowing
# for libm differences between machines.
PINNED = {
    ("tear_drop", 0, False): (0.7807031958, 28.76788685, 51.23951544, -0.08094427881),
    ("tear_drop", 0, True): (0.4896137673, 28.76788685, 40.31322848, -0.1152513701),
    ("tear_drop", 3, False): (1.088448337, 5.200986517, 33.92725299, -0.09194282106),
    ("tear_drop", 3, True): (0.717289985, 5.200986517, 15.7513615, 0.2895689335),
    ("tear_drop", 4, False): (1.046717522, 5.40630821, 27.17890687, -0.004494256217),
    ("tear_drop", 4, True): (0.6443740215, 5.40630821, 18.50965163, 0.1493668914),
    ("tear_drop", 5, False): (1.224018374, 3.670844155, 40.0252956, 0.02207285537),
    ("tear_drop", 5, True): (0.7198375537, 3.670844155, 29.2200289, 0.07549050274),
    ("hawkmoth_real", 3, True): (0.6998110384, 5.312439301, 13.30095883, 0.323620188),
    ("hawkmoth_real", 4, True): (0.6492545177, 5.522160865, 17.33693522, 0.166045354),
    ("hawkmoth_real", 5, True): (0.7226165182, 3.74950727, 29.42370385, 0.09110929936),
}


@pytest.mark.parametrize("speed", [0, 3, 4, 5])
def test_table_4_3_regression_and_induced_flow_direction(engine, speed):
    """Table 4-3 rows: pinned regression values, and what the model itself determines: induced
    flow lowers L/W and P_aero at every speed (the thesis: by 5-14 % and 2-35 %)."""
    case = load_case(CASES / f"hawkmoth_table_4_1_V{speed}.yaml")
    on, off = evaluate_case(case, engine, histories=False)
    for induced, res in ((False, off), (True, on)):
        got = (res["lift_to_weight"][0], res["power_inertial_per_kg"][0], res["power_aero_per_kg"][0],
               res["thrust_to_weight"][0])
        assert got == pytest.approx(PINNED[("tear_drop", speed, induced)], rel=1e-6, abs=1e-9)
    assert on["lift_to_weight"][0] < off["lift_to_weight"][0]
    assert on["power_aero_per_kg"][0] < off["power_aero_per_kg"][0]
    # the inertial power does not depend on the induction (Eq. 3-15 uses the flapping velocity)
    assert on["power_inertial_per_kg"][0] == off["power_inertial_per_kg"][0]


@pytest.mark.parametrize("speed", [3, 4, 5])
def test_table_4_4_real_wing_regression(engine, speed):
    """Table 4-4 real-wing rows (Eq. 3-2): pinned regression values (rel 1e-6 as above)."""
    case = load_case(CASES / f"hawkmoth_table_4_1_V{speed}.yaml").with_wing(shape="hawkmoth_real")
    on, _ = evaluate_case(case, engine, histories=False)
    got = (on["lift_to_weight"][0], on["power_inertial_per_kg"][0], on["power_aero_per_kg"][0],
           on["thrust_to_weight"][0])
    assert got == pytest.approx(PINNED[("hawkmoth_real", speed, True)], rel=1e-6, abs=1e-9)


def test_real_wing_keeps_the_measured_area():
    """real_wing_scaling 'mean_chord' (default) keeps S = c_bar R of Table 3-1; 'span' reads c_hat as c/R."""
    wing = replace(HAWKMOTH.wing, shape="hawkmoth_real")
    assert model.wing_area(wing) == pytest.approx(0.0519 * 0.01826, rel=1e-12)
    r, dr, c = model.span_stations(wing, 4000)
    assert c.sum() * dr == pytest.approx(model.wing_area(wing), rel=1e-4)  # midpoint rule on 4000 points
    span_scaled = replace(wing, real_wing_scaling="span")
    assert model.wing_area(span_scaled) / model.wing_area(wing) == pytest.approx(1.2314, abs=1e-3)
