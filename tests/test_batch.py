"""traj4d batch: the spec, the runs on Dask (a local cluster and a separately started
one), the database (every run once, resumable), a worker lost mid-batch, the report."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("distributed", reason="dask.distributed is not installed (.[batch])")

import traj4d  # noqa: E402
from traj4d.batch import BatchSpecError, load_spec  # noqa: E402
from traj4d.batch.database import read_result_document  # noqa: E402
from traj4d.batch.generate import clear_of_ends, generate  # noqa: E402
from traj4d.batch.task import request_for, run_task  # noqa: E402
from traj4d.cli import main  # noqa: E402
from traj4d.scenario import load_scenario  # noqa: E402

SRC = Path(__file__).resolve().parents[1] / "src"
#: what a run is, row for row across databases
ROW = ("SELECT scenario, weight, repetition, status, cost, verdict FROM runs"
       " ORDER BY scenario, weight, repetition")


def _small_spec(folder: Path, repetitions: int = 2) -> Path:
    """3 small scenarios (files, named by a glob) x 2 weights x ``repetitions``, refine off."""
    worlds = folder / "worlds"
    worlds.mkdir(exist_ok=True)
    for i in range(3):
        (worlds / f"w{i}.yaml").write_text(yaml.safe_dump(generate("paper-random", 7, i)))
    spec = folder / f"spec{repetitions}.yaml"
    spec.write_text(yaml.safe_dump({
        "scenarios": ["worlds/*.yaml"],
        "settings": {"weight": [1, 100], "refine": [False], "time_limit": [30]},
        "repetitions": repetitions, "task": "plan"}))
    return spec


def _rows(db: Path, query: str = ROW) -> list[tuple]:
    with sqlite3.connect(db) as con:
        return con.execute(query).fetchall()


@pytest.fixture(scope="module")
def local_batch(tmp_path_factory):
    """The small spec run once on a local cluster of 2 workers."""
    folder = tmp_path_factory.mktemp("local")
    spec = _small_spec(folder)
    db = folder / "runs.sqlite"
    summary = traj4d.batch(spec, db, workers=2)
    return folder, spec, db, summary


def test_every_run_is_recorded_once_with_a_true_verdict(local_batch):
    folder, spec, db, summary = local_batch
    assert (summary.total, summary.recorded, summary.skipped, summary.failed) == (12, 12, 0, 0)
    assert summary.workers == 2
    rows = _rows(db, "SELECT run_key, status, verdict, scenario_sha256, worker, wall_seconds,"
                     " cpu_seconds, peak_memory, coarse_cost, expansions FROM runs")
    assert len(rows) == 12 and len({r[0] for r in rows}) == 12
    assert all(r[1] == "ok" and r[2] == 1 for r in rows)
    assert len({r[3] for r in rows}) == 3  # a SHA-256 per scenario file
    assert len({r[4] for r in rows}) == 2 and all(r[4].startswith("tcp://") for r in rows)
    assert all(r[5] > 0 and r[6] >= 0 and r[7] > 10_000_000 for r in rows)
    assert all(r[8] > 0 and r[9] > 0 for r in rows)  # metrics of the result file as columns
    # the result files themselves, kept whole: their cost is the recorded one
    with sqlite3.connect(db) as con:
        for run_id, cost in con.execute("SELECT id, coarse_cost FROM runs"):
            doc = read_result_document(con, run_id)
            assert doc["status"] == "ok" and doc["metrics"]["coarse"]["cost"] == cost
        (n,) = con.execute("SELECT COUNT(*) FROM experiments").fetchone()
        assert n == 1
        assert con.execute("SELECT COUNT(*) FROM settings").fetchone() == (2,)
    # a repetition plans the same: its cost is the same
    costs = {}
    for scenario, weight, _, _, cost, _ in _rows(db):
        costs.setdefault((scenario, weight), set()).add(cost)
    assert all(len(c) == 1 for c in costs.values())


def test_the_same_spec_again_runs_nothing_and_one_more_repetition_only_the_new(
        local_batch, dask_cluster):
    folder, spec, db, _ = local_batch
    before = _rows(db, "SELECT id, run_key, finished_at FROM runs ORDER BY id")
    again = traj4d.batch(spec, db, workers=2)
    assert (again.recorded, again.skipped) == (0, 12)
    assert _rows(db, "SELECT id, run_key, finished_at FROM runs ORDER BY id") == before

    more = _small_spec(folder, repetitions=3)
    # (on the separately started cluster: a local one would start as the first did)
    summary = traj4d.batch(more, db, scheduler=dask_cluster[0])
    assert (summary.total, summary.skipped, summary.recorded) == (18, 12, 6)
    after = _rows(db, "SELECT id, run_key, finished_at FROM runs ORDER BY id")
    assert after[:12] == before
    assert len({r[1] for r in after}) == 18
    assert {r[0] for r in _rows(db, "SELECT repetition FROM runs WHERE id > 12")} == {2}


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A scheduler and two worker processes started as subprocesses of the test (the
    workers without a nanny, so that killing one loses it); the scheduler allows a task
    one worker loss and gives a worker only the task it runs, as the local cluster does."""
    folder = tmp_path_factory.mktemp("dask")
    file = folder / "scheduler.json"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [
        str(SRC), os.environ.get("PYTHONPATH")])),
        "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1",
        "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0"}
    dask = str(Path(sys.executable).with_name("dask"))
    logs = open(folder / "dask.log", "w")  # noqa: SIM115
    procs = [subprocess.Popen([dask, "scheduler", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(file)], env=env, stdout=logs,
                              stderr=logs)]
    try:
        deadline = time.monotonic() + 60
        while not (file.exists() and file.stat().st_size):
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        for i in range(2):
            procs.append(subprocess.Popen(
                [dask, "worker", "--scheduler-file", str(file), "--nthreads", "1",
                 "--no-nanny", "--no-dashboard", "--name", f"w{i}"],
                env=env, stdout=logs, stderr=logs))
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            names = {w["name"]: a for a, w in client.scheduler_info()["workers"].items()}
        yield address, procs[1:], [names["w0"], names["w1"]]
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
        logs.close()


