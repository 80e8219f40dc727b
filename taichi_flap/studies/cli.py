"""`python -m taichi_flap study {sensitivity,convergence,plunge}`: the arguments and the printed summaries."""
from __future__ import annotations

import argparse
import math
from pathlib import Path
import sys

from .. import model
from ..case import CaseError, load_case
from .common import DEFAULT_CASES, bundled_case, engine_for
from .convergence import (CONVERGENCE_SPAN, CONVERGENCE_SPAN_QUICK, CONVERGENCE_STEPS,
    CONVERGENCE_STEPS_QUICK, CONVERGENCE_TOLERANCE_PERCENT, run_convergence)
from .plunge import run_plunge
from .sensitivity import SENSITIVITY_INPUTS, run_sensitivity

def _int_list(text):
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of integers, got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError("empty list")
    return values


def _grid(text):
    try:
        ns, nt = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected SPANxSTEPS, e.g. 40x400, got {text!r}") from None
    if ns < 1 or nt < 3:
        raise argparse.ArgumentTypeError("need at least 1 span element and 3 time steps")
    return model.Resolution(ns, nt)


def _parser():
    ap = argparse.ArgumentParser(prog="python -m taichi_flap study",
                                 description="Model studies of thesis 3.3 and 3.4.3; each writes a run folder.")
    sub = ap.add_subparsers(dest="study", required=True, metavar="{sensitivity,convergence,plunge}")

    def common(p, default):
        p.add_argument("case", nargs="?", default=None,
                       help=f"case file (default: the bundled cases/{default})")
        p.add_argument("--out", help="run folder (default: runs/<case name>_<study>)")
        p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
        p.add_argument("--pdf", action="store_true", help="also write each figure as PDF")

    s = sub.add_parser("sensitivity", help="one-at-a-time sensitivity of force and power to the inputs of Table 3-9",
                       description="Change R, c_bar, m_wing, C_t, C_D(0), C_D(pi/2), C_r, mu1, mu2 one at a time "
                                   "by -10, -5, +5, +10 % and write the change of total force and power "
                                   "(Figure 3-13); with --reoptimise, the change of the optimised kinematics for "
                                   "the two most sensitive inputs (Figure 3-14).")
    common(s, DEFAULT_CASES["sensitivity"])
    s.add_argument("--resolution", type=_grid, metavar="SPANxSTEPS",
                   help="grid of the screening and, with --reoptimise, of the optima (default: the case's "
                        "resolution)")
    s.add_argument("--reoptimise", action="store_true",
                   help="optimisation case only: optimise, screen the optimum, then re-optimise with each of the "
                        "two most sensitive inputs changed (9 optimisations)")
    s.add_argument("--inputs", type=lambda t: [v.strip() for v in t.split(",") if v.strip()],
                   help="with --reoptimise: these inputs instead of the two most sensitive, e.g. R,C_t "
                        f"(keys: {', '.join(SENSITIVITY_INPUTS)})")
    s.add_argument("--max-iterations", type=int, help="with --reoptimise: PSO iterations (default: the case's)")
    s.add_argument("--particles", type=int, help="with --reoptimise: swarm size (default: the case's)")
    s.add_argument("--search-resolution", type=_grid, metavar="SPANxSTEPS",
                   help="with --reoptimise: the swarm's grid (default: the case's search_resolution)")
    s.add_argument("--seed", type=int, help="with --reoptimise: PSO seed for every optimisation (default: the case's)")

    c = sub.add_parser("convergence", help="L/W and P/W against span elements and time steps (Figure 3-7)",
                       description="Grid convergence: L/W and P/W against the number of span elements (at the "
                                   "finest time steps) and of time steps (at the finest span elements), normalised "
                                   "by the finest grid, with the observed order and the coarsest grid within the "
                                   "tolerance.")
    common(c, DEFAULT_CASES["convergence"])
    c.add_argument("--span", type=_int_list, help="span-element counts (default: " +
                   ",".join(map(str, CONVERGENCE_SPAN)) + ")")
    c.add_argument("--steps", type=_int_list, help="time-step counts (default: " +
                   ",".join(map(str, CONVERGENCE_STEPS)) + ")")
    c.add_argument("--quick", action="store_true", help="shorter lists: span " +
                   ",".join(map(str, CONVERGENCE_SPAN_QUICK)) + ", steps " +
                   ",".join(map(str, CONVERGENCE_STEPS_QUICK)))
    c.add_argument("--tolerance", type=float, default=CONVERGENCE_TOLERANCE_PERCENT,
                   help="tolerance of the coarsest grid, %% of the finest (default 0.5)")

    p = sub.add_parser("plunge", help="lift, w_rel and alpha of the pure plunge of Ol et al. (Figures 3-9, 3-10)",
                       description="Lift over the cycle and against the angle of attack at 75 % span with and "
                                   "without induced flow (Figure 3-9), and w_rel and alpha (Figure 3-10).")
    common(p, DEFAULT_CASES["plunge"])
    return ap


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    try:
        path = args.case or bundled_case(DEFAULT_CASES[args.study])
        case = load_case(path)
        out_dir = Path(args.out or Path("runs") / f"{case.name}_{args.study}")
        figures, pdf = not args.no_figures, args.pdf
        if args.study == "sensitivity":
            if not args.reoptimise and any(v is not None for v in (args.inputs, args.max_iterations, args.particles,
                                                                  args.search_resolution, args.seed)):
                print("error: --inputs, --max-iterations, --particles, --search-resolution and --seed apply with "
                      "--reoptimise only", file=sys.stderr)
                return 2
            overrides = {"max_iterations": args.max_iterations, "particles": args.particles,
                         "search_resolution": args.search_resolution, "seed": args.seed}
            s = run_sensitivity(case, out_dir, engine_for(case), resolution=args.resolution,
                                reoptimise=args.reoptimise, reoptimise_inputs=args.inputs,
                                optimise_overrides=overrides, figures=figures, pdf=pdf)
            _print_sensitivity(s, out_dir)
        elif args.study == "convergence":
            span = args.span or (CONVERGENCE_SPAN_QUICK if args.quick else CONVERGENCE_SPAN)
            steps = args.steps or (CONVERGENCE_STEPS_QUICK if args.quick else CONVERGENCE_STEPS)
            try:
                s = run_convergence(case, out_dir, engine_for(case), span, steps, args.tolerance,
                                    figures=figures, pdf=pdf)
            except ValueError as err:
                print(f"error: {err}", file=sys.stderr)
                return 2
            _print_convergence(s, out_dir)
        else:
            s = run_plunge(case, out_dir, engine_for(case), figures=figures, pdf=pdf)
            _print_plunge(s, out_dir)
    except CaseError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


