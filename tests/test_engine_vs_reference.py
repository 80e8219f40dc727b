"""The Taichi engine against the independent NumPy reference (docs/MODEL.md is their contract).

Tolerance 1e-9 relative (issue: "agree to round-off on small grids"): both compute in float64 with
the same formulas in a different order, so they differ by ~1e-15 per operation; 1e-9 leaves room
for the error growth through the induction iteration while still failing on any formula change.
An absolute floor of 1e-12 covers outputs that are zero by symmetry (thrust in hover).
The momentum model's iteration counts may differ by one step on an annulus (ITERATION_SLACK).
"""
from dataclasses import replace

import numpy as np
import pytest

from taichi_flap import model
from taichi_flap.model import options
from taichi_flap.engine import reference
from conftest import HAWKMOTH, random_kinematics, table_4_1

RTOL = 1e-9
ATOL = 1e-12
GRID = model.Resolution(span_elements=12, time_steps=64)
KEYS = reference.OUTPUT_KEYS
# The momentum solve (docs/MODEL.md 6b) stops when its bracket is narrower than the tolerance; the
# engine's and the reference's round-off (1e-16) can put that moment one Illinois step apart on an
# annulus, when the width after a step lands within round-off of the tolerance. Both have then
# converged (the values agree to RTOL); the counters may differ by one step (max) or 1 / n_annuli
# (mean). The thesis's counters agree exactly.
ITERATION_KEYS = ("induction_mean_iterations", "induction_max_iterations")
ITERATION_SLACK = 1.0
NAN_KEYS = ("induced_power_factor",)  # NaN where the thrust along t̂ is not positive, in both


def assert_agree(a, b, keys=KEYS, where=""):
    for k in keys:
        x, y = np.asarray(a[k], float), np.asarray(b[k], float)
        assert x.shape == y.shape, (k, x.shape, y.shape)
        if k in NAN_KEYS:
            assert (np.isnan(x) == np.isnan(y)).all(), f"{where}: {k}: engine {x} vs reference {y}"
            x, y = np.nan_to_num(x), np.nan_to_num(y)
        assert np.all(np.isfinite(x)), f"{where}: engine {k} not finite"
        # the engine reports no thesis sweeps when the momentum model ran
        if k in ITERATION_KEYS and np.all(np.asarray(a.get("induction_sweeps_per_element_step", 1.0)) == 0):
            assert np.all(np.abs(x - y) <= ITERATION_SLACK), f"{where}: {k}: engine {x} vs reference {y}"
            continue
        bad = np.abs(x - y) > RTOL * np.maximum(np.abs(x), np.abs(y)) + ATOL
        assert not bad.any(), f"{where}: {k}: engine {x[bad]} vs reference {y[bad]}"


# --- every option value against the reference, generated from the options table -------------------
# Each non-default value of each option (options.non_default_variants()), a few non-default induction
# settings (3.2.3) and the combinations the thesis-table cases use, on three cases: hawk moth hover
# and forward flight, dragonfly (two pairs) in slow forward flight. For each: engine and reference
# agree to RTOL (the same tolerance as every comparison here, for the reason in the module
# docstring), and the variant moves at least one cycle mean by more than DIFFERS relative against
# the defaults. DIFFERS = 1000 x RTOL: an option the engine ignored would then break the agreement,
# so the two asserts together show that the engine reads the option as the reference does.
VARIANT_GRID = model.Resolution(span_elements=8, time_steps=60)
DIFFERS = 1e-6
DEFAULTS = model.ModelOptions()
INDUCTION_VARIANTS = {  # non-default settings of the thesis's fixed-point solve (3.2.3); each moves the results
    "max_iterations=3": model.InductionSettings(max_iterations=3),  # most element-steps stop unconverged
    "tolerance=1e-6": model.InductionSettings(tolerance=1e-6),
    "limit=0.2": model.InductionSettings(limit=0.2),  # the limiter acts on many element-steps
    "initial=0.2": model.InductionSettings(initial=0.2),
}
MOMENTUM_VARIANTS = {  # non-default settings of the momentum solve (docs/MODEL.md 6b)
    "max_iterations=3": model.MomentumSettings(max_iterations=3),  # annuli stop unconverged, reported so
    "tolerance=1e-3": model.MomentumSettings(tolerance=1e-3),
    "wake_factor=2": model.MomentumSettings(wake_factor=2.0),  # the hindwing in the developed wake
}
COMBINATIONS = {
    # the readings of every thesis-table case (cases/hawkmoth_table_4_1_V*.yaml, hawkmoth_hover_sun_du.yaml)
    "thesis_tables": {"induced_flow": "thesis", "power_pairing": "thesis", "wing_inertia": "eq_3_15",
                      "rotational_force": "thesis_printed", "power_quadrature": "trapezoid"},
    "analytic_thesis_printed": {"derivatives": "analytic", "power_pairing": "thesis", "frame_order": "printed"},
    # the positive part by the trapezoid (each alone is a variant of the defaults' |P| by the interpolant)
    "positive_part_trapezoid": {"negative_power": "positive_part", "power_quadrature": "trapezoid"},
}
# option values that come with their data: the coefficient table is the Dickinson et al. 1999 fit
# sampled every 10 degrees (as a user would type a table of measured coefficients)
_TABLE_ALPHA = tuple(float(a) for a in range(0, 91, 10))
NEEDS = {("coefficients", "table"): {"coefficient_table": model.CoefficientTable(
    alpha_deg=_TABLE_ALPHA,
    lift=tuple(0.225 + 1.58 * np.sin(np.radians(2.13 * a - 7.20)) for a in _TABLE_ALPHA),
    drag=tuple(1.92 - 1.55 * np.cos(np.radians(2.04 * a - 9.82)) for a in _TABLE_ALPHA))}}
