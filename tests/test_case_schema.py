"""The case schema is generated from the declarations (taichi_flap.model.parameters, taichi_flap.model.options)
and the dataclass defaults: every parameter key is accepted within its declared range and refused
outside it, every option value is accepted and a wrong one refused naming the allowed values, and a
key left out takes its dataclass's default (case units converted by the declared factor)."""
import copy
import dataclasses
import math

import pytest
import yaml

from taichi_flap.model import flight
from taichi_flap import model
from taichi_flap.optimise import pso
from taichi_flap.case import (ENGINE_KEYS, INDUCTION_KEYS, MODEL_KEYS, OPTIMISE_KEYS, RESOLUTION_KEYS,
    WING_KEYS, CaseError, EngineSettings, OptimiseSettings, kinematics_from_mapping, load_case,
    options_from_mapping, parameters_to_case_units)
from taichi_flap.model.options import OPTIONS
from taichi_flap.model.parameters import PARAMETERS
from conftest import CASES

from taichi_flap.case import insects  # noqa: E402

BASE = yaml.safe_load((CASES / "hawkmoth_table_4_1_V3.yaml").read_text())
KINEMATICS = BASE["kinematics"]


def _accepts(p, value):
    params = kinematics_from_mapping("case.yaml", {**KINEMATICS, p.key: value})
    assert params[p.index] == value * p.si_factor
    assert parameters_to_case_units(params)[p.key] == pytest.approx(value, rel=1e-15)


def _refuses(p, value):
    with pytest.raises(CaseError) as err:
        kinematics_from_mapping("case.yaml", {**KINEMATICS, p.key: value})
    message = str(err.value)
    assert f"key 'kinematics.{p.key}'" in message and p.check(value)[1] in message, message
    return message


def _inside_and_outside(p):
    """(values inside the declared range, values outside it), boundaries included."""
    if p.choices:
        return list(p.choices), [min(p.choices) - 1, max(p.choices) + 1]
    upper = p.upper if math.isfinite(p.upper) else p.lower + 10.0
    inside, outside = [0.5 * (p.lower + upper)], []
    (outside if p.lower_open else inside).append(p.lower)
    outside.append(p.lower - 1.0)
    if math.isfinite(p.upper):
        (outside if p.upper_open else inside).append(p.upper)
        outside.append(p.upper + 1.0)
    return inside, outside


@pytest.mark.parametrize("p", PARAMETERS, ids=[p.key for p in PARAMETERS])
def test_every_parameter_key_has_its_declared_range(p):
    inside, outside = _inside_and_outside(p)
    for value in inside:
        _accepts(p, value)
    for value in outside:
        message = _refuses(p, value)
        if p.choices:
            assert "one of " + ", ".join(map(repr, p.choices)) in message
        elif math.isfinite(p.upper):
            assert f"{p.lower:g}, {p.upper:g}" in message
        else:
            assert f"{p.lower:g}" in message


TABLE = {"alpha_deg": [0, 45, 90], "lift": [0.0, 1.5, 0.0], "drag": [0.1, 1.6, 3.1]}
NEEDS = {("coefficients", "table"): {"coefficient_table": TABLE}}  # values that come with their data


@pytest.mark.parametrize("option", OPTIONS, ids=[o.name for o in OPTIONS])
def test_every_option_value_is_accepted_and_a_wrong_one_refused(option):
    for value in option.values:
        given = {option.name: value, **NEEDS.get((option.name, value), {})}
        assert getattr(options_from_mapping("case.yaml", given), option.name) == value
    assert getattr(options_from_mapping("case.yaml", {}), option.name) == option.default
    wrong = "sideways" if option.kind == "bool" else ("sideways" if option.kind == "str" else 2)
    with pytest.raises(CaseError) as err:
        options_from_mapping("case.yaml", {option.name: wrong})
    message = str(err.value)
    assert f"key 'model.{option.name}'" in message
    if option.kind == "bool":
        assert "must be true or false" in message
    else:
        assert "one of " + ", ".join(repr(v) for v in option.values) in message, message
    assert set(MODEL_KEYS) == {o.name for o in OPTIONS}


def _field_defaults(cls):
    return {f.name: f.default for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}


