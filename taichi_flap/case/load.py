"""Reading a case file: YAML -> a validated `Case` (SI inside)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from . import insects, rules as case_rules, strict_yaml
from .. import model
from .kinematics import kernel_vector, pair_slots
from .schema import (BODY_KEYS, ENGINE_KEYS, FLIGHT_KEYS, INSECT_KEYS, INSECT_SECTIONS, MODES,
    OPTIMISE_KEYS, PAIR_NAMES, RESOLUTION_KEYS, SWEEP_KEYS, TOP_KEYS, WING_KEYS)
from .settings import Case, EngineSettings, OptimiseSettings
from .read import (CaseError, legacy_notices, options_from_mapping, raise_all, section, suggestion,
    wing_from_mapping)


def read_yaml(path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise CaseError(path, None, "file not found" if not path.exists() else "not a regular file")
    try:
        data = strict_yaml.read(path)
    except strict_yaml.StrictYAMLError as exc:
        raise CaseError(path, exc.key, exc.message) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise CaseError(path, None, f"malformed YAML{where}: {problem}") from None
    except UnicodeDecodeError:
        raise CaseError(path, None, "not a UTF-8 text file") from None
    except OSError as exc:
        raise CaseError(path, None, f"cannot be read ({exc.strerror or exc})") from None
    if not isinstance(data, dict):
        raise CaseError(path, None, "the top level must be a mapping of keys (name, insect, kinematics, ...)")
    return data


def load_case(path) -> Case:
    """Read and check a case file; every problem found is reported at once (CaseErrors)."""
    return case_from_mapping(path, read_yaml(path))


def case_from_mapping(path, data: dict) -> Case:
    """The validated case of a mapping read from the case file `path` (see load_case)."""
    errors = []

    def attempt(fn, *args, default=None):
        try:
            return fn(*args)
        except CaseError as err:
            errors.append(err)
            return default

    unknown = sorted(set(map(str, data)) - set(TOP_KEYS))
    errors += [CaseError(path, name, f"unknown key{suggestion(name, TOP_KEYS)}; allowed top-level keys: "
                         + ", ".join(TOP_KEYS)) for name in unknown]
    mode = data.get("mode", "evaluate")
    if mode not in MODES:
        raise_all(errors + [CaseError(path, "mode", f"must be one of {', '.join(MODES)}, got {mode!r}"
                                      + suggestion(str(mode), MODES))])
    attempt(case_rules.check_mapping, path, data, mode)  # sections the mode does not use, ...
    needed = ("insect", "kinematics") if mode == "evaluate" else ("insect", "optimise")
    errors += [CaseError(path, key, f"missing (required for mode '{mode}')") for key in needed if key not in data]
    name = data.get("name", Path(path).stem)
    if not isinstance(name, str) or not name:
        errors.append(CaseError(path, "name", "must be a non-empty string"))
    insect, notices = attempt(insect_and_notices, path, data.get("insect"), default=(None, []))
    n_pairs = len(insect.pairs) if insect is not None else _declared_pairs(data.get("insect"))
    flight = attempt(lambda: model.FlightCondition(**section(path, data.get("flight"), "flight", FLIGHT_KEYS)))
    optimise, params, layouts = None, None, ()
    if mode != "evaluate" and "optimise" in data:
        if isinstance(data["optimise"], dict) and REMOVED_BODY_DRAG_KEY in data["optimise"]:
            raise_all(errors + [CaseError(path, f"optimise.{REMOVED_BODY_DRAG_KEY}", REMOVED_BODY_DRAG_MESSAGE)])
        given = attempt(section, path, data["optimise"], "optimise", OPTIMISE_KEYS, default={})
        if "seeds" in given and ("restarts" in given or "seed" in given):
            errors.append(CaseError(path, "optimise.seeds",
                                    "give either seeds: [...] or seed (with restarts: N), not both"))
        if "parameters" in given:
            layouts, fixed, bounds = pairs_of(path, given.pop("parameters"), "optimise.parameters", n_pairs, errors,
                                              allow_bounds=True)
            if layouts and not bounds:
                errors.append(CaseError(path, "optimise.parameters",
                                        "no free parameter: give at least one as [lower, upper]"))
            optimise = OptimiseSettings(fixed=fixed, bounds=bounds, **given) if layouts else None
            params = np.zeros(sum(lay.width for lay in layouts))  # set from the optimum after the search
    elif "kinematics" in data:
        layouts, fixed, _ = pairs_of(path, data["kinematics"], "kinematics", n_pairs, errors)
        if layouts:
            params = np.concatenate([kernel_vector(lay, {k.split(".", 1)[-1] if n_pairs == 2 else k: v
                                                         for k, v in fixed.items()
                                                         if n_pairs == 1 or k.startswith(PAIR_NAMES[w] + ".")})
                                     for w, lay in enumerate(layouts)])
    options = attempt(options_from_mapping, path, data.get("model"))
    notices = list(notices) + legacy_notices(data.get("model"))
    resolution = attempt(lambda: model.Resolution(**section(path, data.get("resolution"), "resolution",
                                                            RESOLUTION_KEYS)))
    engine = attempt(lambda: EngineSettings(**section(path, data.get("engine"), "engine", ENGINE_KEYS)))
    sweep = attempt(sweep_from_mapping, path, data.get("sweep"), mode, default=())
    shapes = attempt(compare_shapes_from_list, path, data.get("compare_shapes"), default=())
    raise_all(errors)
    if all(lay.form == "parameters_14" for lay in layouts):
        layouts = ()  # the default layout: cases and run folders as before
    case = Case(name=name, path=str(path), insect=insect, flight=flight, parameters=params,
                options=options, resolution=resolution, engine=engine,
                description=str(data.get("description", "")).strip(), compare_shapes=shapes, raw=data,
                mode=mode, optimise=optimise, sweep=sweep, layouts=tuple(layouts), notices=tuple(notices))
    case_rules.check_case(case)  # rules across keys, on the loaded case (the grid, the swarm)
    return case


def _declared_pairs(insect) -> int:
    """The number of wing pairs a (possibly broken) insect section declares."""
    if isinstance(insect, dict) and "base" not in insect:
        return 2 if insect.get("hindwing") is not None else 1
    try:
        merged, _ = insects.resolve(insect)
        return 2 if merged.get("hindwing") is not None else 1
    except (KeyError, TypeError, AttributeError):
        return 1


def pairs_of(path, data, prefix, n_pairs, errors, allow_bounds=False):
    """The kinematics (or optimise.parameters) of every pair -> (layouts, fixed, bounds), keys
    pair-prefixed ('forewing.frequency_hz') for two pairs; layouts () when not readable."""
    base_dir = Path(path).parent
    if n_pairs == 1:
        blocks = [(prefix, data, "")]
    elif not isinstance(data, dict) or set(data) != set(PAIR_NAMES):
        errors.append(CaseError(path, prefix, "with a hindwing, give the kinematics as 'forewing:' and "
                                              "'hindwing:' mappings"))
        return (), {}, {}
    else:
        blocks = [(f"{prefix}.{n}", data[n], f"{n}.") for n in PAIR_NAMES]
    layouts, fixed, bounds = [], {}, {}
    before = len(errors)
    for where, block, tag in blocks:
        layout, slots = pair_slots(path, block, where, errors, allow_bounds, base_dir)
        layouts.append(layout)
        for key, value in slots.items():
            (bounds if isinstance(value, tuple) else fixed)[tag + key] = value
    if len(errors) > before or any(lay is None for lay in layouts):
        return (), {}, {}
    return tuple(layouts), fixed, bounds


COEFFICIENT_FIELDS = ("drag_coefficient_0", "drag_coefficient_90", "rotational_coefficient", "viscous_torque_mu1",
                      "viscous_torque_mu2")


def insect_and_notices(path, data):
    """The insect (a library name, `base:` with overrides, or a full section) and the notices of
    every value that is another insect's: the library's borrowed values, and each aerodynamic
    coefficient left out of a section (the model's default is the thesis's hawk moth's)."""
    try:
        data, notices = insects.resolve(data)
    except KeyError as err:
        raise CaseError(path, "insect", err.args[0]) from None
    insect = insect_from_mapping(path, data)
    for section_name in WING_SECTIONS:
        block = data.get(section_name) if isinstance(data, dict) else None
        if not isinstance(block, dict):
            continue
        for key in COEFFICIENT_FIELDS:
            if block.get(key) is None:
                notices.append(f"insect.{section_name}.{key} not given: using the thesis hawk moth's "
                               f"{WING_KEYS[key].default:g} (Table 3-4; mu1, mu2 below Eq. 3-22)")
    return insect, notices


# optimise.body_drag_to_weight (a constant D/W) was superseded by the body model insect.body
REMOVED_BODY_DRAG_KEY = "body_drag_to_weight"
REMOVED_BODY_DRAG_MESSAGE = (
    "removed: the body drag now comes from the body model, D_body = 1/2 rho V^2 S C_D at the case's speed "
    "(docs/MODEL.md section 14); give insect.body: with drag_area_mm2 (S*C_D), or frontal_area_mm2 (or "
    "wetted_area_mm2) and drag_coefficient, and delete this key (0 was the wing-only model: no body)")


def insect_from_mapping(path, data) -> model.Insect:
    """insect: body_mass_mg, wing: (the forewing pair) and optionally hindwing: (a second pair)."""
    if not isinstance(data, dict):
        raise CaseError(path, "insect", "must be a mapping with body_mass_mg and wing, or the name of a library "
                                        "insect (" + ", ".join(insects.available()) + ")")
    allowed = (*INSECT_KEYS, *INSECT_SECTIONS)
    errors = [CaseError(path, f"insect.{name}", f"unknown key{suggestion(name, allowed)}; allowed keys here: "
                        + ", ".join(allowed)) for name in sorted(set(map(str, data)) - set(allowed))]
    parts = {}

    def attempt(name, fn, *args):
        try:
            parts[name] = fn(*args)
        except CaseError as err:
            errors.append(err)

    attempt("body", section, path, {k: v for k, v in data.items() if k in INSECT_KEYS}, "insect", INSECT_KEYS)
    if "wing" not in data:
        errors.append(CaseError(path, "insect.wing", "missing (required)"))
    else:
        attempt("wing", wing_from_mapping, path, data["wing"], "insect.wing")
    if data.get("hindwing") is not None:
        attempt("hindwing", wing_from_mapping, path, data["hindwing"], "insect.hindwing")
    attempt("body_drag", body_from_mapping, path, data.get("body"))
    raise_all(errors)
    return model.Insect(**parts["body"], wing=parts["wing"], hindwing=parts.get("hindwing"),
                        body=parts.get("body_drag"))


WING_SECTIONS = ("wing", "hindwing")  # the sections of insect: that are wings (body: is the body model)


def body_from_mapping(path, data) -> model.Body | None:
    """insect.body: drag_area_mm2, or frontal_area_mm2 / wetted_area_mm2 with drag_coefficient."""
    if data is None:
        return None
    given = section(path, data, "insect.body", BODY_KEYS)
    try:
        return model.Body(**given)
    except ValueError as exc:
        raise CaseError(path, "insect.body", str(exc).removeprefix("body: ").replace(
            "drag_area", "drag_area_mm2").replace("frontal_area", "frontal_area_mm2").replace(
            "wetted_area", "wetted_area_mm2")) from None


def sweep_from_mapping(path, sweep, mode) -> tuple:
    """sweep: {key: [values]} -> ((key, value), ...): one flight condition per value."""
    if sweep is None:
        return ()
    if mode == "evaluate":
        raise CaseError(path, "sweep", "a sweep needs an optimisation mode (hover, level, accelerating)")
    if not isinstance(sweep, dict) or len(sweep) != 1 or next(iter(sweep)) not in SWEEP_KEYS:
        raise CaseError(path, "sweep", "must be a mapping of one key (" + ", ".join(SWEEP_KEYS) +
                        ") to a list of values")
    key, values = next(iter(sweep.items()))
    values = case_rules.check_sweep_values(path, key, values, {**FLIGHT_KEYS, **OPTIMISE_KEYS}[key].check)
    return tuple((key, float(v)) for v in values)


def compare_shapes_from_list(path, shapes) -> tuple:
    """compare_shapes: other outlines to evaluate the same kinematics with (not 'table')."""
    shapes = shapes or []
    allowed_shapes = [s for s in model.SHAPES if s != "table"]
    if not isinstance(shapes, list) or any(s not in allowed_shapes for s in shapes):
        raise CaseError(path, "compare_shapes", "must be a list of shapes from: " + ", ".join(allowed_shapes))
    return tuple(shapes)
