"""Grid convergence (thesis 3.3.1, Figure 3-7).

L/W and P/W against the number of span elements and of time steps, normalised by the finest grid,
with the observed order of convergence and the coarsest grid within a tolerance of the finest (the
grid a multi-fidelity search may use). Writes summary.json and convergence.csv.
"""
from __future__ import annotations

import math
from pathlib import Path
import sys
import time

import numpy as np

from .. import model
from ..case import Case, CaseError
from ..drivers.evaluation import settings_of
from ..runs.files import write_csv
from .common import figures_of_case, finish, run_header

CONVERGENCE_SPAN = (10, 20, 40, 80, 160, 320)
CONVERGENCE_STEPS = (100, 200, 400, 800, 1600, 3200)
CONVERGENCE_SPAN_QUICK = (10, 20, 40, 80)
CONVERGENCE_STEPS_QUICK = (100, 200, 400, 800)
CONVERGENCE_TOLERANCE_PERCENT = 0.5


def observed_order(values, grids):
    """Richardson: p = log(|f2 - f1| / |f3 - f2|) / log(r) from the last three grids (f3 finest).

    Returns a dict with p (None where undefined), r, whether the convergence is monotone, and the
    Richardson estimate of the grid-independent value and of the finest grid's relative error.
    """
    if len(values) < 3:
        return {"order": None, "ratio": None, "monotone": None, "note": "fewer than three grids"}
    f1, f2, f3 = (float(v) for v in values[-3:])
    n1, n2, n3 = (float(n) for n in grids[-3:])
    r = n3 / n2
    out = {"grids": [int(n1), int(n2), int(n3)], "values": [f1, f2, f3], "ratio": r, "order": None,
           "monotone": None, "extrapolated": None, "finest_relative_error_estimate": None}
    if not math.isclose(n2 / n1, r, rel_tol=1e-9):
        out["note"] = "the last three grids do not have a constant refinement ratio"
        return out
    d1, d2 = f2 - f1, f3 - f2
    if d2 == 0.0 or d1 == 0.0:
        out["note"] = "differences vanish (converged to round-off or independent of this grid)"
        out["monotone"] = True
        return out
    out["monotone"] = bool(d1 * d2 > 0)
    p = math.log(abs(d1) / abs(d2)) / math.log(r)
    out["order"] = p
    if not out["monotone"]:
        out["note"] = "oscillatory convergence: p from the magnitudes of the differences"
    elif p <= 0:
        out["note"] = ("the differences do not shrink: not in the asymptotic range (or noise, e.g. of the "
                       "induction tolerance)")
    if out["monotone"] and p > 0:
        ext = f3 + d2 / (r**p - 1.0)
        out["extrapolated"] = ext
        out["finest_relative_error_estimate"] = abs(f3 - ext) / abs(ext) if ext else None
    return out


