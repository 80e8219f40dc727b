"""Executors of a study: independent optimisation tasks (one flight condition x one seed) run in
this process, in local worker processes or on Dask (taichi_flap.studies.dask_executor, docs/SCALING.md).

Every executor runs the same task function, `run_task`: it optimises one condition with one seed
and writes that task's run folder (summary.json, iteration_history.csv, checkpoint.npz, figures/, optimum/,
progress.log with its per-iteration lines). A task therefore gives bit-for-bit the same optimum
wherever it runs. It continues from the folder's checkpoint
- with `--resume` (task.resume), where the folder holds this condition and seed (run.json
  fingerprint), and
- when it is the same task of the same study run again (task.json holds the study's token): a
  task whose worker was lost mid-run continues from its last checkpoint instead of starting over.
Otherwise it starts afresh (removing a stale checkpoint and summary.json first).

A worker process initialises Taichi once (`process_engine`, `warm_up`) and keeps it: ti.init is
process-global, so a task asking for another arch or precision than its worker's fails with a
message instead of re-initialising.
"""
from __future__ import annotations

import concurrent.futures as cf
from dataclasses import dataclass, field
import multiprocessing
import os
from pathlib import Path
import socket
import sys
import threading
import time
import traceback
from typing import Any, Callable

from ..runs import folder as run_folder
from ..runs.progress import ProgressLine, duration
from ..runs.files import read_json, write_json

TASK_FILE = "task.json"  # which study (token) last ran this folder's task, where and when
LOG_FILE = "progress.log"


@dataclass(frozen=True)
class Task:
    """One optimisation of a study: a single case (one condition, one seed) and its run folder."""

    case: Any  # taichi_flap.case.Case with the condition and the seed applied (picklable)
    out_dir: str
    condition: str  # the sweep condition's label (e.g. "P_60"), "" for a single case
    seed: int
    study: str  # token of this run of the study
    resume: bool = False
    figures: bool = True

    @property
    def label(self) -> str:
        return f"{self.condition + ' ' if self.condition else ''}seed {self.seed}"


@dataclass
class Outcome:
    """What became of a task. status: 'finished' (this session), 'taken' (finished before, kept by
    --resume), 'failed' (raised: error holds the message), 'interrupted' (stopped; resumable)."""

    task: Task
    status: str
    summary: dict | None = None
    error: str | None = None
    wall_s: float = 0.0  # this session's wall time of the task (s)
    worker: str = ""
    resumed_from: int | None = None  # the checkpoint's iteration where the task continued one

    @property
    def ok(self) -> bool:
        return self.status in ("finished", "taken")


# ---------------------------------------------------------------------------------------------
# One Taichi runtime per process
_PROCESS = {}
_LOCK = threading.RLock()


def process_engine(arch="cpu", precision="f64", threads=None):
    """This process's Engine, created on first use and kept (Taichi is initialised once)."""
    from ..engine.taichi_engine import Engine

    with _LOCK:
        if "engine" not in _PROCESS:
            _PROCESS.update(engine=Engine(arch=arch, precision=precision, threads=threads),
                            settings=(arch, precision))
        elif _PROCESS["settings"] != (arch, precision):
            raise RuntimeError(f"this worker's Taichi runtime is arch/precision {_PROCESS['settings']}; a task "
                               f"asking for {(arch, precision)} needs a worker of its own (ti.init is "
                               "process-global)")
        return _PROCESS["engine"]


def warm_up(case, threads=None):
    """Initialise Taichi and compile (or load from the offline cache) the kernels of `case` with one
    evaluation on a 1 x 3 grid, so that the tasks of a worker pay no init or compile."""
    from .. import model
    from ..drivers.optimisation import plan_search

    with _LOCK:
        engine = process_engine(case.engine.arch, case.engine.precision, threads)
        space = plan_search(case).space
        middle = 0.5 * (space.problem.lower + space.problem.upper)
        engine.evaluate(space.to_si(space.problem.to_allowed(middle)), case.insect, case.flight, case.options,
                        model.Resolution(span_elements=1, time_steps=3), layouts=case.layouts or None)
    return engine