OPTION_VARIANTS = (
    [pytest.param({name: value, **NEEDS.get((name, value), {})}, id=f"{name}={value}")
     for name, value in options.non_default_variants()]
    + [pytest.param({"induced_flow": "thesis", "induction": settings}, id=f"induction.{label}")
       for label, settings in INDUCTION_VARIANTS.items()]
    + [pytest.param({"momentum": settings}, id=f"momentum.{label}") for label, settings in MOMENTUM_VARIANTS.items()]
    + [pytest.param(combination, id=label) for label, combination in COMBINATIONS.items()]
)
FORCE_KEYS = ("lift_to_weight", "thrust_to_weight", "power_aero_per_kg", "power_inertial_per_kg",
              "mean_lift_coefficient", "mean_drag_coefficient")
ONE_PAIR_ONLY = {"slipstream_coupling"}  # acts on a hindwing only: no effect on one pair, by construction
ONE_PAIR_ONLY_SETTINGS = {"wake_factor=2"}  # likewise


def variant_cases():
    """(label, insect, params, flight): hawk moth hover and V = 4 m/s, dragonfly at 1.5 m/s."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics

    return [
        ("hawkmoth V=0", HAWKMOTH, random_kinematics(np.random.default_rng(10), 5), model.FlightCondition(0.0)),
        ("hawkmoth V=4", HAWKMOTH, random_kinematics(np.random.default_rng(11), 5, forward=True),
         model.FlightCondition(4.0)),
        ("dragonfly V=1.5", DRAGONFLY, random_dragonfly_kinematics(np.random.default_rng(12), 4),
         model.FlightCondition(1.5)),
    ]


def differs(a, b, keys=FORCE_KEYS):
    """True when some cycle mean moves by more than DIFFERS relative (ATOL absolute floor)."""
    return any(np.any(np.abs(a[k] - b[k]) > DIFFERS * np.maximum(np.abs(a[k]), np.abs(b[k])) + ATOL) for k in keys)


def test_variants_cover_every_option_value():
    """The generated variants and the defaults hold every value of every option in options.OPTIONS,
    every option is a field of model.ModelOptions (and vice versa, besides the induction settings),
    and no variant is the default (two "variants" once were)."""
    fields = set(model.ModelOptions.__dataclass_fields__) - {"induction", "momentum", "coefficient_table"}
    assert fields == {o.name for o in options.OPTIONS}
    covered = {(name, value) for name, value in options.non_default_variants()}
    for o in options.OPTIONS:
        assert getattr(DEFAULTS, o.name) == o.default, o.name
        assert covered | {(o.name, o.default)} >= {(o.name, v) for v in o.values}, o.name
    for param in OPTION_VARIANTS:
        (change,) = param.values
        assert model.ModelOptions(**change) != DEFAULTS, param.id


def test_defaults_agree_on_the_variant_cases(engine):
    keys = KEYS + reference.PAIR_OUTPUT_KEYS
    for label, insect, params, flight in variant_cases():
        assert_agree(engine.evaluate(params, insect, flight, DEFAULTS, VARIANT_GRID),
                     reference.evaluate(params, insect, flight, DEFAULTS, VARIANT_GRID), keys=keys, where=label)


@pytest.mark.parametrize("change", OPTION_VARIANTS)
def test_option_variant_agrees_and_differs(engine, change):
    opts = model.ModelOptions(**change)
    keys = KEYS + reference.PAIR_OUTPUT_KEYS
    history_keys = reference.HISTORY_KEYS + reference.PAIR_HISTORY_KEYS
    for label, insect, params, flight in variant_cases():
        where = f"{change} {label}"
        ours = engine.evaluate(params, insect, flight, opts, VARIANT_GRID, histories=True)
        ref = reference.evaluate(params, insect, flight, opts, VARIANT_GRID, histories=True)
        assert_agree(ours, ref, keys=keys, where=where)
        # the engine records the histories of the first parameter set
        assert_agree({k: ours[k][:1] for k in history_keys}, {k: ref[k][:1] for k in history_keys},
                     keys=history_keys, where=where + " histories")
        ref_defaults = reference.evaluate(params, insect, flight, DEFAULTS, VARIANT_GRID)
        one_pair_only = set(change) <= ONE_PAIR_ONLY or (
            "momentum" in change and change["momentum"] == MOMENTUM_VARIANTS["wake_factor=2"])
        if len(insect.pairs) == 1 and one_pair_only:
            for k in KEYS:  # nothing for the option to act on: the very same numbers
                np.testing.assert_array_equal(ref[k], ref_defaults[k], err_msg=f"{where}: {k}")
        else:
            assert differs(ref, ref_defaults), f"{where}: the variant gives the defaults' numbers"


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


@pytest.mark.parametrize("readings", ["defaults", "thesis_tables"])
def test_table_4_1_cases_agree_at_moderate_grid(engine, readings):
    """The four Table 4-1 parameter sets on a 40 x 400 grid, induced flow on, with the default
    readings and with those of the thesis-table cases (power_pairing thesis, wing_inertia eq_3_15)."""
    grid = model.Resolution(40, 400)
    opts = model.ModelOptions(**COMBINATIONS.get(readings, {}))
    for speed in (0, 3, 4, 5):
        params = table_4_1(speed)[None, :]
        flight = model.FlightCondition(speed=float(speed))
        ours = engine.evaluate(params, HAWKMOTH, flight, opts, grid)
        ref = reference.evaluate(params, HAWKMOTH, flight, opts, grid)
        assert_agree(ours, ref, where=f"Table 4-1 V={speed} {readings}")


def test_batch_rows_are_independent(engine):
    """A parameter set gives the same numbers alone or inside a batch (no cross-talk between particles)."""
    rng = np.random.default_rng(7)
    params = random_kinematics(rng, 5)
    flight = model.FlightCondition()
    batch = engine.evaluate(params, HAWKMOTH, flight, model.ModelOptions(), GRID)
    for i in (0, 3):
        alone = engine.evaluate(params[i:i + 1], HAWKMOTH, flight, model.ModelOptions(), GRID)
        for k in KEYS:
            np.testing.assert_array_equal(alone[k][0], batch[k][i], err_msg=k)  # NaN k equals NaN


@pytest.mark.parametrize("induced_flow", ["momentum", "thesis"])
@pytest.mark.parametrize("coupling", [True, False])
@pytest.mark.parametrize("speed", [0.0, 1.5])
def test_tandem_wings_agree(engine, coupling, speed, induced_flow):
    """Dragonfly fore- and hindwing in one launch (3.2.2): totals, per-pair figures and histories."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics

    rng = np.random.default_rng(99 + int(coupling))
    params = random_dragonfly_kinematics(rng, 5)
    opts = model.ModelOptions(slipstream_coupling=coupling, induced_flow=induced_flow)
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


