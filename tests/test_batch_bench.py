"""The benchmark scripts through the batch machinery: bench/paper.py's spec run on one
worker and its table read back from the database, the verifier's seconds recorded,
a database made before that column, bench/fly.py's rows from recorded flights."""

from __future__ import annotations

import sqlite3
import sys
from pathlib import Path

import pytest

pytest.importorskip("distributed", reason="dask.distributed is not installed (.[batch])")

import traj4d  # noqa: E402
from traj4d.batch.database import SCHEMA, RunDatabase  # noqa: E402

BENCH = Path(__file__).resolve().parents[1] / "bench"
sys.path.insert(0, str(BENCH))

import fly  # noqa: E402  (bench/)
import paper  # noqa: E402
import through_batch  # noqa: E402


@pytest.fixture(scope="module")
def paper_batch(tmp_path_factory):
    """bench/paper.py's spec of paper-fig10 (its own W = 100, and W = 1), one repetition
    each, run on one worker; the database, the spec and the table's rows."""
    folder = tmp_path_factory.mktemp("paper")
    db = through_batch.database_path(str(folder / "paper.sqlite"), "paper")
    (spec,) = paper.specs(["paper-fig10"], 1, False, folder)
    summary = through_batch.run(spec, db, workers=1)
    records = through_batch.recorded(db, spec, documents=False)
    return db, spec, summary, records, paper.table_rows(["paper-fig10"], records, False)


def test_paper_runs_through_the_batch_and_its_table_is_read_back(paper_batch):
    db, spec, summary, records, rows = paper_batch
    assert (summary.total, summary.recorded, summary.failed) == (2, 2, 0)
    assert (db.parent / "paper.yaml").is_file()  # the spec, beside its database
    assert [(r["name"], r["W"]) for r in rows] == [("paper-fig10", 100.0), ("paper-fig10", 1.0)]
    for row in rows:
        direct = traj4d.plan("paper-fig10", weight=row["W"], refine=False)
        assert row["status"] == "ok" and row["verified"]
        assert row["expansions"] == direct.metrics["expansions"]
        assert row["pushed"] == direct.metrics["successors_pushed"]
        assert row["cost"] == pytest.approx(direct.metrics["coarse"]["cost"], rel=1e-12)
        assert 0 < row["seconds"] and row["speedup"] == pytest.approx(21.824 / row["seconds"])
    # the worker's first run loaded the compiled code: counted there, and only there
    assert sum(r["load_s"] > 0 for r in rows) <= 1


def test_the_same_spec_again_records_nothing_and_reads_the_same_rows(paper_batch):
    db, spec, _, records, _ = paper_batch
    again = through_batch.run(spec, db, workers=1)
    assert (again.skipped, again.recorded) == (2, 0)
    assert through_batch.recorded(db, spec, documents=False) == records


def test_the_verifiers_seconds_are_recorded_as_part_of_the_runs_wall(paper_batch):
    _, _, _, records, _ = paper_batch
    assert all(0 < r["verify_seconds"] < r["wall_seconds"] for r in records)


def test_a_database_made_before_verify_seconds_gets_the_column_when_opened(tmp_path):
    db = tmp_path / "old.sqlite"
    old_schema = SCHEMA.replace("  verify_seconds REAL,\n", "")
    assert old_schema != SCHEMA
    with sqlite3.connect(db) as con:
        con.executescript(old_schema)
    spec = paper.specs(["paper-fig10"], 1, False, tmp_path)[0]
    run = next(spec.runs())
    outcome = {"status": "ok", "verdict": True, "verify_seconds": 0.25, "metrics": {},
               "progress": []}
    with RunDatabase(str(db)) as opened:
        experiment = opened.start_experiment(spec, scheduler=None, workers=1)
        assert opened.record(experiment, spec, run, outcome)
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT verify_seconds FROM runs").fetchall() == [(0.25,)]


def _flight_record(label: str, status: str, cost: float | None, latencies: list[float],
                   verdict: int = 1) -> dict:
    plans = [{"compute_seconds": 0.3}] + [{"compute_seconds": x} for x in latencies]
    return {"scenario": label, "status": status, "message": "", "verdict": verdict,
            "cost": cost, "fallbacks": 0,
            "document": {"scenario": label.removesuffix(".json"), "plans": plans}}


def test_fly_rows_pair_each_world_with_its_omniscient_twin(tmp_path):
    recorded = [_flight_record("w/world-000.json", "arrived", 110.0, [0.2, 0.4]),
                _flight_record("w/world-000-omniscient.json", "arrived", 100.0, []),
                _flight_record("w/world-001.json", "held", None, [0.9]),
                _flight_record("w/world-001-omniscient.json", "arrived", 100.0, [])]
    rows = fly.flight_rows(recorded, tmp_path)
    assert [r["world"] for r in rows] == ["w/world-000", "w/world-001"]
    assert rows[0]["cost_ratio"] == pytest.approx(1.1) and rows[1]["cost_ratio"] is None
    assert rows[0]["latencies"] == [0.2, 0.4] and rows[0]["replans"] == 2  # not the first
    assert rows[1]["status"] == "held" and rows[1]["omniscient"] == "arrived"
    assert all(r["verified"] and r["limit_breaks"] == r["collisions"] == 0 for r in rows)


def test_the_spec_written_beside_the_database_is_the_one_run(paper_batch):
    db, spec, _, _, _ = paper_batch
    again = through_batch.load_spec(db.parent / "paper.yaml")
    assert again.experiment_hash == spec.experiment_hash
    assert [r.key for r in again.runs()] == [r.key for r in spec.runs()]
    assert {(r.settings.weight, r.settings.refine) for r in again.runs()} == {
        (100.0, False), (1.0, False)}


def test_a_paper_run_recorded_as_an_error_is_a_row_not_a_crash():
    run = {"status": "error", "message": "MemoryError at astar.py:1", "verdict": None,
           "search_seconds": None}
    row = paper.row_of("paper-fig10", 1.0, [run], refine=False)
    assert (row["status"], row["seconds"], row["speedup"], row["verified"]) == (
        "error", None, None, False)
    assert "cost" not in row and row["message"].startswith("MemoryError")
