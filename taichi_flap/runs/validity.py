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


def motionless(case, result) -> bool:
    """At rest (`at_rest`), or any form whose wing angles do not change over the cycle's grid, at
    no flight speed (the engine's angle histories; a result without them is not judged)."""
    if at_rest(case):
        return True
    angles = [result.get(k) for k in ("weaving_angle_by_pair", "flapping_angle_by_pair", "pitching_angle_by_pair")]
    if case.flight.speed != 0 or any(a is None for a in angles):
        return False
    return all(np.ptp(np.asarray(a, dtype=float), axis=1).max() == 0.0 for a in angles)


def no_disc(case, result) -> bool:
    """A wing pair whose stroke sweeps no disc (its weaving angle constant over the grid) under the
    momentum model's swept disc (Eq. M-1): its induced velocity is undefined (docs/MODEL.md 6b)."""
    phi = result.get("weaving_angle_by_pair")
    if phi is None or case.options.induced_flow != "momentum" or case.options.disc_area != "swept":
        return False
    return bool(np.any(~(np.ptp(np.asarray(phi, dtype=float), axis=1) > 0.0)))


AT_REST = ("the wing is at rest (no stroke, deviation or rotation over the cycle and no flight speed): "
           "with no air speed the force coefficients are 0/0")
NO_DISC = ("the stroke sweeps no disc (the weaving angle does not change over the cycle): the momentum "
           "balance of induced_flow: momentum (disc_area: swept) has no disc area, so the induced flow and "
           "every figure with it are undefined; give the stroke an amplitude, or use disc_area: full or "
           "induced_flow: thesis or off")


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
    still, discless = motionless(case, result), no_disc(case, result)
    if still:
        warnings.append(AT_REST + ": the figures that divide by it are undefined")
    elif discless:
        warnings.append(NO_DISC)
    elif not math.isfinite(mach) or mach > INCOMPRESSIBLE_MACH_MAX:
        speed = f"reaches Mach {mach:.3g}" if math.isfinite(mach) else "is not finite"
        warnings.append(f"the air speed relative to the wing {speed} at 75 % span (above Mach "
                        f"{INCOMPRESSIBLE_MACH_MAX}): the model assumes incompressible flow, so its figures are "
                        "outside its validity (check frequency_hz and the amplitudes)")
    if still:
        reason = AT_REST
    elif discless:
        reason = NO_DISC
    elif warnings:
        reason = "not finite: " + warnings[0]
    else:
        reason = "not finite (NaN or infinite) in the engine's result: the inputs lie outside what the model evaluates"
    highest = max((n for layout in getattr(case, "layouts", ()) or () for n in layout.harmonics), default=0)
    n_t = case.resolution.time_steps
    if 2 * highest >= n_t - 1:  # the grid samples a cycle at n_t - 1 intervals: harmonics from (n_t - 1)/2 alias
        warnings.append(f"a Fourier series of {highest} harmonics on a grid of {n_t} time steps: harmonics of order "
                        f"(n_t - 1)/2 = {(n_t - 1) / 2:g} and above are not resolved (they alias onto lower ones); "
                        f"raise resolution.time_steps above {2 * highest + 1}")
    undefined = {path: reason for path in non_finite(summary)}
    if undefined:
        out["undefined"] = undefined
    if warnings:
        out["warnings"] = warnings
    return out