@pytest.mark.parametrize("keys, cls, not_keys", [
    (WING_KEYS, model.Wing, {"chord_table_span", "chord_table_chord"}),  # both: the key chord_table
    (INDUCTION_KEYS, model.InductionSettings, set()),
    (RESOLUTION_KEYS, model.Resolution, set()),
    (ENGINE_KEYS, EngineSettings, set()),
    (OPTIMISE_KEYS, OptimiseSettings, {"fixed", "bounds"}),  # both: the key parameters
])
def test_section_keys_are_the_dataclass_fields_with_their_defaults(keys, cls, not_keys):
    """A field added to one of these dataclasses gets its case key (or is listed here as not one),
    and each key's default is the field's, in case units."""
    fields = {k.field for k in keys.values()}
    assert fields - {"chord_table", "parameters"} == {f.name for f in dataclasses.fields(cls)} - not_keys
    for name, default in _field_defaults(cls).items():
        if name in not_keys:
            continue
        key = next(k for k in keys.values() if k.field == name)
        assert key.default == (default / key.si_factor if isinstance(default, float) else default), name


def test_defaults_in_case_units_and_sources():
    assert WING_KEYS["thickness_mm"].default == pytest.approx(0.1)  # model.Wing.thickness = 1e-4 m
    assert OptimiseSettings.__dataclass_fields__["seed"].default == pso.DEFAULT_SEED == OPTIMISE_KEYS["seed"].default
    assert OPTIMISE_KEYS["available_power_W_per_kg"].default == flight.AVAILABLE_POWER_W_PER_KG
    assert OPTIMISE_KEYS["max_iterations"].default == pso.DEFAULT_MAX_ITERATIONS


def test_a_case_without_optional_keys_takes_the_dataclass_defaults(tmp_path):
    data = copy.deepcopy(BASE)
    data["insect"] = insects.resolve(data["insect"])[0]  # the library insect as a full section
    data["insect"]["wing"] = {k: data["insect"]["wing"][k] for k in ("span_mm", "mean_chord_mm", "mass_mg")}
    for key in ("model", "resolution", "engine", "flight"):
        data.pop(key, None)
    path = tmp_path / "minimal.yaml"
    path.write_text(yaml.safe_dump(data))
    case = load_case(path)
    wing = model.Wing(span=data["insect"]["wing"]["span_mm"] * 1e-3,
                      mean_chord=data["insect"]["wing"]["mean_chord_mm"] * 1e-3,
                      mass=data["insect"]["wing"]["mass_mg"] * 1e-6)
    assert case.insect.wing == wing
    assert case.options == model.ModelOptions()
    assert case.resolution == model.Resolution()
    assert case.engine == EngineSettings()
    assert case.flight == model.FlightCondition()


@pytest.mark.parametrize("table, message", [
    (None, "give it exactly when coefficients is 'table'"),
    ({"alpha_deg": [0, 90], "lift": [0, 1]}, "lists 'alpha_deg'"),
    ({"alpha_deg": [0, 45], "lift": [0, 1], "drag": [0, 1]}, "increase strictly from 0 to 90"),
    ({"alpha_deg": [0, 50, 40, 90], "lift": [0, 1, 1, 0], "drag": [0, 1, 1, 2]}, "increase strictly"),
    ({"alpha_deg": [0, 90], "lift": [0, 1, 2], "drag": [0, 1]}, "one length"),
    ({"alpha_deg": [0, 90], "lift": ["x", 1], "drag": [0, 1]}, "must be a number"),
])
def test_coefficient_table_errors_name_the_key(table, message):
    given = {"coefficients": "table"} if table is None else {"coefficients": "table", "coefficient_table": table}
    with pytest.raises(CaseError, match=message) as err:
        options_from_mapping("case.yaml", given)
    assert "model.coefficient_table" in str(err.value)
    with pytest.raises(CaseError, match="exactly when"):
        options_from_mapping("case.yaml", {"coefficient_table": TABLE})
    table = options_from_mapping("case.yaml", {"coefficients": "table", "coefficient_table": TABLE}).coefficient_table
    assert table.alpha_deg == (0.0, 45.0, 90.0) and table.drag == (0.1, 1.6, 3.1)
