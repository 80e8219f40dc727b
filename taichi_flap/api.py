"""The Python API: load a case, evaluate one or a batch of kinematics given by name and unit,
get results keyed like summary.json with histories for any member, run an optimisation or a
sweep. Taichi is initialised once, on first use, with the case's engine settings (docs/API.md).

    >>> from taichi_flap import api
    >>> case = api.load_case("hawkmoth_hover_sun_du")            # a bundled case, or a path
    >>> batch = api.evaluate(case, weaving_amplitude_deg=[55.0, 60.5], resolution=(20, 200))
    >>> len(batch)
    2
    >>> sorted(batch.summary(1)["power_to_weight_W_per_kg"])
    ['aero', 'inertial', 'total', 'total_perfect_elastic_storage', 'total_zero_elastic_storage']
"""
from __future__ import annotations

from dataclasses import replace
import os
from pathlib import Path

import numpy as np

from . import model  # noqa: F401 (api.model.Resolution in docs/API.md)
from .case import PAIR_NAMES, Case, load_case as _load_case_file
from .case.kinematics import to_case_units
from .model.parameters import FIELD_ALIASES

__all__ = ["load_case", "engine", "evaluate", "Results", "optimise", "sweep", "kinematics_of"]

_ENGINE = {}


def load_case(case) -> Case:
    """A Case from a path, a bundled case's name (cases/<name>.yaml) or a Case (returned as is)."""
    if isinstance(case, Case):
        return _rechecked(case)
    if not isinstance(case, (str, os.PathLike)) or not str(case):
        raise TypeError(f"load_case: give a case file's path, a bundled case's name or a Case, got "
                        f"{type(case).__name__} {str(case)[:80]!r}")
    path = Path(case)
    if not path.exists() and not path.suffix:
        from .cases import case_path

        path = case_path(str(case) + ".yaml")
    return _load_case_file(path)


def _rechecked(case: Case) -> Case:
    """A Case built or changed in Python (e.g. `dataclasses.replace(case.optimise, particles=1)`)
    passes the case loader's checks again, with its messages: each scalar `optimise` setting by the
    schema's rule, then the rules across keys (swarm size, names, grids)."""
    from .case import rules
    from .case.read import checked
    from .case.schema import OPTIMISE_KEYS, SCALAR_KINDS

    if case.optimise is not None:
        for key in OPTIMISE_KEYS.values():
            value = getattr(case.optimise, key.field, None)
            if key.kind in SCALAR_KINDS and key.check is not None and value is not None:
                shown = value / key.si_factor if key.si_factor != 1.0 else value
                checked(case.path, f"optimise.{key.name}", shown, key.kind, key.check)
    rules.check_case(case)
    return case


def engine(arch="cpu", precision="f64", threads=None):
    """The process's Taichi engine (ti.init runs once; later calls with the same settings reuse it,
    different settings raise, as Taichi cannot be re-initialised in one process)."""
    key = (arch, precision, threads)
    if key not in _ENGINE:
        import contextlib
        import io

        from .engine.taichi_engine import Engine

        _ENGINE.clear()
        with contextlib.redirect_stdout(io.StringIO()):  # Taichi's start-up banner, transparently
            _ENGINE[key] = Engine(arch=arch, precision=precision, threads=threads)
    return _ENGINE[key]


def _engine_for(case):
    return engine(case.engine.arch, case.engine.precision, case.engine.threads)


def kinematics_of(case: Case) -> dict:
    """The case's kinematics in case units, keyed as in a case file (one pair: the keys; two pairs:
    'forewing' and 'hindwing'; a Fourier series as its blocks)."""
    if not isinstance(case, Case):
        raise TypeError(f"kinematics_of: give a Case (api.load_case), got {type(case).__name__}")
    return to_case_units(case.parameters, case.pair_layouts)


