"""Evaluate a case whose kinematics are given: the figures of an evaluation run folder.

Joins a Case to the Engine; writes summary.json, time_history.csv, spanwise.npz and figures/
through results/plots (docs/OUTPUTS.md).
"""
from __future__ import annotations

from dataclasses import asdict
import datetime as _dt
import math
from pathlib import Path
import time

import numpy as np

from .. import __version__, model
from ..model.cycle_means import treated_power
from ..runs import folder as run_folder
from . import spanwise
from ..case import PAIR_NAMES, Case, kinematics_to_case_units
from ..runs.warnings import evaluation_warnings, warning
from ..runs.names import SPANWISE, TIME_HISTORY, pair_prefix
from ..model.options import history_element
from ..model.parameters import FORM_PARAMETERS_14, I_STROKE_PLANE, I_WEAVING_PHASE, split_pairs
from ..runs.files import write_csv, write_json

SUMMARY_KEYS = ("lift_to_weight", "thrust_to_weight", "mean_lift_coefficient", "mean_drag_coefficient")


def figures_of(result: dict, i: int = 0) -> dict:
    """The summary figures of parameter set i of an engine result."""
    out = {k: float(result[k][i]) for k in SUMMARY_KEYS}
    out["power_to_weight_W_per_kg"] = {
        "aero": float(result["power_aero_per_kg"][i]),
        "inertial": float(result["power_inertial_per_kg"][i]),
        "total": float(result["power_total_per_kg"][i]),  # aero + inertial, each treated (negative_power)
        # the field's two elastic-storage limits of the total (docs/MODEL.md section 10)
        "total_zero_elastic_storage": float(result["power_total_zero_storage_per_kg"][i]),
        "total_perfect_elastic_storage": float(result["power_total_perfect_storage_per_kg"][i]),
    }
    if "lift_to_weight_by_pair" in result and result["lift_to_weight_by_pair"].shape[1] == 2:
        out["by_pair"] = {
            name: {"lift_to_weight": float(result["lift_to_weight_by_pair"][i, w]),
                   "thrust_to_weight": float(result["thrust_to_weight_by_pair"][i, w]),
                   "power_aero_W_per_kg": float(result["power_aero_per_kg_by_pair"][i, w]),
                   "power_inertial_W_per_kg": float(result["power_inertial_per_kg_by_pair"][i, w])}
            for w, name in enumerate(PAIR_NAMES)}
    out["induced_power"] = {  # docs/MODEL.md section 6b, Eq. M-7
        "ideal_W_per_kg": float(result["ideal_induced_power_per_kg"][i]),
        "factor_k": (float(result["induced_power_factor"][i]) if np.isfinite(result["induced_power_factor"][i])
                     else None),  # None where no air is pushed along t̂ (P_ideal = 0)
        "disc_area_m2_by_pair": [float(x) for x in result["disc_area_m2_by_pair"][i]],
        "induced_velocity_m_s_by_pair": [float(x) for x in result["induced_velocity_by_pair"][i]],
    }
    out["induction"] = {
        "mean_iterations": float(result["induction_mean_iterations"][i]),
        # the momentum solve counts full-grid passes, a coarse pass 1/m (docs/MODEL.md 6b): not always whole
        "max_iterations": _whole_or_float(result["induction_max_iterations"][i]),
        "not_converged_fraction": float(result["induction_not_converged_fraction"][i]),
        "limited_fraction": float(result["induction_limited_fraction"][i]),
        "degenerate_fraction": float(result["induction_degenerate_fraction"][i]),
    }
    return out


WING_KEYS = {"span": "span_m", "mean_chord": "mean_chord_m", "mass": "mass_kg", "thickness": "thickness_m",
             "chord_table_span": "chord_table_r_over_R", "chord_table_chord": "chord_table_chord_over_R"}  # SI, suffixed


def _wing_description(wing: model.Wing, induced_flow: str) -> dict:
    return {
        **{WING_KEYS.get(k, k): (list(v) if isinstance(v, tuple) else v) for k, v in asdict(wing).items()},
        "derived": {
            "wing_area_m2": model.wing_area(wing),
            "aspect_ratio": model.aspect_ratio(wing),
            "translational_coefficient_used": model.translational_coefficient(wing, induced_flow),
            "radius_of_gyration_m": model.radius_of_gyration(wing),
        },
    }


def insect_description(insect: model.Insect, induced_flow: str = "thesis") -> dict:
    out = {"body_mass_kg": insect.body_mass, "wing": _wing_description(insect.wing, induced_flow)}
    out["body"] = None if insect.body is None else {**asdict(insect.body),
                                                     "parasite_drag_area_m2": insect.body.parasite_drag_area}
    if insect.hindwing is not None:
        out["hindwing"] = _wing_description(insect.hindwing, induced_flow)
    return out


