"""Sensitivity of force and power to the model inputs (thesis 3.4.3, Table 3-9, Figures 3-13, 3-14).

One-at-a-time change of each input of Table 3-9 by -10, -5, +5, +10 % and its effect on the total
force and the power; with `reoptimise`, the change of the optimised kinematics for the two most
sensitive inputs (Figure 3-14). Writes summary.json, sensitivity.csv (+ reoptimisation.csv).
"""
from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path
import sys
import time

import numpy as np

from .. import model
from ..case import Case, CaseError, pair_kinematics_from_mapping, parameters_to_case_units
from ..drivers.evaluation import settings_of
from ..runs.files import write_csv
from .common import figures_of_case, finish, null_stream, percent_change, run_header

# Table 3-9: key -> (Wing field, plot label, unit of the value in SI, name)
SENSITIVITY_INPUTS = {
    "R": ("span", "R", "m", "wing length"),
    "c_bar": ("mean_chord", "c̄", "m", "wing mean chord"),
    "m_wing": ("mass", "m_wing", "kg", "wing mass"),
    "C_t": ("translational_coefficient", "C_t", "-", "translational lift coefficient"),
    "C_D0": ("drag_coefficient_0", "C_D(0)", "-", "drag coefficient at alpha = 0"),
    "C_D90": ("drag_coefficient_90", "C_D(π/2)", "-", "drag coefficient at alpha = 90 deg"),
    "C_r": ("rotational_coefficient", "C_r", "-", "rotational lift coefficient"),
    "mu1": ("viscous_torque_mu1", "μ1", "-", "non-dimensional viscous torque mu_1"),
    "mu2": ("viscous_torque_mu2", "μ2", "-", "non-dimensional viscous torque mu_2"),
}
SENSITIVITY_CHANGES = (-10, -5, 5, 10)  # % of the baseline value
SENSITIVITY_DEFINITIONS = {
    "total_force_N": "F = W * |(L/W, T/W)|: the magnitude of the cycle-mean resultant of lift (vertical) and "
                     "thrust (along the flight direction) of the wing pair, W = m_insect g (the lateral forces "
                     "of the two wings cancel)",
    "power_W": "P = (P/W) * m_insect: the cycle-mean total power (aerodynamic + inertial, Eq. 3-25) of the "
               "wing pair; m_insect is not changed by m_wing",
    "change_percent": "100 (x / x_baseline - 1) for the input and for F and P",
    "sensitivity_index": "mean of |dF %| and |dP %| at -10 % and +10 % of the input (4 numbers); inputs are "
                         "ranked by it (ranking_by_force, ranking_by_power: by |dF %| or |dP %| alone)",
    "elasticity": "(d% at +10 % - d% at -10 %) / 20: % change of F (or P) per % change of the input",
    "C_t": "held at its baseline value (the case's, or Eq. 3-19 for the baseline wing) for every change, so "
           "that a change of R or c_bar does not also change C_t through the aspect ratio",
    "engine_calls": "the engine batches kinematic parameter sets, not models: each changed model input is a "
                    "separate engine call with one parameter set",
    "wing_pairs": "with two wing pairs (tandem), an input is changed by the same % on both pairs; input_value "
                  "is the forewing's",
}


def _pin_ct(case: Case) -> Case:
    """The case with C_t set explicitly to the value each wing pair uses (its own or Eq. 3-19)."""
    ins = case.insect
    pin = lambda w: replace(w, translational_coefficient=model.translational_coefficient(w))  # noqa: E731
    return replace(case, insect=replace(ins, wing=pin(ins.wing),
                                        hindwing=None if ins.hindwing is None else pin(ins.hindwing)))


def _scaled(case: Case, field_name: str, factor: float) -> Case:
    """The case with one wing input multiplied by factor (on every wing pair of the insect)."""
    ins = case.insect
    scale = lambda w: replace(w, **{field_name: getattr(w, field_name) * factor})  # noqa: E731
    return replace(case, insect=replace(ins, wing=scale(ins.wing),
                                        hindwing=None if ins.hindwing is None else scale(ins.hindwing)))


