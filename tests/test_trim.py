"""Body drag, trim and the flight modes (docs/MODEL.md section 14, taichi_flap/model/flight.py).

Targets are the formulas themselves (parasite drag 1/2 rho V^2 S C_D, the trim bands of each mode);
tolerances are round-off (1e-12 relative) unless stated beside the assert."""
import io
from dataclasses import replace

import numpy as np
import pytest
import yaml

from taichi_flap import model
from taichi_flap.case import CaseError, load_case
from taichi_flap.model.flight import THRUST_TO_WEIGHT_TOLERANCE, FlightMode, body_drag_to_weight
from taichi_flap.drivers.optimisation import flight_mode_of, run_optimisation
from conftest import CASES


def test_body_drag_is_half_rho_v_squared_s_cd():
    """D_body = 1/2 rho V^2 S C_D: x4 for 2V, x2 for 2 rho, the same for S*C_D given as a drag area."""
    body = model.Body(frontal_area=100e-6, drag_coefficient=0.4)
    rho, V = 1.225, 3.0
    assert model.body_drag(body, rho, V) == pytest.approx(0.5 * rho * V**2 * 100e-6 * 0.4, rel=1e-12)
    assert model.body_drag(body, rho, 2 * V) == pytest.approx(4 * model.body_drag(body, rho, V), rel=1e-12)
    assert model.body_drag(body, 2 * rho, V) == pytest.approx(2 * model.body_drag(body, rho, V), rel=1e-12)
    area = model.Body(drag_area=40e-6)
    assert model.body_drag(area, rho, V) == pytest.approx(model.body_drag(body, rho, V), rel=1e-12)
    assert model.body_drag(model.Body(wetted_area=400e-6, drag_coefficient=0.1), rho, V) == pytest.approx(
        model.body_drag(body, rho, V), rel=1e-12)
    assert model.body_drag(None, rho, V) == 0.0 and model.body_drag(body, rho, 0.0) == 0.0


@pytest.mark.parametrize("given", [{}, {"frontal_area": 1e-4}, {"drag_coefficient": 0.3},
                                   {"drag_area": 1e-5, "drag_coefficient": 0.3},
                                   {"frontal_area": 1e-4, "wetted_area": 1e-4, "drag_coefficient": 0.3}])
def test_body_needs_exactly_one_form(given):
    with pytest.raises(ValueError, match="drag_area"):
        model.Body(**given)