def settings_of(case: Case, engine) -> dict:
    return {
        "model": case.options.as_dict(),
        "resolution": asdict(case.resolution),
        "engine": {"arch_requested": case.engine.arch, "arch_used": engine.arch,
                   "precision": engine.precision, "threads": case.engine.threads,
                   "kernel_optimisation": getattr(engine, "kernel_optimisation", None)},
        "insect": insect_description(case.insect, case.options.induced_flow),
        "flight": {"speed_m_s": case.flight.speed, "air_density_kg_m3": case.flight.air_density,
                   "climb_angle_deg": math.degrees(case.flight.climb_angle)},
    }


def evaluate_case(case: Case, engine, histories=True):
    """Engine results of the case with its induced-flow setting and with induction switched off."""
    parameter_sets = case.parameters[None, :]  # one set: the case's
    layouts = case.layouts or None
    on = engine.evaluate(parameter_sets, case.insect, case.flight, case.options.with_induction(),
                         case.resolution, histories=histories, layouts=layouts)
    off = engine.evaluate(parameter_sets, case.insect, case.flight, case.with_options(induced_flow="off").options,
                          case.resolution, histories=histories, layouts=layouts)
    return on, off


def run_evaluation(case: Case, out_dir, engine, figures=True, fig_dir=None, replace=False) -> dict:
    """Evaluate the case and write its run folder; returns the summary dict. A folder that holds
    something else is refused, or with replace=True emptied first (taichi_flap.runs.folder.claim)."""
    with run_folder.claim(out_dir, replace=replace):
        run_folder.write_record(out_dir, case, "evaluation")
        return _evaluate_into(case, Path(out_dir), engine, figures, fig_dir)


def _evaluate_into(case: Case, out_dir: Path, engine, figures, fig_dir) -> dict:
    from ..runs import validity, workload

    t0 = time.perf_counter()
    engine = workload.with_progress(engine, case)
    on, off = evaluate_case(case, engine)
    primary, other = (on, off) if case.options.induced else (off, on)
    summary = {
        "package": "taichi_flap",
        "version": __version__,
        "kind": "evaluation",
        "case": case.name,
        "case_file": case.path,
        "description": case.description,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        **figures_of(primary),
        "induced_flow": case.options.induced_flow,
        ("without_induced_flow" if case.options.induced else "with_induced_flow"): figures_of(other),
        "kinematics": kinematics_to_case_units(case.parameters, case.pair_layouts),
        "notices": list(case.notices),  # values taken from another insect (docs/CASES.md, insects)
        **flight_figures(case, primary, on),
        **dimensional_figures(case, primary),
        "settings": settings_of(case, engine),
    }
    if case.compare_shapes:
        comparison = {}
        for shape in case.compare_shapes:
            c = case.with_wing(shape=shape)
            # the case's own shape was evaluated above; the others once each
            s_on, s_off = (on, off) if shape == case.insect.wing.shape else evaluate_case(c, engine, histories=False)
            comparison[shape] = {"with_induced_flow": figures_of(s_on), "without_induced_flow": figures_of(s_off),
                                 "wing_area_m2": model.wing_area(c.insect.wing)}
        summary["shape_comparison"] = comparison
    validity_report = validity.report(case, summary, on)  # undefined figures and validity warnings
    if "undefined" in validity_report:
        summary["undefined"] = validity_report["undefined"]
    add_pair_figures(summary, case, primary)  # the case's own induced flow (also when it is off)
    summary["warnings"] = evaluation_warnings(summary) + [
        warning("outside_validity", text) for text in validity_report.get("warnings", [])]
    if validity.motionless(case, on):  # no air speed: the induction counters say nothing (the warning says why)
        summary["warnings"] = [w for w in summary["warnings"] if not w["code"].startswith("induced_flow")]
    summary["wall_time_s"] = time.perf_counter() - t0
    write_csv(out_dir / TIME_HISTORY, history_columns(primary, off, case))  # unsuffixed: the case's induced flow
    spanwise.write(out_dir / SPANWISE, spanwise.distributions(case))
    write_json(out_dir / "summary.json", summary)
    if figures:
        from ..figures.run_figures import evaluation_figures

        summary_figs = evaluation_figures(out_dir, fig_dir=fig_dir)
        summary["figures"] = [str(p) for p in summary_figs]
        write_json(out_dir / "summary.json", summary)
    return summary


def dimensional_figures(case: Case, result: dict, i: int = 0) -> dict:
    """The cycle means in newtons and watts beside the normalised ones (W = m g, Eq. 3-20)."""
    mass = case.insect.body_mass
    weight = mass * model.GRAVITY
    return {"weight_N": weight,
            "lift_N": float(result["lift_to_weight"][i]) * weight,
            "thrust_N": float(result["thrust_to_weight"][i]) * weight,
            "power_W": {"aero": float(result["power_aero_per_kg"][i]) * mass,
                        "inertial": float(result["power_inertial_per_kg"][i]) * mass,
                        "total": float(result["power_total_per_kg"][i]) * mass}}