@pytest.mark.parametrize("induced_flow", ["momentum", "thesis"])
@pytest.mark.parametrize("n_span", [1, 3, 5, 13])
def test_span_counts_that_do_not_fill_the_lanes(engine, n_span, induced_flow):
    """The induction solve takes bemt.LANES elements at a time; a last, partly filled block (and a
    wing of fewer elements than lanes) must give the reference's numbers, single and tandem."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics
    from taichi_flap.kernels import bemt

    assert n_span % bemt.LANES != 0  # the cases this test exists for
    grid = model.Resolution(span_elements=n_span, time_steps=48)
    rng = np.random.default_rng(n_span)
    flight = model.FlightCondition(speed=1.0)
    opts = model.ModelOptions(induced_flow=induced_flow)
    single = random_kinematics(rng, 4)
    assert_agree(engine.evaluate(single, HAWKMOTH, flight, opts, grid),
                 reference.evaluate(single, HAWKMOTH, flight, opts, grid), where=f"n_span={n_span}")
    tandem = random_dragonfly_kinematics(rng, 3)
    assert_agree(engine.evaluate(tandem, DRAGONFLY, flight, opts, grid),
                 reference.evaluate(tandem, DRAGONFLY, flight, opts, grid),
                 keys=KEYS + reference.PAIR_OUTPUT_KEYS, where=f"tandem n_span={n_span}")


def test_plain_reference_gives_the_same_numbers():
    """The bench's second baseline (no early exit: every sweep on all element-steps, a mask keeps
    the stopped ones) must be the same model: identical numbers, only more work. Exact equality,
    because each element-step sees the same operations in the same order."""
    from conftest import DRAGONFLY, random_dragonfly_kinematics

    rng = np.random.default_rng(3)
    flight = model.FlightCondition(speed=0.0)
    thesis = model.ModelOptions(induced_flow="thesis")  # early_exit concerns the thesis's iteration only
    for insect, params in ((HAWKMOTH, random_kinematics(rng, 3)), (DRAGONFLY, random_dragonfly_kinematics(rng, 2))):
        compacted = reference.evaluate(params, insect, flight, thesis, GRID)
        plain = reference.evaluate(params, insect, flight, thesis, GRID, early_exit=False)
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


# --- single precision ------------------------------------------------------------------------------
# float32 unit round-off u = 2^-24 = 6.0e-8. The largest amplification in the model is the
# finite-difference second derivative of the angles and of the span vector (Eq. 3-9..3-11 and §5):
# (x[i+1] - 2 x[i] + x[i-1]) / dt^2 loses a factor (n_t / 2 pi)^2 = 91 at n_t = 60, so the inertial
# terms carry ~1e-5 relative error (5.5e-6 measured for P_inertial on Table 4-1). RTOL_F32 = 1e-4
# leaves a factor ~20. L/W, T/W, C_L and C_D are cycle means of forces that swing through several
# weights within the cycle and mostly cancel, so their error is absolute on the scale of the weight
# (1.6e-6 measured); ATOL_F32 = 2e-5 leaves a factor ~10. A formula slip or a misread option
# moves these numbers by a percent or more (the option values above do, on the same grid).
# The induction counters are not compared: in float32 an element-step may stop its fixed-point
# iteration one sweep earlier or later (the stopping test compares changes of 1e-3 relative).
RTOL_F32 = 1e-4
ATOL_F32 = 2e-5
F32_KEYS = FORCE_KEYS + ("power_total_per_kg",)
F32_SCRIPT = """
import json, sys
import numpy as np
from taichi_flap import model
from taichi_flap.engine import Engine
from conftest import HAWKMOTH
job = json.loads(sys.argv[1])
engine = Engine(arch="cpu", precision="f32")
out = {}
for label, run in job.items():
    result = engine.evaluate(np.array(run["params"]), HAWKMOTH, model.FlightCondition(run["speed"]),
                             model.ModelOptions(induced_flow=run["induced_flow"]), model.Resolution(8, 60))
    out[label] = {k: np.asarray(result[k], dtype=float).tolist() for k in run["keys"]}