def test_a_separate_cluster_gives_the_same_results_row_for_row(local_batch, dask_cluster,
                                                                tmp_path):
    folder, spec, local_db, _ = local_batch
    address, _, _ = dask_cluster
    db = tmp_path / "remote.sqlite"
    assert main(["batch", str(spec), "--out", str(db), "--scheduler", address, "--quiet"]) == 0
    local = [r for r in _rows(local_db) if r[2] < 2]  # before the third repetition
    assert _rows(db) == local
    (scheduler,) = _rows(db, "SELECT DISTINCT scheduler FROM experiments")
    assert scheduler == (address,)


def test_in_this_process_gives_the_same_results_row_for_row(local_batch, tmp_path,
                                                            capsys):
    folder, spec, local_db, _ = local_batch
    db = tmp_path / "inline.sqlite"
    assert main(["batch", str(spec), "--out", str(db), "--workers", "0"]) == 0
    assert "in this process" in capsys.readouterr().out
    local = [r for r in _rows(local_db) if r[2] < 2]  # before the third repetition
    assert _rows(db) == local
    assert _rows(db, "SELECT scheduler, workers FROM experiments") == [("in-process", 0)]
    assert main(["batch", str(spec), "--out", str(db), "--workers", "0", "--quiet"]) == 0
    assert len(_rows(db)) == len(local)  # nothing run twice
    assert len(_rows(db, "SELECT id FROM experiments")) == 1  # the rerun found all done


