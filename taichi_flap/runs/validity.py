"""Outputs the model cannot define, and inputs outside what it models: reported, never hidden.

A summary value that is not finite (0/0, overflow) is written as `null` in strict JSON
(taichi_flap.runs.files.write_json) and listed under `undefined` with the reason; inputs beyond the
model's assumptions give a line under `warnings`. Both appear only when there is something to say.
"""
from __future__ import annotations

import math

import numpy as np

from ..model.parameters import I_FLAPPING_AMPLITUDE, I_PITCHING_AMPLITUDE, I_WEAVING_AMPLITUDE, N_PARAMETERS

# Speed of sound in the model's air (rho = 1.225 kg/m^3 is the ISA sea-level density, 15 degC).
SPEED_OF_SOUND_M_S = 340.3
# Incompressible flow, which the quasi-steady force coefficients assume: density changes stay below
# about 5 % up to Mach 0.3 (the usual engineering bound). Insects fly at Mach < 0.1.
INCOMPRESSIBLE_MACH_MAX = 0.3


def at_rest(case) -> bool:
    """No flight speed and no stroke, deviation or rotation amplitude on any wing pair (the
    14-parameter form; a Fourier or time-series pair is not judged here)."""
    if case.layouts:
        return False
    p = np.asarray(case.parameters).reshape(-1, N_PARAMETERS)
    moving = p[:, [I_WEAVING_AMPLITUDE, I_FLAPPING_AMPLITUDE, I_PITCHING_AMPLITUDE]]
    return case.flight.speed == 0 and not np.any(moving)


def peak_mach(result) -> float:
    """The largest relative air speed at 75 % span over the cycle, over the speed of sound."""
    w = np.abs(np.asarray(result["w_rel_75"], dtype=float))
    return float(np.max(w)) / SPEED_OF_SOUND_M_S if w.size else 0.0


def non_finite(obj, prefix="") -> list:
    """Dotted paths of the float values that are NaN or infinite."""
    if isinstance(obj, dict):
        return [p for k, v in obj.items() for p in non_finite(v, f"{prefix}{k}.")]
    if isinstance(obj, (list, tuple)):
        return [p for i, v in enumerate(obj) for p in non_finite(v, f"{prefix}{i}.")]
    if isinstance(obj, (float, np.floating)) and not math.isfinite(obj):
        return [prefix.rstrip(".")]
    return []


def report(case, summary: dict, result) -> dict:
    """{'undefined': {path: reason}, 'warnings': [...]}, each only when not empty."""
    out = {}
    mach = peak_mach(result)
    warnings = []
    if not math.isfinite(mach) or mach > INCOMPRESSIBLE_MACH_MAX:
        speed = f"reaches Mach {mach:.3g}" if math.isfinite(mach) else "is not finite"
        warnings.append(f"the air speed relative to the wing {speed} at 75 % span (above Mach "
                        f"{INCOMPRESSIBLE_MACH_MAX}): the model assumes incompressible flow, so its figures are "
                        "outside its validity (check frequency_hz and the amplitudes)")
    if at_rest(case):
        reason = ("the wing is at rest (no stroke, deviation or rotation amplitude and no flight speed): "
                  "with no air speed the force coefficients are 0/0")
    elif warnings:
        reason = "not finite: " + warnings[0]
    else:
        reason = "not finite (NaN or infinite) in the engine's result: the inputs lie outside what the model evaluates"
    undefined = {path: reason for path in non_finite(summary)}
    if undefined:
        out["undefined"] = undefined
    if warnings:
        out["warnings"] = warnings
    return out
