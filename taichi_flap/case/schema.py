"""The keys of a case file, generated from the declarations.

Nothing here restates a default, an allowed value or a parameter range:
- the kinematics keys are those of taichi_flap.model.parameters (key, unit factor, range, integer values);
- the `model:` keys are the options of taichi_flap.model.options (allowed values, the default first);
- every other section's keys are fields of the dataclass it fills (model.Wing, model.InductionSettings,
  model.Resolution, model.FlightCondition, model.Insect, EngineSettings, OptimiseSettings): a key's
  kind is its field's type and its default is the field's default converted to case units
  (e.g. model.Wing.thickness 1e-4 m -> `thickness_mm` 0.1).
What is written here is what only the case file knows: each key's unit in case files and the rule
a value must meet (`positive`, `in_range(...)`, `one_of(...)`).
"""
from __future__ import annotations

from dataclasses import MISSING, dataclass, fields
import math
from typing import Callable

import numpy as np

from ..model import flight, parameters
from .. import model
from ..model.options import OPTIONS
from ..optimise import pso
from ..optimise.polish import DIFFERENCES
from .settings import ARCHES, EXECUTORS, GLOBAL_PHASES, PRECISIONS, EngineSettings, OptimiseSettings

class _Required:
    def __repr__(self):
        return "REQUIRED"


REQUIRED = _Required()  # the default of a key that must be given
UNIT_FACTORS = {"": 1.0, "mm": 1e-3, "mm2": 1e-6, "mg": 1e-6, "m_s": 1.0, "kg_m3": 1.0, "deg": math.pi / 180.0}  # case unit (the key's suffix) -> SI


# ---------------------------------------------------------------------------------------------
# Rules: value (case units) -> (ok, "must be ...")
def positive(x):
    return x > 0, "must be > 0"


def non_negative(x):
    return x >= 0, "must be >= 0"


def finite(x):
    return math.isfinite(x) if isinstance(x, float) else True, "must be finite"


def in_range(lower, upper, lower_open=False, upper_open=False):
    def check(x):
        ok = (x > lower if lower_open else x >= lower) and (x < upper if upper_open else x <= upper)
        return ok, f"must be in {'(' if lower_open else '['}{lower}, {upper}{')' if upper_open else ']'}"
    return check


def one_of(*values):
    def check(x):
        return x in values, "must be one of " + ", ".join(repr(v) for v in values)
    return check


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Key:
    """One key of a case section."""

    name: str  # the key in the case file, with its unit suffix
    field: str  # the field it sets (SI)
    kind: str  # "float", "int", "bool", "str"; or a sub-structure: "table", "parameters", "resolution"
    default: object  # case units; REQUIRED: must be given
    check: Callable | None = None  # rule for a given value (case units)
    si_factor: float = 1.0  # case unit -> SI

    def to_si(self, value):
        return value * self.si_factor if self.si_factor != 1.0 else value


SCALAR_KINDS = ("float", "int", "bool", "str")


def field_default(cls, name):
    """The default of dataclass `cls`'s field `name` (REQUIRED where it has none)."""
    f = next(f for f in fields(cls) if f.name == name)
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return REQUIRED


def keys_of(cls, rules: dict) -> dict:
    """{case key: Key} for the fields of dataclass `cls` named in `rules`, in `cls`'s field order.
    rules: field -> (unit, check) or (unit, check, kind); the kind is otherwise the field's type
    (`float`, `int | None`, ...) and the default is the field's, divided by the unit's factor."""
    unknown = set(rules) - {f.name for f in fields(cls)}
    assert not unknown, f"{cls.__name__} has no field {sorted(unknown)}"
    out = {}
    for f in fields(cls):
        if f.name not in rules:
            continue
        unit, check, *kind = rules[f.name]
        factor = UNIT_FACTORS[unit]
        kind = kind[0] if kind else str(f.type).replace(" | None", "")
        assert kind in SCALAR_KINDS or kind in ("table", "resolution", "seeds"), (cls.__name__, f.name, kind)
        default = field_default(cls, f.name)
        if isinstance(default, float) and factor != 1.0:
            default = default / factor
        name = f"{f.name}_{unit}" if unit else f.name
        out[name] = Key(name, f.name, kind, default, check, factor)
    return out


