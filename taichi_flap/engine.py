"""The Taichi engine: owns `ti.init`, turns a NumPy batch of kinematic parameter sets into
per-particle cycle means (and, on request, time histories of the first parameter set).

`Engine.evaluate` has the same signature and returns the same keys as
`taichi_flap.reference.evaluate`, so tests and benchmarks can put the two side by side.
"""
from __future__ import annotations

import os
import sys

import numpy as np

from . import model

ARCHES = ("cpu", "gpu")
PRECISIONS = ("f64", "f32")

OPTION_CODES = {
    "frame_order": {"eq_3_21": 0, "printed": 1},
    "angle_of_attack": {"velocity": 0, "printed": 1},
    "flight_direction": {"-y": 0, "+y": 1},
    "power_pairing": {"thesis": 0, "rigid_body": 1},
    "wing_inertia": {"eq_3_15": 0, "dalembert": 1},
    "derivatives": {"finite_difference": 0, "analytic": 1},
}

_TAICHI_STATE: dict = {}


def init_taichi(arch: str = "cpu", precision: str = "f64", threads: int | None = None):
    """Initialise Taichi once per process; a second call must ask for the same settings.

    `arch: gpu` uses CUDA where a GPU exists and falls back to the CPU with a message otherwise.
    The offline cache stays on so that a second run does not recompile.
    """
    if arch not in ARCHES:
        raise ValueError(f"arch must be one of {ARCHES}, got {arch!r}")
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    wanted = (arch, precision, threads)
    if _TAICHI_STATE:
        if _TAICHI_STATE["wanted"] != wanted:
            raise RuntimeError(
                f"Taichi is already initialised with arch/precision/threads {_TAICHI_STATE['wanted']}; "
                f"ti.init is process-global, so {wanted} cannot be used in the same process")
        return _TAICHI_STATE
    import taichi as ti

    fp = ti.f64 if precision == "f64" else ti.f32
    kwargs = dict(default_fp=fp, default_ip=ti.i32, offline_cache=True, log_level=ti.WARN)
    if threads:
        kwargs["cpu_max_num_threads"] = int(threads)
    if arch == "gpu":
        try:
            ti.init(arch=ti.cuda, **kwargs)  # Taichi itself falls back to the CPU without CUDA
        except Exception as exc:  # a broken driver: start on the CPU instead
            print(f"taichi_flap: CUDA failed to start ({exc}); using the CPU", file=sys.stderr)
            ti.init(arch=ti.cpu, **kwargs)
    else:
        ti.init(arch=ti.cpu, **kwargs)
    actual = "cuda" if ti.lang.impl.current_cfg().arch == ti.cuda else "cpu"
    if arch == "gpu" and actual != "cuda":
        print("taichi_flap: arch 'gpu' asked for but no CUDA device is available; running on the CPU",
              file=sys.stderr)
    _TAICHI_STATE.update(wanted=wanted, actual_arch=actual, precision=precision,
                         dtype=np.float64 if precision == "f64" else np.float32)
    return _TAICHI_STATE


