"""The pure plunge of Ol et al. (thesis 3.3.2, Figures 3-9, 3-10).

Lift over the cycle and against the angle of attack at 75 % span, and w_rel and alpha, with and
without induced flow. Writes summary.json and plunge.csv.
"""
from __future__ import annotations

import math
from pathlib import Path
import time

import numpy as np

from .. import model
from ..model.options import history_element
from ..case import Case, CaseError
from ..drivers.evaluation import evaluate_case, figures_of, settings_of
from ..runs.files import write_csv
from .common import finish, run_header

# Assumed air viscosity for the Reynolds number of the plunge case (not a model input): ISA sea level.
AIR_DYNAMIC_VISCOSITY = 1.789e-5  # Pa s
AIR_KINEMATIC_VISCOSITY = AIR_DYNAMIC_VISCOSITY / model.AIR_DENSITY  # m^2/s


def _half_stroke_peak(x, sel, kind):
    """The maximum (kind "max") or minimum ("min") of x where sel (one half-stroke)."""
    xs = x[sel]
    return float(xs.max() if kind == "max" else xs.min())


def run_plunge(case: Case, out_dir, engine, figures=True, pdf=False) -> dict:
    """Figures 3-9 and 3-10 for a forward-flight case (the pure plunge of cases/ol_plunge.yaml)."""
    out_dir = Path(out_dir)
    if case.mode != "evaluate":
        raise CaseError(case.path, "mode", "the plunge study evaluates given kinematics (mode: evaluate)")
    U = case.flight.speed
    if U <= 0:
        raise CaseError(case.path, "flight.speed_m_s", "the plunge study needs a free stream (speed > 0)")
    t0 = time.perf_counter()
    on, off = evaluate_case(case, engine, histories=True)
    wing = case.insect.wing
    area = model.wing_area(wing)
    weight = case.insect.body_mass * model.GRAVITY
    q = 0.5 * case.flight.air_density * U**2
    to_cl = weight / (q * model.WINGS_PER_PAIR * area)  # C_L = L/W * W / (q N_wing S)
    deg = 180.0 / math.pi
    t = on["time"][0]
    x = t / t[-1]
    n_s = case.resolution.span_elements
    k75 = history_element(n_s)
    r75 = (k75 + 0.5) * wing.span / n_s
    c75 = float(model.chord(wing, r75))
    z75 = r75 * on["tip_path"][0][:, 2]  # vertical position of the 75 % element, m
    cl_on, cl_off = on["lift_to_weight_t"][0] * to_cl, off["lift_to_weight_t"][0] * to_cl
    a_on, a_off = on["alpha_75"][0] * deg, off["alpha_75"][0] * deg
    w_on, w_off = on["w_rel_75"][0], off["w_rel_75"][0]
    cols = {
        "time_s": t, "cycle_fraction": x,
        "plunge_75_over_chord": z75 / c75,
        "lift_coefficient": cl_on, "lift_coefficient_no_induction": cl_off,
        "lift_to_weight": on["lift_to_weight_t"][0], "lift_to_weight_no_induction": off["lift_to_weight_t"][0],
        "alpha_75_deg": a_on, "alpha_75_no_induction_deg": a_off,
        "w_rel_75_m_s": w_on, "w_rel_75_no_induction_m_s": w_off,
        "axial_induction_75": on["axial_induction_75"][0], "tangential_induction_75": on["tangential_induction_75"][0],
    }
    write_csv(out_dir / "plunge.csv", cols)
    f = float(case.parameters[0])
    h0 = 0.5 * (float(z75.max()) - float(z75.min()))
    down, up = x < 0.5, x >= 0.5

    def lift_figs(cl, r):
        return {"peak_lift_coefficient": float(cl.max()), "peak_at_cycle_fraction": float(x[np.argmax(cl)]),
                "min_lift_coefficient": float(cl.min()), "min_at_cycle_fraction": float(x[np.argmin(cl)]),
                "mean_lift_coefficient": float(r["lift_to_weight"][0] * to_cl),
                "mean_lift_to_weight": float(r["lift_to_weight"][0]),
                "mean_thrust_to_weight": float(r["thrust_to_weight"][0]),
                "lift_changes_sign": bool(cl.min() < 0.0 < cl.max())}

    def change(a, b, sel, kind):
        pa, pb = _half_stroke_peak(a, sel, kind), _half_stroke_peak(b, sel, kind)
        return {"peak_with": pa, "peak_without": pb, "change": pa - pb,
                "change_percent_of_peak_without": 100.0 * (pa - pb) / abs(pb) if pb else None}

    summary = run_header(case, "plunge")
    summary.update({
        "parameters": {
            "free_stream_m_s": U, "frequency_hz": f, "chord_75_m": c75, "station_radius_m": r75,
            "station_fraction_of_span": r75 / wing.span,
            "plunge_amplitude_75_over_chord": h0 / c75,
            "reduced_frequency_k": math.pi * f * c75 / U,
            "strouhal_number": 2.0 * f * h0 / U,
            "reynolds_number": U * c75 / AIR_KINEMATIC_VISCOSITY,
            "assumed_kinematic_viscosity_m2_s": AIR_KINEMATIC_VISCOSITY,
            "lift_coefficient_definition": "C_L = L / (1/2 rho U^2 N_wing S) = (L/W) * W / (1/2 rho U^2 N_wing S)",
            "lift_coefficient_per_lift_to_weight": to_cl,
        },
        "with_induced_flow": lift_figs(cl_on, on),
        "without_induced_flow": lift_figs(cl_off, off),
        "induced_flow_effect": {
            "half_strokes": "downstroke: first half-cycle (t/T < 0.5), upstroke: second half; the peak of w_rel is "
                            "its maximum in the half-stroke, that of alpha and C_L the maximum in the downstroke and "
                            "the minimum in the upstroke; change = peak with - peak without induced flow, and in % of "
                            "|peak without|, as in the thesis's discussion of Figure 3-10",
            "w_rel_75_downstroke_m_s": change(w_on, w_off, down, "max"),
            "w_rel_75_upstroke_m_s": change(w_on, w_off, up, "max"),
            "alpha_75_downstroke_deg": change(a_on, a_off, down, "max"),
            "alpha_75_upstroke_deg": change(a_on, a_off, up, "min"),
            "lift_coefficient_downstroke": change(cl_on, cl_off, down, "max"),
            "lift_coefficient_upstroke": change(cl_on, cl_off, up, "min"),
        },
        "induction": figures_of(on)["induction"],
        "experiment": "the measured lift of Ol et al. is not bundled with the package: the figures show the model only",
        "settings": settings_of(case, engine),
    })
    return finish(summary, out_dir, t0, figures, pdf)