def sensitivity_screening(case: Case, engine, changes=SENSITIVITY_CHANGES, inputs=None, resolution=None):
    """One-at-a-time screening (3.4.3): returns (baseline figures, {input: [rows]}, engine calls).

    The case must have given kinematics (mode evaluate). C_t is pinned at its baseline value.
    """
    base = _pin_ct(case)
    res = resolution or case.resolution
    baseline = figures_of_case(engine, base, res)
    calls = 1
    out = {}
    for key in inputs or SENSITIVITY_INPUTS:
        field_name = SENSITIVITY_INPUTS[key][0]
        x0 = float(getattr(base.insect.wing, field_name))
        rows = [dict(change_percent=0.0, value=x0, **baseline)]
        for ch in changes:
            value = x0 * (1.0 + ch / 100.0)
            figs = figures_of_case(engine, _scaled(base, field_name, 1.0 + ch / 100.0), res)
            calls += 1
            rows.append(dict(change_percent=float(ch), value=value, **figs))
        for row in rows:
            row["force_change_percent"] = percent_change(row["total_force_N"], baseline["total_force_N"])
            row["power_change_percent"] = percent_change(row["power_W"], baseline["power_W"])
        rows.sort(key=lambda r: r["change_percent"])
        out[key] = rows
    return baseline, out, calls


def _rank(inputs_rows: dict, changes) -> list:
    lo, hi = min(changes), max(changes)
    ranking = []
    for key, rows in inputs_rows.items():
        by = {r["change_percent"]: r for r in rows}
        ends = [by[float(lo)], by[float(hi)]]
        vals = [abs(r[k]) for r in ends for k in ("force_change_percent", "power_change_percent")]
        index = float(np.nanmean(vals)) if np.any(np.isfinite(vals)) else 0.0
        span = float(hi - lo)
        ranking.append({
            "input": key, "symbol": SENSITIVITY_INPUTS[key][1], "name": SENSITIVITY_INPUTS[key][3],
            "sensitivity_index": index,
            f"force_change_percent_at_{lo:+d}": ends[0]["force_change_percent"],
            f"force_change_percent_at_{hi:+d}": ends[1]["force_change_percent"],
            f"power_change_percent_at_{lo:+d}": ends[0]["power_change_percent"],
            f"power_change_percent_at_{hi:+d}": ends[1]["power_change_percent"],
            "elasticity_force": (ends[1]["force_change_percent"] - ends[0]["force_change_percent"]) / span,
            "elasticity_power": (ends[1]["power_change_percent"] - ends[0]["power_change_percent"]) / span,
            "zero_baseline": rows[0]["value"] == 0.0,
        })
    ranking.sort(key=lambda r: -r["sensitivity_index"])
    for i, r in enumerate(ranking, 1):
        r["rank"] = i
    return ranking


def _rank_by(ranking, quantity, changes) -> list:
    """Input keys by the mean |% change| of one quantity (force or power) at the extreme changes."""
    lo, hi = min(changes), max(changes)

    def size(r):
        v = [abs(r[f"{quantity}_change_percent_at_{c:+d}"]) for c in (lo, hi)]
        return float(np.nanmean(v)) if np.any(np.isfinite(v)) else 0.0
    return [r["input"] for r in sorted(ranking, key=lambda r: -size(r))]


def _sensitivity_csv(inputs_rows: dict) -> dict:
    cols = {k: [] for k in ("input", "symbol", "change_percent", "input_value", "lift_to_weight",
                            "thrust_to_weight", "power_to_weight_W_per_kg", "total_force_N", "power_W",
                            "force_change_percent", "power_change_percent")}
    for key, rows in inputs_rows.items():
        for r in rows:
            cols["input"].append(key)
            cols["symbol"].append(SENSITIVITY_INPUTS[key][1])
            cols["change_percent"].append(r["change_percent"])
            cols["input_value"].append(r["value"])
            for k in ("lift_to_weight", "thrust_to_weight", "power_to_weight_W_per_kg", "total_force_N",
                      "power_W", "force_change_percent", "power_change_percent"):
                cols[k].append(r[k])
    return {k: np.array(v, dtype=object if k in ("input", "symbol") else float) for k, v in cols.items()}