class _Stoppable:
    """An engine that raises KeyboardInterrupt inside an evaluation once should_stop() says so (asked
    at most every `every_s`, a scheduler round trip of about a millisecond on Dask): the PSO then
    checkpoints its last complete iteration and returns."""

    def __init__(self, engine, should_stop: Callable[[], bool], every_s=0.25):
        self._engine, self._should_stop, self._every = engine, should_stop, every_s
        self._last = time.monotonic()

    def evaluate(self, *args, **kwargs):
        now = time.monotonic()
        if now - self._last >= self._every:
            self._last = now
            if self._should_stop():
                raise KeyboardInterrupt
        return self._engine.evaluate(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self._engine, name)


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def run_task(task: Task, engine=None, should_stop=None) -> dict:
    """Optimise one condition x seed into task.out_dir; the same function in every executor.
    Returns {'status': 'finished' | 'interrupted', 'summary', 'wall_s', 'worker', 'resumed_from'}."""
    t0 = time.perf_counter()
    out = Path(task.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with run_folder.claim(out, resume=True, inside_study=True):  # locked by this worker while it runs
        return _run_task_in(task, out, engine, should_stop, t0)


def _run_task_in(task, out, engine, should_stop, t0) -> dict:
    from ..drivers.optimisation import holds_run_of, run_optimisation
    from ..runs.checkpoint import load_checkpoint

    checkpoint = out / "checkpoint.npz"
    marker = out / TASK_FILE
    same_study = marker.is_file() and read_json(marker).get("study") == task.study
    resume = (task.resume or same_study) and holds_run_of(out, task.case) and checkpoint.is_file()
    if not resume:  # a fresh start: neither a retry nor --resume may pick up an older run's files,
        run_folder.clear(out)  # and none of them stays beside the new ones
    write_json(marker, {"study": task.study, "condition": task.condition, "seed": task.seed,
                        "worker": worker_name(), "started_unix_s": time.time()})
    resumed_from = load_checkpoint(checkpoint).iteration if resume else None
    if engine is None:
        s = task.case.engine
        engine = process_engine(s.arch, s.precision, s.threads)
    if should_stop is not None:
        engine = _Stoppable(engine, should_stop)
    with open(out / LOG_FILE, "a", encoding="utf-8") as log:
        log.write(f"--- {task.label} on {worker_name()}: "
                  + (f"resuming from the checkpoint of iteration {resumed_from}\n" if resume else "starting\n"))
        log.flush()
        try:
            summary = run_optimisation(task.case, out, engine, resume=resume, stream=log, figures=task.figures)
            status = "interrupted" if summary.get("stop_reason") == "interrupted" else "finished"
        except KeyboardInterrupt:  # after the search, in the optimum's evaluation: the checkpoint is final
            summary, status = None, "interrupted"
        except Exception:
            log.write(traceback.format_exc())
            raise
        log.write(f"--- {task.label}: {status}\n")
    wall = time.perf_counter() - t0
    write_json(marker, {**read_json(marker), "status": status, "finished_unix_s": time.time(), "wall_s": wall})
    return {"status": status, "summary": summary, "wall_s": wall, "worker": worker_name(),
            "resumed_from": resumed_from}


def outcome_of(task: Task, result: dict | None = None, error: BaseException | None = None) -> Outcome:
    if error is not None:
        return Outcome(task, "failed", error=f"{type(error).__name__}: {error}")
    return Outcome(task, result["status"], summary=result["summary"], wall_s=result["wall_s"],
                   worker=result["worker"], resumed_from=result["resumed_from"])


class StudyInterrupted(KeyboardInterrupt):
    """The study was interrupted; `outcomes` holds what had finished (kept for --resume)."""

    def __init__(self, outcomes):
        super().__init__("interrupted")
        self.outcomes = outcomes


# ---------------------------------------------------------------------------------------------
class InProcessExecutor:
    """One task after the other in this process, sharing one Engine."""

    name = "in_process"
    slots = 1

    def __init__(self, engine=None):
        self.engine = engine

    def run(self, tasks, progress) -> list:
        outcomes = []
        for task in tasks:
            progress.update(running=1)
            try:
                outcome = outcome_of(task, run_task(task, self.engine))
            except Exception as err:  # reported with its condition in one line (as the processes executor
                outcome = outcome_of(task, error=err)  # does); the traceback is in the task's log file
            outcomes.append(outcome)
            progress.done(outcome)
            if outcome.status == "interrupted":
                raise StudyInterrupted(outcomes)
        return outcomes


_POOL_STOP = None  # in a worker of LocalProcessExecutor: the study's stop Event
STOP_GRACE_S = 30.0  # after Ctrl-C / SIGTERM: how long running tasks get to checkpoint before their worker ends


def _pool_worker_init(case, threads, parent_pid, stop):
    """A LocalProcessExecutor worker: dies with its parent (kill -9 of the parent leaves no orphan
    running queued tasks), keeps the stop Event, then compiles the study's kernels (warm_up)."""
    global _POOL_STOP
    _POOL_STOP = stop
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the line above took effect
        os._exit(1)
    warm_up(case, threads)


def _pool_task(task):
    return run_task(task, should_stop=_POOL_STOP.is_set if _POOL_STOP is not None else None)


class LocalProcessExecutor:
    """Local worker processes, each with its own Taichi runtime on one thread (two workers use the two
    cores of this machine), warmed up once per process."""

    name = "processes"

    def __init__(self, workers=2):
        self.slots = self.workers = workers

    def run(self, tasks, progress) -> list:
        if not tasks:
            return []
        ctx = multiprocessing.get_context("spawn")  # a fresh Taichi runtime per worker
        stop = ctx.Event()  # set on Ctrl-C or SIGTERM of this process: the workers stop with a checkpoint
        pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx, initializer=_pool_worker_init,
                                      initargs=(tasks[0].case, 1, os.getpid(), stop))
        futures = {pool.submit(_pool_task, task): i for i, task in enumerate(tasks)}
        outcomes = {}

        def collect(done):
            for f in done:
                i = futures[f]
                if i in outcomes or f.cancelled():
                    continue
                err = f.exception()
                outcomes[i] = outcome_of(tasks[i], None if err else f.result(), err)
                progress.done(outcomes[i])

        try:
            pending = set(futures)
            while pending:
                progress.update(running=min(self.slots, len(pending)))
                done, pending = cf.wait(pending, timeout=1.0, return_when=cf.FIRST_COMPLETED)
                collect(done)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM (which the workers do not get): tell them to stop
            stop.set()  # running tasks checkpoint at their next evaluation; queued ones never start
            workers = list(getattr(pool, "_processes", {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            cf.wait([f for f in futures if not f.done()], timeout=STOP_GRACE_S)
            for w in workers:  # one still compiling or past the grace time: its last checkpoint stands
                if w.is_alive():
                    w.terminate()
            for w in workers:
                w.join(timeout=5)
            collect([f for f in futures if f.done()])
            raise StudyInterrupted(list(outcomes.values())) from None
        pool.shutdown(wait=True)
        if any(o.status == "interrupted" for o in outcomes.values()):
            raise StudyInterrupted(list(outcomes.values()))
        return [outcomes[i] for i in range(len(tasks))]


def make_executor(case, engine=None):
    """The executor that case.optimise.executor names (dask: taichi_flap.studies.dask_executor)."""
    o = case.optimise
    if o.executor == "processes":
        return LocalProcessExecutor(o.workers)
    if o.executor == "dask":
        try:
            from .dask_executor import DaskExecutor, scheduler_address
        except ModuleNotFoundError as err:
            if err.name not in ("dask", "distributed"):
                raise
            from ..case import CaseError

            raise CaseError(case.path, "optimise.executor", "'dask' needs the dask and distributed packages: "
                            'pip install "taichi_flap[dask]"') from None
        return DaskExecutor(scheduler_address(case), workers=o.workers, threads=case.engine.threads,
                            case_path=case.path)
    return InProcessExecutor(engine)


# ---------------------------------------------------------------------------------------------
@dataclass
class StudyProgress:
    """One progress display for a whole study on stderr: tasks done / running / queued / failed, an
    ETA, and per finished task its figure and the best so far of its condition. On a terminal the
    status line is rewritten in place; otherwise it is printed when it changes."""

    total: int
    slots: int
    describe: Callable[[Outcome], str]  # e.g. 'F_a = 0.312 g (feasible)'
    best_of: Callable[[str], str]  # condition -> 'seed 2, F_a = 0.312 g'
    stream: Any = None
    taken: int = 0
    finished: int = 0
    failed: int = 0
    running: int = 0
    task_times: list = field(default_factory=list)

    def __post_init__(self):
        self.line = ProgressLine(self.stream)
        self.t0 = time.perf_counter()
        self._last = None

    def note(self, text):
        self.line.note(text)

    def update(self, running=None):
        if running is not None:
            self.running = running
        self._status()

    def done(self, outcome: Outcome):
        if outcome.status == "taken":
            self.taken += 1
        elif outcome.status == "failed":
            self.failed += 1
            self.note(f"FAILED {outcome.task.label}: {outcome.error}")
        elif outcome.status == "finished":
            self.finished += 1
            self.task_times.append(outcome.wall_s)
            cond = outcome.task.condition
            self.note(f"done {outcome.task.label}: {self.describe(outcome)} in {outcome.wall_s:.1f} s"
                      + (f" (resumed from iteration {outcome.resumed_from})" if outcome.resumed_from is not None
                         else "") + f"; best so far{' for ' + cond if cond else ''}: {self.best_of(cond)}")
        self.running = max(0, min(self.running, self.total - self.closed))
        self._status()

    @property
    def closed(self) -> int:
        return self.taken + self.finished + self.failed

    def eta_s(self) -> float | None:
        """Remaining tasks x mean task time of this session / parallel slots."""
        if not self.task_times:
            return None
        left = self.total - self.closed
        return left * (sum(self.task_times) / len(self.task_times)) / max(1, self.slots)

    def _status(self):
        left = self.total - self.closed
        queued = max(0, left - self.running)
        eta_text = duration(self.eta_s())
        line = (f"study: {self.finished + self.taken}/{self.total} done"
                + (f" ({self.taken} from before)" if self.taken else "")
                + f", {self.running} running, {queued} queued, {self.failed} failed, "
                f"elapsed {time.perf_counter() - self.t0:.0f} s, ETA {eta_text}")
        key = (self.closed, self.running, self.failed)
        self.line.status(line, key != self._last)
        self._last = key

    def close(self):
        self.line.close()
