"""Executor `dask`: the tasks of a study on Dask's distributed scheduler (docs/SCALING.md).

Imported only when a case asks for `executor: dask` (the optional extra
`pip install "taichi_flap[dask]"`). The scheduler is, in this order, `optimise.scheduler` of the
case, the environment variable TAICHI_FLAP_SCHEDULER (both `tcp://HOST:PORT` of a scheduler started
with `dask scheduler`, workers with `dask worker`), or else a LocalCluster on this machine with
`optimise.workers` worker processes of one thread each.

- Each worker process initialises Taichi once and compiles the study's kernels before its first
  task (the `TaichiWorker` plugin runs `executors.warm_up`; a worker that joins later, such as one
  its nanny restarted, does the same).
- A worker lost mid-task: the scheduler runs the task again elsewhere (up to Dask's
  distributed.scheduler.allowed-failures, 3 by default); the task continues from its folder's last
  checkpoint where the folder is on a shared file system, and gives the identical result.
- Without a shared file system each task still writes its folder on its worker; the files come back
  with the result and the client writes those it does not have. A rerun after a lost worker then
  starts that task afresh (same result, more time).
- Ctrl-C in the client sets a Dask Event: running tasks stop at their next evaluation with a
  checkpoint, queued ones do not start, and `--resume` continues.
"""
from __future__ import annotations

import asyncio
import os
from pathlib import Path

from distributed import Client, Event, LocalCluster, WorkerPlugin, wait

from ..case import CaseError
from .executors import StudyInterrupted, outcome_of, run_task, warm_up
from ..runs.files import atomic_write_bytes

SCHEDULER_ENV = "TAICHI_FLAP_SCHEDULER"


CONNECT_TIMEOUT_S = 10  # a TCP connection to the scheduler, then as long again for Dask's handshake


def scheduler_address(case) -> str | None:
    """The case's optimise.scheduler, else $TAICHI_FLAP_SCHEDULER (checked like the case key), else None."""
    from ..case.schema import scheduler_address_error

    if case.optimise.scheduler:
        return case.optimise.scheduler
    address = os.environ.get(SCHEDULER_ENV) or None
    if address is not None and (problem := scheduler_address_error(address)) is not None:
        raise CaseError(case.path, "optimise.scheduler", f"${SCHEDULER_ENV} = {address[:120]!r} is not a Dask "
                                                         f"scheduler address like tcp://HOST:PORT ({problem})")
    return address


def _probe(address):
    """A TCP connection to the scheduler's host and port within CONNECT_TIMEOUT_S (refused, unresolvable
    or silent hosts fail here in seconds); an OSError otherwise."""
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(address)
    if parts.scheme not in ("tcp", "tls"):
        return
    with socket.create_connection((parts.hostname, parts.port), timeout=CONNECT_TIMEOUT_S):
        pass


def connect_client(address, case_path=""):
    """A Client of the scheduler at `address`, or a one-line CaseError within about 3 x CONNECT_TIMEOUT_S:
    nothing listening, a host that does not answer, or a service that is not a Dask scheduler (one
    that sends a banner: its bytes read as a frame length; one that never answers the handshake)."""
    import threading

    def refuse(why):
        return CaseError(case_path, "optimise.scheduler", f"no Dask scheduler reachable at {address} (from the "
                                                          f"case or ${SCHEDULER_ENV}): {why}")

    try:
        _probe(address)
    except OSError as err:
        raise refuse(err.strerror or str(err) or type(err).__name__) from None
    box = {}

    def connect():  # in a thread: Dask's timeout covers connecting, not a handshake that never ends
        try:
            box["client"] = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except BaseException as exc:  # MemoryError of a banner read as a frame length, OSError, TimeoutError ...
            box["error"] = exc

    thread = threading.Thread(target=connect, name="taichi_flap-dask-connect", daemon=True)
    thread.start()
    thread.join(2 * CONNECT_TIMEOUT_S)
    if thread.is_alive():
        raise refuse(f"no Dask handshake within {2 * CONNECT_TIMEOUT_S} s (another kind of service?)")
    if "error" in box:
        err = box["error"]
        kind = "not a Dask scheduler (its answer is not Dask's protocol)" if isinstance(err, MemoryError) else \
            f"{type(err).__name__}: {str(err)[:200]}"
        raise refuse(kind)
    return box["client"]


