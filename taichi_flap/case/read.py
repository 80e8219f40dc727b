"""Validation of the sections of a case file against the key tables of taichi_flap.case.schema:
typed values, sections, chord tables, kinematic parameters (fixed values and bounds). Every
error is a `CaseError` naming the file, the key and what is allowed."""
from __future__ import annotations

import math

import numpy as np

from .. import model
from . import strict_yaml
from ..model.options import INDUCED_FLOW_BOOLEANS, OPTION
from .schema import INDUCTION_KEYS, MODEL_KEYS, MOMENTUM_KEYS, REQUIRED, RESOLUTION_KEYS, WING_KEYS


class CaseError(Exception):
    """A problem with a case file: `str(err)` is the one-line message for the user."""

    def __init__(self, path, key, message):
        self.path, self.key = str(path), key
        where = f"{self.path}: " + (f"key '{key}': " if key else "")
        super().__init__(strict_yaml.one_line(where + message))


class CaseErrors(CaseError):
    """Several problems of one case file, reported together (one line each)."""

    def __init__(self, errors):
        self.errors = list(errors)
        first = self.errors[0]
        Exception.__init__(self, "\n".join(str(e) for e in self.errors) if len(self.errors) > 1 else str(first))
        self.path, self.key = first.path, first.key


def raise_all(errors):
    """Raise the collected errors (none: nothing)."""
    flat = [e for err in errors for e in (err.errors if isinstance(err, CaseErrors) else [err])]
    if flat:
        raise CaseErrors(flat) if len(flat) > 1 else flat[0]


def suggestion(name, allowed) -> str:
    """' (did you mean 'x'?)' for a near miss among `allowed`, else ''."""
    import difflib

    near = difflib.get_close_matches(str(name), [str(a) for a in allowed], n=1, cutoff=0.6)
    return f" (did you mean '{near[0]}'?)" if near else ""


def _yaml_number_hint(value) -> str:
    """For text that is a number to Python but not to YAML 1.1 (1e-4, 6e1): how to write it."""
    if not isinstance(value, str):
        return ""
    try:
        x = float(value)
    except ValueError:
        return ""
    if not math.isfinite(x):
        return ""
    return f" (YAML 1.1 reads {value} as text; write it with a decimal point and a signed exponent, {x:.6e})"


