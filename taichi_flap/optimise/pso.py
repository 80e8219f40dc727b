"""Constriction particle-swarm optimiser with a ring topology (thesis 3.4.2, Eqs. 3-45, 3-46).

This module knows nothing of aerodynamics; it needs NumPy only. It minimises a *batch*
objective ``f(X) -> (cost, violation)``: ``X`` has shape ``(n_particles, n_dims)`` in the
problem's own units, ``cost`` and ``violation`` are arrays of shape ``(n_particles,)``,
``violation >= 0`` and ``violation == 0`` means feasible. One call per iteration evaluates the
whole swarm (the Taichi engine evaluates all parameter sets of a swarm at once).

Algorithm (one iteration; thesis Eqs. 3-45 and 3-46)::

    v_jd <- chi * v_jd + U(0, phi/2) (p_jd - x_jd) + U(0, phi/2) (p_qd - x_jd)    (3-45)
    x_jd <- x_jd + v_jd                                                         (3-46)

with ``chi = 0.7298`` (the thesis's alpha_pso, Clerc's constriction coefficient) and
``phi/2 = 1.4961`` (beta_pso = psi_pso / 2, psi_pso = 2.9922). Each ``U(0, phi/2)`` is drawn
independently per particle and per dimension. ``p_j`` is particle j's personal best, ``p_q``
the best personal best of its ring neighbourhood ``{j-1, j, j+1} (mod n)`` (lbest topology,
"each particle has a bidirectional link with its neighbours").

The rules this implementation fixes (the thesis does not state them):

Feasibility rule (Deb's rule), used for personal, neighbourhood and global bests:
    a feasible solution (violation == 0) beats an infeasible one; of two feasible solutions
    the lower cost wins; of two infeasible solutions the lower violation wins. There are no
    penalty weights. Ties keep the incumbent (a best is replaced only by a strictly better
    solution); in a neighbourhood a tie prefers the particle itself, then j-1, then j+1.
    A NaN cost is treated as +inf and a NaN violation as +inf (infinitely infeasible); a
    negative violation breaks the objective's contract and raises ``ValueError``.

Integer dimensions:
    the swarm keeps a continuous position in ``[lower, upper]`` for each integer dimension,
    but the objective is always called with that position rounded to the nearest *allowed*
    value (for N in {1, 2}: 1 or 2; a position exactly half-way between two allowed values
    goes to the larger one). Personal bests and the global best store the rounded value, so
    Eq. 3-45 attracts the continuous position towards allowed values.

Boundaries ("absorbing walls"):
    each velocity component is first clamped to ``|v_d| <= vmax_d = upper_d - lower_d``;
    after Eq. 3-46 a coordinate that left ``[lower_d, upper_d]`` is set to the bound it
    crossed and its velocity component is set to zero. Every evaluated position therefore
    lies inside the bounds. Dimensions with ``lower == upper`` are not allowed: a fixed
    parameter takes no dimension and the caller removes it before optimising.

Initialisation (iteration 0):
    positions uniform in ``[lower, upper]``, velocities uniform in ``+-(upper - lower) / 2``;
    the initial swarm is evaluated once and becomes the personal bests. ``iterations``
    counts the Eq. 3-45/3-46 updates after that, so a run of ``t`` iterations has made
    ``n_particles * (t + 1)`` evaluations and its history arrays have ``t + 1`` entries
    (entry 0 is the initial swarm).

Stopping:
    after ``max_iterations`` iterations (default 1000), or when the best feasible cost has
    improved by no more than a relative ``tolerance`` (default 1e-4) over the last
    ``window`` iterations (default 50): ``c[t - window] - c[t] <= tolerance * |c[t - window]|``,
    tested only once the global best was already feasible at iteration ``t - window``.
    ``tolerance=None`` (or ``window=None``) switches that rule off.

Island restarts (``restart_window``; default None: none, the thesis PSO as printed):
    after each iteration the best personal best of each island (by Deb's rule; the island's
    *attempt* best) is recorded. Before an iteration, an island whose attempt has run at least
    ``restart_window`` iterations and whose attempt best improved by no more than a relative
    ``restart_tolerance`` over the last ``restart_window`` iterations (``c[t - w] - c[t] <=
    tol * |c[t - w]|`` where the best was feasible at ``t - w``; the same test on the violation
    where it was infeasible at both ends) is re-initialised: its personal bests go to the
    *archive* (with the island and attempt they came from), its particles get positions uniform
    in the box and velocities uniform in +-width/2 as at iteration 0 (drawn, island by island in
    index order, before that iteration's r1 and r2), they are evaluated in that iteration's batch
    without moving, and those evaluations become their personal bests. The global best is a
    record and keeps the archived points' best. With restarts the tolerance stopping rule is
    ``stop_rule``'s: "global_best" the rule above on the global best, as without
    restarts; "every_island" (the default) stop when every island has *completed* an attempt that began after
    the global best last improved by more than ``tolerance`` (relative; any improvement of an
    infeasible best counts), i.e. every island made one whole independent search since and none
    improved it (``SwarmState.island_done``, kept in the state under either rule).

Reproducibility and checkpoints:
    the random numbers come from ``numpy.random.Generator(PCG64(seed))``; the generator's
    state is part of ``SwarmState`` and each iteration draws, in this fixed order, ``r1``
    then ``r2`` (each ``(n_particles, n_dims)``, ``U(0, 1)`` scaled by phi/2). The same
    problem and seed give a bit-identical result, and a run resumed from a checkpoint
    (written between iterations) ends bit-identically to an uninterrupted one.

Interruption:
    a ``KeyboardInterrupt`` during ``PSO.run`` (inside the objective, the callback or between
    iterations) does not propagate: the last *completed* iteration is checkpointed (when a
    checkpoint callback is set) and ``run`` returns a ``Result`` with ``stop_reason ==
    'interrupted'`` (``result.interrupted`` is True) whose ``state`` can be resumed. (An
    interrupt before the initial swarm has been evaluated propagates: there is nothing to keep.)
    Any other exception from the objective or the callback propagates unchanged; the latest
    periodic checkpoint remains valid.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import time
from typing import Callable, Mapping, Optional

import numpy as np


CHI = 0.7298  # alpha_pso, constriction coefficient (Eq. 3-45)
PHI_HALF = 1.4961  # beta_pso = psi_pso / 2, psi_pso = 2.9922 (Eq. 3-45)

DEFAULT_PARTICLES_PER_DIMENSION = 10  # "10 particles for each optimized parameter" (3.4.2)
DEFAULT_MAX_ITERATIONS = 1000
DEFAULT_TOLERANCE = 1e-4
DEFAULT_WINDOW = 50
DEFAULT_CHECKPOINT_EVERY = 5
DEFAULT_SEED = 1  # also the default `optimise.seed` of a case (taichi_flap.case)

DEFAULT_RESTART_TOLERANCE = DEFAULT_TOLERANCE

STOP_REASONS = ("max_iterations", "tolerance", "interrupted")
STOP_RULES = ("global_best", "every_island")  # the tolerance rule with restarts (module docstring, Stopping)
DEFAULT_STOP_RULE = "every_island"  # the fifth round's rule (docs/OPTIMISATION.md, fifth and tenth rounds)
CHECKPOINT_FORMAT = "taichi_flap.pso.SwarmState/1"  # the format name, kept from before the move to optimise/

Objective = Callable[[np.ndarray], "tuple[np.ndarray, np.ndarray]"]


# ----------------------------------------------------------------------------------------------
# Problem description
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Problem:
    """Search box and integer dimensions of a minimisation problem.

    ``lower`` and ``upper`` give the bounds per dimension (problem units, ``lower < upper``
    strictly). ``integers`` maps a dimension index to its allowed integer values, e.g.
    ``{12: (1, 2)}`` for N in {1, 2}; the allowed values must lie within that dimension's
    bounds and there must be at least two of them. ``names`` optionally labels the dimensions.
    """

    lower: np.ndarray
    upper: np.ndarray
    integers: Mapping[int, tuple] = field(default_factory=dict)
    names: Optional[tuple] = None

    def __post_init__(self):
        lower = np.array(self.lower, dtype=np.float64).reshape(-1)
        upper = np.array(self.upper, dtype=np.float64).reshape(-1)
        if lower.shape != upper.shape or lower.size == 0:
            raise ValueError(f"lower and upper need the same, non-zero length; got {lower.size} and {upper.size}")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ValueError("bounds must be finite")
        fixed = np.flatnonzero(lower == upper)
        if fixed.size:
            raise ValueError(f"dimensions {fixed.tolist()} have lower == upper: a fixed parameter takes no "
                             "dimension, remove it from the problem")
        bad = np.flatnonzero(lower > upper)
        if bad.size:
            raise ValueError(f"dimensions {bad.tolist()} have lower > upper")
        integers = {}
        for dim, values in dict(self.integers).items():
            dim = int(dim)
            if not 0 <= dim < lower.size:
                raise ValueError(f"integer dimension {dim} is outside 0..{lower.size - 1}")
            vals = np.unique(np.asarray(values, dtype=np.float64))
            if vals.size < 2:
                raise ValueError(f"integer dimension {dim} needs at least two allowed values; got {values!r}")
            if np.any(vals != np.round(vals)):
                raise ValueError(f"integer dimension {dim} has non-integer allowed values {values!r}")
            if vals[0] < lower[dim] or vals[-1] > upper[dim]:
                raise ValueError(f"allowed values {vals.tolist()} of dimension {dim} are not within its bounds "
                                 f"[{lower[dim]}, {upper[dim]}]")
            integers[dim] = tuple(int(v) for v in vals)
        if self.names is not None and len(self.names) != lower.size:
            raise ValueError(f"{len(self.names)} names for {lower.size} dimensions")
        lower.setflags(write=False)
        upper.setflags(write=False)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "integers", dict(sorted(integers.items())))
        object.__setattr__(self, "names", None if self.names is None else tuple(self.names))

    @property
    def n_dims(self) -> int:
        return int(self.lower.size)

    @property
    def width(self) -> np.ndarray:
        """``upper - lower``; also the velocity clamp vmax."""
        return self.upper - self.lower

    def to_allowed(self, positions: np.ndarray) -> np.ndarray:
        """Return a copy of ``positions`` (shape ``(..., n_dims)``) with every integer dimension
        rounded to its nearest allowed value (half-way goes to the larger value)."""
        out = np.array(positions, dtype=np.float64, copy=True)
        for dim, values in self.integers.items():
            vals = np.asarray(values, dtype=np.float64)
            midpoints = 0.5 * (vals[1:] + vals[:-1])
            out[..., dim] = vals[np.searchsorted(midpoints, out[..., dim], side="right")]
        return out


# Alias: the issue speaks of a Problem/Bounds description.
Bounds = Problem


# ----------------------------------------------------------------------------------------------
# Feasibility rule
# ----------------------------------------------------------------------------------------------
def checked_objective(objective, X):
    """One call of the objective on the batch X (a copy): (cost, violation), each of shape (n,), checked
    (a pair, the shapes, violation >= 0), NaN read as +inf. The swarm's and CMA-ES's (cmaes.py) one call."""
    out = objective(X.copy())
    try:
        cost, violation = out
    except (TypeError, ValueError):
        raise TypeError("the objective must return a pair (cost, violation)") from None
    n = X.shape[0]
    cost = np.array(cost, dtype=np.float64).reshape(-1)
    violation = np.array(violation, dtype=np.float64).reshape(-1)
    if cost.shape != (n,) or violation.shape != (n,):
        raise ValueError(f"the objective must return cost and violation of shape ({n},); "
                         f"got {cost.shape} and {violation.shape}")
    if np.any(violation < 0):
        raise ValueError("the objective returned a negative violation (must be >= 0, 0 = feasible)")
    cost[np.isnan(cost)] = np.inf
    violation[np.isnan(violation)] = np.inf
    return cost, violation


def better(cost_a, violation_a, cost_b, violation_b) -> np.ndarray:
    """Deb's feasibility rule, element-wise: is solution a strictly better than solution b?

    Feasible (violation == 0) beats infeasible; two feasible: lower cost; two infeasible:
    lower violation. Equal solutions are not better (ties keep the incumbent).
    """
    cost_a, violation_a = np.asarray(cost_a), np.asarray(violation_a)
    cost_b, violation_b = np.asarray(cost_b), np.asarray(violation_b)
    feasible_a, feasible_b = violation_a == 0, violation_b == 0
    return np.where(feasible_a & feasible_b, cost_a < cost_b,
                    np.where(feasible_a | feasible_b, feasible_a, violation_a < violation_b))


def island_of(n: int, islands: int = 1) -> np.ndarray:
    """The island of each of n particles: ``islands`` consecutive blocks of (nearly) equal size
    (``numpy.array_split``'s sizes)."""
    islands = max(1, min(int(islands), n))
    return np.repeat(np.arange(islands), [len(b) for b in np.array_split(np.arange(n), islands)])


def _ring_bests(costs: np.ndarray, violations: np.ndarray, islands: int = 1) -> np.ndarray:
    """Index q of the best personal best in each ring neighbourhood {j-1, j, j+1} (mod n); with
    ``islands`` > 1, each island (``island_of``) is a ring of its own: no neighbourhood crosses two."""
    n = costs.size
    index = np.arange(n)
    best = index.copy()
    island = island_of(n, islands)
    start = np.searchsorted(island, island, side="left")
    size = np.bincount(island)[island]
    for neighbour in (start + (index - start - 1) % size, start + (index - start + 1) % size):
        replace = better(costs[neighbour], violations[neighbour], costs[best], violations[best])
        best = np.where(replace, neighbour, best)
    return best


def _best_index(costs: np.ndarray, violations: np.ndarray) -> int:
    """Index of the best solution by Deb's rule (lowest index among equals)."""
    infeasible = (violations != 0).astype(np.int8)
    key = np.where(infeasible == 1, violations, costs)
    return int(np.lexsort((np.arange(costs.size), key, infeasible))[0])


def island_bests(costs: np.ndarray, violations: np.ndarray, islands: int = 1):
    """(cost, violation) of the best personal best of each island (``island_of``), by Deb's rule."""
    island = island_of(costs.size, islands)
    out_cost, out_violation = [], []
    for k in range(int(island.max()) + 1):
        members = np.flatnonzero(island == k)
        j = members[_best_index(costs[members], violations[members])]
        out_cost.append(costs[j])
        out_violation.append(violations[j])
    return np.array(out_cost, dtype=np.float64), np.array(out_violation, dtype=np.float64)


def _no_better_by(then_cost, then_violation, now_cost, now_violation, tolerance) -> bool:
    """Whether a best went from (then) to (now) improving by no more than the relative tolerance: on
    the cost where it was feasible then, on the violation where it was infeasible at both ends (an
    infeasible best that became feasible has improved)."""
    if then_violation == 0:
        if not np.isfinite(then_cost):
            return not np.isfinite(now_cost)
        return bool(then_cost - now_cost <= tolerance * abs(then_cost))
    if now_violation == 0:
        return False
    if not np.isfinite(then_violation):
        return not np.isfinite(now_violation)
    return bool(then_violation - now_violation <= tolerance * then_violation)


# ----------------------------------------------------------------------------------------------
# State, result, callback info
# ----------------------------------------------------------------------------------------------
@dataclass
class SwarmState:
    """Everything needed to continue a run bit-identically (saved by taichi_flap.runs.checkpoint).

    Positions are the swarm's continuous positions; ``best_positions`` (personal bests) and
    ``global_best_position`` hold the evaluated, rounded values. ``neighbour_best[j]`` is the
    index q of particle j's best ring neighbour (recomputable from the personal bests).
    ``iteration`` is the number of completed Eq. 3-45/3-46 updates (0: initial swarm only);
    the history arrays have ``iteration + 1`` entries: the global best's cost and violation and
    the feasible fraction of the current swarm after each iteration. ``rng_state`` is
    ``Generator.bit_generator.state`` after the last completed iteration. ``elapsed`` is the
    wall time (s) spent in ``initialise``/``step`` (objective included; callback and checkpoint
    writing excluded) over all sessions so far; informative, not part of the algorithm.
    """

    positions: np.ndarray
    velocities: np.ndarray
    best_positions: np.ndarray
    best_costs: np.ndarray
    best_violations: np.ndarray
    neighbour_best: np.ndarray
    global_best_position: np.ndarray
    global_best_cost: float
    global_best_violation: float
    iteration: int
    evaluations: int
    history_cost: np.ndarray
    history_violation: np.ndarray
    history_feasible_fraction: np.ndarray
    rng_state: dict
    elapsed: float = 0.0
    # island restarts (None without them; RESTART_ARRAYS): the attempt best of each island after each
    # iteration ((iteration + 1, islands)), the iteration at which each island's attempt began (its
    # initial evaluation), the restarts each island made, whether it has completed an attempt begun after
    # the global best's last improvement by more than the tolerance (`reference_*`, at `reference_iteration`),
    # and the archive of the personal bests of the ended attempts (their island and attempt number)
    island_history_cost: Optional[np.ndarray] = None
    island_history_violation: Optional[np.ndarray] = None
    island_attempt_start: Optional[np.ndarray] = None
    island_restarts: Optional[np.ndarray] = None
    island_done: Optional[np.ndarray] = None
    reference: Optional[np.ndarray] = None  # [cost, violation, iteration] of the global best's last improvement
    archive_positions: Optional[np.ndarray] = None
    archive_costs: Optional[np.ndarray] = None
    archive_violations: Optional[np.ndarray] = None
    archive_island: Optional[np.ndarray] = None
    archive_attempt: Optional[np.ndarray] = None

    @property
    def restarts(self) -> bool:
        """Whether the state carries island restarts."""
        return self.island_restarts is not None

    @property
    def n_particles(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_dims(self) -> int:
        return int(self.positions.shape[1])

    @property
    def feasible(self) -> bool:
        """Whether the global best is feasible."""
        return bool(self.global_best_violation == 0)


@dataclass(frozen=True)
class IterationInfo:
    """What the per-iteration callback receives (for a progress display and history)."""

    iteration: int
    best_cost: float
    best_violation: float
    feasible_fraction: float  # of the current swarm (not of the personal bests)
    evaluations: int
    wall_time: float  # s, all sessions together (SwarmState.elapsed: steps incl. objective)
    best_position: np.ndarray  # a copy, problem units, integer dimensions rounded

    @property
    def feasible(self) -> bool:
        return bool(self.best_violation == 0)


@dataclass
class Result:
    """Outcome of ``PSO.run``. ``best_*`` is the global best by Deb's rule; history arrays
    have ``iterations + 1`` entries (entry 0: the initial swarm). ``state`` is the final
    ``SwarmState`` (resume from it, e.g. after an interruption)."""

    best_position: np.ndarray
    best_cost: float
    best_violation: float
    feasible: bool
    iterations: int
    evaluations: int
    stop_reason: str  # one of STOP_REASONS
    history_cost: np.ndarray
    history_violation: np.ndarray
    history_feasible_fraction: np.ndarray
    wall_time: float
    state: SwarmState

    @property
    def interrupted(self) -> bool:
        return self.stop_reason == "interrupted"


# ----------------------------------------------------------------------------------------------
# Checkpoints
# ----------------------------------------------------------------------------------------------
STATE_ARRAYS = ("positions", "velocities", "best_positions", "best_costs", "best_violations",
                "neighbour_best", "global_best_position", "history_cost", "history_violation",
                "history_feasible_fraction")  # the array fields of SwarmState (a checkpoint stores them)
RESTART_ARRAYS = ("island_history_cost", "island_history_violation", "island_attempt_start", "island_restarts",
                  "island_done", "reference", "archive_positions", "archive_costs", "archive_violations",
                  "archive_island", "archive_attempt")  # the island restarts' fields (stored where not None)


def iteration_info(state: SwarmState) -> "IterationInfo":
    """What the callback receives after the iteration ``state`` holds."""
    return IterationInfo(iteration=state.iteration, best_cost=state.global_best_cost,
                         best_violation=state.global_best_violation,
                         feasible_fraction=float(state.history_feasible_fraction[-1]),
                         evaluations=state.evaluations, wall_time=state.elapsed,
                         best_position=state.global_best_position.copy())


# ----------------------------------------------------------------------------------------------
# The optimiser
# ----------------------------------------------------------------------------------------------
def generator(rng_state: dict) -> np.random.Generator:
    """The PCG64 generator of a saved ``rng_state`` (raises on a malformed state)."""
    bit_generator = np.random.PCG64()
    bit_generator.state = rng_state
    return np.random.Generator(bit_generator)


class PSO:
    """Constriction PSO with ring topology (thesis 3.4.2) for a batch objective.

    Parameters
    ----------
    objective : callable ``f(X) -> (cost, violation)``, X of shape ``(n_particles, n_dims)``.
    problem : ``Problem``.
    n_particles : swarm size; default ``10 * n_dims`` (or the size of a state to resume).
    max_iterations : number of Eq. 3-45/3-46 updates at most (default 1000).
    tolerance, window : relative-improvement stopping rule (defaults 1e-4 over 50 iterations;
        ``None`` switches it off). See the module docstring.
    seed : seed of ``Generator(PCG64(seed))`` (default 1; None draws OS entropy, which is not
        reproducible); ignored when resuming a state, whose RNG state is used instead.
    on_checkpoint : ``on_checkpoint(SwarmState)`` saves the state (None: no checkpoints); the
        caller owns the file (taichi_flap.runs.checkpoint.writer), this module writes none.
    checkpoint_every : checkpoint after every this many iterations (default 5; 0 or None: only
        at the end and on interruption). A checkpoint is always taken at the end.
    callback : ``callback(IterationInfo)`` after the initial evaluation and each iteration.
    islands : split the ring into this many disjoint rings of consecutive particles (default 1:
        the thesis's one ring); ``island_of`` gives each particle's. The islands share nothing but
        the random generator and the global best (a record, not an attractor), so they search as
        independent swarms of n / islands particles, in one batch per iteration.
    restart_window, restart_tolerance : island restarts (module docstring): an island whose best
        improved by no more than a relative ``restart_tolerance`` (default 1e-4) over the last
        ``restart_window`` iterations of its attempt is re-initialised, its personal bests archived
        (``SwarmState.archive_*``); the tolerance stopping rule then waits for every island to
        complete an attempt begun after the global best's last improvement. ``restart_window=None``
        (the default): no restarts.
    stop_rule : the tolerance stopping rule with restarts: "global_best" (the thesis's rule
        on the global best, as without restarts) or "every_island" (default; wait for every island to
        complete an attempt begun after the global best's last improvement; module docstring).
    """

    def __init__(self, objective: Objective, problem: Problem, *, n_particles: Optional[int] = None,
                 max_iterations: int = DEFAULT_MAX_ITERATIONS, tolerance: Optional[float] = DEFAULT_TOLERANCE,
                 window: Optional[int] = DEFAULT_WINDOW, seed: Optional[int] = DEFAULT_SEED,
                 on_checkpoint: Optional[Callable[[SwarmState], None]] = None,
                 checkpoint_every: Optional[int] = DEFAULT_CHECKPOINT_EVERY,
                 callback: Optional[Callable[[IterationInfo], None]] = None, islands: int = 1,
                 restart_window: Optional[int] = None, restart_tolerance: float = DEFAULT_RESTART_TOLERANCE,
                 stop_rule: str = DEFAULT_STOP_RULE):
        if not isinstance(problem, Problem):
            raise TypeError("problem must be a taichi_flap.optimise.pso.Problem")
        if n_particles is not None and int(n_particles) < 1:
            raise ValueError(f"n_particles must be >= 1; got {n_particles}")
        if int(max_iterations) < 0:
            raise ValueError(f"max_iterations must be >= 0; got {max_iterations}")
        if tolerance is not None and not tolerance >= 0:
            raise ValueError(f"tolerance must be >= 0 or None; got {tolerance}")
        if window is not None and int(window) < 1:
            raise ValueError(f"window must be >= 1 or None; got {window}")
        if checkpoint_every is not None and int(checkpoint_every) < 0:
            raise ValueError(f"checkpoint_every must be >= 0 or None; got {checkpoint_every}")
        self.objective = objective
        self.problem = problem
        self.n_particles = None if n_particles is None else int(n_particles)
        self.max_iterations = int(max_iterations)
        self.tolerance = None if tolerance is None else float(tolerance)
        self.window = None if window is None else int(window)
        self.seed = seed
        self.on_checkpoint = on_checkpoint
        self.checkpoint_every = int(checkpoint_every or 0)
        self.callback = callback
        if int(islands) < 1:
            raise ValueError(f"islands must be >= 1; got {islands}")
        self.islands = int(islands)
        if restart_window is not None and int(restart_window) < 1:
            raise ValueError(f"restart_window must be >= 1 or None; got {restart_window}")
        if not restart_tolerance >= 0:
            raise ValueError(f"restart_tolerance must be >= 0; got {restart_tolerance}")
        self.restart_window = None if restart_window is None else int(restart_window)
        self.restart_tolerance = float(restart_tolerance)
        if stop_rule not in STOP_RULES:
            raise ValueError(f"stop_rule must be one of {STOP_RULES}; got {stop_rule!r}")
        self.stop_rule = stop_rule

    # -- evaluation ------------------------------------------------------------------------------
    def _evaluate(self, positions: np.ndarray):
        """Round integer dimensions to allowed values, call the objective once for the swarm."""
        X = self.problem.to_allowed(positions)
        cost, violation = checked_objective(self.objective, X)
        return X, cost, violation

    # -- initialisation and one iteration ---------------------------------------------------------
    def initialise(self) -> SwarmState:
        """Iteration 0: uniform positions in the bounds, uniform velocities in +-width/2, one
        evaluation of the whole swarm, which becomes the personal bests."""
        t0 = time.perf_counter()
        problem = self.problem
        n = self.n_particles or DEFAULT_PARTICLES_PER_DIMENSION * problem.n_dims
        rng = np.random.Generator(np.random.PCG64(self.seed))
        width = problem.width
        # Fixed draw order: positions, then velocities.
        positions = problem.lower + rng.random((n, problem.n_dims)) * width
        positions = np.clip(positions, problem.lower, problem.upper)
        velocities = (rng.random((n, problem.n_dims)) - 0.5) * width
        X, cost, violation = self._evaluate(positions)
        best = _best_index(cost, violation)
        restarts = {}
        if self.restart_window is not None:
            island_cost, island_violation = island_bests(cost, violation, self.islands)
            k = island_cost.size
            restarts = dict(
                island_history_cost=island_cost[None, :], island_history_violation=island_violation[None, :],
                island_attempt_start=np.zeros(k, dtype=np.int64), island_restarts=np.zeros(k, dtype=np.int64),
                island_done=np.zeros(k, dtype=bool),
                reference=np.array([cost[best], violation[best], 0.0]),
                archive_positions=np.zeros((0, problem.n_dims)), archive_costs=np.zeros(0),
                archive_violations=np.zeros(0), archive_island=np.zeros(0, dtype=np.int64),
                archive_attempt=np.zeros(0, dtype=np.int64))
        return SwarmState(
            positions=positions, velocities=velocities,
            best_positions=X, best_costs=cost, best_violations=violation,
            neighbour_best=_ring_bests(cost, violation, self.islands),
            global_best_position=X[best].copy(), global_best_cost=float(cost[best]),
            global_best_violation=float(violation[best]),
            iteration=0, evaluations=n,
            history_cost=np.array([cost[best]]), history_violation=np.array([violation[best]]),
            history_feasible_fraction=np.array([np.mean(violation == 0)]),
            rng_state=rng.bit_generator.state,
            elapsed=time.perf_counter() - t0, **restarts,
        )

    def step(self, state: SwarmState) -> SwarmState:
        """One iteration: Eq. 3-45 (velocity), clamp, Eq. 3-46 (position), walls, evaluation,
        personal/neighbourhood/global bests by Deb's rule. Returns a new state; ``state`` is
        not modified (so an interruption always leaves a complete state behind)."""
        t0 = time.perf_counter()
        problem = self.problem
        lower, upper, vmax = problem.lower, problem.upper, problem.width
        rng = generator(state.rng_state)
        shape = state.positions.shape
        stagnant = self.stagnant_islands(state)
        fresh = np.zeros(shape[0], dtype=bool)
        if stagnant:  # re-initialise them, drawn first, island by island: positions, then velocities
            island = island_of(shape[0], self.islands)
            fresh_positions, fresh_velocities = state.positions.copy(), state.velocities.copy()
            for k in stagnant:
                members = island == k
                m = int(members.sum())
                fresh_positions[members] = np.clip(lower + rng.random((m, shape[1])) * vmax, lower, upper)
                fresh_velocities[members] = (rng.random((m, shape[1])) - 0.5) * vmax
                fresh |= members
        # Fixed draw order: r1 (cognitive term), then r2 (social term); U(0, phi/2) each.
        r1 = PHI_HALF * rng.random(shape)
        r2 = PHI_HALF * rng.random(shape)
        x = state.positions
        p_j = state.best_positions
        p_q = state.best_positions[state.neighbour_best]
        # Eq. 3-45, then the velocity clamp |v| <= vmax = upper - lower.
        v = CHI * state.velocities + r1 * (p_j - x) + r2 * (p_q - x)
        v = np.clip(v, -vmax, vmax)
        # Eq. 3-46, then absorbing walls: clamp to the bound, zero that velocity component.
        x = x + v
        outside = (x < lower) | (x > upper)
        x = np.clip(x, lower, upper)
        v = np.where(outside, 0.0, v)
        if stagnant:  # a restarted island's particles are evaluated where they were drawn
            x = np.where(fresh[:, None], fresh_positions, x)
            v = np.where(fresh[:, None], fresh_velocities, v)

        X, cost, violation = self._evaluate(x)

        improved = better(cost, violation, state.best_costs, state.best_violations) | fresh
        best_positions = np.where(improved[:, None], X, state.best_positions)
        best_costs = np.where(improved, cost, state.best_costs)
        best_violations = np.where(improved, violation, state.best_violations)

        best = _best_index(best_costs, best_violations)
        if better(best_costs[best], best_violations[best], state.global_best_cost, state.global_best_violation):
            global_position = best_positions[best].copy()
            global_cost, global_violation = float(best_costs[best]), float(best_violations[best])
        else:
            global_position = state.global_best_position
            global_cost, global_violation = state.global_best_cost, state.global_best_violation

        restarts = {}
        if state.restarts:
            restarts = self._restart_fields(state, stagnant, best_costs, best_violations, global_cost,
                                            global_violation)
        return SwarmState(
            positions=x, velocities=v,
            best_positions=best_positions, best_costs=best_costs, best_violations=best_violations,
            neighbour_best=_ring_bests(best_costs, best_violations, self.islands),
            global_best_position=global_position, global_best_cost=global_cost,
            global_best_violation=global_violation,
            iteration=state.iteration + 1, evaluations=state.evaluations + shape[0],
            history_cost=np.append(state.history_cost, global_cost),
            history_violation=np.append(state.history_violation, global_violation),
            history_feasible_fraction=np.append(state.history_feasible_fraction, np.mean(violation == 0)),
            rng_state=rng.bit_generator.state,
            elapsed=state.elapsed + (time.perf_counter() - t0), **restarts,
        )

    # -- island restarts --------------------------------------------------------------------------
    def stagnant_islands(self, state: SwarmState) -> list:
        """The islands the next iteration re-initialises: those whose attempt has run at least
        ``restart_window`` iterations and whose best improved by no more than ``restart_tolerance``
        (relative) over the last ``restart_window`` of them. [] without restarts."""
        if self.restart_window is None or not state.restarts:
            return []
        t, w = state.iteration, self.restart_window
        out = []
        for k in range(state.island_restarts.size):
            if t - int(state.island_attempt_start[k]) < w:
                continue
            if _no_better_by(state.island_history_cost[t - w, k], state.island_history_violation[t - w, k],
                             state.island_history_cost[t, k], state.island_history_violation[t, k],
                             self.restart_tolerance):
                out.append(k)
        return out

    def _restart_fields(self, state: SwarmState, stagnant, best_costs, best_violations, global_cost,
                        global_violation) -> dict:
        """The restart fields of the state after an iteration that re-initialised ``stagnant``."""
        t = state.iteration + 1
        attempt_start = state.island_attempt_start.copy()
        restarts = state.island_restarts.copy()
        done = state.island_done.copy()
        reference = state.reference.copy()
        archive = [state.archive_positions], [state.archive_costs], [state.archive_violations], \
            [state.archive_island], [state.archive_attempt]
        island = island_of(state.n_particles, self.islands)
        for k in stagnant:  # the ended attempt's personal bests go to the archive
            members = island == k
            m = int(members.sum())
            for column, values in zip(archive, (state.best_positions[members], state.best_costs[members],
                                                state.best_violations[members], np.full(m, k, dtype=np.int64),
                                                np.full(m, restarts[k], dtype=np.int64))):
                column.append(values)
            if attempt_start[k] > reference[2]:
                done[k] = True  # a whole attempt begun after the last improvement: it did not improve it
            restarts[k] += 1
            attempt_start[k] = t
        tolerance = 0.0 if self.tolerance is None else self.tolerance
        if better(global_cost, global_violation, reference[0], reference[1]) and not (
                global_violation == 0 and reference[1] == 0
                and _no_better_by(reference[0], reference[1], global_cost, global_violation, tolerance)):
            reference = np.array([global_cost, global_violation, float(t)])
            done[:] = False
        island_cost, island_violation = island_bests(best_costs, best_violations, self.islands)
        return dict(
            island_history_cost=np.vstack([state.island_history_cost, island_cost[None, :]]),
            island_history_violation=np.vstack([state.island_history_violation, island_violation[None, :]]),
            island_attempt_start=attempt_start, island_restarts=restarts, island_done=done, reference=reference,
            archive_positions=np.concatenate(archive[0]), archive_costs=np.concatenate(archive[1]),
            archive_violations=np.concatenate(archive[2]), archive_island=np.concatenate(archive[3]),
            archive_attempt=np.concatenate(archive[4]))

    # -- stopping ---------------------------------------------------------------------------------
    def stop_reason(self, state: SwarmState) -> Optional[str]:
        """'tolerance', 'max_iterations' or None (continue); a function of the state only."""
        t, w = state.iteration, self.window
        if state.restarts and self.stop_rule == "every_island":  # every island completed an attempt
            # since the global best last improved
            if self.tolerance is not None and w is not None and bool(np.all(state.island_done)):
                return "tolerance"
        elif self.tolerance is not None and w is not None and t >= w and state.history_violation[t - w] == 0:
            then, now = state.history_cost[t - w], state.history_cost[t]
            if np.isfinite(then) and then - now <= self.tolerance * abs(then):
                return "tolerance"
        if t >= self.max_iterations:
            return "max_iterations"
        return None

    # -- driver -----------------------------------------------------------------------------------
    def _check_state(self, state: SwarmState):
        n_dims = self.problem.n_dims
        if state.n_dims != n_dims:
            raise ValueError(f"state has {state.n_dims} dimensions, the problem {n_dims}")
        if self.n_particles is not None and state.n_particles != self.n_particles:
            raise ValueError(f"state has {state.n_particles} particles, n_particles={self.n_particles}")
        if np.any(state.positions < self.problem.lower) or np.any(state.positions > self.problem.upper):
            raise ValueError("state positions lie outside the problem's bounds (a different problem?)")
        if state.restarts != (self.restart_window is not None):
            raise ValueError("the state was written " + ("with" if state.restarts else "without")
                             + " island restarts, the optimiser runs " + ("with" if self.restart_window else "without"))
        if state.restarts and state.island_restarts.size != island_of(state.n_particles, self.islands).max() + 1:
            raise ValueError(f"the state has {state.island_restarts.size} islands, the optimiser {self.islands}")

    def _notify(self, state: SwarmState):
        if self.callback is not None:
            self.callback(iteration_info(state))

    def _checkpoint(self, state: SwarmState):
        if self.on_checkpoint is not None:
            self.on_checkpoint(state)

    def run(self, state: Optional[SwarmState] = None) -> Result:
        """Optimise from scratch, or continue from ``state`` (e.g. a checkpoint's).

        Checkpoints (when ``on_checkpoint`` is set) after every ``checkpoint_every``-th
        iteration and at the end. On ``KeyboardInterrupt`` the last completed iteration is
        checkpointed and a result with ``stop_reason='interrupted'`` is returned.
        """
        reason = None
        try:
            if state is None:
                state = self.initialise()
                self._notify(state)
            else:
                self._check_state(state)
            while True:
                reason = self.stop_reason(state)
                if reason is not None:
                    break
                state = self.step(state)
                self._notify(state)
                if self.checkpoint_every and state.iteration % self.checkpoint_every == 0:
                    self._checkpoint(state)
        except KeyboardInterrupt:
            if state is None:  # interrupted before the initial swarm was evaluated
                raise
            reason = "interrupted"
        self._checkpoint(state)
        return Result(
            best_position=state.global_best_position.copy(), best_cost=state.global_best_cost,
            best_violation=state.global_best_violation, feasible=state.feasible,
            iterations=state.iteration, evaluations=state.evaluations, stop_reason=reason,
            history_cost=state.history_cost.copy(), history_violation=state.history_violation.copy(),
            history_feasible_fraction=state.history_feasible_fraction.copy(),
            wall_time=state.elapsed, state=state)


def optimise(objective: Objective, problem: Problem, *, state: Optional[SwarmState] = None, **options) -> Result:
    """``PSO(objective, problem, **options).run(state)``; see ``PSO`` for the options."""
    return PSO(objective, problem, **options).run(state)
