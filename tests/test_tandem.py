"""Tandem wings (3.2.2): the slipstream coupling of Eq. 3-44 (thesis) and Eq. M-8 (momentum, docs/MODEL.md
6b), and regression pins of the dragonfly."""
from dataclasses import replace

import numpy as np
import pytest

from taichi_flap import model
from conftest import DEG, DRAGONFLY

GRID = model.Resolution(24, 240)


def dragonfly_kinematics():
    """Fixed, flying kinematics (fore / hind, Table 3-8 ranges): both pairs at 35 Hz."""
    fore = [35.0, 20.0, 45.0, 5.0, 45.0, 0.0, 10.0, 60.0, 0.0, 0.0, 90.0, 0.5, 1, 2.0]
    hind = [35.0, 20.0, 45.0, 5.0, 45.0, 0.0, -10.0, 60.0, 30.0, 0.0, 120.0, 0.5, 1, 2.0]
    x = np.array(fore + hind, float)
    for w in (0, 14):
        x[w + 1:w + 11] *= DEG
    return x[None, :]


def test_without_forewing_induction_the_hindwing_sees_the_uncoupled_velocity(engine):
    """a_f = 0 everywhere (induction off): the coupling factor (1 + a_f) is exactly 1."""
    opts = model.ModelOptions(induced_flow="off")
    on = engine.evaluate(dragonfly_kinematics(), DRAGONFLY, model.FlightCondition(1.5), opts, GRID)
    off = engine.evaluate(dragonfly_kinematics(), DRAGONFLY, model.FlightCondition(1.5),
                          model.ModelOptions(induced_flow="off", slipstream_coupling=False), GRID)
    for key in ("lift_to_weight_by_pair", "thrust_to_weight_by_pair", "power_aero_per_kg_by_pair"):
        assert np.array_equal(on[key], off[key])


def test_coupling_changes_the_hindwing_inflow_angle_as_eq_3_44_says(engine):
    """Eq. 3-44: tan psi_h = v_z (1 + a_f)(1 + a_h) / (v_y (1 - a'_h)). Between coupling on and off
    only the factor (1 + a_f) and the hindwing's own induction differ, so at every step
    tan psi_on (1 + a_h,off)(1 - a'_h,on) = tan psi_off (1 + a_f)(1 + a_h,on)(1 - a'_h,off)
    (round-off: 1e-9); the forewing is untouched; and where a_f > 0 the normal inflow grows."""
    x = dragonfly_kinematics()
    flight = model.FlightCondition(1.5)
    thesis = model.ModelOptions(induced_flow="thesis")
    on = engine.evaluate(x, DRAGONFLY, flight, thesis, GRID, histories=True)
    off = engine.evaluate(x, DRAGONFLY, flight, replace(thesis, slipstream_coupling=False), GRID, histories=True)
    psi_on, psi_off = on["inflow_angle_75_by_pair"][0, :, 1], off["inflow_angle_75_by_pair"][0, :, 1]
    a_f = on["axial_induction_75_by_pair"][0, :, 0]
    a_on, a_off = on["axial_induction_75_by_pair"][0, :, 1], off["axial_induction_75_by_pair"][0, :, 1]
    ap_on, ap_off = on["tangential_induction_75_by_pair"][0, :, 1], off["tangential_induction_75_by_pair"][0, :, 1]
    lhs = np.tan(psi_on) * (1 + a_off) * (1 - ap_on)
    rhs = np.tan(psi_off) * (1 + a_f) * (1 + a_on) * (1 - ap_off)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-12)
    assert np.any(a_f > 0.05), "the test needs forewing induction to mean anything"
    grows = a_f > 0
    assert np.all(np.abs(lhs[grows]) >= np.abs(np.tan(psi_off[grows]) * (1 + a_on[grows]) * (1 - ap_off[grows])) - 1e-12)
    # the forewing does not see the hindwing
    for key in ("alpha_75_by_pair", "axial_induction_75_by_pair", "inflow_angle_75_by_pair"):
        assert np.array_equal(on[key][..., 0], off[key][..., 0])
    assert on["lift_to_weight_by_pair"][0, 0] == off["lift_to_weight_by_pair"][0, 0]
    assert on["lift_to_weight_by_pair"][0, 1] != off["lift_to_weight_by_pair"][0, 1]


@pytest.mark.parametrize("induced_flow", ["thesis", "momentum"])
def test_dragonfly_regression(engine, induced_flow):
    """Our own numbers for fixed dragonfly kinematics at 24 x 240 (rel 1e-6, see test_validation)."""
    # the thesis's induction with the thesis's coefficients (the reading its cases name); momentum: the defaults
    options = model.ModelOptions(induced_flow=induced_flow, **({"coefficients": "thesis"} if induced_flow == "thesis" else {}))
    res = engine.evaluate(dragonfly_kinematics(), DRAGONFLY, model.FlightCondition(1.5), options, GRID)
    got = (res["lift_to_weight"][0], res["thrust_to_weight"][0], res["power_total_per_kg"][0],
           res["lift_to_weight_by_pair"][0, 1])
    assert got == pytest.approx(PINNED[induced_flow], rel=1e-6)


PINNED = {  # L/W, T/W, P/W, hindwing L/W; re-pinned for the derived rotational term (issue 20, rotational_force:
    # thin_airfoil; with the printed Eq. 3-17: thesis 0.6106282957, 0.1450130257, 34.79730071, 0.2882656384,
    # momentum 1.098491087, 0.331271247, 42.32101909, 0.5647307573)
    # P/W re-pinned for power_quadrature interpolant (issue 19's ninth round; with the trapezoid: thesis
    # 30.6050959, momentum 44.12957545)
    "thesis": (0.7580137433, -0.04597478483, 30.60039224, 0.4088561415),
    # the package defaults (docs/MODEL.md 6b, 8b); with the thesis forms (before robofly_deinduced became the
    # default): 1.136535633, 0.1286756291, 37.2306225, 0.5805416175; with Eq. M-9 unsmoothed (s = 0, before
    # issue 19's eighth round): 1.214933032, -0.1289853268, 44.18160009, 0.574394318
    "momentum": (1.197947476, -0.13563038, 44.12403412, 0.5701931413),
}


def test_momentum_hindwing_in_the_forewing_wake(engine):
    """Eq. M-8: the forewing's induced velocity v_f reaches the hindwing as m v_f, in its velocity and
    in its momentum flux (a climbing disc), so the hindwing needs less induced velocity of its own
    the larger m (0 without coupling, 1 at the disc, 2 in the developed wake), while the forewing,
    which does not see the hindwing, is untouched (bit for bit)."""
    x = dragonfly_kinematics()
    flight = model.FlightCondition(0.0)
    runs = {}
    for label, opts in (("none", model.ModelOptions(slipstream_coupling=False)), ("disc", model.ModelOptions()),
                        ("developed", model.ModelOptions(momentum=model.MomentumSettings(wake_factor=2.0)))):
        runs[label] = engine.evaluate(x, DRAGONFLY, flight, opts, GRID, histories=True)
    fore = [r["induced_velocity_span_by_pair"][0, :, 0] for r in runs.values()]
    assert all(np.array_equal(fore[0], f) for f in fore[1:])
    assert np.mean(fore[0]) > 0.1  # the forewing pushes air down
    hind = [float(np.mean(r["induced_velocity_by_pair"][0, 1])) for r in runs.values()]
    assert hind[0] > hind[1] > hind[2]
    assert all(r["induction_not_converged_fraction"][0] == 0 for r in runs.values())