def run_sensitivity(case: Case, out_dir, engine, changes=SENSITIVITY_CHANGES, resolution=None,
                    reoptimise=False, reoptimise_inputs=None, optimise_overrides=None, figures=True,
                    pdf=False, stream=None) -> dict:
    """The sensitivity study; writes summary.json, sensitivity.csv (+ reoptimisation.csv) and figures/."""
    out_dir = Path(out_dir)
    stream = stream or sys.stdout
    t0 = time.perf_counter()
    if reoptimise and case.mode == "evaluate":
        raise CaseError(case.path, "mode", "--reoptimise re-optimises the kinematics and needs an optimisation case "
                        "(mode: hover or level with an 'optimise:' section, e.g. cases/hawkmoth_level_V5_opt.yaml); "
                        "this is an evaluation case (mode: evaluate)")
    if not reoptimise and case.mode != "evaluate":
        raise CaseError(case.path, "mode", f"the sensitivity screening needs given kinematics (mode: evaluate); this "
                        f"is an optimisation case (mode: {case.mode}): add --reoptimise to optimise first and "
                        "screen the optimum, or pass an evaluation case such as cases/hawkmoth_table_4_1_V5.yaml")
    unknown = [k for k in (reoptimise_inputs or []) if k not in SENSITIVITY_INPUTS]
    if unknown:
        raise CaseError(case.path, None, f"unknown input {unknown[0]!r} for --inputs; allowed: "
                        + ", ".join(SENSITIVITY_INPUTS))
    if reoptimise and case.sweep:
        raise CaseError(case.path, "sweep", "--reoptimise takes one flight condition; this case sweeps "
                        f"{case.sweep[0][0]}: remove the sweep (or copy the case with one value)")
    summary = run_header(case, "sensitivity")
    reopt = None
    if reoptimise:
        opt_case = _optimisation_case(_pin_ct(case), optimise_overrides or {})
        if resolution is not None:  # the grid the optima are evaluated on, and the screening's
            opt_case = replace(opt_case, resolution=resolution)
        print(f"sensitivity: optimising the baseline of {case.name} ...", file=stream, flush=True)
        base_run = _optimise(opt_case, out_dir / "optimisations" / "baseline", engine)
        screen_case = replace(opt_case, mode="evaluate", optimise=None, compare_shapes=(),
                              parameters=pair_kinematics_from_mapping(case.path, base_run["optimum_kinematics"],
                                                                      case.n_pairs))
        reopt = {"baseline": base_run, "case": opt_case}
    else:
        screen_case = case
    baseline, inputs_rows, calls = sensitivity_screening(screen_case, engine, changes, resolution=resolution)
    ranking = _rank(inputs_rows, changes)
    res = resolution or screen_case.resolution
    summary.update({
        "definitions": SENSITIVITY_DEFINITIONS,
        "screened_kinematics": ("the optimum of the baseline optimisation (optimisations/baseline)" if reoptimise
                                else "the case's kinematics"),
        "kinematics": parameters_to_case_units(screen_case.parameters),
        "induced_flow": screen_case.options.induced_flow,
        "resolution": {"span_elements": res.span_elements, "time_steps": res.time_steps},
        "changes_percent": list(changes),
        "baseline": {**baseline, "weight_N": screen_case.insect.body_mass * model.GRAVITY,
                     "inputs": {k: float(getattr(_pin_ct(screen_case).insect.wing, v[0]))
                                for k, v in SENSITIVITY_INPUTS.items()}},
        "inputs": {k: {"symbol": SENSITIVITY_INPUTS[k][1], "name": SENSITIVITY_INPUTS[k][3],
                       "wing_field": SENSITIVITY_INPUTS[k][0], "unit": SENSITIVITY_INPUTS[k][2],
                       "rows": rows} for k, rows in inputs_rows.items()},
        "ranking": ranking,
        "most_sensitive": [r["input"] for r in ranking[:2]],
        "ranking_by_force": _rank_by(ranking, "force", changes),
        "ranking_by_power": _rank_by(ranking, "power", changes),
        "engine_calls": calls,
        "note": f"the engine batches kinematic parameter sets, not models: the {calls} models (baseline and "
                f"{calls - 1} changed inputs) were {calls} separate engine calls",
        "settings": settings_of(screen_case, engine),
    })
    write_csv(out_dir / "sensitivity.csv", _sensitivity_csv(inputs_rows))
    if reoptimise:
        chosen = list(reoptimise_inputs or summary["most_sensitive"])
        summary["reoptimisation"] = _reoptimise(reopt["case"], reopt["baseline"], chosen, changes, out_dir, engine,
                                                stream)
    return finish(summary, out_dir, t0, figures, pdf)


def _optimisation_case(case: Case, overrides: dict) -> Case:
    o = case.optimise
    changes = {k: v for k, v in overrides.items() if v is not None}
    if changes:
        o = replace(o, **changes)
    return replace(case, optimise=o)