def _checked_changes(case: Case, changes: dict) -> dict:
    """The keyword values of `evaluate`, checked with the case loader's declarations and messages
    (taichi_flap.model.parameters: each parameter's type and range, e.g. K in (0, 1], f > 0, N in {1, 2}):
    {key: float array (n,) or float}, in case units before any alias factor. A CaseError (path
    '<api>') names the keyword; a key or pair that does not exist is a KeyError."""
    from .case.read import CaseError, checked
    from .model.parameters import BY_KEY

    where = f"{case.path or case.name} (api.evaluate)"
    n_pairs = len(case.pair_layouts)
    out, targets = {}, {}
    for key, value in changes.items():
        pair_name, _, name = str(key).rpartition(".")
        if pair_name and (pair_name not in PAIR_NAMES or PAIR_NAMES.index(pair_name) >= n_pairs):
            raise KeyError(f"{key!r}: no wing pair {pair_name!r} in this case (pairs: "
                           f"{', '.join(PAIR_NAMES[:n_pairs])}" + ("; a plain key changes the only pair)" if n_pairs == 1 else ")"))
        target = FIELD_ALIASES[name][0] if name in FIELD_ALIASES else name
        if (pair_name, target) in targets:
            raise CaseError(where, key, f"gives {target} a second time (with {targets[pair_name, target]}); keep one of the two")
        targets[pair_name, target] = key
        values = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
        if np.ndim(value) > 1 or not values:
            raise CaseError(where, key, f"must be a number or a non-empty list of numbers, got {value!r}")
        p = BY_KEY.get(target)
        factor = FIELD_ALIASES[name][1] if name in FIELD_ALIASES else 1.0
        kind = "int" if p is not None and p.integer else "float"
        check = p.check if p is not None else (lambda v: (np.isfinite(v), "must be finite"))
        got = [checked(where, key, v.item() if isinstance(v, np.generic) else v, kind, None) for v in values]
        for v in got:
            checked(where, key, v * factor, kind, check)
        out[key] = np.array(got, dtype=float) if np.ndim(value) == 1 else float(got[0])
    return out


def _resolution(case: Case, resolution):
    """resolution=(span elements, time steps) or a model.Resolution, checked as the case's section."""
    from .case.schema import RESOLUTION_KEYS
    from .case.read import CaseError, section

    if resolution is None:
        return case.resolution
    if isinstance(resolution, model.Resolution):
        resolution = (resolution.span_elements, resolution.time_steps)
    if not isinstance(resolution, (tuple, list)) or len(resolution) != 2:
        raise CaseError(f"{case.path or case.name} (api.evaluate)", "resolution",
                        f"must be (span_elements, time_steps), got {resolution!r}")
    return model.Resolution(**section(f"{case.path or case.name} (api.evaluate)",
                                      dict(zip(("span_elements", "time_steps"), resolution)), "resolution",
                                      RESOLUTION_KEYS))


def _batch(case: Case, changes: dict) -> np.ndarray:
    """The case's parameter vector repeated, with `changes` {key: value or list} in case units.
    Keys as in the case's kinematics; for two pairs 'forewing.key' or 'hindwing.key' (a plain key
    changes both pairs). Lists must all have one length: the batch size."""
    layouts = case.pair_layouts
    sizes = {len(v) for v in changes.values() if np.ndim(v) == 1}
    if len(sizes) > 1:
        raise ValueError(f"the lists of values must have one length, got {sorted(sizes)}")
    n = sizes.pop() if sizes else 1
    offsets = np.cumsum([0] + [lay.width for lay in layouts])
    values = np.concatenate([lay.from_kernel(case.parameters[offsets[w]:offsets[w + 1]])
                             for w, lay in enumerate(layouts)])
    batch = np.repeat(values[None, :], n, axis=0)
    for key, value in changes.items():
        pair_name, _, name = key.rpartition(".")
        pairs = [PAIR_NAMES.index(pair_name)] if pair_name else range(len(layouts))
        for w in pairs:
            keys = layouts[w].keys
            factor = 1.0
            if name in FIELD_ALIASES and name not in keys:  # the field's names, e.g. stroke_amplitude_deg
                target, factor, _ = FIELD_ALIASES[name]
                name = target
            if name not in keys:
                import difflib

                near = difflib.get_close_matches(name, keys, n=1)
                raise KeyError(f"{name!r} is not a kinematics key of pair {w} ({layouts[w].form})"
                               + (f"; did you mean {near[0]!r}?" if near else f"; keys: {', '.join(keys)}"))
            batch[:, offsets[w] + keys.index(name)] = np.asarray(value, dtype=float) * factor
    return np.concatenate([lay.to_kernel(batch[:, offsets[w]:offsets[w + 1]]) for w, lay in enumerate(layouts)],
                          axis=1)