def flight_figures(case: Case, primary: dict, on: dict) -> dict:
    """3.5 figures (excess forces, efficiency), mean angle of attack per pair, phase relation."""
    from ..model.flight import body_drag_to_weight, derived_figures

    out = derived_figures(float(primary["lift_to_weight"][0]), float(primary["thrust_to_weight"][0]),
                          float(primary["power_total_per_kg"][0]), case.flight.speed,
                          body_drag_to_weight(case.insect, case.flight), case.flight.climb_angle)
    pairs = split_pairs(case.parameters, case.pair_layouts)  # one parameter vector per pair
    if case.n_pairs == 2:
        lead = np.degrees(weaving_phase(pairs[1], case.pair_layouts[1]) - weaving_phase(pairs[0], case.pair_layouts[0]))
        out["hindwing_lead_deg"] = float((lead + 180.0) % 360.0 - 180.0)  # Figure 4-16: + leads
    return out


def weaving_phase(vector, layout) -> float:
    """The stroke angle's phase (rad) as the thesis's Phi_phi of sin(2 pi f t + Phi_phi): for a
    Fourier series that of its first harmonic, X_1 cos(2 pi f t + delta_1), Phi = delta_1 + pi/2."""
    if layout.code == FORM_PARAMETERS_14:
        return float(vector[I_WEAVING_PHASE])
    off = layout.series_offsets()[0]
    if layout.harmonics[0] == 0:
        return 0.0
    return float(math.atan2(-vector[off + 2], vector[off + 1]) + math.pi / 2)


def pair_figures(case: Case, on: dict, pair: int) -> dict:
    """Figures of one wing pair: mean |alpha| at the history station (the case's induced flow), the
    stroke-plane angle, and where the element histories are taken (r/R, c/R)."""
    alpha = on["alpha_75_by_pair"][0, :, pair]
    r_over_R, chord_over_R = history_station(case, pair)
    return {"mean_angle_of_attack_75_deg": float(np.degrees(np.mean(np.abs(alpha)))),
            "stroke_plane_angle_deg":
                float(np.degrees(split_pairs(case.parameters, case.pair_layouts)[pair][I_STROKE_PLANE])),
            "history_station_r_over_R": r_over_R, "history_station_chord_over_R": chord_over_R}


def add_pair_figures(summary: dict, case: Case, on: dict):
    """Per-pair figures by the one rule (taichi_flap.runs.names): under by_pair.<pair> for two pairs,
    at the top level for one."""
    for w in range(case.n_pairs):
        figures = pair_figures(case, on, w)
        if case.n_pairs == 2:
            summary["by_pair"][PAIR_NAMES[w]].update(figures)
        else:
            summary.update(figures)


def history_station(case: Case, pair: int = 0) -> tuple:
    """(r/R, c/R) of the span element whose histories are written (the "75 %" element, index
    floor(0.75 n_s), as the kernels record it) of one wing pair."""
    wing = case.insect.pairs[pair]
    n = int(case.resolution.span_elements)
    r, _, c = model.span_stations(wing, n)
    k = history_element(n)
    return float(r[k] / wing.span), float(c[k] / wing.span)


def chord_sticks(case: Case, on: dict, pair: int) -> dict:
    """Leading- and trailing-edge positions (over R, from the wing base, earth frame) of the chord
    at the history station, and whether each step is a downstroke.

    The chord axis is the blade frame's y axis in earth, row 2 of R_eta T R_beta (docs/MODEL.md
    section 4), from the NumPy reference's kinematics stage (the engine's angles to round-off). The
    model has no pitch-axis position along the chord: the chord is drawn centred on the element.
    The model does not tell the edges apart either (its alpha is defined modulo 180 deg, section 7),
    so the "leading edge" is, at each instant, the end that moves ahead: chord axis . V_e > 0, V_e
    = r e-dot + V d-hat the wing's velocity through the air (Eq. 3-12). Downstroke: the tip moves
    towards the head (the flight direction), i.e. the weaving angle decreases for flight towards -y
    (increases for +y).
    """
    from ..engine import reference

    params = np.asarray(split_pairs(case.parameters, case.pair_layouts)[pair], float)[None]
    kin = reference.kinematics(params, int(case.resolution.time_steps), case.options, case.pair_layouts[pair])
    blade = (kin.R_eta @ kin.Q)[0]  # earth -> blade, (n_t, 3, 3)
    chord_axis, span_axis = blade[:, 1, :], blade[:, 0, :]  # span axis = the tip path over R
    r_hat, c_hat = history_station(case, pair)
    d_hat = reference.flight_direction(case.options)
    wing = case.insect.pairs[pair]
    path = reference.flight_path(case.options, float(case.flight.climb_angle))
    velocity = r_hat * wing.span * kin.span_earth_rate[0] + case.flight.speed * path
    lead = np.where(np.sum(chord_axis * velocity, axis=1) >= 0.0, 1.0, -1.0)[:, None]
    centre = r_hat * span_axis
    forward = d_hat[1]
    return {"leading_edge": centre + 0.5 * c_hat * lead * chord_axis,
            "trailing_edge": centre - 0.5 * c_hat * lead * chord_axis,
            "downstroke": (forward * kin.dphi[0] > 0.0).astype(int)}


