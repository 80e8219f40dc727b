"""The Taichi engine against the independent NumPy reference (docs/MODEL.md is their contract).

Tolerance 1e-9 relative (issue: "agree to round-off on small grids"): both compute in float64 with
the same formulas in a different order, so they differ by ~1e-15 per operation; 1e-9 leaves room
for the error growth through the induction iteration while still failing on any formula change.
An absolute floor of 1e-12 covers outputs that are zero by symmetry (thrust in hover).
"""
from dataclasses import replace

import numpy as np
import pytest

from taichi_flap import model, reference
from conftest import HAWKMOTH, random_kinematics, table_4_1

RTOL = 1e-9
ATOL = 1e-12
GRID = model.Resolution(span_elements=12, time_steps=64)
KEYS = reference.OUTPUT_KEYS


def assert_agree(a, b, keys=KEYS, where=""):
    for k in keys:
        x, y = np.asarray(a[k], float), np.asarray(b[k], float)
        assert x.shape == y.shape, (k, x.shape, y.shape)
        assert np.all(np.isfinite(x)), f"{where}: engine {k} not finite"
        bad = np.abs(x - y) > RTOL * np.maximum(np.abs(x), np.abs(y)) + ATOL
        assert not bad.any(), f"{where}: {k}: engine {x[bad]} vs reference {y[bad]}"


VARIANTS = {
    "defaults": {},
    "no_induction": {"induced_flow": False},
    "no_tip_loss": {"tip_loss": False},
    "printed_frames": {"frame_order": "printed"},
    "printed_alpha": {"angle_of_attack": "printed"},
    "plus_y": {"flight_direction": "+y"},
    "rigid_body_power": {"power_pairing": "rigid_body"},
    "positive_part": {"negative_power": "positive_part"},
    "dalembert": {"wing_inertia": "dalembert"},
    "pitch_sign": {"pitch_phase_sign": -1},
    "analytic": {"derivatives": "analytic"},
    "analytic_rigid_printed": {"derivatives": "analytic", "power_pairing": "rigid_body", "frame_order": "printed"},
}


@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize("speed", [0.0, 4.0])
def test_random_kinematics_agree(engine, variant, speed):
    rng = np.random.default_rng(1234 + int(speed))
    params = random_kinematics(rng, 6, forward=speed > 0)
    opts = model.ModelOptions(**VARIANTS[variant])
    flight = model.FlightCondition(speed=speed)
    ours = engine.evaluate(params, HAWKMOTH, flight, opts, GRID)
    ref = reference.evaluate(params, HAWKMOTH, flight, opts, GRID)
    assert_agree(ours, ref, where=f"{variant} V={speed}")


@pytest.mark.parametrize("shape,scaling", [("hawkmoth_real", "mean_chord"), ("hawkmoth_real", "span"),
                                           ("table", "mean_chord"), ("table", "span")])
def test_wing_shapes_agree(engine, shape, scaling):
    wing = replace(HAWKMOTH.wing, shape=shape, real_wing_scaling=scaling,
                   chord_table_span=(0.0, 0.3, 0.7, 1.0), chord_table_chord=(0.2, 0.45, 0.35, 0.0))
    insect = replace(HAWKMOTH, wing=wing)
    params = np.stack([table_4_1(0), table_4_1(4)])
    for speed in (0.0, 4.0):
        flight = model.FlightCondition(speed=speed)
        ours = engine.evaluate(params, insect, flight, model.ModelOptions(), GRID)
        ref = reference.evaluate(params, insect, flight, model.ModelOptions(), GRID)
        assert_agree(ours, ref, where=f"{shape}/{scaling} V={speed}")


def test_histories_agree(engine):
    params = table_4_1(5)[None, :]
    flight = model.FlightCondition(speed=5.0)
    opts = model.ModelOptions()
    ours = engine.evaluate(params, HAWKMOTH, flight, opts, GRID, histories=True)
    ref = reference.evaluate(params, HAWKMOTH, flight, opts, GRID, histories=True)
    assert_agree(ours, ref, keys=reference.HISTORY_KEYS, where="histories")