# ---------------------------------------------------------------------------------------------
# Sections
INSECT_KEYS = keys_of(model.Insect, {"body_mass": ("mg", positive)})  # + wing:, hindwing: (WING_KEYS), body:
INSECT_SECTIONS = ("wing", "hindwing", "body")
BODY_KEYS = keys_of(model.Body, {  # parasite drag (docs/MODEL.md section 14): an area with C_D, or S*C_D
    "frontal_area": ("mm2", positive),
    "wetted_area": ("mm2", positive),
    "drag_coefficient": ("", positive),
    "drag_area": ("mm2", positive),
    "source": ("", None),
})
WING_KEYS = keys_of(model.Wing, {
    "span": ("mm", positive),
    "mean_chord": ("mm", positive),
    "mass": ("mg", non_negative),
    "thickness": ("mm", non_negative),
    "shape": ("", one_of(*model.SHAPES)),
    "real_wing_scaling": ("", one_of(*model.REAL_WING_SCALINGS)),
    "drag_coefficient_0": ("", non_negative),
    "drag_coefficient_90": ("", non_negative),
    "rotational_coefficient": ("", finite),
    "rotation_axis": ("", in_range(0, 1)),
    "translational_coefficient": ("", positive),
    "viscous_torque_mu1": ("", non_negative),
    "viscous_torque_mu2": ("", non_negative),
})
# shape "table": one key for the two fields chord_table_span, chord_table_chord
WING_KEYS["chord_table"] = Key("chord_table", "chord_table", "table", None)

MODEL_KEYS = {o.name: Key(o.name, o.name, o.kind, field_default(model.ModelOptions, o.name),
                          None if o.kind == "bool" else one_of(*o.values))
              for o in OPTIONS}  # + induction: (INDUCTION_KEYS), momentum: (MOMENTUM_KEYS)
INDUCTION_KEYS = keys_of(model.InductionSettings, {
    "max_iterations": ("", in_range(1, 10000)),
    "tolerance": ("", positive),
    "tolerance_floor": ("", positive),
    "initial": ("", in_range(0, 1)),
    "limit": ("", in_range(0, 1, lower_open=True, upper_open=True)),
})
MOMENTUM_KEYS = keys_of(model.MomentumSettings, {  # docs/MODEL.md section 6b
    "wake_factor": ("", in_range(1, 2)),
    "tolerance": ("", positive),
    "max_iterations": ("", in_range(1, 10000)),
    "balance_min_intervals": ("", in_range(1, 1000000)),
})
RESOLUTION_KEYS = keys_of(model.Resolution, {
    "span_elements": ("", in_range(1, 100000)),
    "time_steps": ("", in_range(3, 1000000)),
})
ENGINE_KEYS = keys_of(EngineSettings, {
    "arch": ("", one_of(*ARCHES)),
    "precision": ("", one_of(*PRECISIONS)),
    "threads": ("", in_range(1, 1024)),
})
FLIGHT_KEYS = keys_of(model.FlightCondition, {"speed": ("m_s", in_range(0, 100)),
                                               "air_density": ("kg_m3", positive),
                                               "climb_angle": ("deg", in_range(-90, 90))})