def history_columns(on: dict, off: dict, case: Case) -> dict:
    """The per-time-step history of an evaluation (time_history.csv; docs/OUTPUTS.md). Totals over
    the wing pairs unprefixed; per-pair columns prefixed 'forewing.' / 'hindwing.' for two pairs
    (taichi_flap.runs.names)."""
    t = on["time"][0]
    deg_per_rad = 180.0 / math.pi
    weight_N = case.insect.body_mass * model.GRAVITY
    n_pairs = on["lift_to_weight_t_by_pair"].shape[2]
    rule = case.options.negative_power
    power_total = sum(treated_power(on["power_aero_t_by_pair"][0, :, w], rule)
                      + treated_power(on["power_inertial_t_by_pair"][0, :, w], rule) for w in range(n_pairs))
    cols = {
        "time_s": t,
        "cycle_fraction": t / t[-1],
        "lift_to_weight": on["lift_to_weight_t"][0],
        "lift_to_weight_no_induction": off["lift_to_weight_t"][0],
        "thrust_to_weight": on["thrust_to_weight_t"][0],
        "thrust_to_weight_no_induction": off["thrust_to_weight_t"][0],
        "lift_N": on["lift_to_weight_t"][0] * weight_N,
        "thrust_N": on["thrust_to_weight_t"][0] * weight_N,
        "power_aero_W_per_kg": on["power_aero_t"][0],
        "power_aero_no_induction_W_per_kg": off["power_aero_t"][0],
        "power_inertial_W_per_kg": on["power_inertial_t"][0],
        "power_total_W_per_kg": power_total,
    }
    for w in range(n_pairs):
        pre = pair_prefix(w, n_pairs)
        if n_pairs == 2:
            cols[pre + "lift_to_weight"] = on["lift_to_weight_t_by_pair"][0, :, w]
            cols[pre + "thrust_to_weight"] = on["thrust_to_weight_t_by_pair"][0, :, w]
            cols[pre + "power_aero_W_per_kg"] = on["power_aero_t_by_pair"][0, :, w]
            cols[pre + "power_inertial_W_per_kg"] = on["power_inertial_t_by_pair"][0, :, w]
        cols[pre + "alpha_75_deg"] = on["alpha_75_by_pair"][0, :, w] * deg_per_rad
        cols[pre + "alpha_75_no_induction_deg"] = off["alpha_75_by_pair"][0, :, w] * deg_per_rad
        cols[pre + "w_rel_75_m_s"] = on["w_rel_75_by_pair"][0, :, w]
        cols[pre + "w_rel_75_no_induction_m_s"] = off["w_rel_75_by_pair"][0, :, w]
        cols[pre + "axial_induction_75"] = on["axial_induction_75_by_pair"][0, :, w]
        cols[pre + "tangential_induction_75"] = on["tangential_induction_75_by_pair"][0, :, w]
        for j, axis in enumerate("xyz"):
            cols[pre + f"tip_{axis}_over_R"] = on["tip_path_by_pair"][0, :, w, j]
        cols[pre + "weaving_angle_deg"] = on["weaving_angle_by_pair"][0, :, w] * deg_per_rad
        cols[pre + "flapping_angle_deg"] = on["flapping_angle_by_pair"][0, :, w] * deg_per_rad
        cols[pre + "pitching_angle_deg"] = on["pitching_angle_by_pair"][0, :, w] * deg_per_rad
        sticks = chord_sticks(case, on, w)
        for j, axis in enumerate("xyz"):
            cols[pre + f"leading_edge_75_{axis}_over_R"] = sticks["leading_edge"][:, j]
        for j, axis in enumerate("xyz"):
            cols[pre + f"trailing_edge_75_{axis}_over_R"] = sticks["trailing_edge"][:, j]
        cols[pre + "downstroke"] = sticks["downstroke"]
    return cols


def _whole_or_float(x):
    """An int where x is a whole number (the thesis's sweeps), else the float (momentum passes)."""
    x = float(x)
    return int(x) if x.is_integer() else x