def _optimise(case: Case, out_dir, engine) -> dict:
    from ..drivers.optimisation import run_optimisation

    s = run_optimisation(case, out_dir, engine, stream=null_stream(), figures=False, replace=True)  # the study owns it
    if s.get("stop_reason") == "interrupted":
        raise KeyboardInterrupt
    return {
        "run_dir": str(out_dir), "optimum_kinematics": s["optimum_kinematics"],
        "lift_to_weight": s["lift_to_weight"], "thrust_to_weight": s["thrust_to_weight"],
        "power_to_weight_W_per_kg": s["power_to_weight_W_per_kg"]["total"],
        "feasible_at_full_resolution": s["feasible_at_full_resolution"], "iterations": s["iterations"],
        "stop_reason": s["stop_reason"], "free_parameters": s["free_parameters"], "bounds": s["bounds"],
    }


def _flat_kinematics(kin: dict) -> dict:
    """{'forewing': {...}, 'hindwing': {...}} -> {'forewing.key': ...}; one pair stays as it is."""
    if "forewing" in kin:
        return {f"{pair}.{k}": v for pair, sub in kin.items() for k, v in sub.items()}
    return dict(kin)


def _reoptimise(opt_case: Case, baseline: dict, inputs, changes, out_dir, engine, stream) -> dict:
    """Figure 3-14: re-optimise with each chosen input changed; kinematics in % of the baseline optimum."""
    o = opt_case.optimise
    free = baseline["free_parameters"]
    bounds = baseline["bounds"]
    runs = []
    rows = {k: [] for k in ("input", "input_change_percent", "parameter", "baseline_value", "optimum_value",
                            "change_percent_of_baseline", "change_percent_of_range")}

    def add_row(key, ch, name, b, v, width):
        rows["input"].append(key)
        rows["input_change_percent"].append(float(ch))
        rows["parameter"].append(name)
        rows["baseline_value"].append(b)
        rows["optimum_value"].append(v)
        rows["change_percent_of_baseline"].append(percent_change(v, b))
        rows["change_percent_of_range"].append(100.0 * (v - b) / width if width else float("nan"))

    for key in inputs:
        field_name = SENSITIVITY_INPUTS[key][0]
        x0 = float(getattr(opt_case.insect.wing, field_name))
        for ch in changes:
            label = f"{key}_{ch:+d}pct"
            print(f"sensitivity: re-optimising with {key} {ch:+d} % ...", file=stream, flush=True)
            run = _optimise(_scaled(opt_case, field_name, 1.0 + ch / 100.0), out_dir / "optimisations" / label,
                            engine)
            kin_change = {}
            base_kin = _flat_kinematics(baseline["optimum_kinematics"])
            run_kin = _flat_kinematics(run["optimum_kinematics"])
            for name in free:
                b, v = float(base_kin[name]), float(run_kin[name])
                lo, hi = bounds[name]
                add_row(key, ch, name, b, v, hi - lo)
                kin_change[name] = percent_change(v, b)
            add_row(key, ch, "power_to_weight_W_per_kg", baseline["power_to_weight_W_per_kg"],
                    run["power_to_weight_W_per_kg"], 0.0)
            runs.append({"input": key, "input_change_percent": float(ch), "input_value": x0 * (1.0 + ch / 100.0),
                         **run, "kinematics_change_percent_of_baseline": kin_change,
                         "power_change_percent": percent_change(run["power_to_weight_W_per_kg"],
                                                          baseline["power_to_weight_W_per_kg"])})
    write_csv(Path(out_dir) / "reoptimisation.csv",
              {k: np.array(v, dtype=object if k in ("input", "parameter") else float) for k, v in rows.items()})
    return {
        "inputs": list(inputs), "changes_percent": list(changes), "baseline": baseline, "runs": runs,
        "search": {"max_iterations": o.max_iterations,
                   "particles": o.particles or o.particles_per_dimension * len(free),
                   "search_resolution": asdict(o.search_resolution or opt_case.resolution),
                   "full_resolution": asdict(opt_case.resolution), "seed": o.seed},
        "note": "every optimisation uses the same seed and settings, so the changes are the input's, plus the "
                "scatter of the swarm between nearby problems; a change in % of a baseline near 0 (an offset "
                "or phase) is large by construction: reoptimisation.csv also gives it in % of the search range",
    }