def test_table_4_1_cases_agree_at_moderate_grid(engine):
    """The four Table 4-1 parameter sets on a 40 x 400 grid, induced flow on."""
    grid = model.Resolution(40, 400)
    for speed in (0, 3, 4, 5):
        params = table_4_1(speed)[None, :]
        flight = model.FlightCondition(speed=float(speed))
        ours = engine.evaluate(params, HAWKMOTH, flight, model.ModelOptions(), grid)
        ref = reference.evaluate(params, HAWKMOTH, flight, model.ModelOptions(), grid)
        assert_agree(ours, ref, where=f"Table 4-1 V={speed}")


def test_batch_rows_are_independent(engine):
    """A parameter set gives the same numbers alone or inside a batch (no cross-talk between particles)."""
    rng = np.random.default_rng(7)
    params = random_kinematics(rng, 5)
    flight = model.FlightCondition()
    batch = engine.evaluate(params, HAWKMOTH, flight, model.ModelOptions(), GRID)
    for i in (0, 3):
        alone = engine.evaluate(params[i:i + 1], HAWKMOTH, flight, model.ModelOptions(), GRID)
        for k in KEYS:
            assert alone[k][0] == batch[k][i], k


@pytest.mark.parametrize("coupling", [True, False])
@pytest.mark.parametrize("speed", [0.0, 1.5])
def test_tandem_wings_agree(engine, coupling, speed):
    """Dragonfly fore- and hindwing in one launch (3.2.2): totals, per-pair figures and histories."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics

    rng = np.random.default_rng(99 + int(coupling))
    params = random_dragonfly_kinematics(rng, 5)
    opts = model.ModelOptions(slipstream_coupling=coupling)
    flight = model.FlightCondition(speed=speed)
    ours = engine.evaluate(params, DRAGONFLY, flight, opts, GRID, histories=True)
    ref = reference.evaluate(params, DRAGONFLY, flight, opts, GRID, histories=True)
    assert_agree(ours, ref, keys=KEYS + reference.PAIR_OUTPUT_KEYS, where=f"tandem coupling={coupling}")
    hist = reference.HISTORY_KEYS + reference.PAIR_HISTORY_KEYS
    assert_agree({k: ours[k][:1] for k in hist}, {k: ref[k][:1] for k in hist}, keys=hist, where="tandem histories")


def test_dragonfly_real_wings_agree(engine):
    """Eq. 3-3 real wings of both pairs (Table 3-3) against the reference."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics

    insect = replace(DRAGONFLY, wing=replace(DRAGONFLY.wing, shape="dragonfly_forewing_real"),
                     hindwing=replace(DRAGONFLY.hindwing, shape="dragonfly_hindwing_real"))
    assert model.wing_area(insect.wing) == pytest.approx(27.85e-3 * 5.88e-3)  # equal area (4.2.4)
    params = random_dragonfly_kinematics(np.random.default_rng(5), 4)
    for speed in (0.0, 1.5):
        flight = model.FlightCondition(speed=speed)
        ours = engine.evaluate(params, insect, flight, model.ModelOptions(), GRID)
        ref = reference.evaluate(params, insect, flight, model.ModelOptions(), GRID)
        assert_agree(ours, ref, keys=KEYS + reference.PAIR_OUTPUT_KEYS, where=f"dragonfly real V={speed}")


