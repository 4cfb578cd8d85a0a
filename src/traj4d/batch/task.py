"""One run of a batch, as a worker does it: plan (or fly, or plan a fleet), verify, measure.

:func:`run_task` takes a plain request (what :func:`request_for` makes of a
:class:`~traj4d.batch.spec.Run`) and returns a plain outcome: the status, the result
file's document, the verifier's verdict on that document (run here, independently
of the planner's own checks, on the result as the file holds it), wall and CPU
seconds, the verifier's seconds, the worker process's peak memory and address.
Nothing a run does escapes as an exception: a failure is an outcome of status
``error`` with the reason, so the batch goes on.
"""

from __future__ import annotations

import json
import os
import pickle
import resource
import sys
import time
import traceback
import zlib
from typing import Any

from .database import best_cost, result_metrics, result_progress
from .spec import Run

#: of the worker's memory limit, the share a plan's own budget (max_memory) may use:
#: the plan stops with status timeout before the worker's nanny would kill it
PLAN_MEMORY_SHARE = 0.8


def request_for(run: Run, task: str) -> dict[str, Any]:
    """The plain mapping a worker needs for ``run`` (sent over the wire)."""
    s = run.scenario
    return {"key": run.key, "task": task, "label": s.label, "path": s.path,
            "document": s.document, "settings": run.settings.as_dict(),
            "repetition": run.repetition}


def pack_requests(requests: list[dict[str, Any]]) -> bytes:
    """Several requests as one opaque argument of a Dask task: Dask walks every dict
    and list it is handed, looking for futures, which for a scenario's whole document
    costs the client more than sending it."""
    return pickle.dumps(requests, protocol=pickle.HIGHEST_PROTOCOL)


def run_tasks(packed: bytes) -> list[dict[str, Any]]:
    """Do the runs of :func:`pack_requests` one after the other (one Dask task); their
    outcomes in order."""
    return [run_task(request) for request in pickle.loads(packed)]


def run_task(request: dict[str, Any]) -> dict[str, Any]:
    """Do one run (in a worker process) and return its outcome; never raises."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    outcome: dict[str, Any] = {"key": request["key"], "status": "error", "message": "",
                               "document": None, "verdict": None, "violations": "",
                               "verify_seconds": None}
    try:
        memory = _memory_budget()
        kind = request["task"]
        if kind == "plan":
            outcome.update(_plan(request, memory))
        elif kind == "fly":
            outcome.update(_fly(request))
        else:
            outcome.update(_fleet(request))
    except MemoryError:
        outcome["message"] = "out of memory: an allocation failed"
    except Exception as exc:
        where = traceback.extract_tb(exc.__traceback__)[-1:]
        at = f" at {os.path.basename(where[0].filename)}:{where[0].lineno}" if where else ""
        outcome["message"] = f"{type(exc).__name__}: {exc}{at}"
    outcome["wall_seconds"] = time.perf_counter() - wall0
    outcome["cpu_seconds"] = time.process_time() - cpu0
    outcome["peak_memory"] = peak_memory()
    outcome["worker"] = _worker_address()
    document = outcome.pop("document")
    outcome["metrics"], outcome["progress"], outcome["blob"] = {}, [], None
    outcome["cost"] = None
    if document is not None:
        outcome["metrics"] = result_metrics(request["task"], document)
        outcome["cost"] = best_cost(request["task"], document)
        outcome["progress"] = result_progress(document)
        text = json.dumps(document, allow_nan=False, separators=(",", ":"))
        outcome["blob"] = zlib.compress(text.encode(), 6)
    return outcome


def peak_memory() -> int:
    """The worker process's peak resident memory so far, in bytes (a high-water mark
    over the process's life, so at least the peak of the run just done)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak) if sys.platform == "darwin" else int(peak) * 1024


def _worker() -> Any:
    try:
        from distributed import get_worker

        return get_worker()
    except (ImportError, ValueError):
        return None


def _worker_address() -> str | None:
    worker = _worker()
    return None if worker is None else str(worker.address)


def _memory_budget() -> int | str:
    """The plan's ``max_memory``: a share of the worker's memory limit, else the default."""
    worker = _worker()
    limit = getattr(getattr(worker, "memory_manager", None), "memory_limit", None)
    return int(limit * PLAN_MEMORY_SHARE) if limit else "auto"


def _scenario(request: dict[str, Any]):
    """The run's scenario, its margin replaced when the settings say so, and its weight
    for a flight (a flight plans with its scenario's search weight)."""
    from ..scenario import load_scenario
    from ..scenario.files import read_document

    settings = request["settings"]
    margin = settings["margin"]
    weight = settings["weight"] if request["task"] == "fly" else None
    if request["document"] is not None:
        doc, label, folder = dict(request["document"]), request["label"], None
    elif margin is None and weight is None:
        return load_scenario(request["path"])
    else:
        doc, label, name, folder = read_document(request["path"])
        doc = dict(doc)
        doc.setdefault("name", name)
    if margin is not None:
        doc["safety"] = {**(doc.get("safety") or {}), "margin": margin}
    if weight is not None:
        doc["search"] = {k: v for k, v in (doc.get("search") or {}).items()
                         if k != "dynamic_weight"} | {"weight": weight}
    return load_scenario(doc, source=label, base_dir=folder)


def _plan(request: dict[str, Any], memory: int | str) -> dict[str, Any]:
    from ..api import plan
    from ..io import result_from_json, result_to_json
    from ..verification import verify_result

    settings = request["settings"]
    scenario = _scenario(request)
    result = plan(scenario, refine=settings["refine"], weight=settings["weight"],
                  time_limit=settings["time_limit"], max_memory=memory,
                  anytime=settings["anytime"])
    document = result_to_json(result)
    # the verdict is the verifier's on the result as its file holds it
    t0 = time.perf_counter()
    checks = verify_result(scenario, result_from_json(document, request["label"]))
    problems = [f"{kind}: {v.message}" for kind, check in checks.items()
                for v in check.violations]
    return {"status": result.status.value, "message": result.message, "document": document,
            "verdict": not problems, "violations": "; ".join(problems),
            "verify_seconds": time.perf_counter() - t0}


def _fly(request: dict[str, Any]) -> dict[str, Any]:
    from ..flight import fly, verify_flight
    from ..flight.record import flight_from_json, flight_to_json

    settings = request["settings"]
    scenario = _scenario(request)
    flight = fly(scenario, refine=settings["refine"], time_limit=settings["time_limit"])
    document = flight_to_json(flight)
    t0 = time.perf_counter()
    check = verify_flight(scenario, flight_from_json(document, request["label"]))
    problems = [v.message for v in check.violations]
    return {"status": flight.status.value, "message": flight.message, "document": document,
            "verdict": not problems, "violations": "; ".join(problems),
            "verify_seconds": time.perf_counter() - t0}


def _fleet(request: dict[str, Any]) -> dict[str, Any]:
    from ..fleet import load_fleet, plan_fleet, verify_fleet
    from ..fleet.record import fleet_from_json, fleet_to_json

    settings = request["settings"]
    fleet = load_fleet(request["path"])
    result = plan_fleet(fleet, refine=settings["refine"],
                        vehicle_time_limit=settings["time_limit"], weight=settings["weight"])
    document = json.loads(json.dumps(fleet_to_json(result), allow_nan=False))
    t0 = time.perf_counter()
    problems = verify_fleet(fleet, fleet_from_json(document, request["label"]))
    return {"status": document["status"], "message": document["message"],
            "document": document, "verdict": not problems, "violations": "; ".join(problems),
            "verify_seconds": time.perf_counter() - t0}
