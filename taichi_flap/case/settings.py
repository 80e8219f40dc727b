"""The settings of a case that are not physics (how to run, how to search) and the validated
`Case` itself. The field defaults here are the defaults of the case keys (taichi_flap.case.schema
reads them); the search defaults are the optimiser's (taichi_flap.optimise.pso) and the flight modes'
(taichi_flap.model.flight)."""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..model import flight
from .. import model
from ..optimise import cmaes, pso
from ..model.options import ARCHES, PRECISIONS  # engine.arch, engine.precision (declared once there)
from ..optimise.certificate import KKT_TOLERANCE
from ..optimise.polish import DIFFERENCES, SEARCH_DIFFERENCES

GLOBAL_PHASES = ("pso", "cmaes")  # optimise.global_phase: the swarm (the default) or CMA-ES (pycma, optional)
EXECUTORS = ("in_process", "processes", "dask")  # how a study runs its tasks (taichi_flap.studies.executors)


@dataclass(frozen=True)
class EngineSettings:
    arch: str = ARCHES[0]
    precision: str = PRECISIONS[0]
    threads: int | None = None  # None: Taichi's default (all cores)


@dataclass(frozen=True)
class OptimiseSettings:
    """The search of 3.4: which parameters are free (bounds, case units) and how to search."""

    fixed: dict  # key -> value (case units)
    bounds: dict  # key -> (lower, upper) (case units); N -> (1, 2) is an integer dimension
    seed: int = pso.DEFAULT_SEED
    particles_per_dimension: int = pso.DEFAULT_PARTICLES_PER_DIMENSION
    particles: int | None = None  # None: particles_per_dimension x the number of free parameters
    max_iterations: int = pso.DEFAULT_MAX_ITERATIONS
    tolerance: float = pso.DEFAULT_TOLERANCE
    window: int = pso.DEFAULT_WINDOW
    checkpoint_every: int = pso.DEFAULT_CHECKPOINT_EVERY
    lift_to_weight_min: float = flight.LIFT_TO_WEIGHT_MIN
    available_power_W_per_kg: float = flight.AVAILABLE_POWER_W_PER_KG
    thrust_to_weight_tolerance: float = flight.THRUST_TO_WEIGHT_TOLERANCE  # trim: |T - D_body|/W (flight.py)
    search_resolution: model.Resolution | None = None  # None: the case's resolution
    search_margin: float = 0.005  # L/W >= L_min (1 + margin) on a coarser search grid
    objective: str | None = None  # None: the mode's default (flight.DEFAULT_OBJECTIVES)
    executor: str = EXECUTORS[0]  # sweeps, multi-start: run tasks in this process, local processes or Dask
    same_frequency: bool = True  # two pairs: the hindwing flaps at the forewing's frequency
    workers: int = 2  # executor "processes", or "dask" without a scheduler: local worker processes
    # multi-start (taichi_flap.studies.multistart) and Dask (taichi_flap.studies.dask_executor, docs/SCALING.md)
    seeds: tuple | None = None  # one independent optimisation per seed
    restarts: int | None = None  # seeds seed, seed + 1, ..., seed + restarts - 1
    agreement_tolerance: float = 0.01  # seeds agree: objective within this (relative) of the best's
    scheduler: str | None = None  # executor dask: tcp://HOST:PORT of a running scheduler
    # the local polish after the swarm (taichi_flap.optimise.polish; off: the thesis PSO as printed)
    polish: bool = True
    global_phase: str = GLOBAL_PHASES[0]  # the swarm (taichi_flap.optimise.pso) or CMA-ES with IPOP restarts
    # (taichi_flap.optimise.cmaes, pycma) on the swarm's evaluation budget, particles x (max_iterations + 1)
    cmaes_sigma0: float = cmaes.DEFAULT_SIGMA0  # CMA-ES's initial step size, box widths
    islands: int | None = None  # the swarm's ring split into this many disjoint rings (None: ISLANDS_WITH_POLISH
    # with the polish, 1 without it: the thesis PSO as printed); see swarm_islands
    island_restart_window: int | None = None  # an island stagnant over this many iterations is re-initialised
    # (None: the swarm's `window` with the polish, no restarts without it; 0: no restarts); see swarm_restarts
    island_restart_tolerance: float | None = None  # ... by no more than this relative improvement (None: `tolerance`)
    swarm_stop: str | None = None  # the tolerance stopping rule with restarts (taichi_flap.optimise.pso.STOP_RULES;
    # None: SWARM_STOP_WITH_POLISH with the polish); see swarm_stop_rule
    polish_starts: int | None = None  # distinct personal bests polished on the search grid, the best kept (None:
    # one per search, at least MIN_POLISH_STARTS, at most MAX_POLISH_STARTS; see drivers.optimisation.polish_starts)
    polish_max_iterations: int = 100  # SLSQP iterations per polish (and per integer value)
    polish_budget: float = 1.5  # the polish's evaluations at most this times the swarm's (an equal share per start)
    polish_differences: str = SEARCH_DIFFERENCES  # the search-grid polishes' finite differences (forward or
    # central, taichi_flap.optimise.polish.DIFFERENCES); the full-grid polish and its certificate are central
    kkt_tolerance: float = KKT_TOLERANCE  # the certificate's tolerance (taichi_flap.optimise.certificate)


