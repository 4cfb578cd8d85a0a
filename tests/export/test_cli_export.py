"""``traj4d export``: every format from the command line, and what it refuses (one line,
exit 2 for bad input, exit 1 for nothing to export), writing nothing when it refuses."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import yaml

from traj4d.cli import main
from traj4d.io import read_result, write_result
from traj4d.result import Result
from traj4d.trajectory import Trajectory

from .conftest import variant


@pytest.mark.parametrize("fmt", ["csv", "geojson", "kml", "wpl", "qgc", "f3548"])
def test_every_format_is_written(files, tmp_path, capsys, fmt: str) -> None:
    scenario, result = files
    out = tmp_path / f"flight.{fmt}"
    assert main(["export", str(result), "--scenario", str(scenario), "--format", fmt,
                 "--out", str(out)]) == 0
    assert f"{fmt} written to {out}" in capsys.readouterr().out
    assert out.stat().st_size > 100
    assert not (tmp_path / f"flight.{fmt}.tmp").exists()


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err.strip()


@pytest.mark.parametrize(("fmt", "drop", "field"), [
    ("geojson", "origin", "origin"),
    ("wpl", "origin", "origin"),
    ("qgc", "origin", "origin"),
    ("kml", "origin", "origin"),
    ("kml", "start_time", "start_time"),
    ("f3548", "start_time", "start_time"),
])
def test_a_missing_field_is_exit_2_naming_it(files, tmp_path, capsys, fmt, drop,
                                             field) -> None:
    _, result = files
    scenario = tmp_path / "bare.yaml"
    scenario.write_text(yaml.safe_dump(variant(**{drop: None})), encoding="utf-8")
    out = tmp_path / "out.txt"
    assert main(["export", str(result), "--scenario", str(scenario), "--format", fmt,
                 "--out", str(out)]) == 2
    line = _one_line_error(capsys)
    assert line.startswith(f"traj4d: {scenario}: {field}: is required by --format {fmt}")
    assert not out.exists()


def test_csv_needs_no_geography(files, tmp_path) -> None:
    _, result = files
    scenario = tmp_path / "bare.yaml"
    scenario.write_text(yaml.safe_dump(variant(origin=None, start_time=None)))
    out = tmp_path / "out.csv"
    assert main(["export", str(result), "--scenario", str(scenario), "--format", "csv",
                 "--out", str(out)]) == 0
    assert out.read_text().startswith("t,x,y,h,v\n")


@pytest.mark.parametrize("which", ["result", "scenario"])
def test_out_never_overwrites_an_input(files, capsys, which: str) -> None:
    scenario, result = files
    target = result if which == "result" else scenario
    before = target.read_bytes()
    assert main(["export", str(result), "--scenario", str(scenario), "--format", "csv",
                 "--out", str(target)]) == 2
    assert "--out: is an input" in _one_line_error(capsys)
    assert target.read_bytes() == before


def test_an_unknown_format_is_exit_2(files, tmp_path, capsys) -> None:
    scenario, result = files
    with pytest.raises(SystemExit) as info:
        main(["export", str(result), "--scenario", str(scenario), "--format", "gpx",
              "--out", str(tmp_path / "x.gpx")])
    assert info.value.code == 2
    assert "invalid choice: 'gpx'" in _one_line_error(capsys)


def test_nothing_to_export_is_exit_1(files, tmp_path, capsys) -> None:
    scenario, _ = files
    empty = tmp_path / "none.json"
    write_result(Result("export-flight", "no_path", "nothing found"), empty)
    out = tmp_path / "out.csv"
    assert main(["export", str(empty), "--scenario", str(scenario), "--format", "csv",
                 "--out", str(out)]) == 1
    assert "holds no trajectory to export (status no_path)" in _one_line_error(capsys)
    assert not out.exists()


def test_a_trajectory_through_an_obstacle_is_not_exported(files, tmp_path, capsys) -> None:
    scenario, result = files
    good = read_result(result)
    straight = Trajectory.from_path([[0, 0, 60], [600, 0, 80], [1200, 0, 100]],
                                    [15.0, 15.0, 15.0])  # through the tower
    metrics = json.loads(json.dumps(good.metrics))
    bad = replace(good, refined=Trajectory.empty(), coarse=straight, metrics=metrics)
    path = tmp_path / "bad.result.json"
    write_result(bad, path)
    out = tmp_path / "out.f3548"
    assert main(["export", str(path), "--scenario", str(scenario), "--format", "f3548",
                 "--out", str(out)]) == 1
    line = _one_line_error(capsys)
    assert "fails verification" in line and "not exported" in line
    assert "enters obstacle 'tower'" in line
    assert not out.exists()
    assert np.ptp(good.best.y) > 100  # the planned one went around
