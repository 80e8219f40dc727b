"""How much work a case asks for, a limit beyond which it must be confirmed, and a progress line
for evaluations long enough to need one.

The unit is the element-step: one span element at one time step of one wing pair, for one
parameter set (the engine's cost grows with it; docs/PERFORMANCE.md). The estimate counts the most
work the case can ask for (an optimisation that runs all its iterations).
"""
from __future__ import annotations

from dataclasses import dataclass
import sys
import time

from ..case import CaseError
from ..case.rules import swarm_size

# docs/PERFORMANCE.md, whole row: 79 evaluations/s of 100 x 1000 element-steps with induced flow
# on the 2-core CPU machine (its slowest runs: 55/s). Used only to put the estimate in minutes.
REFERENCE_RATE = 7.9e6  # element-steps per second
# The confirmation limit: about 40 min at the reference rate. The thesis's runs need less (the
# hover optimisation of cases/: 1.9e9; a whole 8-speed sweep: see tests/test_hardening.py).
LIMIT_ELEMENT_STEPS = 2e10
# An evaluation estimated to take longer than this prints a line per engine call.
PROGRESS_AFTER_S = 20.0


@dataclass(frozen=True)
class Workload:
    element_steps: float
    key: str  # the case key of the largest term
    detail: str

    @property
    def seconds(self) -> float:
        return self.element_steps / REFERENCE_RATE


def evaluation_calls(case) -> int:
    """Engine calls of an evaluation: with and without induced flow, for each shape compared."""
    others = [s for s in case.compare_shapes if s != case.insect.wing.shape]
    return 2 * (1 + len(others))


def _grid(res) -> str:
    return f"{res.span_elements} x {res.time_steps}"


def estimate(case) -> Workload:
    full = case.n_pairs * case.resolution.span_elements * case.resolution.time_steps
    if case.optimise is None:
        calls = evaluation_calls(case)
        return Workload(calls * full, "resolution", f"{calls} evaluations on the {_grid(case.resolution)} grid")
    o = case.optimise
    search = o.search_resolution or case.resolution
    n_particles = swarm_size(case)
    swarm = n_particles * (o.max_iterations + 1) * case.n_pairs * search.span_elements * search.time_steps
    conditions = max(1, len(case.sweep))
    seeds = len(o.seeds) if o.seeds is not None else (o.restarts or 1)  # a multi-start: each seed a whole search
    total = conditions * seeds * (swarm + 2 * full)
    key = ("optimise.search_resolution" if o.search_resolution is not None else "resolution") if swarm >= 2 * full \
        else "resolution"
    if seeds > 1 and seeds * swarm > 2 * full * 10:
        key = "optimise.seeds" if o.seeds is not None else "optimise.restarts"
    detail = (f"{n_particles} particles x {o.max_iterations + 1} iterations on the {_grid(search)} grid"
              + (f", for each of {seeds} seeds" if seeds > 1 else "")
              + (f", for each of {conditions} conditions" if conditions > 1 else ""))
    return Workload(total, key, detail)


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.2g} h"


def check(case, allow_large=False) -> Workload:
    """The case's workload; refused (CaseError) beyond LIMIT_ELEMENT_STEPS unless allow_large."""
    w = estimate(case)
    if w.element_steps > LIMIT_ELEMENT_STEPS and not allow_large:
        raise CaseError(case.path, w.key,
                        f"the run needs up to {w.element_steps:.2g} element-steps ({w.detail}), about "
                        f"{_duration(w.seconds)} on 2 CPU cores at {REFERENCE_RATE:.2g}/s (docs/PERFORMANCE.md), "
                        f"beyond the limit of {LIMIT_ELEMENT_STEPS:.0e}: reduce it, or pass --allow-large to run it")
    return w


class _ProgressEngine:
    """An engine that writes a line before and after each evaluation call."""

    def __init__(self, engine, case, stream):
        self._engine, self._stream = engine, stream
        self._calls, self._call = evaluation_calls(case), 0
        self._each = estimate(case).seconds / self._calls
        self._grid = _grid(case.resolution)

    def __getattr__(self, name):
        return getattr(self._engine, name)

    def evaluate(self, *args, **kwargs):
        self._call += 1
        tag = f"evaluation {self._call}/{self._calls} on the {self._grid} grid"
        self._stream.write(f"{tag}: started (about {_duration(self._each)} each on 2 CPU cores)\n")
        self._stream.flush()
        t0 = time.perf_counter()
        out = self._engine.evaluate(*args, **kwargs)
        self._stream.write(f"{tag}: done in {_duration(time.perf_counter() - t0)}\n")
        self._stream.flush()
        return out


def with_progress(engine, case, stream=None):
    """The engine itself, or for an evaluation estimated beyond PROGRESS_AFTER_S one that reports
    each call on stream (stderr by default)."""
    if estimate(case).seconds <= PROGRESS_AFTER_S:
        return engine
    return _ProgressEngine(engine, case, stream or sys.stderr)
