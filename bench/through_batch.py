"""A benchmark's runs through the batch machinery: the spec written, run, read back.

The benchmark scripts (paper.py, fly.py, fleet.py) build their runs as a batch spec
(docs/batch-format.md), written beside the database so that ``traj4d batch`` can run
it again, run it with :func:`traj4d.batch.run_batch` (one worker by default, so that
the runs' times are not perturbed by each other), and print their tables from what
the database holds: the ``runs`` table's columns and the result documents. The
database is left for ``traj4d report``. A database given again with the same spec
skips the runs it holds (the batch is resumable), so its table is printed again
without planning anything.
"""

from __future__ import annotations

import sqlite3
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml

from traj4d.batch import BatchSpec, BatchSummary, load_spec
from traj4d.batch.database import read_result_document
from traj4d.batch.runner import run_batch

#: what a warmed worker plans first, so that loading the compiled search code is not
#: part of any measured run (the request format of ``traj4d.batch.task``)
WARM_REQUEST = {"key": "warm", "task": "plan", "label": "paper-fig10", "path": "paper-fig10",
                "document": None, "repetition": 0,
                "settings": {"weight": 100.0, "time_limit": 30.0, "anytime": False,
                             "margin": None, "refine": False}}


#: the local cluster's worker processes closer to the plain process the scripts' old
#: loops timed their runs in: no statistical profiler (a thread sampling the running
#: thread's stack every 10 ms, for the dashboard), and the nanny's environment without
#: its MALLOC_TRIM_THRESHOLD_ (glibc's malloc would return freed memory to the system
#: eagerly, its adaptive threshold ended); the thread counts kept at one, as the nanny
#: sets them
WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                 "distributed.nanny.pre-spawn-environ": {
                     "OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1}}


def add_arguments(parser, *, unperturbed: str, beside: str = "") -> None:
    """The flags every script run through the batch takes: ``--workers`` (default 0: in
    this process, so that ``unperturbed`` are), ``--db`` (with what is written
    ``beside`` it) and ``--progress``."""
    parser.add_argument("--workers", type=int, default=0,
                        help=f"worker processes (default 0: in this process, {unperturbed}"
                             " unperturbed)")
    parser.add_argument("--db", help="the batch database (default: a new temporary"
                                     " folder's)" + (f"; {beside} are written beside it"
                                                     if beside else ""))
    parser.add_argument("--progress", action="store_true", help="the batch's progress bar")


def database_path(given: str | None, name: str) -> Path:
    """The database to record in: ``given`` (``--db``), else ``NAME.sqlite`` in a new
    temporary folder, which is kept for ``traj4d report``."""
    if given:
        path = Path(given).resolve()
        path.parent.mkdir(parents=True, exist_ok=True)
        return path
    return Path(tempfile.mkdtemp(prefix=f"traj4d-{name}-")) / f"{name}.sqlite"


def write_spec(folder: Path, name: str, mapping: dict[str, Any]) -> BatchSpec:
    """The spec ``mapping`` written to ``folder/NAME.yaml`` (its scenario paths are
    relative to that folder) and loaded from there."""
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(mapping, sort_keys=False), encoding="utf-8")
    return load_spec(path)


def run(spec: BatchSpec, db: Path, *, workers: int = 0, show_progress: bool = False,
        warm: bool = False) -> BatchSummary:
    """Run ``spec``'s runs not yet in ``db`` in this process (``workers`` 0) or on a
    local cluster of ``workers`` (set up as ``WORKER_CONFIG`` says); ``warm``: this
    process, or each worker, plans ``WARM_REQUEST``
    first (the scripts' old loops loaded the compiled code before their clocks
    started; a worker's first run would pay it)."""
    if workers == 0:
        if warm:
            from traj4d.batch.task import run_task

            run_task(WARM_REQUEST)
        return run_batch(spec, str(db), workers=0, show_progress=show_progress)
    import dask
    import distributed  # noqa: F401  (its defaults loaded before they are overridden)

    from traj4d.batch.runner import local_client
    from traj4d.batch.task import run_task

    with dask.config.set(WORKER_CONFIG):
        client, cluster = local_client(workers)
    try:
        if warm:
            client.run(run_task, WARM_REQUEST)
        return run_batch(spec, str(db), client=client, show_progress=show_progress)
    finally:
        client.close()
        cluster.close()


def recorded(db: Path, spec: BatchSpec, *, documents: bool = True) -> list[dict[str, Any]]:
    """Every run of ``spec`` recorded in ``db``, in the spec's order (a run recorded
    twice, by two invocations, once): its ``runs`` row as a mapping, with its result
    document under ``document`` (None when it left none)."""
    connection = sqlite3.connect(db)
    connection.row_factory = sqlite3.Row
    try:
        rows = {row["run_key"]: dict(row) for row in connection.execute(
            "SELECT * FROM runs WHERE spec_hash = ?", (spec.experiment_hash,))}
        out = [rows[r.key] for r in spec.runs() if r.key in rows]
        for row in out:
            row["document"] = read_result_document(connection, row["id"]) if documents else None
        return out
    finally:
        connection.close()


def say_where(db: Path, summary: BatchSummary) -> None:
    """One line on stderr: what the batch did and where its database is."""
    skipped = f", {summary.skipped} recorded before" if summary.skipped else ""
    failed = f", {summary.failed} FAILED (error or false verdict)" if summary.failed else ""
    print(f"batch: {summary.recorded} runs recorded{skipped}{failed} in {summary.seconds:.0f} s;"
          f" database {db} (traj4d report {db} --out report.html)", file=sys.stderr, flush=True)
