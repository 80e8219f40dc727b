"""Kernel microbenchmarks and the NumPy reference on the same workload (`python -m taichi_flap bench`).

Workload: the hawk moth with Table 4-1 hover kinematics, a batch of P parameter sets jittered
(seeded) within ±2 % of the Table 3-7 ranges, default model settings: the momentum induced flow
(docs/MODEL.md 6b); the thesis's iteration (`induced_flow: thesis`, §6) on the same batch in the
same run, in the rows marked (thesis).

Stages (engine and reference measured the same way; the reference's stage functions are those of
taichi_flap.engine.reference):
  kinematics       angles, finite-difference rates, span-vector derivatives per time step
                   (engine: kernels/stages.py kinematics_only; reference: reference.kinematics)
  induction        the momentum model's state and annulus solve: whole run with induced flow minus
                   whole run without
  induction (thesis)  the thesis's fixed-point solve of every element-step, measured the same way
  forces+moments   element forces, span sums, moments and per-step power: whole run without induced
                   flow minus kinematics and reductions
  reductions       the cycle means (engine: bemt.reduce_cycle; reference: reference.reduce_cycle)
  whole            Engine.evaluate / reference.evaluate with induced flow, everything included
  whole (thesis)   the same with induced_flow: thesis

FLOP estimate: hand counts of the operations in the formulas (transcendental functions counted
as 20 flops, sqrt and division as 1), multiplied by the work actually done (the number of induction
sweeps is measured). The same count is used for the reference, so the ratio of GFLOP/s equals the
speed ratio. The momentum solve costs (iterations + 2) residuals of n_t steps per annulus
(measured iterations, in full-grid passes: the coarse start's passes over every m-th step count
1/m, docs/MODEL.md 6b), each step FLOPS_PER_ANNULUS_STEP. Peak: cores × clock × double-precision flops per cycle (16 with AVX2+FMA, 32 with
AVX-512), from /proc/cpuinfo; an estimate, not a measurement.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

from .. import model
from ..model.options import OPTION
from ..model.parameters import ANGLE_PARAMETERS, DEG, I_WEAVING_SHAPE_K, N_PARAMETERS

FLOPS_KINEMATICS_PER_STEP = 1500  # 4 angle sets (~156 each) + 4 span directions (~210 each) + FD
FLOPS_FRAMES_PER_STEP = 400  # T, R_beta, Q, omega, back-rotations, moments and power per step
FLOPS_PER_SWEEP = 130  # one induction update (steps 1-8 of 3.2.3), tip loss included
FLOPS_FORCES_PER_ELEMENT = 160  # blade-frame flow, circulation, added mass, drag, inertia, sums
FLOPS_PER_ANNULUS_STEP = 45  # one step of the momentum residual: w, (u, v), sin 2a, |w|, C_D, Gamma, F . t

# In the order of parameters.PARAMETERS, case units: Table 4-1 hover kinematics and the widths of the
# Table 3-7 ranges (0 where the parameter is not varied).
HOVER = [26.3, 14.13, 61.02, 2.23, 57.20, -23.59, 18.41, 90, 90, 70.36, 180, 0.78, 2, 2.15]
RANGES = [0, 4.7, 2.4, 19, 89, 60, 60, 180, 0, 360, 360, 0.99, 0, 4.99]


def workload(n_particles: int, seed: int = 2016) -> np.ndarray:
    """(n_particles, 14) parameter sets in SI: HOVER jittered by ±2 % of RANGES (seeded)."""
    rng = np.random.default_rng(seed)
    base = np.array(HOVER, float)
    jitter = rng.uniform(-0.02, 0.02, (n_particles, N_PARAMETERS)) * np.array(RANGES)
    x = base[None, :] + jitter
    x[:, I_WEAVING_SHAPE_K] = np.clip(x[:, I_WEAVING_SHAPE_K], 0.01, 1.0)
    x[:, list(ANGLE_PARAMETERS)] *= DEG
    return x


def hawkmoth() -> model.Insect:
    return model.Insect(body_mass=1648e-6, wing=model.Wing(span=0.0519, mean_chord=0.01826, mass=47e-6))


def cpu_peak_gflops(threads: int):
    """(description, peak GFLOP/s) from /proc/cpuinfo: threads x MHz x flops/cycle."""
    name, mhz, flags = platform.processor() or "unknown CPU", None, ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                key, _, val = line.partition(":")
                key = key.strip()
                if key == "model name" and name in ("", "unknown CPU", platform.processor()):
                    name = val.strip()
                elif key == "cpu MHz" and mhz is None:
                    mhz = float(val)
                elif key == "flags" and not flags:
                    flags = val
    except OSError:
        pass
    per_cycle = 32 if " avx512f" in flags else (16 if " fma" in flags and " avx2" in flags else 4)
    if mhz is None:
        return name, None, per_cycle
    return name, threads * mhz * 1e-3 * per_cycle, per_cycle


def _median_time(fn, repeats: int) -> float:
    fn()  # warm-up (compilation, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run(n_particles=140, n_span=100, n_time=1000, repeats=5, ref_particles=4, ref_repeats=1,
        arch="cpu", precision="f64", threads=None) -> dict:
    from ..engine.taichi_engine import Engine
    from ..engine import reference

    engine = Engine(arch=arch, precision=precision, threads=threads)
    from ..kernels import bemt, stages

    insect, flight, opts = hawkmoth(), model.FlightCondition(0.0), model.ModelOptions()
    thesis = model.ModelOptions(induced_flow="thesis")
    off = model.ModelOptions(induced_flow="off")
    res = model.Resolution(n_span, n_time)
    params = workload(n_particles)
    p_dev = params.astype(np.float64 if engine.precision == "f64" else np.float32)
    codes = engine.option_codes(opts, n_span)
    out = np.zeros((n_particles, n_time), dtype=p_dev.dtype)
    steps = np.ones((n_particles, n_time, bemt.N_STEP), dtype=p_dev.dtype)
    reduced = np.zeros((n_particles, bemt.N_REDUCED), dtype=p_dev.dtype)

    def sync():
        import taichi as ti

        ti.sync()

    t_kin = _median_time(lambda: (stages.kinematics_only(p_dev, n_time, codes, out), sync()), repeats)
    t_fused_off = _median_time(lambda: engine.evaluate(params, insect, flight, off, res), repeats)
    whole, whole_thesis = {}, {}
    t_whole = _median_time(lambda: whole.update(engine.evaluate(params, insect, flight, opts, res)), repeats)
    t_whole_thesis = _median_time(lambda: whole_thesis.update(engine.evaluate(params, insect, flight, thesis, res)),
                                  repeats)
    reduce_codes = (OPTION["negative_power"].code(opts.negative_power),
                    OPTION["power_quadrature"].code(opts.power_quadrature))
    t_red = _median_time(lambda: (bemt.reduce_cycle(steps, *reduce_codes, reduced), sync()), repeats)
    sweeps = float(np.mean(whole_thesis["induction_sweeps_per_element_step"]))
    annulus_iterations = float(np.mean(whole["induction_mean_iterations"]))

    # NumPy reference on a sub-batch (its cost is linear in the batch), same workload
    n_ref = min(ref_particles, n_particles)
    rp = params[:n_ref]
    t_ref_on = _median_time(lambda: reference.evaluate(rp, insect, flight, opts, res), ref_repeats)
    t_ref_thesis = _median_time(lambda: reference.evaluate(rp, insect, flight, thesis, res), ref_repeats)
    t_plain_thesis = _median_time(lambda: reference.evaluate(rp, insect, flight, thesis, res, early_exit=False),
                                  ref_repeats)
    t_ref_off = _median_time(lambda: reference.evaluate(rp, insect, flight, off, res), ref_repeats)
    t_ref_kin = _median_time(lambda: reference.kinematics(rp, n_time, opts), ref_repeats)
    # the reference's reduction stage on the sums of one pass of its stages (induction off: the
    # reduction's cost does not depend on it)
    geometry = reference.wing_geometry(insect.wing, n_span)
    kin = reference.kinematics(rp, n_time, off)
    d_hat = reference.flight_direction(off)
    flow = reference.flow_state(kin, geometry, flight.speed, d_hat)
    a, ap, _ = reference.induction(flow, geometry, insect.wing, off)
    loads = reference.element_loads(kin, flow, a, ap, geometry, insect.wing, off, flight.air_density)
    sums = reference.span_sums_and_power(kin, flow, loads, geometry, m_insect=insect.body_mass, d_hat=d_hat,
                                         options=off)
    t_ref_red = _median_time(lambda: reference.reduce_cycle(kin, sums, geometry, m_insect=insect.body_mass,
                                                            rho=flight.air_density, options=opts), ref_repeats)
    agree = 0.0
    for options, result in ((opts, whole), (thesis, whole_thesis)):
        ref_check = reference.evaluate(rp, insect, flight, options, res)
        agree = max([agree] + [float(np.max(np.abs(ref_check[k] - result[k][:n_ref]) /
                                            np.maximum(np.abs(ref_check[k]), 1e-300)))
                               for k in ("lift_to_weight", "power_total_per_kg")])

    el_steps = n_time * n_span
    flops = {
        "kinematics": n_time * FLOPS_KINEMATICS_PER_STEP,
        "induction": n_time * FLOPS_KINEMATICS_PER_STEP + el_steps * (annulus_iterations + 2) * FLOPS_PER_ANNULUS_STEP,
        "forces+moments": n_time * FLOPS_FRAMES_PER_STEP + el_steps * FLOPS_FORCES_PER_ELEMENT,
        "reductions": n_time * 7 * 3,
    }
    flops["whole"] = sum(flops.values())
    flops["induction (thesis)"] = el_steps * sweeps * FLOPS_PER_SWEEP
    flops["whole (thesis)"] = flops["whole"] - flops["induction"] + flops["induction (thesis)"]
    t_ref_forces = max(t_ref_off - t_ref_kin - t_ref_red, 0.0)  # the same code in both baselines
    # seconds for the whole batch: engine, reference, plain reference (the momentum solve has one
    # form, so its plain column repeats the reference's)
    stage_times = {
        "kinematics": (t_kin, t_ref_kin, t_ref_kin),
        "induction": (max(t_whole - t_fused_off, 0.0), max(t_ref_on - t_ref_off, 0.0), max(t_ref_on - t_ref_off, 0.0)),
        "forces+moments": (max(t_fused_off - t_kin - t_red, 0.0), t_ref_forces, t_ref_forces),
        "reductions": (t_red, t_ref_red, t_ref_red),
        "whole": (t_whole, t_ref_on, t_ref_on),
        "induction (thesis)": (max(t_whole_thesis - t_fused_off, 0.0), max(t_ref_thesis - t_ref_off, 0.0),
                               max(t_plain_thesis - t_ref_off, 0.0)),
        "whole (thesis)": (t_whole_thesis, t_ref_thesis, t_plain_thesis),
    }
    threads_used = threads or os.cpu_count()
    cpu, peak, per_cycle = cpu_peak_gflops(threads_used)
    rows = []
    for stage, (t_eng, t_ref, t_plain) in stage_times.items():
        per_eval_eng = t_eng / n_particles
        per_eval_ref = t_ref / n_ref
        per_eval_plain = t_plain / n_ref
        gflops = flops[stage] / per_eval_eng / 1e9 if per_eval_eng > 0 else None
        rows.append({
            "stage": stage,
            "batch": f"{n_particles} x {n_time} x {n_span}",
            "median_s": t_eng,
            "evaluations_per_s": 1.0 / per_eval_eng if per_eval_eng > 0 else None,
            "reference_batch": f"{n_ref} x {n_time} x {n_span}",
            "reference_median_s": t_ref,
            "reference_evaluations_per_s": 1.0 / per_eval_ref if per_eval_ref > 0 else None,
            "ratio_to_reference": per_eval_ref / per_eval_eng if per_eval_eng > 0 and per_eval_ref > 0 else None,
            "plain_reference_median_s": t_plain,
            "plain_reference_evaluations_per_s": 1.0 / per_eval_plain if per_eval_plain > 0 else None,
            "ratio_to_plain_reference": (per_eval_plain / per_eval_eng
                                         if per_eval_eng > 0 and per_eval_plain > 0 else None),
            "gflops": gflops,
            "percent_of_peak": 100.0 * gflops / peak if gflops and peak else None,
        })
    return {
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "cpu": cpu, "threads": threads_used, "arch": engine.arch, "precision": precision,
        "peak_gflops_estimate": peak, "flops_per_cycle_assumed": per_cycle,
        "induction_sweeps_per_element_step": sweeps,
        "momentum_iterations_per_annulus": annulus_iterations,
        "momentum_speedup_over_thesis": t_whole_thesis / t_whole if t_whole > 0 else None,
        "engine_vs_reference_max_relative_difference": agree,
        "rows": rows,
    }


def format_table(result) -> str:
    head = (f"CPU: {result['cpu']} | threads {result['threads']} | arch {result['arch']} | "
            f"{result['precision']} | {result['date']}\n"
            f"peak estimate {result['peak_gflops_estimate'] or float('nan'):.0f} GFLOP/s "
            f"({result['flops_per_cycle_assumed']} DP flops/cycle/core) | thesis induction sweeps per "
            f"element-step {result['induction_sweeps_per_element_step']:.2f} | momentum iterations per "
            f"annulus {result['momentum_iterations_per_annulus']:.2f} | engine vs reference "
            f"max rel. difference {result['engine_vs_reference_max_relative_difference']:.1e}\n"
            f"whole evaluation, momentum (default) vs thesis iteration: "
            f"{result['momentum_speedup_over_thesis'] or float('nan'):.2f} x the thesis's evaluations/s\n")
    cols = f"{'stage':<19} {'batch (PxTxS)':<17} {'median s':>9} {'eval/s':>9} {'ref eval/s':>10} " \
           f"{'ratio':>8} {'plain eval/s':>12} {'ratio':>7} {'GFLOP/s':>8} {'% peak':>7}"
    lines = [head + "ref = the NumPy reference (per-element early exit by compaction); plain = the same "
             "reference without early exit (every sweep on all element-steps, a mask keeps the stopped ones)\n"
             + cols]
    for r in result["rows"]:
        def f(x, fmt):
            return format(x, fmt) if x is not None else "-"
        lines.append(f"{r['stage']:<19} {r['batch']:<17} {f(r['median_s'], '9.4f')} "
                     f"{f(r['evaluations_per_s'], '9.1f')} {f(r['reference_evaluations_per_s'], '10.2f')} "
                     f"{f(r['ratio_to_reference'], '8.1f')} {f(r['plain_reference_evaluations_per_s'], '12.2f')} "
                     f"{f(r['ratio_to_plain_reference'], '7.1f')} {f(r['gflops'], '8.2f')} {f(r['percent_of_peak'], '7.1f')}")
    return "\n".join(lines)


def main(argv=None) -> int:
    if argv and "--study" in argv:  # a study's wall time on each executor (taichi_flap.studies.executor_timing)
        from ..studies.executor_timing import main as study_main

        return study_main(argv)
    ap = argparse.ArgumentParser(prog="python -m taichi_flap bench", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small batch and grid (finishes in well under a minute)")
    ap.add_argument("--particles", type=int, default=140)
    ap.add_argument("--span", type=int, default=100)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--reference-particles", type=int, default=4,
                    help="batch for the NumPy reference (its cost per evaluation does not depend on it)")
    ap.add_argument("--arch", choices=("cpu", "gpu"), default="cpu")
    ap.add_argument("--precision", choices=("f64", "f32"), default="f64")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--json", help="write the figures to this JSON file")
    args = ap.parse_args(argv)
    if args.json:  # before the work (a bench takes minutes)
        from ..runs.folder import check_output_file

        check_output_file(args.json)
    if args.quick:
        args.particles, args.span, args.steps, args.repeats = 28, 40, 400, 3
    result = run(args.particles, args.span, args.steps, args.repeats, args.reference_particles, 3,
                 args.arch, args.precision, args.threads)
    print(format_table(result))
    if args.json:
        from ..runs.files import write_json

        write_json(args.json, result)
    return 0
