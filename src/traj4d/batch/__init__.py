"""Batch runs: a planner run thousands of times on Dask, every run kept in SQLite.

``traj4d batch SPEC.yaml --out runs.sqlite`` (or :func:`batch`) reads the spec
(:mod:`.spec`: scenarios, a settings grid, repetitions, a task; generated scenarios
from :mod:`.generate`), runs each run not yet recorded on a Dask cluster
(:mod:`.runner`; one run, planned, verified and measured in a worker: :mod:`.task`)
and records it in the database (:mod:`.database`, docs/batch-format.md). ``traj4d
report runs.sqlite`` draws a page from the database alone (:mod:`.report`).
"""

from __future__ import annotations

import os
import sys
import types

from .runner import BatchSummary, run_batch
from .spec import BatchSpec, BatchSpecError, load_spec

__all__ = ["BatchSpec", "BatchSpecError", "BatchSummary", "batch", "load_spec"]


def batch(spec: str | os.PathLike[str] | BatchSpec, out: str | os.PathLike[str], *,
          workers: int | None = None, scheduler: str | None = None,
          chunk: int | None = None, memory_limit: str | int = "auto",
          show_progress: bool = False) -> BatchSummary:
    """Run the batch ``spec`` (a spec file, or a loaded :class:`BatchSpec`) and record
    every run in the SQLite database ``out`` (created when new).

    Runs already recorded there (the same experiment, scenario, settings and
    repetition) are skipped, so a stopped batch is resumed by running it again.
    ``workers``: the local cluster's worker processes (default: one per core; 0:
    every run in this process, one after another, no Dask);
    ``scheduler``: ``tcp://HOST:PORT`` of an existing Dask cluster instead;
    ``chunk``: runs submitted at a time (default: twice the workers);
    ``memory_limit``: each local worker's (Dask's ``"auto"``: the machine's memory
    shared among them); ``show_progress``: a progress bar on stderr.
    A bad spec raises :class:`BatchSpecError` (an ``InputError``) naming the field."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 0):
        from ..errors import ArgumentError

        raise ArgumentError("workers", f"must be an integer >= 0 (got {workers!r})")
    if workers == 0 and scheduler is not None:
        from ..errors import ArgumentError

        raise ArgumentError("workers", "0 runs every run in this process: it takes no"
                                       " scheduler")
    # the arguments first: loading a spec reads every scenario it names
    loaded = spec if isinstance(spec, BatchSpec) else load_spec(spec)
    return run_batch(loaded, os.fspath(out), workers=workers, scheduler=scheduler,
                     chunk=chunk, memory_limit=memory_limit, show_progress=show_progress)


class _CallablePackage(types.ModuleType):
    """``traj4d.batch`` names both this package and the function :func:`batch`: once the
    package is imported, Python binds ``traj4d.batch`` to it, so calling the package
    calls the function, and ``traj4d.batch(spec, out)`` works whichever was bound."""

    def __call__(self, *args, **kwargs) -> BatchSummary:
        return batch(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