def _print_sensitivity(s, out_dir):
    b = s["baseline"]
    lo, hi = min(s["changes_percent"]), max(s["changes_percent"])
    print(f"sensitivity of {s['case']}: baseline F = {b['total_force_N']:.5g} N (L/W {b['lift_to_weight']:.4f}, "
          f"T/W {b['thrust_to_weight']:.4f}), P = {b['power_W']:.5g} W (P/W {b['power_to_weight_W_per_kg']:.3f} W/kg)")
    print(f"  {'rank':>4} {'input':<8} {'index %':>8} {'dF@' + f'{lo:+d}':>9} {'dF@' + f'{hi:+d}':>9} "
          f"{'dP@' + f'{lo:+d}':>9} {'dP@' + f'{hi:+d}':>9}   (% change)")
    for r in s["ranking"]:
        print(f"  {r['rank']:>4} {r['input']:<8} {r['sensitivity_index']:8.3f} "
              f"{r[f'force_change_percent_at_{lo:+d}']:9.3f} {r[f'force_change_percent_at_{hi:+d}']:9.3f} "
              f"{r[f'power_change_percent_at_{lo:+d}']:9.3f} {r[f'power_change_percent_at_{hi:+d}']:9.3f}")
    print(f"  most sensitive: {', '.join(s['most_sensitive'])} (by force alone: "
          f"{', '.join(s['ranking_by_force'][:2])}; by power alone: {', '.join(s['ranking_by_power'][:2])})")
    print(f"  {s['note']}")
    if "reoptimisation" in s:
        ro = s["reoptimisation"]
        print(f"  baseline optimum: P/W = {ro['baseline']['power_to_weight_W_per_kg']:.3f} W/kg")
        for run in ro["runs"]:
            kc = {k: v for k, v in run["kinematics_change_percent_of_baseline"].items() if math.isfinite(v)}
            big = max(kc, key=lambda k: abs(kc[k])) if kc else None
            print(f"  re-optimised with {run['input']} {run['input_change_percent']:+.0f} %: P/W = "
                  f"{run['power_to_weight_W_per_kg']:.3f} W/kg ({run['power_change_percent']:+.2f} %)"
                  + (f", largest kinematic change {big} {kc[big]:+.1f} % of baseline" if big else ""))
    _print_wrote(s, out_dir, "sensitivity.csv")