def global_budget(settings: OptimiseSettings, n_particles: int) -> int:
    """The global phase's evaluations at most: what the swarm spends when it runs to max_iterations
    (its initial swarm and max_iterations updates), also CMA-ES's budget."""
    return int(n_particles) * (int(settings.max_iterations) + 1)


ISLANDS_WITH_POLISH = 16  # the default global phase (docs/OPTIMISATION.md, third and sixth rounds; 8 before)
RESTART_TOLERANCE_WITH_POLISH = 1e-2  # an island restarts once its best improved by no more than 1 % over the
# restart window: the polish takes each attempt's best to its local optimum, so an attempt need only find a
# basin (docs/OPTIMISATION.md, tenth round; the swarm's `tolerance`, 1e-4, before it)
SWARM_STOP_WITH_POLISH = "global_best"  # the thesis's rule on the global best, also with restarts (tenth
# round; pso.DEFAULT_STOP_RULE, every_island, before it)
MIN_ISLAND_PARTICLES = 7  # the default never splits the swarm into islands of fewer particles than this
MIN_POLISH_STARTS = 8  # the default polishes every search's best, and at least this many starts (8: the
# default before issue 19's eighth round, for every swarm)
MAX_POLISH_STARTS = 16  # ... and at most this many, the best searches' bests (tenth round: the restarts at 1 %
# make 28-47 searches on the hawk-moth hover, and its best basin was found within the first 4 starts)


def swarm_islands(settings: OptimiseSettings, n_particles: int) -> int:
    """The number of disjoint rings of a swarm of n_particles: `optimise.islands`, else with the polish
    ISLANDS_WITH_POLISH, fewer where islands would hold under MIN_ISLAND_PARTICLES (at least 1), and
    1 (the thesis's one ring) without it."""
    if settings.islands is not None:
        return int(settings.islands)
    if not settings.polish:
        return 1
    return max(1, min(ISLANDS_WITH_POLISH, int(n_particles) // MIN_ISLAND_PARTICLES))


def swarm_restarts(settings: OptimiseSettings) -> tuple:
    """(restart_window, restart_tolerance) of the swarm's island restarts (taichi_flap.optimise.pso):
    `optimise.island_restart_window`, else the swarm's `window` with the polish and None (no restarts:
    the thesis PSO as printed) without it; 0 is None. The tolerance: `island_restart_tolerance`, else
    RESTART_TOLERANCE_WITH_POLISH with the polish and the swarm's `tolerance` without it
    (docs/OPTIMISATION.md, fifth and tenth rounds)."""
    window = settings.island_restart_window
    if window is None:
        window = settings.window if settings.polish else None
    tolerance = settings.island_restart_tolerance
    if tolerance is None:
        tolerance = (RESTART_TOLERANCE_WITH_POLISH if settings.polish else
                     settings.tolerance if settings.tolerance is not None else pso.DEFAULT_RESTART_TOLERANCE)
    return (int(window) if window else None), float(tolerance)


def swarm_stop_rule(settings: OptimiseSettings) -> str:
    """The swarm's tolerance stopping rule with island restarts (taichi_flap.optimise.pso, Stopping):
    `optimise.swarm_stop`, else SWARM_STOP_WITH_POLISH with the polish and pso.DEFAULT_STOP_RULE without
    it (docs/OPTIMISATION.md, tenth round)."""
    return settings.swarm_stop or (SWARM_STOP_WITH_POLISH if settings.polish else pso.DEFAULT_STOP_RULE)


@dataclass(frozen=True)
class Case:
    """A validated case: what to evaluate, with which model settings and resolution."""

    name: str
    path: str
    insect: model.Insect
    flight: model.FlightCondition
    parameters: np.ndarray  # SI: each pair's vector (its layout's width, 14 for the thesis form), concatenated
    options: model.ModelOptions
    resolution: model.Resolution
    engine: EngineSettings
    description: str = ""
    compare_shapes: tuple = ()
    mode: str = "evaluate"
    optimise: OptimiseSettings | None = None
    sweep: tuple = ()  # ((key, value), ...): each value is its own flight condition
    raw: dict = field(default_factory=dict, repr=False, compare=False)  # the case file's mapping
    layouts: tuple = ()  # parameters.PairLayout of each pair; () = the 14 parameters for every pair
    notices: tuple = ()  # values taken from another insect (library records, coefficient defaults)

    @property
    def pair_layouts(self) -> tuple:
        from ..model.parameters import PARAMETERS_14

        return self.layouts or (PARAMETERS_14,) * self.n_pairs

    @property
    def n_pairs(self) -> int:
        return len(self.insect.pairs)

    def with_wing(self, **changes) -> "Case":
        wing = replace(self.insect.wing, **changes)
        return replace(self, insect=replace(self.insect, wing=wing))

    def with_options(self, **changes) -> "Case":
        return replace(self, options=replace(self.options, **changes))
