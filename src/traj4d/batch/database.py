"""The batch database (docs/batch-format.md): SQLite tables shaped like OMPL's benchmarks.

``experiments`` (one row per invocation of a spec), ``settings`` (each point of a
settings grid), ``runs`` (one row per run: the scenario and its SHA-256, the
settings, the repetition, the status, the verifier's verdict, the measurements,
and every metric of the result file as a column of its own), ``progress`` (the
anytime improvements of a run) and ``results`` (the result file itself, zlib-
compressed JSON). A run is recorded once: ``runs.run_key`` is unique, and a batch
started again skips the keys it finds. Each run is committed as it arrives.

The functions that read a result document into columns (:func:`result_metrics`,
:func:`result_progress`, :func:`best_cost`) run in the worker, beside the plan.
"""

from __future__ import annotations

import json
import re
import sqlite3
import zlib
from collections.abc import Iterable
from datetime import UTC, datetime
from typing import Any

from ..errors import InputError
from .spec import BatchSpec, Run, Settings

SCHEMA_VERSION = 1

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS experiments (
  id INTEGER PRIMARY KEY,
  spec_file TEXT NOT NULL,
  spec_text TEXT NOT NULL,
  spec_hash TEXT NOT NULL,
  task TEXT NOT NULL,
  traj4d_version TEXT NOT NULL,
  host TEXT NOT NULL,
  python TEXT NOT NULL,
  dask_version TEXT,
  scheduler TEXT,
  workers INTEGER,
  start_time TEXT NOT NULL,
  end_time TEXT,
  interrupted INTEGER
);
CREATE TABLE IF NOT EXISTS settings (
  id INTEGER PRIMARY KEY,
  key TEXT NOT NULL UNIQUE,
  weight REAL,
  time_limit REAL NOT NULL,
  anytime INTEGER NOT NULL,
  margin REAL,
  refine INTEGER NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
  id INTEGER PRIMARY KEY,
  run_key TEXT NOT NULL UNIQUE,
  experiment_id INTEGER NOT NULL REFERENCES experiments(id),
  spec_hash TEXT NOT NULL,
  task TEXT NOT NULL,
  scenario TEXT NOT NULL,
  scenario_sha256 TEXT NOT NULL,
  generator TEXT,
  seed INTEGER,
  generator_index INTEGER,
  setting_id INTEGER NOT NULL REFERENCES settings(id),
  weight REAL,
  time_limit REAL NOT NULL,
  anytime INTEGER NOT NULL,
  margin REAL,
  refine INTEGER NOT NULL,
  repetition INTEGER NOT NULL,
  status TEXT NOT NULL,
  message TEXT,
  verdict INTEGER,
  violations TEXT,
  cost REAL,
  wall_seconds REAL,
  cpu_seconds REAL,
  verify_seconds REAL,
  peak_memory INTEGER,
  worker TEXT,
  finished_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS progress (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  step INTEGER NOT NULL,
  t REAL,
  cost REAL,
  bound REAL,
  expansions INTEGER,
  PRIMARY KEY (run_id, step)
);
CREATE TABLE IF NOT EXISTS results (
  run_id INTEGER PRIMARY KEY REFERENCES runs(id),
  kind TEXT NOT NULL,
  document BLOB NOT NULL
);
"""

#: the columns of ``runs`` a metric may not take (it is stored as ``metric_NAME``)
FIXED_RUN_COLUMNS = frozenset(re.findall(r"^  (\w+) ", SCHEMA.split("CREATE TABLE IF NOT EXISTS"
                                                                      " runs")[1].split(");")[0],
                                         re.MULTILINE))
RESULT_KINDS = {"plan": "result", "fly": "flight", "fleet": "fleet"}
#: the columns of ``runs`` added to schema 1 since its first databases, with their types:
#: a database that lacks one gets it when opened (NULL in the runs it holds)
ADDED_RUN_COLUMNS = {"verify_seconds": "REAL"}


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def _flat(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(f"{prefix}_{k}" if prefix else str(k), v, out)
    elif isinstance(value, list):
        out[prefix] = json.dumps(value)
    else:
        out[prefix] = value


def metric_column(name: str) -> str:
    """The ``runs`` column of a flattened metric: lower-case word characters, prefixed
    ``metric_`` when the name is one of the fixed columns."""
    column = re.sub(r"\W", "_", name).lower()
    return f"metric_{column}" if column in FIXED_RUN_COLUMNS or column[:1].isdigit() else column


def result_metrics(task: str, document: dict[str, Any]) -> dict[str, Any]:
    """Every metric of a result document, flattened (``coarse.cost`` -> ``coarse_cost``)
    and named by its column; for a fleet, its summary (vehicles, planned, rounds, the
    planning seconds, the pairs in the air together and the closest pair's ratio)."""
    out: dict[str, Any] = {}
    if task == "fleet":
        vehicles = document.get("vehicles", [])
        pairs = document.get("pairs", [])
        out = {"vehicles": len(vehicles),
               "planned": sum(1 for v in vehicles if v["result"]["status"] in
                              ("ok", "refine_failed")),
               "rounds": document.get("rounds"), "seconds": document.get("seconds"),
               "pairs": len(pairs),
               "least_separation_ratio": min((p["ratio"] for p in pairs), default=None)}
    else:
        _flat("", document.get("metrics", {}), out)
    return {metric_column(k): (int(v) if isinstance(v, bool) else v) for k, v in out.items()}


def _best_of_result(doc: dict[str, Any]) -> float | None:
    m = doc.get("metrics", {})
    if doc.get("refined", {}).get("t") and m.get("refine_preferred") != "coarse":
        return m.get("refined", {}).get("cost")
    if doc.get("coarse", {}).get("t"):
        return m.get("coarse", {}).get("cost")
    return None


def best_cost(task: str, document: dict[str, Any]) -> float | None:
    """The cost of what would be flown: the result's best trajectory, the flown flight,
    a fleet's vehicles' together (None when there is nothing to fly)."""
    if task == "plan":
        return _best_of_result(document)
    if task == "fly":
        return document.get("metrics", {}).get("cost") if document.get("flown", {}).get(
            "t") else None
    costs = [_best_of_result(v["result"]) for v in document.get("vehicles", [])]
    known = [c for c in costs if c is not None]
    return float(sum(known)) if costs and len(known) == len(costs) else None


def result_progress(document: dict[str, Any]) -> list[dict[str, Any]]:
    """The anytime improvements a result records (``t``, ``cost``, ``bound``)."""
    return [dict(p) for p in document.get("progress", []) or []]


class RunDatabase:
    """A batch database file, opened (and created when new) for recording runs."""

    def __init__(self, path: str) -> None:
        self.path = path
        try:
            self.db = sqlite3.connect(path)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            self.db.executescript(SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise InputError(path, "--out", f"is not a batch database ({exc})") from None
        self.db.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)",
                        (str(SCHEMA_VERSION),))
        self.db.commit()
        self._columns = {row[1] for row in self.db.execute("PRAGMA table_info(runs)")}
        for name, kind in ADDED_RUN_COLUMNS.items():
            if name not in self._columns:
                self.db.execute(f'ALTER TABLE runs ADD COLUMN "{name}" {kind}')
                self._columns.add(name)
        self.db.commit()
        self._settings: dict[Settings, int] = {}

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> RunDatabase:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def recorded_keys(self) -> set[str]:
        return {row[0] for row in self.db.execute("SELECT run_key FROM runs")}

    def start_experiment(self, spec: BatchSpec, *, scheduler: str | None,
                         workers: int | None) -> int:
        import platform
        import socket

        from .. import __version__

        try:
            import dask

            dask_version: str | None = dask.__version__
        except ImportError:
            dask_version = None
        cur = self.db.execute(
            "INSERT INTO experiments (spec_file, spec_text, spec_hash, task, traj4d_version,"
            " host, python, dask_version, scheduler, workers, start_time)"
            " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (spec.file, spec.text, spec.experiment_hash, spec.task, __version__,
             socket.gethostname(), platform.python_version(), dask_version, scheduler,
             workers, _now()))
        self.db.commit()
        assert cur.lastrowid is not None
        return cur.lastrowid

    def end_experiment(self, experiment_id: int, *, interrupted: bool) -> None:
        self.db.execute("UPDATE experiments SET end_time = ?, interrupted = ? WHERE id = ?",
                        (_now(), int(interrupted), experiment_id))
        self.db.commit()

    def setting_id(self, settings: Settings) -> int:
        """The ``settings`` row's id (inserted the first time), remembered per setting."""
        if settings not in self._settings:
            key = json.dumps(settings.as_dict(), sort_keys=True)
            self.db.execute(
                "INSERT OR IGNORE INTO settings (key, weight, time_limit, anytime, margin,"
                " refine) VALUES (?, ?, ?, ?, ?, ?)",
                (key, settings.weight, settings.time_limit, int(settings.anytime),
                 settings.margin, int(settings.refine)))
            (self._settings[settings],) = self.db.execute(
                "SELECT id FROM settings WHERE key = ?", (key,)).fetchone()
        return self._settings[settings]

    def _add_columns(self, names: Iterable[str]) -> None:
        for name in names:
            if name not in self._columns:
                self.db.execute(f'ALTER TABLE runs ADD COLUMN "{name}"')
                self._columns.add(name)

    def record(self, experiment_id: int, spec: BatchSpec, run: Run,
               outcome: dict[str, Any]) -> bool:
        """Record ``run``'s outcome and commit; False (and nothing written) when its key
        is recorded already."""
        s, st = run.scenario, run.settings
        row: dict[str, Any] = {
            "run_key": run.key, "experiment_id": experiment_id,
            "spec_hash": spec.experiment_hash, "task": spec.task, "scenario": s.label,
            "scenario_sha256": s.sha256, "generator": s.generator, "seed": s.seed,
            "generator_index": s.index, "setting_id": self.setting_id(st),
            "weight": st.weight, "time_limit": st.time_limit, "anytime": int(st.anytime),
            "margin": st.margin, "refine": int(st.refine), "repetition": run.repetition,
            "status": outcome["status"], "message": outcome.get("message") or "",
            "verdict": None if outcome.get("verdict") is None else int(outcome["verdict"]),
            "violations": outcome.get("violations") or "", "cost": outcome.get("cost"),
            "wall_seconds": outcome.get("wall_seconds"),
            "cpu_seconds": outcome.get("cpu_seconds"),
            "verify_seconds": outcome.get("verify_seconds"),
            "peak_memory": outcome.get("peak_memory"), "worker": outcome.get("worker"),
            "finished_at": _now(),
        }
        metrics = outcome.get("metrics") or {}
        self._add_columns(metrics)
        row.update(metrics)
        names = ", ".join(f'"{k}"' for k in row)
        marks = ", ".join("?" for _ in row)
        try:
            with self.db:
                cur = self.db.execute(f"INSERT INTO runs ({names}) VALUES ({marks})",
                                      list(row.values()))
                run_id = cur.lastrowid
                self.db.executemany(
                    "INSERT INTO progress VALUES (?, ?, ?, ?, ?, ?)",
                    [(run_id, i, p.get("t"), p.get("cost"), p.get("bound"),
                      p.get("expansions")) for i, p in enumerate(outcome.get("progress", []))])
                if outcome.get("blob") is not None:
                    self.db.execute("INSERT INTO results VALUES (?, ?, ?)",
                                    (run_id, RESULT_KINDS[spec.task], outcome["blob"]))
        except sqlite3.IntegrityError:
            if self.db.execute("SELECT 1 FROM runs WHERE run_key = ?", (run.key,)).fetchone():
                return False  # recorded already (by another invocation)
            raise
        return True


def read_result_document(db: sqlite3.Connection, run_id: int) -> dict[str, Any] | None:
    """The result file of a run, as it was written (None when the run left none)."""
    row = db.execute("SELECT document FROM results WHERE run_id = ?", (run_id,)).fetchone()
    return None if row is None else json.loads(zlib.decompress(row[0]))
