"""Rules of a case that span several keys, or that the key-by-key schema cannot see: sections the
mode does not use, a name that must stay a plain folder name, chord tables of numbers, a wing that
has chord on the grid, a swarm of at least two, an objective that is not constant, sweep values
within the key's range and distinct. Each rule raises `CaseError` naming the file and the key.

`check_mapping` runs on the raw mapping before it is read key by key; `check_case` on the loaded
case (it needs the grid and the free parameters).
"""
from __future__ import annotations

import math
import re

import numpy as np

from .. import model
from .read import CaseError, typed
from .space import ParameterSpace

# A case name becomes a folder name (runs/<name>, a sweep's <name>_V_1): letters, digits and
# . _ + -, not starting with a dot, so that it can never name a path outside its folder.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,99}")

# What each mode does not read: giving it anyway is refused, not ignored.
UNUSED = {
    "evaluate": {"optimise": "an evaluation takes its kinematics from 'kinematics:'; set mode: hover, "
                             "level or accelerating to optimise"},
    "optimisation": {"kinematics": "an optimisation searches the kinematics within optimise.parameters; "
                                   "give fixed values there",
                     "compare_shapes": "only an evaluation compares wing shapes"},
}


def check_mapping(path, data: dict, mode: str):
    """Rules on the raw mapping (after the top-level keys and the mode are known to be valid)."""
    unused = UNUSED["evaluate" if mode == "evaluate" else "optimisation"]
    for key, why in unused.items():
        if key in data:
            raise CaseError(path, key, f"not used in mode '{mode}' ({why}); remove it")
    if data.get("compare_shapes") is not None and not isinstance(data["compare_shapes"], list):
        raise CaseError(path, "compare_shapes", f"must be a list of shapes, got {data['compare_shapes']!r}")
    if data.get("description") is not None and not isinstance(data["description"], str):
        raise CaseError(path, "description", f"must be text, got {type(data['description']).__name__}")
    insect = data.get("insect")
    for wing in ("wing", "hindwing"):
        table = insect.get(wing, {}) if isinstance(insect, dict) else None
        table = table.get("chord_table") if isinstance(table, dict) else None
        if isinstance(table, dict):
            for column in ("span", "chord"):
                values = table.get(column)
                if isinstance(values, list) and any(isinstance(v, bool) or not isinstance(v, (int, float))
                                                    for v in values):
                    raise CaseError(path, f"insect.{wing}.chord_table",
                                    f"'{column}' must be a list of numbers, got {values!r}")


def check_sweep_values(path, key, values, check):
    """Sweep values: numbers, each allowed for `key` by its own `check`, no two equal."""
    if not isinstance(values, list) or not values:
        raise CaseError(path, f"sweep.{key}", "must be a non-empty list of numbers")
    out = []
    for v in values:
        v = typed(path, f"sweep.{key}", v, "float")
        ok, msg = check(v)
        if not ok:
            raise CaseError(path, f"sweep.{key}", f"values {msg}, got {v!r}")
        if v in out:
            raise CaseError(path, f"sweep.{key}", f"values must be distinct, {v!r} is given twice")
        out.append(v)
    return out


def check_case(case):
    """Rules on the loaded case."""
    path = case.path
    if not NAME_PATTERN.fullmatch(case.name) or ".." in case.name:
        raise CaseError(path, "name", "must be a plain folder name of letters, digits and . _ + - (at most 100, "
                                      f"not starting with '.', no '/' or '..'), got {case.name!r}"
                                      + ("" if "name" in case.raw else " (from the file name)"))
    _check_magnitudes(path, case)
    grids = {"resolution.span_elements": case.resolution.span_elements}
    o = case.optimise
    if o is not None and o.search_resolution is not None:
        grids["optimise.search_resolution.span_elements"] = o.search_resolution.span_elements
    _check_chord_on_grid(path, case, grids)
    _check_flight_path(path, case)
    if o is None:
        return
    n_free, n_particles = _free_parameters(case), swarm_size(case)
    if n_particles < 2:
        raise CaseError(path, "optimise.particles_per_dimension",
                        f"gives a swarm of {n_particles} particle for {n_free} free parameter; the swarm "
                        "needs at least 2 (raise it or give optimise.particles)")
    if o.scheduler and o.executor != "dask":  # (it was ignored silently)
        raise CaseError(path, "optimise.scheduler", f"is used by executor: dask only; this case's executor is "
                                                    f"{o.executor!r} (set executor: dask, or remove scheduler)")
    if o.global_phase == "cmaes":
        _check_cmaes(path, o)
    if o.seeds is None and o.restarts and o.seed + o.restarts - 1 > 2**63 - 1:
        raise CaseError(path, "optimise.restarts", f"seeds {o.seed} .. {o.seed + o.restarts - 1} go beyond "
                                                   "2**63 - 1, the largest seed; lower seed or restarts")
    speeds = [v for k, v in case.sweep if k == "speed_m_s"] or [case.flight.speed]
    if o.objective == "max_efficiency" and min(speeds) == 0:
        raise CaseError(path, "optimise.objective",
                        "'max_efficiency' maximises eta = T V / P (Eq. 3-47), which is 0 for every kinematics "
                        "at flight speed 0: use min_power in hover")