def _case_with(tmp_path, name, change):
    data = yaml.safe_load((CASES / name).read_text())
    change(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_case_body_and_air_density_keys(tmp_path):
    """insect.body in case units (mm^2) and flight.air_density_kg_m3 reach the model; a wrong body
    names the keys to give; the superseded optimise.body_drag_to_weight is refused with the way out."""
    case = load_case(CASES / "hawkmoth_level_V4_opt.yaml")
    assert case.insect.body.frontal_area == pytest.approx(113.9e-6, rel=1e-12)
    assert case.flight.air_density == model.AIR_DENSITY

    def thin_air(data):
        data["flight"]["air_density_kg_m3"] = 0.6
        data["insect"]["body"] = {"drag_area_mm2": 20.0}
    case = load_case(_case_with(tmp_path, "hawkmoth_level_V4_opt.yaml", thin_air))
    assert case.flight.air_density == 0.6 and case.insect.body.parasite_drag_area == pytest.approx(20e-6)
    assert flight_mode_of(case).body_drag_to_weight == pytest.approx(
        0.5 * 0.6 * 16.0 * 20e-6 / (case.insect.body_mass * model.GRAVITY), rel=1e-12)

    def both(data):
        data["insect"]["body"]["drag_area_mm2"] = 20.0
    with pytest.raises(CaseError, match="insect.body.*drag_area_mm2"):
        load_case(_case_with(tmp_path, "hawkmoth_level_V4_opt.yaml", both))

    def old_key(data):
        data["optimise"]["body_drag_to_weight"] = 0.0
    with pytest.raises(CaseError, match="body_drag_to_weight.*removed.*insect.body"):
        load_case(_case_with(tmp_path, "hawkmoth_level_V4_opt.yaml", old_key))


def _violation(mode, lift_to_weight, thrust_to_weight, power=10.0):
    figures = {"lift_to_weight": np.array([lift_to_weight]), "thrust_to_weight": np.array([thrust_to_weight]),
               "power_total_per_kg": np.array([power])}
    return mode.cost_and_violation(figures)[1][0]


def test_level_flight_asks_thrust_at_least_body_drag():
    """Level flight: D/W <= T/W <= D/W + tau, L/W >= 1; for either objective."""
    tau = THRUST_TO_WEIGHT_TOLERANCE
    for objective in ("min_power", "max_efficiency"):
        mode = FlightMode("level", speed=4.0, body_drag_to_weight=0.05, objective=objective)
        assert _violation(mode, 1.0, 0.05) == 0.0 and _violation(mode, 1.0, 0.05 + 0.9 * tau) == 0.0
        assert _violation(mode, 1.0, 0.04) == pytest.approx(0.01, rel=1e-9)  # thrust short of the body drag
        assert _violation(mode, 1.0, 0.05 + tau + 0.01) == pytest.approx(0.01, rel=1e-9)  # accelerating
        assert _violation(mode, 0.99, 0.05) == pytest.approx(0.01, rel=1e-9)
    margin = FlightMode("level", speed=4.0, body_drag_to_weight=0.05, trim_margin=0.005)
    assert _violation(margin, 1.0, 0.052) == pytest.approx(0.003, rel=1e-9)  # the search grid's narrower band


def test_hover_asks_trim_and_accelerating_counts_net_thrust():
    hover = FlightMode("hover")
    assert _violation(hover, 1.0, 0.019) == 0.0 and _violation(hover, 1.0, -0.019) == 0.0
    assert _violation(hover, 1.0, 0.03) == pytest.approx(0.01, rel=1e-9)
    assert _violation(hover, 1.0, -0.03) == pytest.approx(0.01, rel=1e-9)
    accel = FlightMode("accelerating", speed=2.0, body_drag_to_weight=0.1, objective="max_excess_force")
    figures = {"lift_to_weight": np.array([1.3]), "thrust_to_weight": np.array([0.5]),
               "power_total_per_kg": np.array([10.0])}
    cost, violation = accel.cost_and_violation(figures)
    assert cost[0] == pytest.approx(-np.hypot(0.3, 0.4), rel=1e-12) and violation[0] == 0.0  # F_h = T/W - D/W
    assert _violation(accel, 1.3, 0.05) == pytest.approx(0.05, rel=1e-9)  # thrust below the body drag


def test_hover_optimum_of_a_tiny_case_is_trimmed(tmp_path, engine):
    """A tiny hover search (24 particles in one ring, 15 iterations, 8 x 48 search grid) ends with
    |T/W| within the trim tolerance on the full grid; the same search with the band opened to 0.99
    ends far outside it, at more than 3x the band (T/W 0.40 when written, 0.091 since power_quadrature
    interpolant: a 15-iteration search on 48 time steps), so the trim constraint is what holds the optimum
    there. One ring (islands: 1): 8 islands of 3 particles (the default) ended at T/W 0.049, outside
    the band but not far, which says nothing of the band's hold."""
    thrust = {}
    for tolerance in (THRUST_TO_WEIGHT_TOLERANCE, 0.99):
        def tiny(data):
            data["optimise"].update(max_iterations=15, particles=24, checkpoint_every=100, islands=1,
                                    thrust_to_weight_tolerance=tolerance,
                                    search_resolution={"span_elements": 8, "time_steps": 48})
            data["resolution"] = {"span_elements": 12, "time_steps": 80}
        case = load_case(_case_with(tmp_path, "hawkmoth_hover_opt.yaml", tiny))
        s = run_optimisation(case, tmp_path / f"run_{tolerance}", engine, figures=False, stream=io.StringIO())
        assert s["feasible_at_full_resolution"] and s["lift_to_weight"] >= 1.0
        thrust[tolerance] = s["thrust_to_weight"]
        assert s["constraints"]["thrust_to_weight_tolerance"] == tolerance
    assert abs(thrust[THRUST_TO_WEIGHT_TOLERANCE]) <= THRUST_TO_WEIGHT_TOLERANCE
    assert abs(thrust[0.99]) > 3 * THRUST_TO_WEIGHT_TOLERANCE


def test_evaluation_reports_body_drag_and_net_horizontal_force(engine):
    """An evaluation at 4 m/s with a body: summary figures carry D/W and F_h = T/W - D/W."""
    from taichi_flap.drivers.evaluation import flight_figures

    case = load_case(CASES / "hawkmoth_table_4_1_V4.yaml")
    case = replace(case, insect=replace(case.insect, body=model.Body(drag_area=50e-6)),
                   resolution=model.Resolution(8, 48))
    on = engine.evaluate(case.parameters[None, :], case.insect, case.flight, case.options, case.resolution,
                         histories=True)
    figures = flight_figures(case, on, on)
    drag = body_drag_to_weight(case.insect, case.flight)
    assert figures["body_drag_to_weight"] == pytest.approx(drag, rel=1e-12) and drag > 0
    assert figures["specific_excess_force_horizontal"] == pytest.approx(float(on["thrust_to_weight"][0]) - drag,
                                                                        rel=1e-12)