@pytest.mark.parametrize("n_span", [1, 3, 5, 13])
def test_span_counts_that_do_not_fill_the_lanes(engine, n_span):
    """The induction solve takes bemt.LANES elements at a time; a last, partly filled block (and a
    wing of fewer elements than lanes) must give the reference's numbers, single and tandem."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics
    from taichi_flap.kernels import bemt

    assert n_span % bemt.LANES != 0  # the cases this test exists for
    grid = model.Resolution(span_elements=n_span, time_steps=48)
    rng = np.random.default_rng(n_span)
    flight = model.FlightCondition(speed=1.0)
    single = random_kinematics(rng, 4)
    assert_agree(engine.evaluate(single, HAWKMOTH, flight, model.ModelOptions(), grid),
                 reference.evaluate(single, HAWKMOTH, flight, model.ModelOptions(), grid), where=f"n_span={n_span}")
    tandem = random_dragonfly_kinematics(rng, 3)
    assert_agree(engine.evaluate(tandem, DRAGONFLY, flight, model.ModelOptions(), grid),
                 reference.evaluate(tandem, DRAGONFLY, flight, model.ModelOptions(), grid),
                 keys=KEYS + reference.PAIR_OUTPUT_KEYS, where=f"tandem n_span={n_span}")


def test_plain_reference_gives_the_same_numbers():
    """The bench's second baseline (no early exit: every sweep on all element-steps, a mask keeps
    the stopped ones) must be the same model: identical numbers, only more work. Exact equality,
    because each element-step sees the same operations in the same order."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics

    rng = np.random.default_rng(3)
    flight = model.FlightCondition(speed=0.0)
    for insect, params in ((HAWKMOTH, random_kinematics(rng, 3)), (DRAGONFLY, random_dragonfly_kinematics(rng, 2))):
        compacted = reference.evaluate(params, insect, flight, model.ModelOptions(), GRID)
        plain = reference.evaluate(params, insect, flight, model.ModelOptions(), GRID, early_exit=False)
        assert np.mean(compacted["induction_mean_iterations"]) > 2  # the iteration did run
        for k in KEYS:
            np.testing.assert_array_equal(plain[k], compacted[k], err_msg=k)


def test_tip_loss_shortcuts_are_round_off(engine):
    """Eq. 3-37 in the kernel takes two shortcuts: F = 1 for x > 40 and, for exp(-x) < 0.02, the
    Taylor series of acos instead of acos. Where they apply (x > 3.9) F must equal
    (2/pi) acos(exp(-x)) to 4e-16 absolute (a few ulp of F <= 1; the series' truncation error is
    below 2e-17). Below, the kernel calls acos like NumPy; there 1-ulp differences in x and exp(-x)
    grow by 1/sqrt(2x) near x = 0 (acos at 1), so the check is 1e-13 relative."""
    import taichi as ti
    from taichi_flap.kernels import bemt

    @ti.kernel
    def tip_loss_of(r_hat: ti.types.ndarray(), sin_psi: ti.types.ndarray(), out: ti.types.ndarray()):
        for j in range(out.shape[0]):
            s = sin_psi[j]
            out[j] = bemt.tip_loss(r_hat[j], s, ti.sqrt(1.0 - s * s), 2.0)

    rng = np.random.default_rng(37)
    r_hat = rng.uniform(0.05, 0.999, 4000)
    sin_psi = rng.uniform(1e-4, 1.0, 4000)
    x = (1.0 - r_hat) * np.sqrt(1.0 - sin_psi**2 + r_hat**2 * sin_psi**2) / (r_hat * sin_psi)
    keep = (x > 1e-3) & (x < 45.0)
    r_hat, sin_psi, x = r_hat[keep], sin_psi[keep], x[keep]
    assert (x < 3.9).sum() > 100 and ((x > 3.9) & (x < 40)).sum() > 100 and (x > 40).sum() > 10
    out = np.zeros_like(x)
    tip_loss_of(r_hat, sin_psi, out)
    exact = 2.0 / np.pi * np.arccos(np.exp(-x))
    short = x > 3.9
    np.testing.assert_allclose(out[short], exact[short], rtol=0, atol=4e-16)
    np.testing.assert_allclose(out[~short], exact[~short], rtol=1e-13, atol=0)
