"""Running a batch on Dask: submit in chunks, record each run as it completes.

By default a ``LocalCluster`` of one single-threaded worker process per core (or
``workers``); ``scheduler`` (``tcp://HOST:PORT``) runs on an existing cluster
instead. The runs not yet in the database are submitted a chunk of tasks at a
time, never all at once, so that the scheduler holds a few per worker and a stop
leaves little to cancel; each task has a key of its own and ``retries=1``. Short
runs share a task (as many as take about half a second, measured as they
complete), so that Dask's round trip per task is not paid per run. A
worker lost mid-run (a crash, or its memory limit reached and the nanny's kill)
has its task run once more elsewhere: the local scheduler allows one failure
(``distributed.scheduler.allowed-failures``) and gives a worker no task beyond the
one it runs (``worker-saturation`` 1), so that no other task is lost with it; a
second loss is recorded as status ``error`` with the reason, and the batch goes on.
Ctrl-C stops submitting, cancels what is queued, and keeps what is recorded.

``workers=0`` runs every run in this process, one after another, with no Dask: the
same runs, outcomes and database, for a debugger or a profiler, and for timing
benchmarks (a run timed in a worker process beside a nanny and a scheduler on a
machine of two cores takes longer than the same run alone). A run that crashes
the process stops the batch there; what is recorded stays.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import Traj4dError
from .database import RunDatabase
from .spec import BatchSpec, Run
from .task import pack_requests, request_for, run_task, run_tasks

#: the ``scheduler`` an experiment run with ``workers=0`` records
IN_PROCESS = "in-process"
#: worker losses a task survives on the local cluster before it is recorded as an error
ALLOWED_WORKER_LOSSES = 1
#: the local scheduler's settings: a task survives one worker loss, and a worker holds
#: only the task it runs (none queued behind it), so that a worker lost takes no other
#: task's chances with it
LOCAL_SCHEDULER_CONFIG = {"distributed.scheduler.allowed-failures": ALLOWED_WORKER_LOSSES,
                          "distributed.scheduler.worker-saturation": 1.0}
#: a task's runs, together, take about this long (when runs are short)
TASK_SECONDS = 0.5
MAX_RUNS_PER_TASK = 64
PACE_WINDOW = 32


@dataclass(frozen=True)
class BatchSummary:
    """What a batch did: ``total`` runs in the spec, ``skipped`` already recorded,
    ``recorded`` now, of which ``failed`` (status ``error`` or a false verdict);
    ``interrupted`` when Ctrl-C stopped it."""

    total: int
    skipped: int
    recorded: int
    failed: int
    interrupted: bool
    seconds: float
    workers: int
    dashboard: str | None = None


def _lost_outcome(run: Run, exc: BaseException | None) -> dict[str, Any]:
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        reason = ("the worker running it was lost each time it ran (a crash, or the worker's"
                  " memory limit reached)")
    else:
        reason = f"{type(exc).__name__}: {exc}"
    return {"key": run.key, "status": "error", "message": reason, "verdict": None,
            "violations": "", "metrics": {}, "progress": [], "blob": None}


def _client(workers: int | None, scheduler: str | None, memory_limit: str | int):
    """A Dask client on the given scheduler, or on a new local cluster."""
    try:
        from distributed import Client
    except ImportError:
        raise Traj4dError("traj4d batch runs on Dask, which is not installed: pip install"
                          " 'traj4d[batch]' (dask[distributed])") from None

    if scheduler is not None:
        return Client(scheduler, timeout="30s"), None
    return local_client(workers, memory_limit)


def local_client(workers: int | None = None, memory_limit: str | int = "auto"):
    """``(client, cluster)``: a new local cluster as ``traj4d batch`` runs on, of
    ``workers`` single-threaded worker processes (None: one per core); the caller
    closes both."""
    import dask
    from distributed import Client, LocalCluster

    with dask.config.set(LOCAL_SCHEDULER_CONFIG):
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, memory_limit=memory_limit,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
    client = Client(cluster)
    client.register_plugin(_local_worker_plugin())
    return client, cluster


def _local_worker_plugin():
    """A plugin for the local cluster's workers: Ctrl-C at the terminal reaches every
    process of its group, and is the client's to handle (it stops the batch and closes
    the cluster); a worker that took it would die with a traceback mid-run."""
    from distributed import WorkerPlugin

    class IgnoreInterrupt(WorkerPlugin):
        name = "traj4d-ignore-interrupt"

        def setup(self, worker) -> None:
            import signal
            import threading

            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreInterrupt()


def _dashboard(client, local: bool) -> str | None:
    """The dashboard's address when the scheduler serves one (a local one draws only
    with bokeh installed)."""
    import importlib.util

    services = client.scheduler_info().get("services", {})
    if "dashboard" not in services or (local and importlib.util.find_spec("bokeh") is None):
        return None
    return client.dashboard_link


def run_batch(spec: BatchSpec, out: str, *, workers: int | None = None,
              scheduler: str | None = None, chunk: int | None = None,
              memory_limit: str | int = "auto", show_progress: bool = True,
              on_record: Callable[[Run, dict[str, Any]], None] | None = None,
              client: Any = None) -> BatchSummary:
    """Run every run of ``spec`` not yet recorded in the database ``out``, record each
    (``on_record(run, outcome)`` after each); ``client``: a Dask client to run on
    (left open) instead of a new one; ``workers=0``: every run in this process."""
    t0 = time.perf_counter()
    with RunDatabase(out) as db:
        recorded = db.recorded_keys()
        pending = [run for run in spec.runs() if run.key not in recorded]
        skipped = spec.run_count - len(pending)
        if not pending:
            return BatchSummary(spec.run_count, skipped, 0, 0, False,
                                time.perf_counter() - t0, 0)
        if workers == 0 and client is None and scheduler is None:
            experiment = db.start_experiment(spec, scheduler=IN_PROCESS, workers=0)
            with _Bar(len(pending), skipped, enabled=show_progress) as bar:
                done, failed, interrupted = _record_all(
                    db, experiment, spec, _in_process(spec, pending), bar, on_record)
            db.end_experiment(experiment, interrupted=interrupted)
            return BatchSummary(spec.run_count, skipped, done, failed, interrupted,
                                time.perf_counter() - t0, 0)
        own = client is None
        if own:
            client, cluster = _client(workers, scheduler, memory_limit)
        else:
            cluster = None
        try:
            n_workers = len(client.scheduler_info()["workers"])
            dashboard = _dashboard(client, cluster is not None)
            if dashboard and show_progress:
                print(f"Dask dashboard: {dashboard}", file=sys.stderr)
            where = scheduler if own else client.scheduler.address
            experiment = db.start_experiment(spec, scheduler=where, workers=n_workers)
            with _Bar(len(pending), skipped, enabled=show_progress) as bar:
                completed = _completed(client, spec, pending, chunk or 2 * max(n_workers, 1),
                                       n_workers)
                try:
                    done, failed, interrupted = _record_all(db, experiment, spec, completed,
                                                            bar, on_record)
                finally:
                    completed.close()  # cancels what is still in flight
            db.end_experiment(experiment, interrupted=interrupted)
        finally:
            if own:
                client.close()
            if cluster is not None:
                cluster.close()
    return BatchSummary(spec.run_count, skipped, done, failed, interrupted,
                        time.perf_counter() - t0, n_workers, dashboard)


def _record_all(db: RunDatabase, experiment: int, spec: BatchSpec, completed, bar,
                on_record) -> tuple[int, int, bool]:
    """Record each (run, outcome) as it comes; (recorded, failed, interrupted)."""
    done, failed = 0, 0
    try:
        for run, outcome in completed:
            if db.record(experiment, spec, run, outcome):
                done += 1
                failed += outcome["status"] == "error" or outcome.get("verdict") is False
                if on_record is not None:
                    on_record(run, outcome)
            bar.advance(failed)
    except KeyboardInterrupt:
        return done, failed, True
    return done, failed, False


def _in_process(spec: BatchSpec, pending: list[Run]):
    """(run, outcome) for each run, done here, one after another."""
    for run in pending:
        yield run, run_task(request_for(run, spec.task))


class _TaskSize:
    """How many runs the next task holds: one until each worker has done a run, then
    enough for about ``TASK_SECONDS`` at the recent runs' pace (the last
    ``PACE_WINDOW``: a worker's first run loads the compiled code and is no guide),
    so that Dask's round trip per task is shared by many short runs; at most
    ``MAX_RUNS_PER_TASK``, and never more than a share of what is left, so every
    worker stays busy to the end."""

    def __init__(self, workers: int) -> None:
        from collections import deque

        self.workers = max(workers, 1)
        self.recent: deque[float] = deque(maxlen=PACE_WINDOW)
        self.runs = 0

    def measured(self, outcome: dict[str, Any]) -> None:
        self.recent.append(float(outcome.get("wall_seconds") or 0.0))
        self.runs += 1

    def next(self, left: int) -> int:
        if self.runs < self.workers:
            return 1
        pace = max(sum(self.recent) / len(self.recent), 1e-4)
        share = max(left // (2 * self.workers), 1)
        return max(1, min(int(TASK_SECONDS / pace), MAX_RUNS_PER_TASK, share))


def _completed(client, spec: BatchSpec, pending: list[Run], chunk: int, workers: int):
    """(run, outcome) as the runs complete. Runs go to Dask in tasks of one or more
    (:class:`_TaskSize`), ``chunk`` more tasks submitted whenever no more than
    ``chunk`` are in flight. A task of several runs lost for good is split: its runs
    are submitted again one a task, so that only the one that loses a worker is
    recorded as lost. A stop (Ctrl-C, or closing this generator) cancels what is in
    flight."""
    from collections import deque

    from distributed import as_completed

    todo = deque(pending)
    alone: deque[Run] = deque()  # the runs of a lost task, each to run in a task alone
    flight: dict[str, tuple[list[Run], Any]] = {}
    stream = as_completed()
    size = _TaskSize(workers)

    def submit(n: int) -> None:
        for _ in range(n):
            if alone:
                runs = [alone.popleft()]
            elif todo:
                runs = [todo.popleft() for _ in range(min(size.next(len(todo)), len(todo)))]
            else:
                return
            requests = [request_for(run, spec.task) for run in runs]
            future = client.submit(run_tasks, pack_requests(requests), pure=False, retries=1,
                                   key=f"traj4d-runs-{runs[0].key}-{len(runs)}")
            flight[future.key] = (runs, future)
            stream.add(future)

    submit(2 * chunk)
    try:
        for future in stream:
            runs, _ = flight.pop(future.key)
            if future.status == "finished":
                outcomes = future.result()
            elif len(runs) > 1:
                alone.extend(runs)
                outcomes = []
            else:
                outcomes = [_lost_outcome(runs[0], future.exception())]
            future.release()
            if len(flight) <= chunk:
                submit(chunk)
            for run, outcome in zip(runs, outcomes, strict=False):
                size.measured(outcome)
                yield run, outcome
    finally:
        if flight:
            client.cancel([f for _, f in flight.values()])


class _Bar:
    """The progress bar over the completed runs (rich, on stderr): done of total,
    failures, rate and time left."""

    def __init__(self, total: int, skipped: int, *, enabled: bool) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.progress = Progress(
            TextColumn("batch"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[failed]} failed"),
            TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"),
            TimeRemainingColumn(), console=Console(file=sys.stderr), disable=not enabled)
        note = f" ({skipped} recorded before)" if skipped else ""
        self.task = self.progress.add_task(note, total=total, failed=0, rate="")
        self.t0 = time.perf_counter()
        self.count = 0

    def advance(self, failed: int) -> None:
        self.count += 1
        rate = self.count / max(time.perf_counter() - self.t0, 1e-9)
        self.progress.update(self.task, advance=1, failed=failed, rate=f"{rate:.1f}/s")

    def __enter__(self) -> _Bar:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()