def run_convergence(case: Case, out_dir, engine, span_list=CONVERGENCE_SPAN, steps_list=CONVERGENCE_STEPS,
                    tolerance_percent=CONVERGENCE_TOLERANCE_PERCENT, figures=True, pdf=False, stream=None) -> dict:
    """Grid convergence (Figure 3-7); writes summary.json, convergence.csv and figures/."""
    out_dir = Path(out_dir)
    stream = stream or sys.stdout
    if case.mode != "evaluate":
        raise CaseError(case.path, "mode", "the convergence study evaluates given kinematics (mode: evaluate); "
                        f"this is an optimisation case (mode: {case.mode})")
    span_list = sorted({int(n) for n in span_list})
    steps_list = sorted({int(n) for n in steps_list})
    if len(span_list) < 2 or len(steps_list) < 2 or span_list[0] < 1 or steps_list[0] < 3:
        raise ValueError("need at least two span-element counts (>= 1) and two time-step counts (>= 3)")
    t0 = time.perf_counter()
    ns_f, nt_f = span_list[-1], steps_list[-1]
    cache = {}

    def figs(ns, nt):
        if (ns, nt) not in cache:
            cache[(ns, nt)] = figures_of_case(engine, case, model.Resolution(ns, nt))
        return cache[(ns, nt)]

    ref = figs(ns_f, nt_f)
    lw0, pw0 = ref["lift_to_weight"], ref["power_to_weight_W_per_kg"]
    tol = tolerance_percent / 100.0
    cols = {k: [] for k in ("sweep", "span_elements", "time_steps", "lift_to_weight", "power_to_weight_W_per_kg",
                            "lift_normalised", "power_normalised", "thrust_to_weight",
                            "induction_not_converged_fraction", "within_tolerance")}

    def add(sweep, ns, nt):
        f = figs(ns, nt)
        ln, pn = f["lift_to_weight"] / lw0, f["power_to_weight_W_per_kg"] / pw0
        cols["sweep"].append(sweep)
        cols["span_elements"].append(ns)
        cols["time_steps"].append(nt)
        cols["lift_to_weight"].append(f["lift_to_weight"])
        cols["power_to_weight_W_per_kg"].append(f["power_to_weight_W_per_kg"])
        cols["lift_normalised"].append(ln)
        cols["power_normalised"].append(pn)
        cols["thrust_to_weight"].append(f["thrust_to_weight"])
        cols["induction_not_converged_fraction"].append(f["induction_not_converged_fraction"])
        cols["within_tolerance"].append(int(abs(ln - 1) <= tol and abs(pn - 1) <= tol))
        return ln, pn

    span_sweep = [add("span", ns, nt_f) for ns in span_list]
    time_sweep = [add("time", ns_f, nt) for nt in steps_list]
    # candidate grids: every pair of the two lists
    err = np.zeros((len(span_list), len(steps_list)))
    for i, ns in enumerate(span_list):
        for j, nt in enumerate(steps_list):
            ln, pn = add("candidate", ns, nt)
            err[i, j] = max(abs(ln - 1.0), abs(pn - 1.0))
    case_grid = (case.resolution.span_elements, case.resolution.time_steps)
    ln_c, pn_c = add("case", *case_grid)
    print(f"convergence: {len(cache)} grids evaluated ({len(cache)} engine calls)", file=stream, flush=True)

    within = err <= tol
    # safe: the candidate and every candidate at least as fine in both directions are within tolerance
    safe = np.zeros_like(within)
    for i in range(len(span_list)):
        for j in range(len(steps_list)):
            safe[i, j] = bool(np.all(within[i:, j:]))

    def cheapest(mask):
        best = None
        for i, ns in enumerate(span_list):
            for j, nt in enumerate(steps_list):
                if mask[i, j] and (ns, nt) != (ns_f, nt_f):
                    key = (ns * nt, err[i, j])
                    if best is None or key < best[0]:
                        best = (key, ns, nt, err[i, j])
        if best is None:
            return None
        _, ns, nt, e = best
        f = figs(ns, nt)
        return {"span_elements": ns, "time_steps": nt, "element_steps": ns * nt,
                "cost_relative_to_finest": ns * nt / (ns_f * nt_f), "max_deviation_percent": 100.0 * e,
                "lift_normalised": f["lift_to_weight"] / lw0, "power_normalised": f["power_to_weight_W_per_kg"] / pw0}

    def orders(values, grids):
        return {"lift_to_weight": observed_order([v[0] * lw0 for v in values], grids),
                "power_to_weight": observed_order([v[1] * pw0 for v in values], grids)}

    coarsest = cheapest(safe)
    summary = run_header(case, "convergence")
    summary.update({
        "finest_grid": {"span_elements": ns_f, "time_steps": nt_f, "lift_to_weight": lw0,
                        "power_to_weight_W_per_kg": pw0},
        "normalisation": "each value divided by its value on the finest grid "
                         f"({ns_f} span elements x {nt_f} time steps)",
        "span_sweep": {"time_steps": nt_f, "span_elements": span_list,
                       "lift_normalised": [v[0] for v in span_sweep], "power_normalised": [v[1] for v in span_sweep]},
        "time_sweep": {"span_elements": ns_f, "time_steps": steps_list,
                       "lift_normalised": [v[0] for v in time_sweep], "power_normalised": [v[1] for v in time_sweep]},
        "observed_order": {"span_elements": orders(span_sweep, span_list), "time_steps": orders(time_sweep, steps_list),
                           "formula": "p = log(|f2 - f1| / |f3 - f2|) / log(r) on the last three grids of a sweep "
                                      "(f3 the finest, r the refinement ratio); "
                                      "extrapolated = f3 + (f3 - f2)/(r^p - 1)"},
        "tolerance_percent": tolerance_percent,
        "coarsest_grid_within_tolerance": coarsest,
        "coarsest_grid_rule": "the candidate (pair of the span and time lists, finest excluded) with the fewest "
                              "element-steps whose |L/W / L/W_finest - 1| and |P/W / P/W_finest - 1| are within the "
                              "tolerance, and so are those of every candidate at least as fine in both counts "
                              "(no lucky cancellation); ties: the smaller deviation",
        "coarsest_grid_pointwise": cheapest(within),
        "case_grid": {"span_elements": case_grid[0], "time_steps": case_grid[1], "lift_normalised": ln_c,
                      "power_normalised": pn_c},
        "induced_flow": case.options.induced_flow,
        "engine_calls": len(cache),
        "note": "the engine batches kinematic parameter sets, not grids: every grid is a separate engine call",
        "settings": settings_of(case, engine),
    })
    write_csv(out_dir / "convergence.csv",
              {k: np.array(v, dtype=object if k == "sweep" else (int if k in ("span_elements", "time_steps",
                                                                             "within_tolerance") else float))
               for k, v in cols.items()})
    return finish(summary, out_dir, t0, figures, pdf)