def typed(path, key, value, kind):
    """`value` as a `kind` ("float", "int", "bool", "str"), or CaseError."""
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise CaseError(path, key, f"must be a number, got {value!r}{_yaml_number_hint(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise CaseError(path, key, f"must be finite, got {value!r}")
        return value
    if kind == "int":
        if isinstance(value, bool) or not (isinstance(value, int) or (isinstance(value, float) and value.is_integer())):
            raise CaseError(path, key, f"must be an integer, got {value!r}")
        return int(value)
    if kind == "bool":
        if not isinstance(value, bool):
            raise CaseError(path, key, f"must be true or false, got {value!r}")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise CaseError(path, key, f"must be a string, got {value!r}")
        return value
    raise AssertionError(kind)


def unknown_key_error(path, key, name, allowed, listing=None, where="here") -> CaseError:
    """The error of one unknown key `name` (at `key`): a "did you mean" among `allowed` for a near
    miss, and the keys allowed `where` (listing: `allowed` unless given)."""
    listing = ", ".join(allowed if listing is None else listing)
    return CaseError(path, key, f"unknown key{suggestion(name, allowed)}; allowed keys {where}: {listing}")


def reject_unknown(path, prefix, data, allowed, sort=True):
    """Every unknown key of the mapping, each with a "did you mean" for a near miss."""
    unknown = sorted(set(map(str, data)) - set(map(str, allowed)))
    raise_all([unknown_key_error(path, f"{prefix}.{name}" if prefix else name, name, allowed,
                                 sorted(allowed) if sort else allowed) for name in unknown])


def section(path, data, prefix, keys) -> dict:
    """Validate one mapping against its keys; returns {field: value (SI)} for the keys given, so
    that the dataclass it fills supplies the defaults of the others."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise CaseError(path, prefix, f"must be a mapping of keys, got {type(data).__name__}")
    errors = []
    try:
        reject_unknown(path, prefix, data, keys)
    except CaseError as err:
        errors.append(err)
    out = {}
    for name, key in keys.items():
        full = f"{prefix}.{name}"
        if name not in data or data[name] is None:
            if key.default is REQUIRED:
                errors.append(CaseError(path, full, "missing (required)"))
            continue
        value = data[name]
        try:
            if key.kind == "table":
                out[key.field] = chord_table(path, full, value)
            elif key.kind == "parameters":
                out[key.field] = value  # validated by load_case, which knows the number of wing pairs
            elif key.kind == "resolution":
                out[key.field] = model.Resolution(**section(path, value, full, RESOLUTION_KEYS))
            elif key.kind == "seeds":
                out[key.field] = seed_list(path, full, value)
            else:
                out[key.field] = key.to_si(checked(path, full, value, key.kind, key.check))
        except CaseError as err:
            errors.append(err)
    raise_all(errors)
    return out


def checked(path, key, value, kind, check, what=""):
    """typed(value), then the key's rule; `what` prefixes the rule in the message ("bound ")."""
    v = typed(path, key, value, kind)
    if check is not None:
        ok, msg = check(v)
        if not ok:
            raise CaseError(path, key, f"{what}{msg}, got {value!r}")
    return v


def seed_list(path, key, data) -> tuple:
    """optimise.seeds: a non-empty list of distinct integer seeds (taichi_flap.studies.multistart)."""
    if not isinstance(data, list) or not data:
        raise CaseError(path, key, f"must be a non-empty list of integer seeds, got {data!r}")
    seeds = tuple(typed(path, key, v, "int") for v in data)
    if any(not 0 <= v <= 2**63 - 1 for v in seeds):
        raise CaseError(path, key, f"seeds must be in [0, 2**63 - 1], got {data!r}")
    if len(set(seeds)) != len(seeds):
        raise CaseError(path, key, f"seeds must be distinct, got {data!r}")
    return seeds


def chord_table(path, key, data):
    """A wing outline as a table: ((r/R, ...), (c/R, ...))."""
    if not isinstance(data, dict) or set(data) != {"span", "chord"}:
        raise CaseError(path, key, "must be a mapping with lists 'span' (r/R) and 'chord' (c/R)")
    try:
        span = np.asarray(data["span"], dtype=float)
        chord = np.asarray(data["chord"], dtype=float)
    except (TypeError, ValueError):
        raise CaseError(path, key, "'span' and 'chord' must be lists of numbers") from None
    if span.ndim != 1 or span.shape != chord.shape or span.size < 2:
        raise CaseError(path, key, "'span' and 'chord' must be lists of the same length (at least 2)")
    if not (np.all(np.isfinite(span)) and np.all(np.isfinite(chord))):
        raise CaseError(path, key, "values must be finite")
    if np.any(np.diff(span) <= 0) or span[0] < 0 or span[-1] > 1:
        raise CaseError(path, key, "'span' must be strictly increasing within [0, 1]")
    if np.any(chord < 0):
        raise CaseError(path, key, "'chord' must be >= 0")
    if not np.any(chord > 0):
        raise CaseError(path, key, "'chord' must not be all zero")
    return tuple(span.tolist()), tuple(chord.tolist())


# ---------------------------------------------------------------------------------------------
# Wings, options
def wing_from_mapping(path, data, prefix) -> model.Wing:
    given = section(path, data, prefix, WING_KEYS)
    table = given.pop("chord_table", None)
    wing = model.Wing(**given)
    if wing.shape == "table" and table is None:
        raise CaseError(path, f"{prefix}.chord_table", "missing (required when shape is 'table')")
    if wing.shape != "table" and table is not None:
        raise CaseError(path, f"{prefix}.chord_table", "only allowed when shape is 'table'")
    if table is None:
        return wing
    return model.Wing(**given, chord_table_span=table[0], chord_table_chord=table[1])


def legacy_notices(data, prefix="model") -> list:
    """Notices for a model section written before the momentum model (docs/MODEL.md section 6b)."""
    legacy = data.get("induced_flow") if isinstance(data, dict) else None
    if not isinstance(legacy, bool):
        return []
    return [f"{prefix}.induced_flow: {str(legacy).lower()} is read as '{INDUCED_FLOW_BOOLEANS[legacy]}' (its meaning "
            f"before the momentum model); write one of {', '.join(OPTION['induced_flow'].values)}"]


def options_from_mapping(path, data, prefix="model") -> model.ModelOptions:
    data = dict(data or {}) if isinstance(data, dict) or data is None else data
    if not isinstance(data, dict):
        raise CaseError(path, prefix, "must be a mapping")
    induction = data.pop("induction", None)
    momentum = data.pop("momentum", None)
    table = data.pop("coefficient_table", None)
    legacy = data.get("induced_flow")
    if isinstance(legacy, bool):  # written before the momentum model: a notice says so (legacy_notices)
        data["induced_flow"] = INDUCED_FLOW_BOOLEANS[legacy]
    options = section(path, data, prefix, MODEL_KEYS)
    induction = section(path, induction, f"{prefix}.induction", INDUCTION_KEYS)
    if "initial" in induction and induction["initial"] > induction.get("limit", model.InductionSettings().limit):
        raise CaseError(path, f"{prefix}.induction.initial", f"must not exceed the limit a_max "
                                                             f"({induction.get('limit', model.InductionSettings().limit):g}), "
                                                             f"got {induction['initial']!r}")
    momentum = section(path, momentum, f"{prefix}.momentum", MOMENTUM_KEYS)
    table = coefficient_table(path, f"{prefix}.coefficient_table", table)
    if (options.get("coefficients") == "table") != bool(table.alpha_deg):
        raise CaseError(path, f"{prefix}.coefficient_table", "give it exactly when coefficients is 'table'")
    return model.ModelOptions(**options, induction=model.InductionSettings(**induction),
                              momentum=model.MomentumSettings(**momentum), coefficient_table=table)


def coefficient_table(path, key, data) -> model.CoefficientTable:
    """model.coefficient_table: lists alpha_deg (0 .. 90), lift and drag."""
    if data is None:
        return model.CoefficientTable()
    if not isinstance(data, dict) or set(data) != {"alpha_deg", "lift", "drag"}:
        raise CaseError(path, key, "must be a mapping with lists 'alpha_deg' (0 .. 90), 'lift' and 'drag'")
    if not all(isinstance(data[k], list) for k in data):  # (a mapping was read as its keys)
        raise CaseError(path, key, "'alpha_deg', 'lift' and 'drag' must be lists of numbers")
    try:
        columns = {k: tuple(float(typed(path, key, v, "float")) for v in data[k]) for k in data}
        if any(d < 0 for d in columns["drag"]):
            raise ValueError("drag must be >= 0 at every angle (a drag coefficient cannot push the wing forward)")
        if columns["alpha_deg"] and columns["alpha_deg"][0] == 0 and columns["lift"][0] != 0:
            raise ValueError(f"lift at alpha 0 must be 0 (C_L is odd in alpha), got {columns['lift'][0]!r}")
        return model.CoefficientTable(**columns)
    except TypeError:
        raise CaseError(path, key, "'alpha_deg', 'lift' and 'drag' must be lists of numbers") from None
    except ValueError as exc:
        raise CaseError(path, key, str(exc).removeprefix("coefficient_table: ")) from None


# ---------------------------------------------------------------------------------------------
# Kinematic parameters: given values, or bounds of an optimisation (the forms: case/kinematics.py)