OPTIMISE_KEYS = {
    # each kinematic parameter: a value (fixed) or [lower, upper] (free); checked by load_case,
    # which knows the number of wing pairs
    "parameters": Key("parameters", "parameters", "parameters", REQUIRED),
    **keys_of(OptimiseSettings, {
        "seed": ("", in_range(0, 2**63 - 1)),
        "particles_per_dimension": ("", in_range(1, 1000)),
        "particles": ("", in_range(2, 100000)),
        "max_iterations": ("", in_range(0, 1000000)),
        "tolerance": ("", non_negative),
        "window": ("", in_range(1, 1000000)),
        "checkpoint_every": ("", in_range(1, 1000000)),
        "lift_to_weight_min": ("", positive),
        "available_power_W_per_kg": ("", positive),
        "thrust_to_weight_tolerance": ("", in_range(0, 1, lower_open=True)),
        "search_resolution": ("", None, "resolution"),
        "search_margin": ("", in_range(0, 0.5)),
        "objective": ("", one_of(*flight.OBJECTIVES)),
        "executor": ("", one_of(*EXECUTORS)),
        "same_frequency": ("", None),
        "workers": ("", in_range(1, 64)),
        "seeds": ("", None, "seeds"),  # a list of distinct integer seeds (validate.seed_list)
        "restarts": ("", in_range(1, 10000)),
        "agreement_tolerance": ("", in_range(0, 1, lower_open=True, upper_open=True)),
        "scheduler": ("", lambda x: (scheduler_address_error(x) is None,
                                     f"must be a Dask scheduler address like tcp://HOST:PORT ({scheduler_address_error(x)})")),
        "polish": ("", None),
        "global_phase": ("", one_of(*GLOBAL_PHASES)),
        "cmaes_sigma0": ("", in_range(0, 1, lower_open=True)),
        "islands": ("", in_range(1, 100000)),
        "island_restart_window": ("", in_range(0, 1000000)),
        "island_restart_tolerance": ("", non_negative),
        "swarm_stop": ("", one_of(*pso.STOP_RULES)),
        "polish_starts": ("", in_range(1, 1000)),
        "polish_max_iterations": ("", in_range(0, 100000)),
        "polish_budget": ("", positive),
        "polish_differences": ("", one_of(*DIFFERENCES)),
        "kkt_tolerance": ("", positive),
    }),
}

SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")  # Dask's network schemes (not inproc://)


def scheduler_address_error(text) -> str | None:
    """What is wrong with a Dask scheduler address (SCHEME://HOST:PORT, a port in 1..65535), or None."""
    from urllib.parse import urlsplit

    if not isinstance(text, str) or "://" not in text:
        return "no SCHEME:// part"
    if any(c.isspace() for c in text) or len(text) > 300:
        return "spaces, or longer than 300 characters"
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError as exc:
        return f"unreadable: {exc}"
    if parts.scheme not in SCHEDULER_SCHEMES:
        return f"scheme {parts.scheme!r}; use one of {', '.join(SCHEDULER_SCHEMES)}"
    if not parts.hostname:
        return "no host"
    if port is None or not 1 <= port <= 65535:
        return "no port number (HOST:PORT, 1 to 65535)"
    if parts.path not in ("", "/") or parts.query or parts.fragment:
        return "a path or query after HOST:PORT"
    return None


TOP_KEYS = ("name", "description", "mode", "insect", "flight", "kinematics", "optimise", "model", "resolution",
            "engine", "compare_shapes", "sweep")
MODES = ("evaluate",) + flight.FLIGHT_MODES
OBJECTIVES = flight.OBJECTIVES
PAIR_NAMES = ("forewing", "hindwing")  # two pairs: the kinematics as forewing: and hindwing: mappings
SWEEP_KEYS = ("speed_m_s", "available_power_W_per_kg")


# ---------------------------------------------------------------------------------------------
# The kinematic parameters (taichi_flap.model.parameters) in case files
def parameter_kind(p: parameters.KinematicParameter) -> str:
    return "int" if p.integer else "float"


def parameters_to_case_units(params) -> dict:
    """The 14 (or 2 x 14) parameters in the units of a case file (degrees, Hz); two pairs come back
    as {'forewing': {...}, 'hindwing': {...}}."""
    params = np.asarray(params)
    n = parameters.N_PARAMETERS
    if params.size == len(PAIR_NAMES) * n:
        return {name: parameters.to_case_units(params[w * n:(w + 1) * n]) for w, name in enumerate(PAIR_NAMES)}
    return parameters.to_case_units(params)