print("RESULT " + json.dumps(out))
"""


def test_f32_engine_agrees_with_float64_reference():
    """Engine(precision='f32') against the float64 reference, Table 4-1 kinematics, induced flow
    on and off, hover and 4 m/s. ti.init is process-global and this suite runs in float64
    (conftest), so the f32 engine runs in a subprocess."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    params = np.stack([table_4_1(speed) for speed in (0, 3, 4, 5)])
    job = {f"induced_flow={induced} V={speed}": dict(params=params.tolist(), speed=speed, induced_flow=induced,
                                                     keys=list(F32_KEYS))
           for induced in ("momentum", "thesis", "off") for speed in (0.0, 4.0)}
    tests = Path(__file__).resolve().parent
    done = subprocess.run([sys.executable, "-c", F32_SCRIPT, json.dumps(job)], capture_output=True, text=True,
                          cwd=tests, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    (line,) = [ln for ln in done.stdout.splitlines() if ln.startswith("RESULT ")]
    ours = json.loads(line[len("RESULT "):])
    for label, run in job.items():
        opts = model.ModelOptions(induced_flow=run["induced_flow"])
        ref = reference.evaluate(params, HAWKMOTH, model.FlightCondition(run["speed"]), opts, VARIANT_GRID)
        for k in F32_KEYS:
            x, y = np.asarray(ours[label][k]), ref[k]
            bad = np.abs(x - y) > RTOL_F32 * np.abs(y) + ATOL_F32
            assert not bad.any(), f"f32 {label}: {k}: engine {x[bad]} vs reference {y[bad]}"
