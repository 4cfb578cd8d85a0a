"""The batch report (``traj4d report runs.sqlite --out report.html``), from the database alone.

One self-contained HTML page: the experiments recorded, a table per point of the
settings grid (runs, successes, verdicts, cost and time medians), the success rate,
the cost and wall-time distributions per setting, and the anytime runs' proven bound
against time. The figures (:mod:`traj4d.plotting.batch`) are embedded as base64 PNG,
so the page is one file with nothing to fetch.
"""

from __future__ import annotations

import base64
import html
import io
import os
import sqlite3
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError

#: the statuses a run succeeds with: a plan's ``ok``, a flight's ``arrived``
SUCCESS = ("ok", "arrived")
SETTING_NAMES = ("weight", "time_limit", "anytime", "margin", "refine")


@dataclass
class SettingRuns:
    label: str
    runs: int = 0
    succeeded: int = 0
    verdicts_false: int = 0
    errors: int = 0
    costs: list[float] = field(default_factory=list)
    walls: list[float] = field(default_factory=list)


def open_database(path: str | os.PathLike[str]) -> sqlite3.Connection:
    """The batch database at ``path``, read-only; bad input when it is not one."""
    file = os.fspath(path)
    if not Path(file).is_file():
        raise InputError(file, "", "no such batch database")
    try:
        db = sqlite3.connect(f"file:{Path(file).resolve()}?mode=ro", uri=True)
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    except sqlite3.DatabaseError as exc:
        raise InputError(file, "", f"not a batch database ({exc})") from None
    if not {"runs", "settings", "experiments", "progress"} <= tables:
        raise InputError(file, "", "not a batch database (no runs, settings, experiments"
                                   " and progress tables)")
    return db


def _label(values: dict[str, Any], varying: list[str]) -> str:
    def show(name: str, v: Any) -> str:
        if name in ("anytime", "refine"):
            return f"{name} {'on' if v else 'off'}"
        if v is None:
            return f"{name} (scenario's)"
        return f"{name} {v:g}"

    return ", ".join(show(n, values[n]) for n in varying) or "one setting"


def summarize(db: sqlite3.Connection) -> tuple[list[SettingRuns], list[tuple], list[dict]]:
    """Per setting (in the order of the settings table): its runs' numbers; the anytime
    series (label, times, bounds); the experiments."""
    settings = [dict(zip(("id", *SETTING_NAMES), row, strict=True)) for row in db.execute(
        f"SELECT id, {', '.join(SETTING_NAMES)} FROM settings ORDER BY id")]
    varying = [n for n in SETTING_NAMES if len({repr(s[n]) for s in settings}) > 1]
    by_id = {s["id"]: SettingRuns(_label(s, varying)) for s in settings}
    for sid, status, verdict, cost, wall in db.execute(
            "SELECT setting_id, status, verdict, cost, wall_seconds FROM runs ORDER BY id"):
        s = by_id[sid]
        s.runs += 1
        s.succeeded += status in SUCCESS and verdict != 0
        s.verdicts_false += verdict == 0
        s.errors += status == "error"
        if cost is not None:
            s.costs.append(cost)
        if wall is not None:
            s.walls.append(wall)
    points: dict[int, tuple[str, list[float], list[float]]] = {}
    for run_id, sid, t, bound in db.execute(
            "SELECT p.run_id, r.setting_id, p.t, p.bound FROM progress p JOIN runs r"
            " ON r.id = p.run_id WHERE p.bound IS NOT NULL ORDER BY p.run_id, p.step"):
        label, ts, bounds = points.setdefault(run_id, (by_id[sid].label, [], []))
        ts.append(t)
        bounds.append(bound)
    columns = ("id", "spec_file", "task", "traj4d_version", "host", "workers", "scheduler",
               "start_time", "end_time", "interrupted")
    experiments = [dict(zip(columns, row, strict=True)) for row in db.execute(
        f"SELECT {', '.join(columns)} FROM experiments ORDER BY id")]
    return [s for s in by_id.values() if s.runs], list(points.values()), experiments


def _png(fig) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.4g}" if values else "—"


