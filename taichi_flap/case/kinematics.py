"""One wing pair's kinematics in a case: the form (`form:`), its keys and their checks.

- `parameters_14` (the default): the 14 keys of taichi_flap.model.parameters.PARAMETERS; offsets and
  phases default to 0; the field's names (parameters.FIELD_ALIASES, e.g. `stroke_amplitude_deg`,
  peak to peak) are accepted and converted;
- `fourier`: `frequency_hz`, `stroke_plane_angle_deg` and one block per angle,
  `weaving_angle_deg` (or `stroke_angle_deg`, `phi_deg`), `flapping_angle_deg` (`deviation_angle_deg`,
  `theta_deg`), `pitching_angle_deg` (`rotation_angle_deg`, `eta_deg`), each
  `{mean: x0, amplitude: [X_1, ...], phase: [delta_1, ...]}` or `{mean: x0, cos: [a_1, ...], sin: [b_1, ...]}`
  (x = x0 + sum X_k cos(2 pi k f t + delta_k) = x0 + sum a_k cos(2 pi k f t) + b_k sin(2 pi k f t));
  an angle without a block stays 0;
- `time_series`: `table:` (a CSV file, relative to the case file, or a mapping of columns) of the
  angles over one cycle, `stroke_plane_angle_deg`, and `frequency_hz` unless the table's time is
  in seconds (the cycle is taken from the table, taichi_flap.model.kinematic_forms.one_cycle).

In an optimisation every value may be [lower, upper] (free) instead of a number (fixed).
Errors are collected (`errors`, a list of CaseError) so that a case reports all of them at once.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model import kinematic_forms
from ..model.parameters import (BY_KEY, FIELD_ALIASES, FORM, FORM_FOURIER, I_FREQUENCY, I_STROKE_PLANE,
    PARAMETERS, SERIES_ANGLES, SERIES_FIELD_TERMS, SERIES_SYMBOLS, PairLayout)
from .read import CaseError, checked, raise_all, suggestion, unknown_key_error
from .schema import PAIR_NAMES

FORM_KEY = "form"
SERIES_BLOCKS = {angle: (f"{angle}_angle_deg", f"{field}_angle_deg", f"{sym}_deg")
                 for angle, field, sym in zip(SERIES_ANGLES, SERIES_FIELD_TERMS, SERIES_SYMBOLS)}
SERIES_PARTS = {"amplitude_phase": ("amplitude", "phase"), "cos_sin": ("cos", "sin")}
COMMON_KEYS = (PARAMETERS[I_FREQUENCY].key, PARAMETERS[I_STROKE_PLANE].key)
TIME_SERIES_KEYS = ("table", "frequency_hz", "stroke_plane_angle_deg", FORM_KEY)


def _semi_amplitude_hint(p, value):
    """The range error of an amplitude explains the semi-amplitude (and the field's alias)."""
    if "semi-amplitude" not in p.field_term:
        return ""
    alias = next((a for a, (target, factor, _) in FIELD_ALIASES.items() if target == p.key and factor == 0.5), None)
    half = f"{value / 2:g}" if isinstance(value, (int, float)) else "half of it"
    return (f" ({p.key} is the semi-amplitude, half the peak-to-peak amplitude; for a peak-to-peak "
            f"amplitude of {value!r} write {p.key}: {half}" + (f" or {alias}: {value!r}" if alias else "") + ")")


def _value_or_bounds(path, key, value, kind, check, allow_bounds, factor=1.0, hint=None):
    """A number (fixed) or, when allowed, [lower, upper] (free); in case units times `factor`."""
    if allow_bounds and isinstance(value, list):
        if len(value) != 2:
            raise CaseError(path, key, f"bounds must be [lower, upper], got {value!r}")
        lower, upper = (_checked(path, key, v * factor if _is_number(v) else v, kind, check, "bound ", hint)
                        for v in value)
        if not lower < upper:
            raise CaseError(path, key, f"lower bound must be below the upper bound, got {value!r}")
        return (lower, upper)
    return _checked(path, key, value * factor if _is_number(value) else value, kind, check, "", hint)


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _checked(path, key, value, kind, check, what, hint):
    try:
        return checked(path, key, value, kind, check, what=what)
    except CaseError as err:
        if hint is not None and str(err).endswith(f"got {value!r}"):
            raise CaseError(path, key, str(err).split(f"key '{key}': ", 1)[-1] + hint(value)) from None
        raise


def _thesis_slots(path, data, prefix, allow_bounds, errors):
    """The 14 parameters: {key: value or (lower, upper)} in case units."""
    given = {}
    for name, value in data.items():
        if name in FIELD_ALIASES:
            target, factor, _ = FIELD_ALIASES[name]
            if data.get(target) is not None:
                errors.append(CaseError(path, f"{prefix}.{name}", f"gives {target} a second time; keep one of the two"))
                continue
            given[target] = (name, value, factor)
        elif name in BY_KEY:
            given[name] = (name, value, 1.0)
        elif name != FORM_KEY:
            errors.append(unknown_key_error(path, f"{prefix}.{name}", name, [*BY_KEY, *FIELD_ALIASES],
                                            [*BY_KEY, *FIELD_ALIASES, FORM_KEY]))
    slots = {}
    for p in PARAMETERS:
        if p.key not in given or given[p.key][1] is None:
            if p.default is None:
                errors.append(CaseError(path, f"{prefix}.{p.key}", f"missing (required): {p.field_term}"
                                        + (" (a value, or [lower, upper] to optimise)" if allow_bounds else "")))
            else:
                slots[p.key] = p.default
            continue
        name, value, factor = given[p.key]
        try:
            slots[p.key] = _value_or_bounds(path, f"{prefix}.{name}", value, "int" if p.integer else "float",
                                            p.check, allow_bounds, factor, lambda v, p=p: _semi_amplitude_hint(p, v))
        except CaseError as err:
            errors.append(err)
    return PairLayout(), slots


def _series_block(path, block, key, allow_bounds, errors):
    """One angle's block -> (coefficients kind or None, mean, [(first, second), ...]) in case units."""
    if not isinstance(block, dict):
        errors.append(CaseError(path, key, "must be a mapping {mean, amplitude: [...], phase: [...]} or "
                                           "{mean, cos: [...], sin: [...]}"))
        return None, 0.0, []
    allowed = ("mean", "amplitude", "phase", "cos", "sin")
    for name in block:
        if name not in allowed:
            errors.append(unknown_key_error(path, f"{key}.{name}", name, allowed))
    kinds = [k for k, parts in SERIES_PARTS.items() if any(part in block for part in parts)]
    if len(kinds) > 1:
        errors.append(CaseError(path, key, "give amplitude/phase or cos/sin, not both"))
        return None, 0.0, []
    kind = kinds[0] if kinds else None
    try:
        mean = _value_or_bounds(path, f"{key}.mean", block.get("mean", 0.0), "float",
                                lambda x: (abs(x) <= 360.0, "must be in [-360, 360]"), allow_bounds)
    except CaseError as err:
        errors.append(err)
        mean = 0.0
    if kind is None:
        return None, mean, []
    first, second = SERIES_PARTS[kind]
    lists = {}
    for part in (first, second):
        v = block.get(part, [])
        if not isinstance(v, list):
            v = [v]
        lists[part] = v
    if kind == "amplitude_phase" and not lists["phase"]:
        lists["phase"] = [0.0] * len(lists["amplitude"])  # phases default to 0
    if len(lists[first]) != len(lists[second]):
        errors.append(CaseError(path, key, f"'{first}' and '{second}' must have one entry per harmonic, got "
                                           f"{len(lists[first])} and {len(lists[second])}"))
        return None, mean, []
    rules = {"amplitude": lambda x: (0.0 <= x <= 360.0, "must be in [0, 360]"),
             "phase": lambda x: (-360.0 <= x <= 360.0, "must be in [-360, 360]"),
             "cos": lambda x: (abs(x) <= 360.0, "must be in [-360, 360]"),
             "sin": lambda x: (abs(x) <= 360.0, "must be in [-360, 360]")}
    harmonics = []
    for k, pair in enumerate(zip(lists[first], lists[second]), start=1):
        out = []
        for part, v in zip((first, second), pair):
            try:
                out.append(_value_or_bounds(path, f"{key}.{part}[{k}]", v, "float", rules[part], allow_bounds))
            except CaseError as err:
                errors.append(err)
                out.append(0.0)
        harmonics.append(tuple(out))
    return kind, mean, harmonics


def _common_slots(path, data, prefix, allow_bounds, errors, required=COMMON_KEYS):
    slots = {}
    for key in COMMON_KEYS:
        p = BY_KEY[key]
        if key not in data or data[key] is None:
            if key in required:
                errors.append(CaseError(path, f"{prefix}.{key}", f"missing (required): {p.field_term}"))
            continue
        try:
            slots[key] = _value_or_bounds(path, f"{prefix}.{key}", data[key], "float", p.check, allow_bounds)
        except CaseError as err:
            errors.append(err)
    return slots


def _series_slots(path, data, prefix, allow_bounds, errors):
    names = {name: angle for angle, names in SERIES_BLOCKS.items() for name in names}
    allowed = [FORM_KEY, *COMMON_KEYS, *names]
    for name in data:
        if name not in allowed:
            errors.append(unknown_key_error(path, f"{prefix}.{name}", name, allowed, where="with form fourier"))
    slots = _common_slots(path, data, prefix, allow_bounds, errors)
    blocks, kinds = {}, set()
    for angle, aliases in SERIES_BLOCKS.items():
        hits = [a for a in aliases if a in data]
        if len(hits) > 1:
            errors.append(CaseError(path, f"{prefix}.{hits[1]}", f"the {angle} angle is given twice ({', '.join(hits)})"))
        kind, mean, harmonics = (_series_block(path, data[hits[0]], f"{prefix}.{hits[0]}", allow_bounds, errors)
                                 if hits else (None, 0.0, []))
        if kind:
            kinds.add(kind)
        blocks[angle] = (mean, harmonics)
    if len(kinds) > 1:
        errors.append(CaseError(path, prefix, "give every angle's harmonics the same way: amplitude/phase or cos/sin"))
    layout = PairLayout("fourier", tuple(len(blocks[a][1]) for a in SERIES_ANGLES),
                        kinds.pop() if len(kinds) == 1 else "amplitude_phase")
    keys = iter(layout.keys[2:])
    for angle in SERIES_ANGLES:
        mean, harmonics = blocks[angle]
        slots[next(keys)] = mean
        for first, second in harmonics:
            slots[next(keys)] = first
            slots[next(keys)] = second
    return layout, slots


def _time_series_slots(path, data, prefix, errors, base_dir):
    for name in data:
        if name not in TIME_SERIES_KEYS:
            errors.append(unknown_key_error(path, f"{prefix}.{name}", name, TIME_SERIES_KEYS,
                                            where="with form time_series"))
    slots = _common_slots(path, data, prefix, False, errors, required=(PARAMETERS[I_STROKE_PLANE].key,))
    table = data.get("table")
    if table is None:
        errors.append(CaseError(path, f"{prefix}.table", "missing (required): a CSV file or a mapping of columns "
                                                         "(t or t_over_T, and the three angles in degrees)"))
        return None, slots
    try:
        source = table if isinstance(table, dict) else Path(base_dir) / str(table)
        if not isinstance(table, dict) and not Path(source).is_file():
            raise ValueError(f"no file {source}")
        t, angles, kind = kinematic_forms.read_time_series(source)
        phase, angles, f = kinematic_forms.one_cycle(t, angles, kind, slots.get(PARAMETERS[I_FREQUENCY].key))
        coefficients = kinematic_forms.time_series_to_fourier(phase, angles)
    except (ValueError, OSError, KeyError, IndexError, TypeError) as err:
        errors.append(CaseError(path, f"{prefix}.table", str(err)))
        return None, slots
    slots[PARAMETERS[I_FREQUENCY].key] = f
    layout = PairLayout("time_series", tuple((len(coefficients[a]) - 1) // 2 for a in SERIES_ANGLES), "cos_sin")
    keys = iter(layout.keys[2:])
    for angle in SERIES_ANGLES:
        for c in coefficients[angle]:
            slots[next(keys)] = float(c)
    return layout, slots


def pair_slots(path, data, prefix, errors, allow_bounds=False, base_dir="."):
    """One pair's kinematics block -> (PairLayout, {slot key: value or (lower, upper)}), case units;
    (None, {}) when the block cannot be read (the reasons appended to `errors`)."""
    if not isinstance(data, dict):
        errors.append(CaseError(path, prefix, "must be a mapping of the kinematics keys (docs/CASES.md)"))
        return None, {}
    form = data.get(FORM_KEY, "parameters_14")
    if not isinstance(form, str) or form not in FORM:  # (a list or mapping is unhashable)
        errors.append(CaseError(path, f"{prefix}.{FORM_KEY}", f"must be one of {', '.join(FORM)}, got {form!r}"
                                + suggestion(str(form), FORM)))
        return None, {}
    if FORM[form].code != FORM_FOURIER:
        return _thesis_slots(path, data, prefix, allow_bounds, errors)
    if form == "time_series":
        if allow_bounds:
            errors.append(CaseError(path, f"{prefix}.{FORM_KEY}", "a time series cannot be optimised; fit a "
                                                                  "Fourier series to it (python -m taichi_flap fit)"))
            return None, {}
        return _time_series_slots(path, data, prefix, errors, base_dir)
    return _series_slots(path, data, prefix, allow_bounds, errors)


def kernel_vector(layout: PairLayout, slots: dict) -> np.ndarray:
    """All values fixed: the pair's vector for the kernels (SI)."""
    return layout.to_kernel(np.array([slots[k] for k in layout.keys], dtype=float))


def to_case_units(params, layouts) -> dict:
    """The kernels' vector of every pair (concatenated) -> {key: value in case units} per pair
    (one pair: the keys directly; two: 'forewing'/'hindwing'). Series come back as their blocks."""

    params = np.asarray(params, dtype=float).ravel()
    out, col = {}, 0
    for w, layout in enumerate(layouts):
        values = layout.from_kernel(params[col:col + layout.width])
        col += layout.width
        flat = {p.key: (int(round(v)) if p.integer else float(v)) for p, v in zip(layout.parameters, values)}
        out[PAIR_NAMES[w]] = flat if layout.code != FORM_FOURIER else _series_mapping(layout, flat)
    return out[PAIR_NAMES[0]] if len(layouts) == 1 else out


def _series_mapping(layout, flat):
    out = {FORM_KEY: "fourier"}  # a time series comes back as its Fourier series
    for key in COMMON_KEYS:
        out[key] = flat[key]
    first, second = SERIES_PARTS[layout.coefficients]
    for angle, n in zip(SERIES_ANGLES, layout.harmonics):
        block = {"mean": flat[f"{angle}_mean_deg"]}
        if int(n):
            block[first] = [flat[f"{angle}_{first}_{k}_deg"] for k in range(1, int(n) + 1)]
            block[second] = [flat[f"{angle}_{second}_{k}_deg"] for k in range(1, int(n) + 1)]
        out[SERIES_BLOCKS[angle][0]] = block
    return out


def kinematics_from_mapping(path, data, prefix="kinematics") -> np.ndarray:
    """One pair's kinematics (case units, any form) -> its parameter vector (SI)."""
    errors = []
    layout, slots = pair_slots(path, data, prefix, errors)
    raise_all(errors)
    return kernel_vector(layout, slots)


def pair_kinematics_from_mapping(path, data, n_pairs, prefix="kinematics") -> np.ndarray:
    """The kinematics of one or two pairs ('forewing:', 'hindwing:') -> the concatenated vectors (SI)."""
    if n_pairs == 1:
        return kinematics_from_mapping(path, data, prefix)
    if not isinstance(data, dict) or set(data) != set(PAIR_NAMES):
        raise CaseError(path, prefix, "with a hindwing, give the kinematics as 'forewing:' and 'hindwing:' mappings")
    return np.concatenate([kinematics_from_mapping(path, data[n], f"{prefix}.{n}") for n in PAIR_NAMES])