def test_in_this_process_takes_no_scheduler(local_batch, tmp_path, capsys):
    _, spec, _, _ = local_batch
    db = tmp_path / "never.sqlite"
    assert main(["batch", str(spec), "--out", str(db), "--workers", "0",
                 "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "--workers" in err and "--scheduler" in err and "Traceback" not in err
    assert not db.exists()


def test_a_stopped_batch_keeps_what_it_recorded_and_resumes(dask_cluster, tmp_path):
    from traj4d.batch.runner import run_batch

    spec = tmp_path / "stop.yaml"
    spec.write_text(yaml.safe_dump({"scenarios": [{"generator": "fuzz", "seed": 5,
                                                   "count": 8}],
                                    "settings": {"refine": [False], "time_limit": [10]}}))
    db = tmp_path / "stop.sqlite"
    seen = []

    def ctrl_c_after_three(run, outcome) -> None:
        seen.append(run.key)
        if len(seen) == 3:
            raise KeyboardInterrupt

    stopped = run_batch(load_spec(spec), str(db), scheduler=dask_cluster[0], chunk=1,
                        show_progress=False, on_record=ctrl_c_after_three)
    assert stopped.interrupted and stopped.recorded == 3
    assert sorted(r[0] for r in _rows(db, "SELECT run_key FROM runs")) == sorted(seen)
    assert _rows(db, "SELECT interrupted FROM experiments") == [(1,)]
    rest = traj4d.batch(spec, db, scheduler=dask_cluster[0])
    assert (rest.skipped, rest.recorded, rest.interrupted) == (3, 5, False)
    assert len(_rows(db, "SELECT DISTINCT run_key FROM runs")) == 8


def test_a_worker_killed_mid_batch_loses_no_run_and_records_none_twice(dask_cluster,
                                                                        tmp_path):
    address, workers, (killed, survivor) = dask_cluster
    spec = tmp_path / "slow.yaml"
    spec.write_text(yaml.safe_dump({"scenarios": ["paper-fig10"],
                                    "settings": {"weight": [1], "refine": [False]},
                                    "repetitions": 10}))
    db = tmp_path / "slow.sqlite"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [
        str(SRC), os.environ.get("PYTHONPATH")]))}
    batch = subprocess.Popen([sys.executable, "-m", "traj4d", "batch", str(spec), "--out",
                              str(db), "--scheduler", address, "--chunk", "2", "--quiet"],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        recorded = 0
        while recorded < 2:
            assert batch.poll() is None, batch.communicate()
            assert time.monotonic() < deadline, "no run was recorded"
            time.sleep(0.1)
            try:
                recorded = _rows(db, "SELECT COUNT(*) FROM runs")[0][0]
            except sqlite3.Error:
                recorded = 0
        workers[0].send_signal(signal.SIGKILL)
        workers[0].wait(timeout=10)
        out, err = batch.communicate(timeout=120)
    finally:
        if batch.poll() is None:
            batch.kill()
    assert batch.returncode == 0, err
    at_kill = recorded
    rows = _rows(db, "SELECT run_key, repetition, status, verdict, worker FROM runs")
    assert len(rows) == 10 and len({r[0] for r in rows}) == 10
    assert sorted(r[1] for r in rows) == list(range(10))
    assert all(r[2] == "ok" and r[3] == 1 for r in rows)
    assert at_kill < 10  # the kill came mid-batch; the runs after it went to the survivor
    by = [r[4] for r in rows]
    assert set(by) <= {killed, survivor}
    assert by.count(killed) <= at_kill + 1 and by.count(survivor) >= 10 - at_kill - 1


def test_a_failing_run_is_an_outcome_not_an_exception(tmp_path):
    spec = tmp_path / "one.yaml"
    spec.write_text("scenarios: [paper-fig10]\nsettings: {refine: [false]}\n")
    (run,) = load_spec(spec).runs()
    request = request_for(run, "plan") | {"path": None,
                                           "document": {"format": 1, "name": "broken"}}
    outcome = run_task(request)
    assert outcome["status"] == "error" and "ScenarioError" in outcome["message"]
    assert outcome["blob"] is None and outcome["wall_seconds"] >= 0


@pytest.mark.parametrize("spec, field", [
    ({"scenarios": ["paper-fig10"], "settings": {"weight": [1, -3]}}, "settings.weight[1]"),
    ({"scenarios": ["paper-fig10"], "settings": {"speed": [1]}}, "settings.speed"),
    ({"scenarios": ["paper-fig10"], "settings": {"refine": False}}, "settings.refine"),
    ({"settings": {}}, "scenarios"),
    ({"scenarios": [{"generator": "mystery", "count": 2}]}, "scenarios[0].generator"),
    ({"scenarios": [{"generator": "fuzz", "count": 0}]}, "scenarios[0].count"),
    ({"scenarios": ["paper-fig10", "nowhere/*.yaml"]}, "scenarios[1]"),
    ({"scenarios": ["paper-fig10"], "repetitions": 0}, "repetitions"),
    ({"scenarios": ["paper-fig10"], "task": "fly", "settings": {"anytime": [True]}},
     "settings.anytime"),
    ({"scenarios": ["paper-fig10"], "task": "sing"}, "task"),
    ({"scenarios": ["paper-fig10"], "extra": 1}, "extra"),
])
def test_a_bad_spec_exits_2_naming_the_field(tmp_path, capsys, spec, field):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert main(["batch", str(path), "--out", str(tmp_path / "x.sqlite")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"traj4d: {path}: {field}: "), err
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "x.sqlite").exists()


def test_a_bad_scenario_named_by_the_spec_is_bad_input_of_the_spec(tmp_path, capsys):
    (tmp_path / "w.yaml").write_text("format: 1\nname: w\n")
    path = tmp_path / "bad.yaml"
    path.write_text("scenarios: [w.yaml]\n")
    with pytest.raises(BatchSpecError) as caught:
        load_spec(path)
    assert caught.value.field == "scenarios[0]" and "w.yaml" in caught.value.rule


def test_generated_scenarios_are_valid_small_and_reproduced_from_seed_and_index():
    for generator in ("fuzz", "paper-random"):
        docs = [generate(generator, 11, i) for i in range(25)]
        assert docs[3] == generate(generator, 11, 3)
        assert docs[3] != generate(generator, 12, 3)
        for doc in docs:
            assert clear_of_ends(doc)
            s = load_scenario(doc)
            assert s.grid.nx * s.grid.ny * s.grid.nh <= 1200
    assert any(doc["obstacles"] for doc in docs)


def test_the_report_is_one_self_contained_page(local_batch, tmp_path):
    _, _, db, _ = local_batch
    out = tmp_path / "report.html"
    assert main(["report", str(db), "--out", str(out)]) == 0
    page = out.read_text()
    # success, cost, time, and the bounds the W = 1 searches proved
    bounds = _rows(db, "SELECT COUNT(*) FROM progress WHERE bound IS NOT NULL")[0][0]
    assert bounds > 0
    assert page.count('src="data:image/png;base64,') == 4
    assert "weight 1" in page and "weight 100" in page
    assert "http" not in page.replace("http-equiv", "")  # nothing to fetch
    assert main(["report", str(out), "--out", str(tmp_path / "r2.html")]) == 2


def test_a_report_never_writes_over_its_database(local_batch, tmp_path, capsys):
    _, _, db, _ = local_batch
    copy = tmp_path / "runs.sqlite"
    copy.write_bytes(db.read_bytes())
    assert main(["report", str(copy), "--out", str(copy)]) == 2
    assert "--out" in capsys.readouterr().err
    assert copy.read_bytes() == db.read_bytes()  # the runs are all still there


def test_anytime_progress_is_recorded_and_drawn(dask_cluster, tmp_path):
    spec = tmp_path / "anytime.yaml"
    spec.write_text(yaml.safe_dump({"scenarios": ["paper-fig10"],
                                    "settings": {"anytime": [True], "refine": [False],
                                                 "time_limit": [20]}}))
    db = tmp_path / "a.sqlite"
    summary = traj4d.batch(spec, db, scheduler=dask_cluster[0])
    assert summary.recorded == 1 and summary.failed == 0
    steps = _rows(db, "SELECT t, cost, bound FROM progress ORDER BY step")
    assert steps and all(b is None or b >= 1.0 for _, _, b in steps)
    assert [c for _, c, _ in steps] == sorted((c for _, c, _ in steps), reverse=True)
    out = tmp_path / "report.html"
    assert main(["report", str(db), "--out", str(out)]) == 0
    assert out.read_text().count("data:image/png;base64,") == 4


def test_a_run_that_crashes_its_worker_each_time_is_recorded_as_an_error(tmp_path):
    import dask
    from distributed import Client, LocalCluster, WorkerPlugin

    from traj4d.batch.runner import LOCAL_SCHEDULER_CONFIG, run_batch

    class CrashOn(WorkerPlugin):
        """In every worker (restarted ones too): the plan of one scenario ends the process."""

        def setup(self, worker) -> None:
            from traj4d.batch import task

            plain = task._plan

            def crashing(request, memory):
                if request["label"] == "fuzz-5-1":
                    os._exit(70)
                return plain(request, memory)

            task._plan = crashing

    spec = tmp_path / "crash.yaml"
    spec.write_text(yaml.safe_dump({"scenarios": [{"generator": "fuzz", "seed": 5,
                                                   "count": 4}],
                                    "settings": {"refine": [False], "time_limit": [10]}}))
    db = tmp_path / "crash.sqlite"
    with dask.config.set(LOCAL_SCHEDULER_CONFIG):  # as traj4d batch makes its cluster
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=50)
    try:
        with Client(cluster) as client:
            client.register_plugin(CrashOn())
            summary = run_batch(load_spec(spec), str(db), client=client, show_progress=False)
    finally:
        cluster.close()
    assert (summary.recorded, summary.failed) == (4, 1)
    rows = dict((r[0], r[1:]) for r in _rows(db, "SELECT scenario, status, message, verdict"
                                                 " FROM runs"))
    status, message, verdict = rows.pop("fuzz-5-1")
    assert status == "error" and "worker running it was lost" in message and verdict is None
    assert all(r[0] != "error" and r[2] == 1 for r in rows.values())