def report_html(path: str | os.PathLike[str]) -> str:
    """The report page of the batch database at ``path``."""
    from ..plotting.batch import bound_figure, distribution_figure, success_figure

    db = open_database(path)
    try:
        settings, series, experiments = summarize(db)
        statuses = db.execute("SELECT status, COUNT(*) FROM runs GROUP BY status"
                              " ORDER BY status").fetchall()
    finally:
        db.close()
    e = html.escape
    parts = [f"<h1>Batch report: {e(os.path.basename(os.fspath(path)))}</h1>"]
    total = sum(s.runs for s in settings)
    parts.append(f"<p>{total} runs recorded; by status: "
                 + ", ".join(f"{e(st)} {n}" for st, n in statuses) + ".</p>")
    rows = "".join(
        f"<tr><td>{x['id']}</td><td>{e(str(x['spec_file']))}</td><td>{e(x['task'])}</td>"
        f"<td>{e(x['host'])}</td><td>{x['workers']}</td><td>{e(str(x['scheduler'] or 'local'))}"
        f"</td><td>{e(x['start_time'])}</td><td>{e(str(x['end_time'] or ''))}</td>"
        f"<td>{'yes' if x['interrupted'] else ''}</td></tr>" for x in experiments)
    parts.append("<h2>Experiments</h2><table><tr><th>#</th><th>spec</th><th>task</th>"
                 "<th>host</th><th>workers</th><th>scheduler</th><th>started</th><th>ended</th>"
                 f"<th>interrupted</th></tr>{rows}</table>")
    rows = "".join(
        f"<tr><td>{e(s.label)}</td><td>{s.runs}</td><td>{s.succeeded}"
        f" ({100 * s.succeeded / s.runs:.0f}%)</td><td>{s.errors}</td>"
        f"<td>{s.verdicts_false}</td><td>{_median(s.costs)}</td><td>{_median(s.walls)}</td>"
        "</tr>" for s in settings)
    parts.append("<h2>Per setting</h2><table><tr><th>setting</th><th>runs</th>"
                 "<th>succeeded</th><th>errors</th><th>verdict false</th>"
                 f"<th>median cost</th><th>median wall s</th></tr>{rows}</table>")
    if settings:
        labels = [s.label for s in settings]
        figures = [
            success_figure(labels, [s.succeeded / s.runs for s in settings],
                           [s.runs for s in settings]),
            distribution_figure(labels, [s.costs for s in settings], xlabel="cost (eq. 1)",
                                title="Cost per setting"),
            distribution_figure(labels, [s.walls for s in settings],
                                xlabel="wall seconds per run", title="Time per setting",
                                log=True),
        ]
        parts.append("<h2>Figures</h2>")
        parts += [f'<img alt="figure" src="data:image/png;base64,{_png(f)}">' for f in figures]
    parts.append("<h2>Anytime</h2>")
    if series:
        parts.append(f'<img alt="bound against time" src="data:image/png;base64,'
                     f'{_png(bound_figure(series))}">')
    else:
        parts.append("<p>No run recorded a proven bound over time.</p>")
    style = ("body{font-family:sans-serif;max-width:60em;margin:2em auto}"
             "table{border-collapse:collapse;margin:1em 0}"
             "td,th{border:1px solid #ccc;padding:.2em .5em;font-size:90%}"
             "img{display:block;margin:1em 0;max-width:100%}")
    return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>traj4d batch report"
            f"</title><style>{style}</style></head><body>\n" + "\n".join(parts)
            + "\n</body></html>\n")


def write_report(path: str | os.PathLike[str], out: str | os.PathLike[str]) -> int:
    """Write the report of the database ``path`` to ``out`` (an ``.html`` page, never
    the database); the runs it covers."""
    from ..writing import replace_text

    if Path(out).suffix.lower() not in (".html", ".htm"):
        raise InputError(os.fspath(out), "--out", "must be an .html file (a page, never"
                                                   " an input)")
    page = report_html(path)
    replace_text(out, page)
    db = open_database(path)
    try:
        (count,) = db.execute("SELECT COUNT(*) FROM runs").fetchone()
    finally:
        db.close()
    return int(count)

