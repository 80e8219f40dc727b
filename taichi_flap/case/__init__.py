"""Case files: YAML -> validated, typed objects (SI inside). Every error names the file, the key
and what is allowed, and is raised as `CaseError` (the CLI prints it without a traceback).

- schema.py: the key tables, generated from taichi_flap.model.parameters, taichi_flap.model.options and the
  defaults of the dataclasses each section fills;
- validate.py: typed values, sections, chord tables, kinematic parameters and their bounds;
- load.py: read_yaml (strict: taichi_flap.case.strict_yaml), load_case, case_from_mapping (the rules
  across keys: taichi_flap.case.rules);
- settings.py: EngineSettings, OptimiseSettings and Case.
"""
from .load import case_from_mapping, load_case, read_yaml
from .schema import (BODY_KEYS, ENGINE_KEYS, FLIGHT_KEYS, INDUCTION_KEYS, INSECT_KEYS, MODEL_KEYS, MODES,
    MOMENTUM_KEYS, OBJECTIVES, OPTIMISE_KEYS, PAIR_NAMES, REQUIRED, RESOLUTION_KEYS, SWEEP_KEYS, TOP_KEYS,
    WING_KEYS, Key, parameters_to_case_units)
from .settings import Case, EngineSettings, OptimiseSettings
from .kinematics import kinematics_from_mapping, pair_kinematics_from_mapping
from .kinematics import to_case_units as kinematics_to_case_units
from .read import CaseError, CaseErrors, options_from_mapping, wing_from_mapping

__all__ = ["BODY_KEYS", "Case", "CaseError", "CaseErrors", "kinematics_to_case_units", "ENGINE_KEYS", "EngineSettings", "FLIGHT_KEYS", "INDUCTION_KEYS", "INSECT_KEYS", "MOMENTUM_KEYS",
           "Key", "MODEL_KEYS", "MODES", "OBJECTIVES", "OPTIMISE_KEYS", "OptimiseSettings", "PAIR_NAMES", "REQUIRED",
           "RESOLUTION_KEYS", "SWEEP_KEYS", "TOP_KEYS", "WING_KEYS", "case_from_mapping", "kinematics_from_mapping",
           "load_case",
           "options_from_mapping", "pair_kinematics_from_mapping", "parameters_to_case_units", "read_yaml",
           "wing_from_mapping"]