class TaichiWorker(WorkerPlugin):
    """Initialise Taichi and compile the study's kernels in each worker process, off the worker's
    event loop (in a thread), before the worker takes a task of this study."""

    def __init__(self, case, threads=None):
        self.case, self.threads = case, threads

    async def setup(self, worker):
        await asyncio.get_running_loop().run_in_executor(None, warm_up, self.case, self.threads)


def folder_files(out_dir) -> dict:
    """Every file of a run folder, {relative path: bytes} (sent back to the client)."""
    out = Path(out_dir)
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and not p.name.endswith(".tmp")}


def dask_task(task, stop_name):
    """The task on a worker: run_task, stoppable through the study's Event, with the folder's files."""
    stop = Event(stop_name)
    if stop.is_set():
        return {"status": "not_started"}
    result = run_task(task, should_stop=stop.is_set)
    result["files"] = folder_files(task.out_dir)
    return result


def write_back(out_dir, files) -> int:
    """Write the files a worker returned where this machine's copy differs or is missing."""
    written = 0
    for rel, data in files.items():
        p = Path(out_dir) / rel
        if not p.is_file() or p.read_bytes() != data:
            atomic_write_bytes(p, data)
            written += 1
    return written


class DaskExecutor:
    name = "dask"

    def __init__(self, address=None, workers=2, threads=None, case_path=""):
        self.address, self.workers, self.threads, self.case_path = address, workers, threads, case_path
        self.slots = workers

    def _connect(self):
        if self.address:
            return connect_client(self.address, self.case_path), None
        cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        return Client(cluster), cluster

    def run(self, tasks, progress) -> list:
        if not tasks:
            return []
        client, cluster = self._connect()
        try:
            return self._run(client, cluster, tasks, progress)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    def _run(self, client, cluster, tasks, progress) -> list:
        info = client.scheduler_info()
        where = ("a LocalCluster at " if cluster is not None else "") + info.get("address", "?")
        text = f"dask: {len(info.get('workers', {}))} workers on {where}"
        if "dashboard" in info.get("services", {}):
            text += f"; dashboard {client.dashboard_link}"
        progress.note(text)
        # Taichi threads per worker process: the case's engine.threads, else on a LocalCluster the
        # cores shared out between its workers, else Taichi's default (all cores of the machine)
        threads = self.threads or (max(1, (os.cpu_count() or 1) // self.workers) if cluster is not None else None)
        client.register_plugin(TaichiWorker(tasks[0].case, threads), name="taichi_flap")
        token = tasks[0].study
        stop = Event(f"taichi_flap-stop-{token}", client=client)
        futures = {client.submit(dask_task, task, stop.name, pure=False,
                                 key=f"taichi_flap-{task.condition or 'case'}-seed_{task.seed}-{token}"): i
                   for i, task in enumerate(tasks)}
        outcomes, pending, returned = {}, set(futures), 0

        def collect(done):
            nonlocal returned
            for f in done:
                i = futures[f]
                if f.status == "finished":
                    result = f.result()
                    if result["status"] == "not_started":
                        continue
                    returned += write_back(tasks[i].out_dir, result.pop("files"))
                    outcomes[i] = outcome_of(tasks[i], result)
                else:  # an exception in the task, or KilledWorker after allowed-failures lost workers
                    err = f.exception() if f.status == "error" else RuntimeError(f"task {f.status}")
                    outcomes[i] = outcome_of(tasks[i], error=err)
                progress.done(outcomes[i])

        try:
            while pending:
                try:
                    done, not_done = wait(list(pending), timeout=1.0, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done, not_done = set(), pending
                pending = set(not_done)
                collect(done)
                nthreads = sum(client.nthreads().values())
                processing = sum(len(keys) for keys in client.processing().values())
                progress.slots = max(1, nthreads)
                progress.update(running=min(nthreads, processing, len(pending)))
        except KeyboardInterrupt:
            progress.note("interrupted: stopping the running tasks at their next checkpoint ...")
            stop.set()
            try:
                done, _ = wait(list(pending), timeout=120)
            except TimeoutError:
                done = [f for f in pending if f.done()]
            collect(done)
            raise StudyInterrupted(list(outcomes.values())) from None
        finally:
            if returned:
                progress.note(f"dask: wrote {returned} files returned by the workers (no shared file system)")
        if any(o.status == "interrupted" for o in outcomes.values()):
            raise StudyInterrupted(list(outcomes.values()))
        return [outcomes[i] for i in range(len(tasks))]