def _check_cmaes(path, o):
    """global_phase cmaes: pycma importable, and no swarm-only key given (it would be ignored)."""
    from ..optimise.cmaes import INSTALL

    for key in ("islands", "island_restart_window", "island_restart_tolerance", "swarm_stop"):
        if getattr(o, key) is not None:
            raise CaseError(path, f"optimise.{key}", "is a setting of the particle swarm (global_phase: pso); this "
                                                     "case's global_phase is cmaes: remove it")
    try:
        import cma  # noqa: F401 (pycma, the optional extra `cmaes`)
    except ImportError:
        raise CaseError(path, "optimise.global_phase", f"cmaes needs pycma, which is not installed: {INSTALL}; "
                                                       "or use global_phase: pso (the default)") from None


def _check_flight_path(path, case):
    """A climb angle needs a path: a speed > 0 (at every speed of a sweep), and no hover mode."""
    if case.flight.climb_angle == 0.0:
        return
    speeds = [v for k, v in case.sweep if k == "speed_m_s"] or [case.flight.speed]
    if min(speeds) <= 0.0:
        raise CaseError(path, "flight.climb_angle_deg",
                        "needs a flight speed > 0: at V = 0 there is no flight path to climb along (hover); "
                        "give flight.speed_m_s > 0 (a vertical climb is climb_angle_deg: 90 with its speed)")
    if case.mode == "hover":
        raise CaseError(path, "flight.climb_angle_deg",
                        "is not used by mode: hover (the insect hovers in place); use mode: level for a "
                        "steady climb or descent along the path, or evaluate")


def _check_magnitudes(path, case):
    """Values valid one by one that the arithmetic cannot carry: a body too light to weigh anything
    in floating point (W = m g underflows: a division by zero), a wing thicker than its chord (b_t^2
    of the added mass overflows at 1e308 mm)."""
    from ..model import GRAVITY

    weight = case.insect.body_mass * GRAVITY
    if not (math.isfinite(weight) and weight > 0.0):
        raise CaseError(path, "insect.body_mass_mg", f"gives a weight of {weight:g} N, which the figures divide by; "
                                                     "give a mass an insect can have")
    for name, wing in zip(("wing", "hindwing"), case.insect.pairs):
        if wing.thickness > wing.mean_chord:
            raise CaseError(path, f"insect.{name}.thickness_mm", f"{wing.thickness * 1e3:g} mm is more than the "
                                                                 f"mean chord ({wing.mean_chord * 1e3:g} mm): a wing is thin")


def _free_parameters(case) -> int:
    return len(ParameterSpace(case.optimise, case.n_pairs, case.layouts).free)


def swarm_size(case) -> int:
    """The number of particles: optimise.particles, or particles_per_dimension per free parameter."""
    o = case.optimise
    return o.particles or o.particles_per_dimension * _free_parameters(case)


def _check_chord_on_grid(path, case, grids):
    for name, wing in zip(("wing", "hindwing"), case.insect.pairs):
        # lengths far beyond any insect's over- or underflow in the derived geometry (area s c,
        # aspect ratio s^2 / S, second moment c s^3, ...): their 4th powers must be finite numbers > 0
        try:
            powers = (wing.span ** 4, wing.mean_chord ** 4, wing.span ** 3 * wing.mean_chord)
        except OverflowError:
            powers = (math.inf,)
        if not all(math.isfinite(x) and x > 0 for x in powers):
            raise CaseError(path, f"insect.{name}", "span_mm and mean_chord_mm are too large or too small for the "
                                                    f"wing's geometry to be computed: {wing.span * 1e3:g} mm x "
                                                    f"{wing.mean_chord * 1e3:g} mm")
        for key, n_span in grids.items():
            if not np.any(model.span_stations(wing, n_span)[2] > 0):
                raise CaseError(path, f"insect.{name}.chord_table",
                                f"the chord is zero at all {n_span} span stations of the grid ({key}: "
                                f"{n_span}), so the wing has no area there and every figure is 0/0: "
                                "refine the grid or the table")