def _print_convergence(s, out_dir):
    f = s["finest_grid"]
    print(f"grid convergence of {s['case']} (induced flow: {s['induced_flow']}): finest "
          f"{f['span_elements']} x {f['time_steps']}: L/W = {f['lift_to_weight']:.6f}, "
          f"P/W = {f['power_to_weight_W_per_kg']:.5f} W/kg")
    for sweep, label in (("span_elements", "span elements"), ("time_steps", "time steps")):
        o = s["observed_order"][sweep]
        parts = []
        for q in ("lift_to_weight", "power_to_weight"):
            p = o[q]["order"]
            parts.append(f"{q.split('_')[0]} p = {p:.2f}" if p is not None else f"{q.split('_')[0]} p undefined")
        print(f"  observed order in {label} (last three grids): " + ", ".join(parts))
    c = s["coarsest_grid_within_tolerance"]
    if c:
        print(f"  coarsest grid within {s['tolerance_percent']} % of the finest: {c['span_elements']} x "
              f"{c['time_steps']} (max deviation {c['max_deviation_percent']:.3f} %, "
              f"{100 * c['cost_relative_to_finest']:.2f} % of the finest's element-steps)")
    else:
        print(f"  no candidate grid is within {s['tolerance_percent']} % of the finest")
    g = s["case_grid"]
    print(f"  the case's grid {g['span_elements']} x {g['time_steps']}: L/W {100 * (g['lift_normalised'] - 1):+.3f} %, "
          f"P/W {100 * (g['power_normalised'] - 1):+.3f} %")
    _print_wrote(s, out_dir, "convergence.csv")


def _print_plunge(s, out_dir):
    p = s["parameters"]
    print(f"plunge {s['case']}: U = {p['free_stream_m_s']:.4g} m/s, f = {p['frequency_hz']:.4g} Hz, "
          f"k = {p['reduced_frequency_k']:.4f}, St = {p['strouhal_number']:.4f}, Re = {p['reynolds_number']:.4g}, "
          f"h0/c at 75 % = {p['plunge_amplitude_75_over_chord']:.3f}")
    for key in ("with_induced_flow", "without_induced_flow"):
        w = s[key]
        print(f"  {key.replace('_', ' ')}: peak C_L = {w['peak_lift_coefficient']:.3f} at t/T = "
              f"{w['peak_at_cycle_fraction']:.3f}, min {w['min_lift_coefficient']:.3f}, "
              f"mean {w['mean_lift_coefficient']:.3f}")
    e = s["induced_flow_effect"]
    for k in ("w_rel_75_downstroke_m_s", "w_rel_75_upstroke_m_s", "alpha_75_downstroke_deg", "alpha_75_upstroke_deg"):
        v = e[k]
        print(f"  induced flow, {k}: {v['change']:+.3f} ({v['change_percent_of_peak_without']:+.1f} % of the peak "
              "without)")
    _print_wrote(s, out_dir, "plunge.csv")


def _print_wrote(s, out_dir, csv_name):
    print(f"  wrote {out_dir}/summary.json, {csv_name} and figures/ in {s['wall_time_s']:.1f} s")