class Results:
    """The results of a batch: `len()`, `summary(i)` (the figures of summary.json), `history(i)`
    (the columns of time_history.csv, evaluated for member i on request), `array(key)` (engine arrays)."""

    def __init__(self, case: Case, params: np.ndarray, raw: dict, resolution):
        self.case, self.params, self.raw, self.resolution = case, params, raw, resolution

    def __len__(self):
        return self.params.shape[0]

    def array(self, key) -> np.ndarray:
        """An engine output over the batch (e.g. 'lift_to_weight', 'power_total_per_kg')."""
        return self.raw[key]

    def summary(self, i=0) -> dict:
        """Member i's figures with the keys of summary.json (lift_to_weight, thrust_to_weight,
        power_to_weight_W_per_kg {aero, inertial, total}, mean_lift_coefficient, ..., induction)
        and its kinematics in case units."""
        from .drivers.evaluation import figures_of

        out = figures_of(self.raw, i)
        out["kinematics"] = to_case_units(self.params[i], self.case.pair_layouts)
        return out

    def history(self, i=0) -> dict:
        """Member i's time histories, the columns of time_history.csv (time_s, lift_to_weight, ...,
        weaving_angle_deg, ...; docs/OUTPUTS.md), with and without induced flow."""
        from .drivers.evaluation import evaluate_case, history_columns

        member = replace(self.case, parameters=self.params[i], resolution=self.resolution)
        on, off = evaluate_case(member, _engine_for(self.case))
        return history_columns(on, off, member)


def evaluate(case, resolution=None, **kinematics) -> Results:
    """Evaluate the case's kinematics with `kinematics` changed (case keys and units; a list per key
    makes a batch). resolution: (span elements, time steps) or a model.Resolution (default: the case's).

    >>> r = evaluate("hawkmoth_hover_sun_du", pitching_amplitude_deg=[28.0, 32.0], resolution=(20, 200))
    >>> [round(r.summary(i)["lift_to_weight"], 3) for i in range(len(r))]  # doctest: +SKIP
    """
    case = load_case(case)
    resolution = _resolution(case, resolution)
    params = _batch(case, _checked_changes(case, kinematics))
    given = set()
    for key in kinematics:
        pair_name, _, name = str(key).rpartition(".")
        name = FIELD_ALIASES[name][0] if name in FIELD_ALIASES else name
        given |= {f"{pair_name}.{name}", name} if pair_name else {name, *(f"{p}.{name}" for p in PAIR_NAMES)}
    free = sorted(k for k in (case.optimise.bounds if case.optimise is not None else {}) if k not in given)
    if free or not np.all(np.isfinite(params)):  # an optimisation case: its free parameters have no value
        raise ValueError(f"case {case.name!r} (mode {case.mode}) leaves kinematics without a value (its free "
                         f"parameters{': ' + ', '.join(free) if free else ''}); give them as keywords, or "
                         "evaluate an evaluation case")
    raw = _engine_for(case).evaluate(params, case.insect, case.flight, case.options, resolution,
                                     layouts=case.layouts or None)
    return Results(case, params, raw, resolution)


def optimise(case, out_dir, resume=False, figures=True, replace=False) -> dict:
    """Run the case's optimisation (mode hover, level or accelerating; a sweep runs one per value)
    into out_dir, as `python -m taichi_flap run`; returns its summary (summary.json). A used
    out_dir is refused unless resume, or replace (its old run deleted first), as with `--replace`."""
    case = load_case(case)
    if not isinstance(out_dir, (str, os.PathLike)) or not str(out_dir):
        raise TypeError(f"optimise: out_dir must be a folder's path, got {type(out_dir).__name__}")
    if case.mode == "evaluate":
        raise ValueError(f"case {case.name!r} has mode evaluate; give an optimisation case")
    if case.sweep:
        return sweep(case, out_dir, resume=resume, replace=replace)
    from .studies.multistart import is_multistart, run_multistart

    if is_multistart(case.optimise):  # seeds / restarts: one task per seed (docs/SCALING.md)
        eng = _engine_for(case) if case.optimise.executor == "in_process" else None
        return run_multistart(case, out_dir, eng, resume=resume, figures=figures, replace=replace)
    from .drivers.optimisation import run_optimisation

    return run_optimisation(case, out_dir, _engine_for(case), resume=resume, figures=figures, replace=replace)


def sweep(case, out_dir, resume=False, replace=False) -> dict:
    """Run the case's sweep (one optimisation per value) into out_dir; returns its summary."""
    case = load_case(case)
    if not case.sweep:
        raise ValueError(f"case {case.name!r} has no sweep")
    from .studies.sweep import run_sweep

    eng = _engine_for(case) if case.optimise.executor == "in_process" else None
    return run_sweep(case, out_dir, eng, resume=resume, replace=replace)