class Engine:
    """Batch evaluator of the single-wing-pair model (docs/MODEL.md) on Taichi kernels."""

    def __init__(self, arch: str = "cpu", precision: str = "f64", threads: int | None = None):
        state = init_taichi(arch, precision, threads)
        self.arch = state["actual_arch"]
        self.precision = precision
        self._dtype = state["dtype"]
        from . import kernels  # noqa: F401  (imports taichi after init)
        from .kernels import bemt
        self._bemt = bemt

    # -- inputs ------------------------------------------------------------------------------
    def _constants(self, insect, flight, options, n_span):
        b = self._bemt
        wing = insect.wing
        consts = np.zeros(b.N_CONSTS, dtype=self._dtype)
        consts[b.C_SPAN] = wing.span
        consts[b.C_CT] = model.translational_coefficient(wing)
        consts[b.C_CD0] = wing.drag_coefficient_0
        consts[b.C_CD90] = wing.drag_coefficient_90
        consts[b.C_CR] = wing.rotational_coefficient
        consts[b.C_MU1] = wing.viscous_torque_mu1
        consts[b.C_MU2] = wing.viscous_torque_mu2
        consts[b.C_THICK] = wing.thickness
        consts[b.C_RHO] = flight.air_density
        consts[b.C_SPEED] = flight.speed
        consts[b.C_BODY_MASS] = insect.body_mass
        consts[b.C_GRAVITY] = model.GRAVITY
        consts[b.C_NWING] = model.WINGS_PER_PAIR
        consts[b.C_R2] = model.radius_of_gyration(wing)
        ind = options.induction
        consts[b.C_TOL] = ind.tolerance
        consts[b.C_FLOOR] = ind.tolerance_floor
        consts[b.C_A0] = ind.initial
        consts[b.C_ALIM] = ind.limit
        consts[b.C_DR] = wing.span / n_span
        opts = np.zeros(b.N_OPTS, dtype=np.int32)
        opts[b.O_INDUCED] = int(bool(options.induced_flow))
        opts[b.O_TIPLOSS] = int(bool(options.tip_loss))
        opts[b.O_FRAME] = OPTION_CODES["frame_order"][options.frame_order]
        opts[b.O_ALPHA] = OPTION_CODES["angle_of_attack"][options.angle_of_attack]
        opts[b.O_DIRECTION] = OPTION_CODES["flight_direction"][options.flight_direction]
        opts[b.O_PAIRING] = OPTION_CODES["power_pairing"][options.power_pairing]
        opts[b.O_INERTIA] = OPTION_CODES["wing_inertia"][options.wing_inertia]
        opts[b.O_PITCHSIGN] = int(options.pitch_phase_sign)
        opts[b.O_DERIV] = OPTION_CODES["derivatives"][options.derivatives]
        opts[b.O_MAXIT] = int(ind.max_iterations)
        opts[b.O_K75] = int(np.floor(0.75 * n_span))
        return consts, opts

    # -- evaluation ----------------------------------------------------------------------------
    def evaluate(self, params, insect, flight, options, resolution, histories=False) -> dict:
        b = self._bemt
        params = np.ascontiguousarray(np.atleast_2d(params), dtype=self._dtype)
        if params.shape[1] != model.N_PARAMETERS:
            raise ValueError(f"params must have {model.N_PARAMETERS} columns, got {params.shape[1]}")
        n_p = params.shape[0]
        n_s, n_t = int(resolution.span_elements), int(resolution.time_steps)
        if n_t < 3 or n_s < 1:
            raise ValueError("need at least 3 time steps and 1 span element")
        r, dr, c = model.span_stations(insect.wing, n_s)
        mass_per_span = insect.wing.mass * c / (np.sum(c) * dr)
        consts, opts = self._constants(insect, flight, options, n_s)
        opts[b.O_HISTORY] = int(bool(histories))
        steps = np.zeros((n_p, n_t, b.N_STEP), dtype=self._dtype)
        history = np.zeros((n_t, b.N_HIST) if histories else (1, b.N_HIST), dtype=self._dtype)
        b.evaluate_swarm(params, r.astype(self._dtype), c.astype(self._dtype),
                         mass_per_span.astype(self._dtype), n_t, consts, opts, steps, history)
        reduced = np.zeros((n_p, b.N_REDUCED), dtype=self._dtype)
        b.reduce_cycle(steps, int(options.negative_power == "positive_part"), reduced)
        return self._results(reduced, steps, history, params, insect, flight, n_s, n_t, histories)

    def _results(self, red, steps, history, params, insect, flight, n_s, n_t, histories):
        b = self._bemt
        red = red.astype(np.float64)
        area = model.wing_area(insect.wing)
        u_ref = red[:, b.R_UREF]
        q = 0.5 * flight.air_density * u_ref**2 * model.WINGS_PER_PAIR * area
        n_el = float(n_s * n_t)
        out = {
            "lift_to_weight": red[:, b.R_LIFT],
            "thrust_to_weight": red[:, b.R_THRUST],
            "power_aero_per_kg": red[:, b.R_PAERO],
            "power_inertial_per_kg": red[:, b.R_PINER],
            "power_total_per_kg": red[:, b.R_PAERO] + red[:, b.R_PINER],
            "mean_lift_coefficient": red[:, b.R_FZAERO] / q,
            "mean_drag_coefficient": red[:, b.R_FYAERO] / q,
            "induction_mean_iterations": red[:, b.R_ITER] / n_el,
            "induction_max_iterations": red[:, b.R_MAXIT],
            "induction_not_converged_fraction": red[:, b.R_NOTCONV] / n_el,
            "induction_limited_fraction": red[:, b.R_LIMITED] / n_el,
            "induction_degenerate_fraction": red[:, b.R_DEGEN] / n_el,
            # engine only: sweeps actually computed (the 2-cycle shortcut skips the rest)
            "induction_sweeps_per_element_step": red[:, b.R_SWEEPS] / n_el,
        }
        if histories:
            st = steps.astype(np.float64)
            f = params[:, 0].astype(np.float64)
            out.update({
                "time": np.arange(n_t)[None, :] / (f[:, None] * (n_t - 1)),
                "lift_to_weight_t": st[:, :, b.S_LIFT],
                "thrust_to_weight_t": st[:, :, b.S_THRUST],
                "power_aero_t": st[:, :, b.S_PAERO],
                "power_inertial_t": st[:, :, b.S_PINER],
                "alpha_75": history[None, :, b.H_ALPHA].astype(np.float64),
                "w_rel_75": history[None, :, b.H_WREL].astype(np.float64),
                "axial_induction_75": history[None, :, b.H_A].astype(np.float64),
                "radial_induction_75": history[None, :, b.H_AP].astype(np.float64),
                "tip_path": history[None, :, b.H_TIPX:b.H_TIPZ + 1].astype(np.float64),
            })
        return out
