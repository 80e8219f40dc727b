"""The Taichi engine: owns `ti.init`, turns a NumPy batch of kinematic parameter sets into
per-particle cycle means (and, on request, time histories of the first parameter set).

`Engine.evaluate` has the same signature and returns the same keys as
`taichi_flap.engine.reference.evaluate`, so tests and benchmarks can put the two side by side.
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
import time

import numpy as np

from .. import model
from ..model.cycle_means import cycle_mean, induced_power_factor, treated_cycle_mean
from . import reference_momentum  # Eq. M-7 at the flight condition, written once (the reference's Glauert disc)
from ..model.options import ARCHES, OPTION, PRECISIONS, history_element
from ..model.parameters import FORM_FOURIER, PARAMETERS_14

_TAICHI_STATE: dict = {}
# How much Taichi optimises the kernels' IR before LLVM (docs/PERFORMANCE.md, "Compile time"): a
# process-wide setting, as ti.init is, read from the environment (it concerns the machine, not a case).
KERNEL_OPTIMISATION_VARIABLE = "TAICHI_FLAP_KERNEL_OPTIMISATION"
KERNEL_OPTIMISATIONS = {  # name -> ti.init settings
    "quick_compile": {"opt_level": 0},  # default: all kernels compile in 12.7 s instead of 73.6 s (PERFORMANCE.md)
    "full": {},  # Taichi's own default (opt_level 1): evaluations 0.4-7.7 % faster, 5.8x the compile time
}


def kernel_optimisation() -> str:
    """The kernel optimisation of this process: $TAICHI_FLAP_KERNEL_OPTIMISATION, quick_compile if unset."""
    value = os.environ.get(KERNEL_OPTIMISATION_VARIABLE, "").strip() or "quick_compile"
    if value not in KERNEL_OPTIMISATIONS:
        raise ValueError(f"{KERNEL_OPTIMISATION_VARIABLE}={value!r}: must be one of "
                         + ", ".join(KERNEL_OPTIMISATIONS))
    return value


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
    optimisation = kernel_optimisation()
    if _TAICHI_STATE:
        if _TAICHI_STATE["wanted"] != wanted:
            raise RuntimeError(
                f"Taichi is already initialised with arch/precision/threads {_TAICHI_STATE['wanted']}; "
                f"ti.init is process-global, so {wanted} cannot be used in the same process")
        return _TAICHI_STATE
    import taichi as ti

    fp = ti.f64 if precision == "f64" else ti.f32
    kwargs = dict(default_fp=fp, default_ip=ti.i32, offline_cache=True, log_level=ti.WARN,
                  **KERNEL_OPTIMISATIONS[optimisation])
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
    _TAICHI_STATE.update(wanted=wanted, actual_arch=actual, precision=precision, kernel_optimisation=optimisation,
                         dtype=np.float64 if precision == "f64" else np.float32)
    return _TAICHI_STATE


class Engine:
    """Batch evaluator of the single-wing-pair model (docs/MODEL.md) on Taichi kernels."""

    def __init__(self, arch: str = "cpu", precision: str = "f64", threads: int | None = None):
        state = init_taichi(arch, precision, threads)
        import taichi as ti
        self.arch = state["actual_arch"]
        self.precision = precision
        self.kernel_optimisation = state["kernel_optimisation"]  # quick_compile or full (KERNEL_OPTIMISATIONS)
        self._dtype = state["dtype"]
        from ..kernels import bemt, momentum
        if bemt.REAL != (ti.f64 if precision == "f64" else ti.f32):  # its structs take the type at import
            raise RuntimeError("taichi_flap.kernels was imported before ti.init; import it after the Engine")
        self._bemt = bemt
        self._momentum = momentum
        self._launched = set()  # the kernel variants this process has run

    # -- compiling -----------------------------------------------------------------------------
    def _variant(self, options):
        """The compiled kernels an evaluation launches and a label for them. The option codes, the
        pair count and the kinematics forms are run-time values: every case shares one compile of
        momentum_flow_state, evaluate_swarm and reduce_cycle, and of momentum_solve where the
        induced flow is the momentum model."""
        kernels = {("momentum_flow_state",), ("evaluate_swarm",), ("reduce_cycle",)}
        if options.induced_flow == "momentum":
            kernels.add(("momentum_solve",))
        label = (f"the swarm{' and the momentum solve' if len(kernels) == 4 else ''} "
                 f"({self.precision}, {self.arch}, {self.kernel_optimisation})")
        return frozenset((self.precision, self.arch) + key for key in kernels), label

    @staticmethod
    def _cache_record():
        """The file in Taichi's offline cache folder that lists the kernels compiled into it (with
        the hash of the kernel sources and the Taichi version); None with the cache off."""
        import taichi as ti
        cfg = ti.lang.impl.current_cfg()
        if not cfg.offline_cache:
            return None
        return os.path.join(cfg.offline_cache_file_path, "taichi_flap_kernels.json")

    def _entries(self, kernels):
        if not hasattr(self, "_tag"):
            import taichi as ti
            digest = hashlib.sha256()
            for module in (self._bemt, self._momentum):
                with open(module.__file__, "rb") as f:
                    digest.update(f.read())
            self._tag = f"taichi {ti.__version__} kernels {digest.hexdigest()[:16]} {self.kernel_optimisation}"
        return {f"{self._tag}: {key!r}" for key in kernels if key not in self._launched}

    def _announce_compile(self, kernels, label):
        """Before an evaluation that launches kernels new to this process and not yet in the offline
        cache: one line on stderr. Returns the start time where it printed, else None."""
        new = self._entries(kernels)
        if not new:
            return None
        record = self._cache_record()
        if record is not None:
            try:
                with open(record) as f:
                    if new <= set(json.load(f)):
                        self._launched |= kernels
                        return None
            except (OSError, ValueError):
                pass
        where = "cached afterwards" if record is not None else "the offline cache is off"
        print(f"taichi_flap: compiling kernels for {label} (first use; {where})", file=sys.stderr, flush=True)
        return time.perf_counter()

    def _compiled(self, kernels, label, started):
        new = self._entries(kernels)
        self._launched |= kernels
        if started is None:
            return
        print(f"taichi_flap: compiled the kernels for {label} in {time.perf_counter() - started:.1f} s",
              file=sys.stderr, flush=True)
        record = self._cache_record()
        if record is None:
            return
        try:
            try:
                with open(record) as f:
                    entries = set(json.load(f))
            except (OSError, ValueError):
                entries = set()
            os.makedirs(os.path.dirname(record), exist_ok=True)
            tmp = f"{record}.{os.getpid()}.tmp"
            with open(tmp, "w") as f:
                json.dump(sorted(entries | new), f, indent=0)
            os.replace(tmp, record)
        except OSError:
            pass  # only the message of a later run depends on it

    # -- inputs ------------------------------------------------------------------------------
    def _constants(self, insect, flight, options, n_span):
        """Per-pair constants (one row per wing pair), shared constants and option codes."""
        b = self._bemt
        wing_consts = np.zeros((len(insect.pairs), b.N_WING_CONSTS), dtype=self._dtype)
        rho = flight.air_density
        for w, wing in enumerate(insect.pairs):
            r, dr, c = model.span_stations(wing, n_span)  # the stations of _stations, summed in increasing k
            m_prime = model.mass_per_span(wing, c, dr)
            derived = dict(translational_coefficient=model.translational_coefficient(wing, options.induced_flow),
                           radius_of_gyration=model.radius_of_gyration(wing),  # Eq. 3-19 or M-0 above
                           element_width=wing.span / n_span,
                           # bemt.step_inertial_sums: the station sums of Eqs. 3-15 and 3-22
                           mass_moment_1=float(np.sum(m_prime * r * dr)),
                           mass_moment_2=float(np.sum(m_prime * r * r * dr)),
                           pitch_inertia_sum=float(np.sum(np.pi * rho * (c * c + wing.thickness ** 2) ** 2 / 128.0 * dr)),
                           viscous_torque_sum=float(np.sum(np.pi / 16.0 * rho * c ** 4 * dr)))
            (derived["rotational_coefficient"],  # Eq. 3-17 (docs/MODEL.md section 8)
             derived["rotational_coefficient_reversed"]) = model.rotational_circulation_coefficients(
                wing, options.rotational_force)
            wing_consts[w] = [derived[name] if name in derived else getattr(wing, name) for name in b.WING_CONSTANTS]
        shared = dict(air_density=flight.air_density, horizontal_speed=flight.horizontal_speed,
                      vertical_speed=flight.vertical_speed, body_mass=insect.body_mass,
                      gravity=model.GRAVITY, wings_per_pair=model.WINGS_PER_PAIR)
        shared.update({name: getattr(options.induction, name) for name in b.INDUCTION_CONSTANTS})
        consts = np.array([shared[name] for name in b.FLIGHT_CONSTANTS + b.INDUCTION_CONSTANTS], dtype=self._dtype)
        return wing_consts, consts, self.option_codes(options, n_span)

    def option_codes(self, options, n_span: int = 1) -> np.ndarray:
        """The kernels' `opts` array: the code of each option of taichi_flap/model/options.py in the order
        of bemt.OPTION_SLOTS, then the run settings (induction sweeps, histories off, 75 % element).
        Public so that stage kernels (bench) read the same packing as evaluate_swarm."""
        b = self._bemt
        opts = np.zeros(b.N_OPTS, dtype=np.int32)
        for slot, name in enumerate(b.OPTION_SLOTS):
            opts[slot] = OPTION[name].code(getattr(options, name))
        opts[b.O_MAXIT] = int(options.induction.max_iterations)
        opts[b.O_K75] = history_element(n_span)
        return opts

    def _stations(self, insect, n_span):
        """r and chord of every pair, shape (n_pairs, n_span) (the mass per span enters through the
        station sums of _constants)."""
        rows = [model.span_stations(wing, n_span) for wing in insect.pairs]
        return [np.ascontiguousarray(np.stack([row[j] for row in rows]), dtype=self._dtype) for j in (0, 2)]

    def _load_coefficient_table(self, table):
        """The rows of a coefficient table (coefficients: table) into the kernels' table field."""
        b = self._bemt
        rows = np.zeros((b.COEFFICIENT_TABLE_MAX_ROWS, 3), dtype=self._dtype)
        n = len(table.alpha_deg)
        rows[:n, 0], rows[:n, 1], rows[:n, 2] = table.alpha_deg, table.lift, table.drag
        b.coefficient_table.from_numpy(rows)
        b.coefficient_table_rows[None] = n

    # -- evaluation ----------------------------------------------------------------------------
    def evaluate(self, params, insect, flight, options, resolution, histories=False, layouts=None) -> dict:
        """Cycle means (and histories of particle 0) of a batch, as taichi_flap.engine.reference.evaluate.
        layouts: one parameters.PairLayout per pair (default: the 14 parameters); each pair's
        columns are its layout's vector, the forewing's first."""
        b = self._bemt
        n_pairs = len(insect.pairs)
        layouts = tuple(layouts) if layouts else (PARAMETERS_14,) * n_pairs
        if len(layouts) != n_pairs:
            raise ValueError(f"{len(layouts)} kinematics layouts for {n_pairs} wing pair(s)")
        params = np.ascontiguousarray(np.atleast_2d(params), dtype=self._dtype)
        widths = [layout.width for layout in layouts]
        if params.shape[1] != sum(widths):
            raise ValueError(f"params must have {sum(widths)} columns ({', '.join(map(str, widths))} for the "
                             f"{n_pairs} wing pair(s)), got {params.shape[1]}")
        layout_rows = np.zeros((n_pairs, b.N_LAYOUT), dtype=np.int32)
        for w, layout in enumerate(layouts):
            layout_rows[w, b.L_COLUMN] = sum(widths[:w])
            if layout.code == FORM_FOURIER:
                layout_rows[w, b.L_NPHI:b.L_NETA + 1] = layout.harmonics
            layout_rows[w, b.L_FORM] = layout.code
        n_p = params.shape[0]
        n_s, n_t = int(resolution.span_elements), int(resolution.time_steps)
        if n_t < 3 or n_s < 1:
            raise ValueError("need at least 3 time steps and 1 span element")
        r, c = self._stations(insect, n_s)
        wing_consts, consts, opts = self._constants(insect, flight, options, n_s)
        opts[b.O_HISTORY] = int(bool(histories))
        steps = np.zeros((n_p, n_t, b.N_STEP), dtype=self._dtype)
        history = np.zeros((n_t, b.N_HIST) if histories else (1, b.N_HIST), dtype=self._dtype)
        if options.coefficients == "table":
            self._load_coefficient_table(options.coefficient_table)
        variant, label = self._variant(options)
        started = self._announce_compile(variant, label)
        momentum = self._momentum_flow(params, r, c, wing_consts, consts, opts, options, n_pairs, n_t, layout_rows)
        b.evaluate_swarm(params, r, c, n_t, wing_consts, consts, opts, steps, history,
                         momentum["state"], momentum["v"], float(options.momentum.wake_factor), layout_rows,
                         momentum["kinematics"])
        reduced = np.zeros((n_p, b.N_REDUCED), dtype=self._dtype)
        b.reduce_cycle(steps, OPTION["negative_power"].code(options.negative_power),
                       OPTION["power_quadrature"].code(options.power_quadrature), reduced)
        self._compiled(variant, label, started)
        out = self._results(reduced, steps, history, params, insect, flight, n_s, n_t, histories)
        out.update(storage_limits(steps, [w * b.PAIR_STRIDE + b.P_PAERO for w in range(n_pairs)],
                                  [w * b.PAIR_STRIDE + b.P_PINER for w in range(n_pairs)], options.negative_power,
                                  options.power_quadrature))
        self._induced_power(out, reduced, momentum, insect, flight, options, r, n_s, histories)
        return out

    def _momentum_flow(self, params, r, c, wing_consts, consts, opts, options, n_pairs, n_t, layout_rows):
        """The momentum model's per-step state (every induced_flow: the stroke angle and t̂ of Eq. M-7
        come from it) and, with induced_flow: momentum, the annulus solve (kernels/momentum.py,
        docs/MODEL.md 6b); otherwise v = 0 in a one-element placeholder the force pass ignores."""
        b, m = self._bemt, self._momentum
        n_p, n_s = params.shape[0], r.shape[1]
        direction = OPTION["induced_direction"].code(options.induced_direction)
        state = np.zeros((n_p, n_pairs, n_t, b.N_MSTATE), dtype=self._dtype)
        kinematics = np.zeros((n_p, n_pairs, n_t, b.N_KSTATE), dtype=self._dtype)  # read by the force pass
        m.momentum_flow_state(params, n_t, consts, opts, direction, state, layout_rows, kinematics)
        if options.induced_flow != "momentum":
            return dict(state=state, kinematics=kinematics, v=np.zeros((1, 1, 1), dtype=self._dtype), iterations=None,
                        converged=None)
        settings = dict(
            wake_factor=options.momentum.wake_factor,
            # the tolerance, but not below what the precision resolves (float32: 9.5e-7 rad; float64 keeps 1e-10)
            tolerance=max(options.momentum.tolerance, 8.0 * float(np.finfo(self._dtype).eps)),
            max_iterations=options.momentum.max_iterations, disc_area=OPTION["disc_area"].code(options.disc_area),
            induced_direction=direction, coarse_stride=reference_momentum.coarse_stride(n_t),
            balance_stride=reference_momentum.balance_stride(n_t, options.momentum.balance_min_intervals))
        mconsts = np.array([settings[name] for name in m.MOMENTUM_CONSTANTS], dtype=self._dtype)
        v = np.zeros((n_p, n_pairs, n_s), dtype=self._dtype)
        iterations = np.zeros((n_p, n_pairs, n_s), dtype=self._dtype)  # in full-grid passes (6b)
        converged = np.zeros((n_p, n_pairs, n_s), dtype=np.int32)
        m.momentum_solve(r, c, state, wing_consts, consts, opts, mconsts, v, iterations, converged)
        if options.disc_area == "swept":  # a stroke that sweeps no disc (Eq. M-1): no momentum balance, v
            stroke = np.ptp(state[:, :, :, b.M_PHI].astype(np.float64), axis=2)  # undefined, never 1/0 (P, pairs)
            v[~(stroke > 0.0)] = np.nan
        return dict(state=state, kinematics=kinematics, v=v, iterations=iterations, converged=converged)

    def _induced_power(self, out, red, momentum, insect, flight, options, r, n_s, histories):
        """Induced velocity, disc area, ideal induced power and k (Eq. M-7) and, for the momentum
        model, the annulus counters in the induction_* figures (docs/MODEL.md 6b)."""
        b = self._bemt
        red = red.astype(np.float64)
        state = momentum["state"].astype(np.float64)
        n_p, n_pairs = state.shape[0], state.shape[1]
        beta = state[:, 0, 0, b.M_BETA]  # the forewing's t̂ carries the thrust of Eq. M-7
        t_y, t_z = (0.0, 1.0) if options.induced_direction == "vertical" else (-np.sin(beta), np.cos(beta))
        thrust = sum(red[:, w * b.PAIR_STRIDE + b.P_FYSIGNED] * t_y + red[:, w * b.PAIR_STRIDE + b.P_FZAERO] * t_z
                     for w in range(n_pairs))
        stroke = np.max(state[:, :, :, b.M_PHI], axis=2) - np.min(state[:, :, :, b.M_PHI], axis=2)  # (P, n_pairs)
        disc = np.stack([model.disc_area(wing, stroke[:, w], options.disc_area)
                         for w, wing in enumerate(insect.pairs)], axis=1)
        d_y = 1.0 if options.flight_direction == "+y" else -1.0  # V_a = −V d̂_p at the disc (Eq. M-7)
        p_ideal = reference_momentum.ideal_induced_power(
            thrust, np.max(disc, axis=1), flight.air_density, flight.speed**2,
            -(flight.horizontal_speed * d_y * t_y + flight.vertical_speed * t_z))
        out["ideal_induced_power_per_kg"] = p_ideal / insect.body_mass
        out["induced_power_factor"] = induced_power_factor(out["power_aero_per_kg"] * insect.body_mass, p_ideal)
        out["disc_area_m2_by_pair"] = disc
        v = np.zeros((n_p, n_pairs, n_s)) if momentum["iterations"] is None else momentum["v"].astype(np.float64)
        weights = r.astype(np.float64)[None, :, :]  # dA_k is proportional to r_k on each pair's disc
        out["induced_velocity_by_pair"] = np.sum(v * weights, axis=2) / np.sum(weights, axis=2)
        if histories:
            out["induced_velocity_span_by_pair"] = np.transpose(v, (0, 2, 1))
        if momentum["iterations"] is not None:
            it = momentum["iterations"].reshape(n_p, -1).astype(np.float64)
            out["induction_mean_iterations"] = it.mean(axis=1)
            out["induction_max_iterations"] = it.max(axis=1)
            out["induction_not_converged_fraction"] = 1.0 - momentum["converged"].reshape(n_p, -1).mean(axis=1)
            out["induction_limited_fraction"] = np.zeros(n_p)
            out["induction_degenerate_fraction"] = np.zeros(n_p)
            out["induction_sweeps_per_element_step"] = np.zeros(n_p)

    def _results(self, red, steps, history, params, insect, flight, n_s, n_t, histories):
        b = self._bemt
        red = red.astype(np.float64)
        n_pairs = len(insect.pairs)
        stride = b.PAIR_STRIDE

        def pair(ch):  # (P, n_pairs)
            return np.stack([red[:, w * stride + ch] for w in range(n_pairs)], axis=1)

        q = sum(0.5 * flight.air_density * red[:, w * stride + b.P_UREF] ** 2 * model.WINGS_PER_PAIR
                * model.wing_area(wing) for w, wing in enumerate(insect.pairs))
        n_el = float(n_s * n_t * n_pairs)
        by_pair = {
            "lift_to_weight_by_pair": pair(b.P_LIFT),
            "thrust_to_weight_by_pair": pair(b.P_THRUST),
            "power_aero_per_kg_by_pair": pair(b.P_PAERO),
            "power_inertial_per_kg_by_pair": pair(b.P_PINER),
        }
        out = {
            "lift_to_weight": by_pair["lift_to_weight_by_pair"].sum(axis=1),
            "thrust_to_weight": by_pair["thrust_to_weight_by_pair"].sum(axis=1),
            "power_aero_per_kg": by_pair["power_aero_per_kg_by_pair"].sum(axis=1),
            "power_inertial_per_kg": by_pair["power_inertial_per_kg_by_pair"].sum(axis=1),
            "mean_lift_coefficient": pair(b.P_FZAERO).sum(axis=1) / q,
            "mean_drag_coefficient": pair(b.P_FYAERO).sum(axis=1) / q,
            "induction_mean_iterations": red[:, b.R_ITER] / n_el,
            "induction_max_iterations": red[:, b.R_MAXIT],
            "induction_not_converged_fraction": red[:, b.R_NOTCONV] / n_el,
            "induction_limited_fraction": red[:, b.R_LIMITED] / n_el,
            "induction_degenerate_fraction": red[:, b.R_DEGEN] / n_el,
            # engine only: sweeps actually computed (the 2-cycle shortcut skips the rest)
            "induction_sweeps_per_element_step": red[:, b.R_SWEEPS] / n_el,
            **by_pair,
        }
        out["power_total_per_kg"] = out["power_aero_per_kg"] + out["power_inertial_per_kg"]
        if histories:
            st = steps.astype(np.float64)
            h = history.astype(np.float64)
            f = params[:, 0].astype(np.float64)

            def pair_t(ch):  # (P, n_t, n_pairs)
                return np.stack([st[:, :, w * stride + ch] for w in range(n_pairs)], axis=2)

            hs = b.HIST_STRIDE

            def hist(ch):  # (1, n_t, n_pairs)
                return np.stack([h[:, w * hs + ch] for w in range(n_pairs)], axis=1)[None]

            tip = np.stack([h[:, w * hs + b.H_TIPX:w * hs + b.H_TIPZ + 1] for w in range(n_pairs)], axis=1)[None]
            out.update({
                "time": np.arange(n_t)[None, :] / (f[:, None] * (n_t - 1)),
                "lift_to_weight_t": pair_t(b.P_LIFT).sum(axis=2),
                "thrust_to_weight_t": pair_t(b.P_THRUST).sum(axis=2),
                "power_aero_t": pair_t(b.P_PAERO).sum(axis=2),
                "power_inertial_t": pair_t(b.P_PINER).sum(axis=2),
                "lift_to_weight_t_by_pair": pair_t(b.P_LIFT),
                "thrust_to_weight_t_by_pair": pair_t(b.P_THRUST),  # engine only
                "power_aero_t_by_pair": pair_t(b.P_PAERO),
                "power_inertial_t_by_pair": pair_t(b.P_PINER),
                "alpha_75_by_pair": hist(b.H_ALPHA),
                "w_rel_75_by_pair": hist(b.H_WREL),
                "axial_induction_75_by_pair": hist(b.H_A),
                "tangential_induction_75_by_pair": hist(b.H_AP),
                "tip_path_by_pair": tip,
                # engine only: the kinematic angles phi, theta, eta (rad), (1, n_t, n_pairs)
                "weaving_angle_by_pair": hist(b.H_PHI),
                "flapping_angle_by_pair": hist(b.H_THETA),
                "pitching_angle_by_pair": hist(b.H_ETA),
                # engine only: inflow angle psi = atan2(w_z, |w_y|) at the 75 % element (Eq. 3-29, 3-44)
                "inflow_angle_75_by_pair": hist(b.H_PSI),
            })
            for key in ("alpha_75", "w_rel_75", "axial_induction_75", "tangential_induction_75"):
                out[key] = out[key + "_by_pair"][:, :, 0]
            out["tip_path"] = tip[:, :, 0, :]
        return out


def storage_limits(steps, aero_channels, inertial_channels, negative_power: str, power_quadrature: str) -> dict:
    """The total power at the two elastic-storage limits (docs/MODEL.md section 10), host-side from
    the signed per-step powers per kg of each pair (steps: (P, n_t, channels)): zero storage, the
    sum P_aero + P_iner of each pair treated by `negative_power` (|.| or max(., 0)) and averaged by
    `power_quadrature`, and perfect storage, the trapezoidal cycle mean of the signed sum (section
    11); each over its pair's own cycle, added over the pairs."""
    st = np.asarray(steps, dtype=np.float64)

    zero = np.zeros(st.shape[0])
    perfect = np.zeros(st.shape[0])
    for aero, inertial in zip(aero_channels, inertial_channels):
        total = np.ascontiguousarray(st[:, :, aero] + st[:, :, inertial])
        zero += treated_cycle_mean(total, negative_power, power_quadrature)
        perfect += cycle_mean(total)
    return {"power_total_zero_storage_per_kg": zero, "power_total_perfect_storage_per_kg": perfect}
