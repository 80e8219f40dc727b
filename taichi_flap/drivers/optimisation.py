"""Optimise the wing kinematics of a case (thesis 3.4): the case and its flight mode join the
engine (aerodynamics) and the PSO, or CMA-ES with `optimise.global_phase: cmaes` (which know nothing of
aerodynamics).

Run folder (docs/OUTPUTS.md): summary.json, iteration_history.csv (one row per iteration),
checkpoint.npz (with the fingerprint of the case it belongs to, also in run.json, and the history
rows), figures/ (convergence, the optimum within its bounds, and the cycle figures of the optimum),
optimum/ (the optimum evaluated on the full grid, as an evaluation run folder).

Multi-fidelity: the swarm searches on `optimise.search_resolution` (default: the case's
resolution) and the optimum is re-evaluated on the case's resolution (100 x 1000 by default);
both sets of figures are reported. On a coarser search grid the lift constraint carries a margin
(`search_margin`, 0.5 %, the grid error allowed by the convergence test), so that the optimum stays
feasible on the full grid.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import math
from pathlib import Path
import sys
import time

import numpy as np

from .. import __version__, model
from ..optimise import cmaes, pso
from ..runs import checkpoint, folder as run_folder
from ..case import Case, kinematics_to_case_units
from ..case.settings import (MAX_POLISH_STARTS, MIN_POLISH_STARTS, global_budget, swarm_islands, swarm_restarts,
                             swarm_stop_rule)
from ..case.space import (ParameterSpace)  # noqa: F401 (taichi_flap.drivers.optimisation.ParameterSpace, as before)
from ..runs.warnings import optimisation_warnings
from .evaluation import run_evaluation, settings_of
from ..model.flight import DEFAULT_OBJECTIVES, FlightMode, body_drag_to_weight
from ..runs.names import ITERATION_HISTORY
from ..runs.progress import ProgressLine, duration
from ..runs.files import write_csv, write_json

HISTORY_COLUMNS = ("iteration", "evaluations", "wall_time_s", "best_cost", "best_violation", "best_feasible",
                   "best_lift_to_weight", "best_thrust_to_weight", "best_power_to_weight_W_per_kg",
                   "best_propulsive_efficiency", "best_specific_excess_force", "feasible_fraction")
# best_cost is what the PSO minimises (P/W for min_power, -eta for max_efficiency, -F_a for
# max_excess_force); the objective's own value, of one meaning and sign, is in its named column.


def objective_figures(lift_to_weight, thrust_to_weight, power_to_weight, speed, climb_angle=0.0) -> dict:
    """eta = T V / P (Eq. 3-47; 0 in hover; F_t V / P on a climbing path) and F_a (Eq. 3-52, of the
    wings' forces alone) of the best, whatever the objective."""
    from ..model.flight import excess_force, path_forces, propulsive_efficiency

    along, normal = path_forces(lift_to_weight, thrust_to_weight, climb_angle)
    return {"best_propulsive_efficiency": float(propulsive_efficiency(along, power_to_weight, speed)),
            "best_specific_excess_force": float(excess_force(normal, along))}


_fingerprint = run_folder.fingerprint


def run_record(out_dir) -> dict:
    """The run.json of a run folder (fingerprint, case file, case name); {} where there is none."""
    f = Path(out_dir) / run_folder.RECORD_NAME
    return run_folder.read_strict_json(f) if f.is_file() else {}


def holds_run_of(out_dir, case: Case) -> bool:
    """Whether out_dir was written by a run of this case and settings (the same fingerprint, in the
    same precision; run.json with the package's marker, read strictly)."""
    try:
        record = run_folder.read_record(out_dir)
    except run_folder.RunFolderError:
        return False
    return record["fingerprint"] == _fingerprint(case) and record["precision"] == case.engine.precision


def flight_mode_of(case: Case) -> FlightMode:
    settings = case.optimise
    return FlightMode(name=case.mode, speed=case.flight.speed, lift_to_weight_min=settings.lift_to_weight_min,
                      available_power_W_per_kg=settings.available_power_W_per_kg,
                      body_drag_to_weight=body_drag_to_weight(case.insect, case.flight),
                      thrust_to_weight_tolerance=settings.thrust_to_weight_tolerance,
                      objective=settings.objective or DEFAULT_OBJECTIVES[case.mode],
                      climb_angle=case.flight.climb_angle)


class Progress:
    """One status line per iteration on a terminal (overwritten), every few iterations otherwise."""

    def __init__(self, total_iterations, stream=None, every=None, objective="min_power", total_evaluations=None):
        self.objective = objective
        self.line = ProgressLine(stream)
        self.total = total_iterations
        self.total_evaluations = total_evaluations  # CMA-ES: its budget, shown (and the time left) by evaluations
        self.every = every or (1 if self.line.tty else max(1, total_iterations // 40))
        self.t0 = time.perf_counter()
        self.start_iteration = None

    def update(self, row):
        it = int(row["iteration"])
        if self.start_iteration is None:
            self.start_iteration = it
            self.t0 = time.perf_counter()
            self.evals0 = row["evaluations"]
        elapsed = time.perf_counter() - self.t0
        done = it - self.start_iteration
        rate = (row["evaluations"] - self.evals0) / elapsed if elapsed > 0 and done > 0 else float("nan")
        speed = f"{rate:7.0f} eval/s" if math.isfinite(rate) else "   - eval/s"
        eta = duration((self.total - it) * elapsed / done if done > 0 else None)
        counter = f"iteration {it:4d}/{self.total}"
        if self.total_evaluations:
            left = self.total_evaluations - row["evaluations"]
            eta = duration(left / rate if done > 0 and math.isfinite(rate) and rate > 0 else None)
            counter = f"batch {it:4d}  evaluations {int(row['evaluations'])}/{self.total_evaluations}"
        goal = ""
        if self.objective == "max_efficiency":
            goal = f"best eta {-row['best_cost']:.4f}  "
        elif self.objective == "max_excess_force":
            goal = f"best F_a {-row['best_cost']:.3f}  "
        line = (f"{counter}  {goal}P/W {row['best_power_to_weight_W_per_kg']:8.3f} W/kg  "
                f"L/W {row['best_lift_to_weight']:.3f}  {'feasible' if row['best_feasible'] else 'INFEASIBLE'}  "
                f"swarm feasible {100 * row['feasible_fraction']:5.1f} %  {speed}  time left <= {eta}")
        self.line.status(line, it % self.every == 0 or it == self.total or (
            bool(self.total_evaluations) and row["evaluations"] >= self.total_evaluations))

    def close(self):
        self.line.close()


# ---------------------------------------------------------------------------------------------
# Compute: the search problem of a case, the search, the summary of its result


@dataclass(frozen=True)
class Search:
    """What the swarm searches: the free parameters, the flight mode on the full grid and on the
    search grid (with the lift margin of a coarser grid), the search grid and the swarm size."""

    space: ParameterSpace
    mode: FlightMode  # on the case's (full) resolution
    search_mode: FlightMode  # on the search resolution
    resolution: model.Resolution  # the search grid
    n_particles: int


def plan_search(case: Case) -> Search:
    settings = case.optimise
    space = ParameterSpace(settings, case.n_pairs, case.layouts)
    mode = flight_mode_of(case)
    resolution = settings.search_resolution or case.resolution
    search_mode = mode
    if resolution != case.resolution:  # the coarse grid is within ~0.5 %: keep that margin on L/W, and
        # narrow the trim band by the same fraction of the weight on each side (at most to a quarter
        # of its width each)
        search_mode = replace(mode, lift_to_weight_min=mode.lift_to_weight_min * (1.0 + settings.search_margin),
                              trim_margin=min(settings.search_margin, 0.25 * mode.thrust_to_weight_tolerance))
    n_particles = settings.particles or settings.particles_per_dimension * len(space.free)
    return Search(space, mode, search_mode, resolution, n_particles)


class SearchRecorder:
    """The objective and the per-iteration callback of one search: evaluates the swarm on the
    search grid, keeps the figures of each position evaluated (for the history row of the best),
    reports progress and writes iteration_history.csv after every checkpoint_every-th iteration; its
    rows go into every checkpoint too (`checkpoint_extra`), with the case fingerprint."""

    CACHE_LIMIT = 200_000  # positions kept; the best is re-evaluated if it was dropped

    def __init__(self, case: Case, search: Search, engine, out_dir, history: list, progress: Progress):
        self.case, self.search, self.engine = case, search, engine
        self.out_dir, self.history, self.progress = Path(out_dir), history, progress
        self.figures_of_position = {}  # position bytes -> (L/W, T/W, P/W) on the search grid

    def evaluate(self, X) -> dict:
        case = self.case
        result = self.engine.evaluate(self.search.space.to_si(X), case.insect, case.flight, case.options,
                                      self.search.resolution, layouts=case.layouts or None)
        for j in range(len(result["lift_to_weight"])):
            self.figures_of_position[np.atleast_2d(X)[j].tobytes()] = (
                float(result["lift_to_weight"][j]), float(result["thrust_to_weight"][j]),
                float(result["power_total_per_kg"][j]))
        return result

    def objective(self, X):
        return self.search.search_mode.cost_and_violation(self.evaluate(X))

    def callback(self, info: pso.IterationInfo):
        if not np.isfinite(info.best_violation) or (info.best_violation == 0 and not np.isfinite(info.best_cost)):
            # the best of the swarm is undefined, so is every evaluation: nothing to rank, nothing to
            # checkpoint (the callback runs before any checkpoint of the iteration)
            from ..case import CaseError

            raise CaseError(self.case.path, "optimise.parameters",
                            f"no evaluation of the search is finite ({info.evaluations} evaluations up to iteration "
                            f"{info.iteration}, every one NaN or infinite): the bounds and fixed kinematics give "
                            "nothing the model evaluates (a stroke that sweeps no disc, an absurd frequency?); "
                            "evaluate one of its points (mode: evaluate) to see why; no optimum is written")
        key = info.best_position.tobytes()
        if key not in self.figures_of_position:  # after a resume: the best was found before it
            self.evaluate(info.best_position)
        lift_to_weight, thrust_to_weight, power_to_weight = self.figures_of_position[key]
        row = {"iteration": info.iteration, "evaluations": info.evaluations, "wall_time_s": info.wall_time,
               "best_cost": info.best_cost, "best_violation": info.best_violation,
               "best_feasible": int(info.feasible), "best_lift_to_weight": lift_to_weight,
               "best_thrust_to_weight": thrust_to_weight, "best_power_to_weight_W_per_kg": power_to_weight,
               **objective_figures(lift_to_weight, thrust_to_weight, power_to_weight, self.case.flight.speed,
                                  self.case.flight.climb_angle),
               "feasible_fraction": info.feasible_fraction}
        self.history.append(row)
        self.progress.update(row)
        if len(self.figures_of_position) > self.CACHE_LIMIT:  # keep memory bounded
            self.figures_of_position.clear()
            self.figures_of_position[key] = (lift_to_weight, thrust_to_weight, power_to_weight)
        if info.iteration % self.case.optimise.checkpoint_every == 0:
            write_history(self.out_dir, self.history)

    def checkpoint_extra(self) -> dict:
        """Saved in the checkpoint itself: whose run it is, and the history up to it."""
        return {"fingerprint": _fingerprint(self.case),
                "history": np.array([[float(row[k]) for k in HISTORY_COLUMNS] for row in self.history])}


def run_search(case: Case, search: Search, engine, out_dir, state=None, history=None, stream=None):
    """The PSO (or CMA-ES: `optimise.global_phase`) on the search grid, checkpointing to out_dir/checkpoint.npz and writing
    iteration_history.csv as it goes; from `state` (a resumed checkpoint) with its `history` rows, or afresh.
    Returns (pso.Result, this session's wall time in s, the history rows)."""
    settings = case.optimise
    history = [] if history is None else history
    budget = global_budget(settings, search.n_particles)
    cma = settings.global_phase == "cmaes"
    progress = Progress(settings.max_iterations, stream, objective=search.mode.objective,
                        total_evaluations=budget if cma else None)
    recorder = SearchRecorder(case, search, engine, out_dir, history, progress)
    if state is not None and len(history) == state.iteration:  # stopped inside the last row's callback
        recorder.callback(pso.iteration_info(state))
    t0 = time.perf_counter()
    if cma:  # CMA-ES with IPOP restarts on the swarm's budget (taichi_flap.optimise.cmaes)
        result = cmaes.CMAES(recorder.objective, search.space.problem, max_evaluations=budget, seed=settings.seed,
                             sigma0=settings.cmaes_sigma0, restart_window=settings.window,
                             restart_tolerance=settings.tolerance,
                             on_checkpoint=checkpoint.writer(Path(out_dir) / "checkpoint.npz", recorder.checkpoint_extra),
                             checkpoint_every=settings.checkpoint_every, callback=recorder.callback).run(state)
        progress.close()
        return result, time.perf_counter() - t0, history
    restart_window, restart_tolerance = swarm_restarts(settings)
    result = pso.PSO(recorder.objective, search.space.problem, n_particles=search.n_particles,
                     max_iterations=settings.max_iterations, tolerance=settings.tolerance, window=settings.window,
                     seed=settings.seed, on_checkpoint=checkpoint.writer(Path(out_dir) / "checkpoint.npz",
                                                                         recorder.checkpoint_extra),
                     checkpoint_every=settings.checkpoint_every, callback=recorder.callback,
                     islands=swarm_islands(settings, search.n_particles), restart_window=restart_window,
                     restart_tolerance=restart_tolerance, stop_rule=swarm_stop_rule(settings)).run(state)
    progress.close()
    return result, time.perf_counter() - t0, history


def nest_by_pair(flat: dict) -> dict:
    """{'forewing.key': v, 'hindwing.key': w} -> {'forewing': {key: v}, 'hindwing': {key: w}} (the
    nesting of optimum_kinematics); a one-pair mapping (no prefixes) is returned as it is."""
    if not any("." in k for k in flat):
        return dict(flat)
    out = {}
    for k, v in flat.items():
        pair, _, key = k.partition(".")
        out.setdefault(pair, {})[key] = v
    return out


def restart_summary(settings, result: pso.Result) -> dict:
    """The island restarts of a search (summary.json and its certificate): the window and tolerance
    (None: no restarts) and the restarts each island made (the swarm's only: `global_phase_summary`)."""
    window, tolerance = swarm_restarts(settings)
    state = result.state
    return {"island_restart_window": window, "island_restart_tolerance": tolerance if window else None,
            "swarm_stop": swarm_stop_rule(settings) if window else None,
            "island_restarts": [int(r) for r in state.island_restarts] if state.restarts
            else [0] * swarm_islands(settings, result.state.positions.shape[0])}


def global_phase_summary(settings, search: Search, result: pso.Result) -> dict:
    """summary.json's keys of the global phase: the swarm's islands and restarts, or CMA-ES's runs."""
    if isinstance(result.state, cmaes.CMAState):
        state = result.state
        return {"global_phase": "cmaes",
                "cmaes": {"budget": global_budget(settings, search.n_particles), "sigma0": settings.cmaes_sigma0,
                          "max_restarts": cmaes.DEFAULT_MAX_RESTARTS, "population_growth": cmaes.POPULATION_GROWTH,
                          "restart_window": settings.window, "restart_tolerance": settings.tolerance,
                          "tolx": cmaes.TOLX, "pycma_version": state.cma_version,
                          "integer_values": [dict(zip([search.space.free[d] for d in search.space.problem.integers],
                                                      combo))
                                             for combo in cmaes.combinations(search.space.problem)],
                          "runs": cmaes.runs_summary(state)}}
    return {"global_phase": "pso", "islands": swarm_islands(settings, search.n_particles),
            **restart_summary(settings, result)}


def search_summary(case: Case, search: Search, result: pso.Result, session_time: float, engine) -> dict:
    """The summary of a search (summary.json before the optimum is evaluated on the full grid)."""
    settings = case.optimise
    best_si = search.space.to_si(result.best_position)[0]
    return {
        "package": "taichi_flap", "version": __version__, "kind": "optimisation",
        "case": case.name, "case_file": case.path, "description": case.description,
        "flight_mode": search.mode.describe(), "speed_m_s": case.flight.speed,
        "climb_angle_deg": math.degrees(case.flight.climb_angle),
        "constraints": {"lift_to_weight_min": settings.lift_to_weight_min,
                        "lift_to_weight_min_on_search_grid": search.search_mode.lift_to_weight_min,
                        "available_power_W_per_kg": settings.available_power_W_per_kg,
                        "body_drag_to_weight": search.mode.body_drag_to_weight,
                        "thrust_to_weight_tolerance": settings.thrust_to_weight_tolerance,
                        "trim_margin_on_search_grid": search.search_mode.trim_margin},
        "stop_reason": result.stop_reason, "iterations": result.iterations, "evaluations": result.evaluations,
        "stopping": {"max_iterations": settings.max_iterations, "tolerance": settings.tolerance,
                     "window": settings.window},
        "particles": search.n_particles, **global_phase_summary(settings, search, result),
        "free_parameters": search.space.free,
        "bounds": nest_by_pair({k: list(v) for k, v in settings.bounds.items()}),
        "fixed_parameters": nest_by_pair(settings.fixed),
        "seed": settings.seed, "wall_time_s": result.wall_time, "session_wall_time_s": session_time,
        "evaluations_per_s": result.evaluations / result.wall_time if result.wall_time > 0 else None,
        "search_resolution": {"span_elements": search.resolution.span_elements,
                              "time_steps": search.resolution.time_steps},
        "optimum_kinematics": kinematics_to_case_units(best_si, case.pair_layouts),
        "search_grid": {"best_cost": result.best_cost, "best_violation": result.best_violation,
                        "feasible": result.feasible},
        "settings": settings_of(case, engine),
    }


def optimum_case(case: Case, search: Search, result: pso.Result, position=None) -> Case:
    """The case evaluating the optimum (on the case's full resolution): the swarm's best, or
    `position` (the polished optimum, free parameters in case units)."""
    best_si = search.space.to_si(result.best_position if position is None else position)[0]
    return replace(case, parameters=best_si, mode="evaluate", optimise=None, compare_shapes=())


OPTIMUM_KEYS = ("lift_to_weight", "thrust_to_weight", "power_to_weight_W_per_kg", "mean_lift_coefficient",
                "mean_drag_coefficient", "induction", "induced_flow", "induced_power", "by_pair",
                "propulsive_efficiency",
                "body_drag_to_weight", "force_along_path_to_weight", "force_normal_to_path_to_weight",
                "specific_excess_force_vertical", "specific_excess_force_horizontal", "specific_excess_force",
                "acceleration_g", "hindwing_lead_deg", "mean_angle_of_attack_75_deg", "stroke_plane_angle_deg",
                "history_station_r_over_R", "history_station_chord_over_R", "weight_N", "lift_N", "thrust_N",
                "power_W", "undefined", "warnings")  # undefined, warnings: taichi_flap.runs.validity and checks


def optimum_figures(case: Case, mode: FlightMode, optimum_summary: dict) -> dict:
    """The figures of the optimum on the full grid (from its evaluation summary) and whether it
    meets the flight mode's constraints there."""
    out = {key: optimum_summary[key] for key in OPTIMUM_KEYS if key in optimum_summary}
    other = "without_induced_flow" if case.options.induced else "with_induced_flow"
    out[other] = optimum_summary[other]
    _, full_violation = mode.cost_and_violation(
        {"lift_to_weight": np.array([out["lift_to_weight"]]),
         "thrust_to_weight": np.array([out["thrust_to_weight"]]),
         "power_total_per_kg": np.array([out["power_to_weight_W_per_kg"]["total"]])})
    out["feasible_at_full_resolution"] = bool(full_violation[0] == 0)
    out["violation_at_full_resolution"] = float(full_violation[0])
    return out


# ---------------------------------------------------------------------------------------------
# The polish after the swarm (taichi_flap.optimise.polish) and the certificate of the optimum

OBJECTIVE_UNITS = {"min_power": ("P/W", "W/kg", +1), "max_efficiency": ("eta", "", -1),
                   "max_excess_force": ("F_a", "g", -1)}  # as the user reads it; sense +1: minimised


def polish_function(case: Case, search: Search, engine, resolution, mode: FlightMode):
    """The batch function of the polish: free parameters (case units) -> (cost, constraint values)
    of `mode` on `resolution`, the whole batch in one engine call."""
    def fun(X):
        figures = engine.evaluate(search.space.to_si(X), case.insect, case.flight, case.options, resolution,
                                  layouts=case.layouts or None)
        return mode.objective_and_constraints(figures)
    return fun


def polish_starts(result: pso.Result, problem: pso.Problem, count: int | None, islands: int = 1) -> list:
    """The starts of the polish: the swarm's best, then the best distinct personal bests
    (taichi_flap.optimise.polish.distinct_starts), `count` in all (None, the default: one per search, at
    least MIN_POLISH_STARTS, at most MAX_POLISH_STARTS: the best searches' bests); with several islands or island restarts,
    each search's best distinct ones in turn, a search being an island's live attempt or one of its ended
    attempts in the archive (pso.SwarmState.archive_*), the searches ordered by their best (Deb's rule;
    ties: island, then attempt): the best search's best, the second's best, ..., the best search's
    second, ..., so that every search is polished, the best ones first. After CMA-ES
    (cmaes.CMAState) the searches are its runs (integer value, restart) and the points their archived
    best ones (cmaes.ARCHIVE_PER_RUN each), taken by the same rule."""
    state = result.state
    if isinstance(state, cmaes.CMAState):
        return _starts_by_search(result.best_position, state.archive_positions, state.archive_costs,
                                 state.archive_violations, state.archive_group, state.archive_attempt, problem, count)
    positions, costs, violations = state.best_positions, state.best_costs, state.best_violations
    group = pso.island_of(state.n_particles, islands) if islands > 1 else np.zeros(state.n_particles, dtype=int)
    attempt = np.zeros(state.n_particles, dtype=int)
    if state.restarts:
        attempt = state.island_restarts[group] if islands > 1 else np.full(state.n_particles, state.island_restarts[0])
        positions = np.concatenate([positions, state.archive_positions])
        costs = np.concatenate([costs, state.archive_costs])
        violations = np.concatenate([violations, state.archive_violations])
        group = np.concatenate([group, state.archive_island])
        attempt = np.concatenate([attempt, state.archive_attempt])
    return _starts_by_search(result.best_position, positions, costs, violations, group, attempt, problem, count)


def _starts_by_search(best_position, positions, costs, violations, group, attempt, problem: pso.Problem,
                      count: int | None) -> list:
    """`polish_starts`' rule on points labelled by their search (group, attempt): the best position,
    then the best distinct points of each search in turn, the searches ordered by their best."""
    from ..optimise.polish import distinct_starts

    searches = sorted(set(zip(group.tolist(), attempt.tolist())))
    if count is None:
        count = min(MAX_POLISH_STARTS, max(MIN_POLISH_STARTS, len(searches)))
    if len(searches) == 1:
        picks = distinct_starts(positions, costs, violations, problem.lower, problem.upper, count,
                                integers=tuple(problem.integers))
    else:
        picks = distinct_starts(positions, costs, violations, problem.lower, problem.upper, costs.size,
                                integers=tuple(problem.integers))
        lists = {key: [i for i in picks if (group[i], attempt[i]) == key] for key in searches}
        lists = [lists[key] for key in searches if lists[key]]  # picks are best first: so is each list
        # the searches by their best pick, Deb's rule (a stable sort: ties keep island, attempt order)
        lists.sort(key=lambda own: (bool(violations[own[0]] != 0),
                                    float(violations[own[0]] if violations[own[0]] != 0 else costs[own[0]])))
        picks = [own[j] for j in range(max(map(len, lists))) for own in lists if j < len(own)]
    starts = [best_position] + [positions[i] for i in picks if not np.array_equal(positions[i], best_position)]
    return starts[:count]


def run_polish(case: Case, search: Search, result: pso.Result, engine, stream=None):
    """The polish phase: the `polish_starts` best distinct personal bests of the swarm (from each
    island in turn: `polish_starts`) polished on the search grid (integers enumerated), the best of
    them continued there if its share ran out, then polished on the case's grid (integers held) to
    SLSQP ftol 1e-10 with restarts while the certificate fails (taichi_flap.optimise.polish.polish_phase).
    Deterministic given the swarm's final state (so a resume re-runs it to the same numbers)."""
    from ..optimise.polish import polish_phase

    settings = case.optimise
    problem = search.space.problem
    starts = polish_starts(result, problem, settings.polish_starts, swarm_islands(settings, search.n_particles))
    out = stream or sys.stderr
    full_fun = None
    if search.resolution != case.resolution:
        full_fun = polish_function(case, search, engine, case.resolution, search.mode)
    t0 = time.perf_counter()
    phase = polish_phase(polish_function(case, search, engine, search.resolution, search.search_mode), starts,
                         problem.lower, problem.upper, integers=problem.integers, full_fun=full_fun,
                         report=lambda line: print(line, file=out, flush=True),
                         max_iterations=settings.polish_max_iterations, tolerance=settings.kkt_tolerance,
                         max_evaluations=int(math.ceil(settings.polish_budget * result.evaluations)),
                         search_differences=settings.polish_differences,
                         constraint_scales=search.mode.constraint_scales())
    return phase, time.perf_counter() - t0


def polish_shortfalls(settings, final) -> list:
    """Why an uncertified final polish fell short, where the polish can tell: SLSQP stopped by the budget
    (or its iteration limit) before it converged, or the measured noise set the finite-difference step
    at its cap, so that the gradient is not resolved (docs/OPTIMISATION.md, tenth round)."""
    from ..optimise.polish import STEP_MAX

    out = []
    if not final.message.startswith("Optimization terminated"):
        out.append(f"the final polish stopped before SLSQP converged ({final.message}): raise optimise.polish_budget "
                   f"({settings.polish_budget:g}) or optimise.polish_max_iterations ({settings.polish_max_iterations})")
    if final.step >= STEP_MAX:
        out.append(f"the measured noise ({final.noise:.1e}, relative) sets the finite-difference step at its cap "
                   f"{STEP_MAX:g}, so the gradient is not resolved below it (a solve stopped at a tolerance, e.g. "
                   "model.induced_flow: thesis, is noisy; the momentum model is smooth)")
    return out


def certificate_summary(case: Case, search: Search, result: pso.Result, phase=None, polish_time=0.0) -> dict:
    """summary.json `certificate` (docs/OUTPUTS.md): how the optimum was found and whether it is a
    certified KKT point of the case's constrained problem."""
    settings = case.optimise
    cma = isinstance(result.state, cmaes.CMAState)
    phase_keys = ({"global_phase": "cmaes", "cmaes_restarts": [int(r) for r in result.state.restarts]} if cma else
                  global_phase_summary(settings, search, result))
    if phase is None:
        plain = swarm_islands(settings, search.n_particles) == 1 and swarm_restarts(settings)[0] is None
        return {"optimiser": "cmaes" if cma else "pso_thesis" if plain else "pso_islands", **phase_keys,
                "certified": False, "evaluations": result.evaluations,
                "global_evaluations": result.evaluations, "polish_evaluations": 0,
                "reasons": [f"no local polish (optimise.polish: false): the {'CMA-ES' if cma else 'swarm'}'s best is "
                            "not checked for the KKT conditions"]}
    final = phase.final
    cert = final.certificate
    name, unit, sense = OBJECTIVE_UNITS[search.mode.objective]
    grid = case.resolution  # the final polish is the full grid's (or the search grid is the full grid)
    names = search.mode.constraint_names()
    multipliers = {}
    for (label, c_unit), lam, value in zip(names, cert.multipliers, final.constraints):
        multipliers[label] = {"multiplier": float(sense * lam), "unit": f"{unit or '1'} per {c_unit}",
                              "value": float(value), "active": bool(names.index((label, c_unit))
                                                                    in cert.active_constraints)}
    free = search.space.free
    reasons = list(cert.reasons) + ([] if cert.certified else polish_shortfalls(settings, final))
    return {
        "optimiser": "cmaes+slsqp" if cma else "pso+slsqp", **phase_keys,
        "certified": bool(cert.certified and not reasons), "reasons": reasons,
        "evaluations": int(result.evaluations + phase.evaluations), "global_evaluations": int(result.evaluations),
        "polish_evaluations": int(phase.evaluations), "polish_full_grid_evaluations": int(phase.full_evaluations),
        "polish_iterations": int(phase.iterations), "polish_starts": len(phase.starts),
        "polish_differences": settings.polish_differences,
        "polish_start_objectives": [float(r.fun) for r in phase.starts],
        "polish_wall_time_s": float(polish_time),
        "grid": {"span_elements": grid.span_elements, "time_steps": grid.time_steps},
        "objective": float(sense * final.fun),
        "kkt": {"stationarity": cert.stationarity, "stationarity_twice_the_step": cert.stationarity_twice_the_step,
                "complementarity": cert.complementarity,
                "feasibility": cert.feasibility, "tolerance": cert.tolerance,
                "feasibility_tolerance": cert.feasibility_tolerance},
        "finite_difference_step": final.step, "noise": final.noise, "objective_noise": final.objective_noise,
        "finite_difference_steps": {free[j]: float(final.steps[j]) for j in range(len(free))
                                    if final.steps is not None and np.isfinite(final.steps[j])},
        "active_constraints": [names[i][0] for i in cert.active_constraints],
        "active_bounds": {**{free[j]: "lower" for j in cert.lower_bounds},
                          **{free[j]: "upper" for j in cert.upper_bounds}},
        "multipliers": multipliers,
        "gradient": {free[j]: float(final.gradient[j]) for j in range(len(free)) if np.isfinite(final.gradient[j])},
    }


# ---------------------------------------------------------------------------------------------
# Write: the run folder (run.json, iteration_history.csv, summary.json; the PSO writes checkpoint.npz)


def write_run_record(out_dir, case: Case):
    run_folder.write_record(out_dir, case, "optimisation")


def read_resume_point(out_dir, case: Case, search: Search):
    """(swarm state, history rows up to it) of the run in out_dir, which must be of this case: its
    run.json and the fingerprint stored in its checkpoint; damaged files are reported naming them
    (taichi_flap.runs.folder.RunFolderError). The rows come from the checkpoint, not iteration_history.csv."""
    out_dir = Path(out_dir)
    run_folder.check_resume(out_dir, case, "optimisation")  # its kind, case, settings and precision
    checkpoint_path = out_dir / "checkpoint.npz"
    if (checkpoint_path.exists() or checkpoint_path.is_symlink()) and (checkpoint_path.is_symlink()
                                                                       or not checkpoint_path.is_file()):
        raise run_folder.RunFolderError(checkpoint_path, "is not a regular file (a folder or a link); refusing to resume")
    if not checkpoint_path.is_file():  # stopped before its first checkpoint: start again
        return None, []  # (the same seed: the same search, bit for bit)
    cma = case.optimise.global_phase == "cmaes"
    state, extra = checkpoint.read_checkpoint(checkpoint_path, _fingerprint(case), None if cma else search.n_particles,
                                              len(search.space.free))
    problem = search.space.problem
    positions = state.archive_positions if cma else state.positions
    if np.any(positions < problem.lower) or np.any(positions > problem.upper):
        raise run_folder.RunFolderError(checkpoint_path, "its swarm lies outside this case's bounds (another case or a "
                                                         "damaged file); start afresh with --replace")
    history = checkpoint.history_rows(checkpoint_path, extra.get("history"), HISTORY_COLUMNS, state.iteration)
    return state, history


INTEGER_COLUMNS = ("iteration", "evaluations", "best_feasible")  # written as integers


def write_history(out_dir, history):
    if history:
        write_csv(Path(out_dir) / ITERATION_HISTORY,
                  {k: np.array([r[k] for r in history], dtype=np.int64 if k in INTEGER_COLUMNS else float)
                   for k in HISTORY_COLUMNS})


# ---------------------------------------------------------------------------------------------
# Draw


def draw_figures(out_dir):
    """figures/convergence.png and optimum_kinematics.png of a finished run folder (the optimum's
    cycle figures are drawn by run_evaluation into the same folder)."""
    from ..figures.run_figures import convergence_figure, optimum_kinematics_figure

    convergence_figure(out_dir)
    optimum_kinematics_figure(out_dir)


# ---------------------------------------------------------------------------------------------
def run_optimisation(case: Case, out_dir, engine, resume=False, stream=None, figures=True, replace=False) -> dict:
    """Optimise, checkpointing to out_dir; with resume=True continue from out_dir/checkpoint.npz.
    Writes the run folder (module docstring) and returns its summary. A folder that holds
    something else is refused, or with replace=True emptied first (taichi_flap.runs.folder.claim)."""
    with run_folder.claim(out_dir, resume=resume, replace=replace):
        return _optimise_into(case, Path(out_dir), engine, resume, stream, figures)


def _optimise_into(case: Case, out_dir: Path, engine, resume, stream, figures) -> dict:
    search = plan_search(case)
    if resume:
        state, history = read_resume_point(out_dir, case, search)
    else:
        state, history = None, []
        write_run_record(out_dir, case)
    result, session_time, history = run_search(case, search, engine, out_dir, state, history, stream)
    write_history(out_dir, history)
    summary = search_summary(case, search, result, session_time, engine)
    if result.interrupted:
        summary["note"] = "interrupted: resume with --resume"
        write_json(out_dir / "summary.json", summary)
        return summary
    phase, polish_time, position = None, 0.0, None
    if case.optimise.polish:
        try:
            phase, polish_time = run_polish(case, search, result, engine, stream)
        except KeyboardInterrupt:  # the swarm's final state is checkpointed: a resume re-runs the polish
            summary["stop_reason"] = "interrupted"
            summary["note"] = "interrupted during the polish: resume with --resume"
            write_json(out_dir / "summary.json", summary)
            return summary
        position = phase.final.x
        summary["optimum_kinematics"] = kinematics_to_case_units(search.space.to_si(position)[0], case.pair_layouts)
    summary["certificate"] = certificate_summary(case, search, result, phase, polish_time)
    optimum_summary = run_evaluation(optimum_case(case, search, result, position), out_dir / "optimum", engine,
                                     figures=figures, fig_dir=out_dir / "figures" if figures else None,
                                     replace=True)
    summary.update(optimum_figures(case, search.mode, optimum_summary))
    summary["warnings"] = optimisation_warnings(summary, {k: [r[k] for r in history] for k in HISTORY_COLUMNS})
    write_json(out_dir / "summary.json", summary)
    if figures:
        draw_figures(out_dir)
    return summary
