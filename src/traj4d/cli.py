"""The command line: ``traj4d plan | verify | simulate | plot | export | view | scenarios |
info | schema``.

Exit codes: 0 ok (or refine_failed: the coarse path is valid), 1 no trajectory
(no_path, timeout) or an invalid result, 2 bad input, 3 an internal error (a
bug). Errors are one line on stderr, never a traceback. Heavy modules are imported inside the
commands so that ``traj4d --help`` and bad-input answers stay fast.
"""

from __future__ import annotations

import argparse
import dataclasses
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from .errors import ArgumentError, InputError, Traj4dError
from .options import (
    check_max_expansions,
    check_max_memory,
    check_time_limit,
    check_weight,
)
from .version import __version__

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message} (see --help)\n")


def _checked(kind, check):
    """An argparse type: text read as ``kind``, then held to the Python API's own
    rule (``options.check_*``), so both refuse the same values with the same words."""

    def convert(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None
        try:
            return check(value)
        except ArgumentError as exc:
            raise argparse.ArgumentTypeError(exc.rule) from None

    convert.__name__ = kind.__name__
    return convert


def _memory_budget(text: str):
    """``--max-memory``: ``auto`` (the default budget) or a size for ``check_max_memory``."""
    if text == "auto":
        return "auto"
    return _checked(str, check_max_memory)(text)


def _int_at_least(least: int) -> Callable[[str], int]:
    """An argparse type: an integer ``>= least``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid integer: {text!r}") from None
        if value < least:
            raise argparse.ArgumentTypeError(f"must be an integer >= {least} (got {value})")
        return value
    return parse


_count, _positive_int = _int_at_least(0), _int_at_least(1)


def _one_line(message: str) -> str:
    """The promised single line, even when a library message spans several."""
    return " ".join(part.strip() for part in str(message).splitlines() if part.strip())


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="traj4d", description="4-D trajectory planning amid obstacles and conflicts")
    p.add_argument("--version", action="version", version=f"traj4d {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("plan", help="plan, verify and write a trajectory")
    s.add_argument("scenario", help="scenario file (YAML/JSON) or built-in name")
    s.add_argument("--out", help="result JSON path (default: NAME.result.json; '-' for stdout)")
    s.add_argument("--weight", type=_checked(float, check_weight),
                   help="A* weight W, finite and > 0 (overrides the scenario)")
    s.add_argument("--time-limit", type=_checked(float, check_time_limit), default=60.0,
                   help="seconds for the whole plan (default 60): the search may use all of"
                        " it, the refinement gets what the search left; 'inf' for none")
    s.add_argument("--max-expansions", type=_checked(int, check_max_expansions),
                   help="search expansion limit (1 to 2**62)")
    s.add_argument("--max-memory", type=_memory_budget, default="auto",
                   help="memory budget, e.g. 4G or 512M (default: half of this machine's"
                        " memory; 'inf' for none): a plan that would pass it stops with"
                        " status timeout")
    s.add_argument("--no-refine", action="store_true", help="skip the smoothing stage")
    s.add_argument("--anytime", action="store_true",
                   help="search with decreasing weights until the path is proven optimal over"
                        " the grid or the time limit: a path at once, better ones after, each"
                        " with a proven bound; a stop (limit, Ctrl-C, SIGTERM) keeps the best"
                        " (default on for W = 1 on a grid of at least"
                        f" {ANYTIME_MIN_POINTS:,} points, without the last proof pass)")
    s.add_argument("--log-progress", action="store_true",
                   help="progress as plain lines (one per better path or bound, and every"
                        " few seconds) instead of the live line on a terminal")
    s.add_argument("-v", "--verbose", action="store_true",
                   help="progress lines even when stderr is not a terminal")
    s.add_argument("--quiet", action="store_true", help="no summary")

    s = sub.add_parser("fleet", help="plan a fleet: every vehicle around the others, with"
                                     " separation (docs/fleet-format.md)")
    s.add_argument("fleet", help="fleet file (YAML/JSON)")
    s.add_argument("--out", help="fleet result JSON path (default: NAME.fleet.json)")
    s.add_argument("--vehicle-time-limit", type=_checked(float, check_time_limit), default=10.0,
                   help="seconds for each vehicle's plan (default 10): a path at once (W = 100),"
                        " improved by the world's weight within it")
    s.add_argument("--weight", type=_checked(float, check_weight),
                   help="A* weight W for every vehicle (overrides the world's)")
    s.add_argument("--no-refine", action="store_true", help="skip the smoothing stage")
    s.add_argument("--quiet", action="store_true", help="no summary")

    s = sub.add_parser("fly", help="fly a mission: sense, replan and splice as the world is"
                                   " learned in flight (the scenario's known, forecast,"
                                   " reveal_at and sensing)")
    s.add_argument("scenario", help="scenario file (YAML/JSON) or built-in name")
    s.add_argument("--out", help="flight JSON path (default: NAME.flight.json)")
    s.add_argument("--time-limit", type=_checked(float, check_time_limit), default=60.0,
                   help="seconds for the plan before take-off (default 60; each plan in"
                        " flight has the scenario's sensing latency)")
    s.add_argument("--no-refine", action="store_true", help="fly coarse plans")
    s.add_argument("--quiet", action="store_true", help="no event lines, no summary")

    s = sub.add_parser("batch", help="run a planner many times on Dask: a spec's scenarios"
                                     " x settings x repetitions, every run recorded in"
                                     " SQLite (docs/batch-format.md)")
    s.add_argument("spec", help="batch spec (YAML)")
    s.add_argument("--out", required=True, help="SQLite database (created when new; the"
                                                " runs it holds are not run again)")
    s.add_argument("--workers", type=_count,
                   help="worker processes of the local cluster (default: one per core);"
                        " 0: every run in this process, no Dask (for timing or debugging)")
    s.add_argument("--scheduler", help="tcp://HOST:PORT of an existing Dask scheduler"
                                       " (instead of a local cluster)")
    s.add_argument("--chunk", type=_positive_int,
                   help="runs submitted at a time (default: twice the workers)")
    s.add_argument("--memory-limit", default="auto",
                   help="each local worker's memory limit, e.g. 2GB (default: Dask's"
                        " 'auto', the machine's memory shared among the workers)")
    s.add_argument("--quiet", action="store_true", help="no progress bar, no summary")

    s = sub.add_parser("report", help="an HTML page of a batch database: success, cost and"
                                      " time per setting, anytime bounds")
    s.add_argument("database", help="SQLite database written by traj4d batch")
    s.add_argument("--out", required=True, help="HTML file to write")

    s = sub.add_parser("verify", help="check a result file against a scenario (or a fleet"
                                      " result against its fleet file, a flight against"
                                      " the scenario's truth)")
    s.add_argument("scenario")
    s.add_argument("result", help="result, fleet result or flight JSON, or a flown track"
                                  " (.csv: t,x,y,h,v), checked against every obstacle")
    s.add_argument("--plan", help="a flown track's plan (result JSON): its cross-track,"
                                  " vertical and time errors against it")

    s = sub.add_parser("simulate", help="fly a result's trajectory in BlueSky (headless) and"
                                        " record the flown track")
    s.add_argument("result", help="result JSON file")
    s.add_argument("--scenario", required=True, help="the scenario it was planned for (with"
                                                     " an origin and a start_time)")
    s.add_argument("--out", required=True, help="the flown track (CSV: t,x,y,h,v,lat,lon,alt)")
    s.add_argument("--scenario-out", help="also write the BlueSky scenario (.scn) flown")
    s.add_argument("--aircraft", help="BlueSky aircraft type (default: the lightest OpenAP"
                                      " rotorcraft whose envelope covers the plan)")
    s.add_argument("--dt", type=float, default=0.5,
                   help="seconds of simulated time between recorded samples (default 0.5)")

    s = sub.add_parser("plot", help="draw a result (3-D, top view, altitude and speed)")
    s.add_argument("result")
    s.add_argument("--scenario", help="scenario file or built-in name, for the obstacles")
    s.add_argument("--out", help="figure path (.png, .pdf, .svg); --out or --show or both")
    s.add_argument("--show", action="store_true",
                   help="open the figure in a window (needs a display)")

    s = sub.add_parser("view", help="write an interactive 4-D view (one HTML page: 3-D scene,"
                                    " time slider) of a result, a flight or a fleet result")
    s.add_argument("result", help="result, flight or fleet result JSON file")
    s.add_argument("--scenario", help="scenario file or built-in name (the fleet file for a"
                                      " fleet result), for the obstacles")
    s.add_argument("--out", required=True, help="HTML page to write (never an input)")
    s.add_argument("--frames", type=_int_at_least(2), default=None,
                   help="instants on the time slider (default 121, at least 2)")
    s.add_argument("--open", action="store_true", help="open the page in the web browser")

    s = sub.add_parser("export", help="write a result's trajectory for other programs")
    s.add_argument("result", help="result JSON file")
    s.add_argument("--scenario", required=True, help="the scenario it was planned for")
    s.add_argument("--format", required=True, choices=_EXPORT_FORMATS,
                   help="csv, geojson, kml, wpl (MAVLink mission), qgc (QGroundControl"
                        " plan) or f3548 (operational intent); all but csv need the"
                        " scenario's origin, kml and f3548 its start_time too")
    s.add_argument("--out", required=True, help="file to write (never an input)")
    s.add_argument("--tolerance", "--simplify", dest="simplify", type=float, metavar="METRES",
                   help="wpl, qgc, kml, geojson, bluesky: drop the points a reader can do"
                        " without, keeping its straight lines (linear in time) within METRES"
                        " of the flight at every instant (default: every point; bluesky:"
                        " waypoints within 1 m)")
    s.add_argument("--aircraft", metavar="TYPE",
                   help="bluesky: the aircraft type that flies it (default: the lightest"
                        " OpenAP rotorcraft whose envelope covers the plan)")
    s.add_argument("--with-obstacles", action="store_true",
                   help="geojson, kml: add the obstacles' footprints, named, with their"
                        " floors and ceilings")

    sub.add_parser("scenarios", help="list the built-in scenarios")

    s = sub.add_parser("info", help="validate a scenario and summarize it")
    s.add_argument("scenario")

    s = sub.add_parser("schema", help="print the JSON Schema of scenario files (for editors)")
    s.add_argument("--out", help="write it to this file (only replaces an older schema file)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _COMMANDS[args.command](args)
    except InputError as exc:
        print(f"traj4d: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Traj4dError as exc:
        print(f"traj4d: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("traj4d: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"traj4d: {exc.strerror or exc}: {exc.filename or ''}".rstrip(), file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print("traj4d: the input needs more memory than this machine has", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # a bug: one line saying so, never a traceback
        print(f"traj4d: internal error (a bug in traj4d, please report it):"
              f" {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return EXIT_INTERNAL


def _cmd_plan(args) -> int:
    from .api import Planner, stop_condition
    from .io import result_to_json, write_result
    from .progress import progress_reporter
    from .scenario import load_scenario

    if args.anytime and args.weight is not None:
        raise ArgumentError("--weight", "an anytime search chooses its own weights: give"
                                        " --weight or --anytime, not both")
    scenario = load_scenario(args.scenario)
    out = args.out or f"{scenario.name}.result.json"
    if out != "-":
        _refuse_input_as_output(out, scenario)
    planner = Planner(scenario)
    anytime, prove = bool(args.anytime), True
    if not anytime and _anytime_by_default(planner, args.weight):
        anytime, prove = True, False
    stopped = _Interrupt()
    # the flags are the parts of the plan's one stop condition, and a signal its cancel
    stop = stop_condition(time_limit=args.time_limit, max_expansions=args.max_expansions,
                          max_memory=args.max_memory, cancel=stopped.is_set)
    progress = progress_reporter(log=args.log_progress, verbose=args.verbose)
    with stopped:
        try:
            result = planner.solve(refine=not args.no_refine,
                                   weight=None if anytime else args.weight, stop=stop,
                                   progress=progress, anytime=anytime, prove=prove)
        finally:
            if progress is not None:
                progress(None)
    if stopped.signal_name:
        result = dataclasses.replace(result, message=result.message.replace(
            "stopped: cancelled by the caller", f"interrupted ({stopped.signal_name})"))
    if out == "-":
        import json

        json.dump(result_to_json(result), sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        write_result(result, out)
    if not args.quiet:
        print(summarize(result, out, units=scenario.units),
              file=sys.stderr if out == "-" else sys.stdout)
    if result.status == "error":
        if args.quiet:  # the one line a bug always gets
            print(f"traj4d: {_one_line(result.message)}", file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_OK if result.status in ("ok", "refine_failed") else EXIT_FAILED


#: a W = 1 plan on a grid of this many spatial points or more runs anytime by default: on
#: smaller grids the W = 1 search ends within seconds on every scenario measured (the paper's
#: 29,791 points: 0.1-0.5 s), on larger ones it may not (docs/architecture.md, "Anytime search")
ANYTIME_MIN_POINTS = 100_000


def _anytime_by_default(planner, weight: float | None) -> bool:
    """Whether a plan with no ``--anytime`` flag runs anytime: at W = 1 (the scenario's,
    or ``--weight 1``, with no dynamic weighting) on a large grid."""
    s = planner.scenario
    w = weight if weight is not None else s.search.weight
    if w != 1.0 or (weight is None and s.search.dynamic_weight is not None):
        return False
    return planner.grid_points() >= ANYTIME_MIN_POINTS


class _Interrupt:
    """SIGINT and SIGTERM, while a plan runs, ask it to stop (its cancel) and keep what it
    found; a second one stops at once."""

    def __init__(self) -> None:
        self._event = threading.Event()
        self.signal_name = ""
        self._old: dict[int, Any] = {}

    def is_set(self) -> bool:
        return self._event.is_set()

    def _handle(self, signum, frame) -> None:
        if self._event.is_set():
            raise KeyboardInterrupt
        self.signal_name = signal.Signals(signum).name
        self._event.set()

    def __enter__(self) -> _Interrupt:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _refuse_input_as_output(out: str, scenario, *others: str) -> None:
    """Bad input: ``out`` names a file the scenario was read from (the scenario
    itself, a mesh) or another input (``others``), which writing would destroy."""
    from pathlib import Path

    target = Path(out)
    inputs = [Path(scenario.source)] if scenario.source else []
    inputs += [Path(f) for f in (*scenario.input_files, *others)]
    for path in inputs:
        try:
            same = target.exists() and path.exists() and target.samefile(path)
        except OSError:
            same = False
        if same or target.resolve() == path.resolve():
            raise InputError(out, "--out", f"is an input of the plan ({path}): it would be"
                                           " overwritten; choose another file")

def summarize(result, out: str | None = None, units: str | None = None) -> str:
    """One paragraph: status, flight time, distance, cost, expansions, seconds.

    Lengths are in ``units`` (``ft`` or ``m``), by default the result's own
    (``result.provenance``); a result that does not say gets bare numbers."""
    m = result.metrics
    if units is None:
        units = result.provenance.get("units")
    length = f" {units}" if units else ""
    parts = [f"{result.scenario}: {result.status}."]
    if result.message:
        parts.append(result.message.rstrip(".") + ".")
    if not result.coarse.is_empty:
        c = m["coarse"]
        parts.append(
            f"Coarse path: {len(result.coarse)} points, flight {c['time']:.1f} s over"
            f" {c['distance']:.1f}{length}, cost {c['cost']:.1f}."
        )
    if not result.refined.is_empty:
        r = m["refined"]
        parts.append(
            f"Refined: flight {r['time']:.1f} s over {r['distance']:.1f}{length},"
            f" cost {r['cost']:.1f} ({m.get('refine_seconds', 0.0):.2f} s)."
        )
    best = m.get("refined" if not result.refined.is_empty else "coarse", {})
    if best.get("clearance") is not None:
        parts.append(
            f"Closest approach: {best['clearance']:.1f}{length} from"
            f" {best['clearance_obstacle']!r} at t {best['clearance_time']:.1f} s."
        )
    bound = m.get("bound")
    proven = ""
    if bound is not None:
        from .progress import format_bound

        proven = (", proven optimal over the grid" if bound <= 1.0
                  else f", proven bound {format_bound(bound, epsilon='')}")
    parts.append(
        f"Search: {m.get('expansions', 0)} expansions, {m.get('search_seconds', 0.0):.3f} s"
        f"{proven}."
    )
    if m.get("compile_seconds", 0.0) >= 1.0:
        parts.append(f"Compiling the search code first took {m['compile_seconds']:.1f} s"
                     " (once per machine: it is cached for later runs).")
    if out and out != "-":
        parts.append(f"Written to {out}.")
    return " ".join(parts)


def _cmd_fleet(args) -> int:
    from .fleet import load_fleet, plan_fleet, write_fleet

    fleet = load_fleet(args.fleet)
    out = args.out or f"{fleet.name}.fleet.json"
    _refuse_input_as_output(out, fleet.world, *fleet.input_files)

    def said(name: str, result) -> None:
        if not args.quiet:
            print(f"  {name}: {result.status.value}"
                  + (f" ({_one_line(result.message)})" if result.status != "ok" else ""),
                  file=sys.stderr)

    result = plan_fleet(fleet, refine=not args.no_refine,
                        vehicle_time_limit=args.vehicle_time_limit, weight=args.weight,
                        progress=said)
    doc = write_fleet(result, out)
    if not args.quiet:
        pairs = doc["pairs"]
        least = min((p["ratio"] for p in pairs), default=None)
        print(f"{fleet.name}: {doc['status']}. {len(result.planned)} of"
              f" {len(fleet.vehicles)} vehicles planned in {result.seconds:.1f} s"
              f" ({result.rounds} round{'s' if result.rounds > 1 else ''});"
              f" {len(pairs)} pairs in the air together"
              + (f", the closest at {least:.3f} of the separation" if least is not None
                 else "") + f". Written to {out}.")
    if doc["status"] == "error":
        return EXIT_INTERNAL
    return EXIT_OK if doc["status"] == "ok" else EXIT_FAILED


def _cmd_fly(args) -> int:
    from .flight import fly, write_flight
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    out = args.out or f"{scenario.name}.flight.json"
    _refuse_input_as_output(out, scenario)
    stopped = _Interrupt()

    def said(what: dict) -> None:
        if not args.quiet:
            print(f"  {_one_line(what['message'])}", file=sys.stderr)

    limit = None if args.time_limit == float("inf") else args.time_limit
    with stopped:
        flight = fly(scenario, refine=not args.no_refine, time_limit=limit, progress=said,
                     cancel=stopped.is_set)
    write_flight(flight, out)
    if not args.quiet:
        print(summarize_flight(flight, out, units=scenario.units))
    if flight.status == "error":
        if args.quiet:
            print(f"traj4d: {_one_line(flight.message)}", file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_OK if flight.status == "arrived" else EXIT_FAILED


def summarize_flight(flight, out: str | None = None, units: str | None = None) -> str:
    """One paragraph: status, the flown flight, the plans, the replanning latency
    (lengths in ``units``, the scenario's, when given)."""
    m = flight.metrics
    length = f" {units}" if units else ""
    parts = [f"{flight.scenario}: {flight.status}."]
    if flight.message:
        parts.append(flight.message.rstrip(".") + ".")
    parts.append(f"Flown: {m['time']:.1f} s over {m['distance']:.1f}{length},"
                 f" cost {m['cost']:.1f}.")
    if m.get("clearance") is not None:
        parts.append(f"Closest approach: {m['clearance']:.1f}{length} from"
                     f" {m['clearance_obstacle']!r} at t {m['clearance_time']:.1f} s.")
    lat = m.get("replan_latency", {})
    learned = len(flight.events)
    parts.append(f"{learned} obstacle{'s' if learned != 1 else ''} learned in flight,"
                 f" {lat.get('replans', 0)} replans"
                 + (f" (latency median {lat['p50']:.2f} s, max {lat['max']:.2f} s)"
                    if lat.get("replans") else "")
                 + f", {m.get('fallbacks', 0)} fallbacks.")
    if lat.get("late"):
        parts.append(f"{lat['late']} of the plans spliced in took longer than their"
                     " latency here, and are flown as if ready in time.")
    if out:
        parts.append(f"Written to {out}.")
    return " ".join(parts)


def _verify_flight(args) -> int:
    from .flight import read_flight, verify_flight
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    flight = read_flight(args.result)
    check = verify_flight(scenario, flight)
    if not check.ok:
        print("\n".join(v.message for v in check.violations))
        return EXIT_FAILED
    print(f"{args.result}: valid ({flight.status.value}: {len(flight.pieces)} pieces,"
          f" {len(flight.plans)} plans)")
    return EXIT_OK


def _document_kind(path: str) -> str:
    """``fleet``, ``flight`` or ``result``: what a JSON file holds (``result`` when it
    cannot be read: the result reader then says why)."""
    import json

    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError):
        return "result"
    from .fleet.record import is_fleet_document
    from .flight.record import is_flight_document

    if is_fleet_document(doc):
        return "fleet"
    return "flight" if is_flight_document(doc) else "result"


def _verify_fleet(args) -> int:
    from .fleet import load_fleet, read_fleet_result, verify_fleet

    fleet = load_fleet(args.scenario)
    record = read_fleet_result(args.result)
    problems = verify_fleet(fleet, record)
    if problems:
        print("\n".join(problems))
        return EXIT_FAILED
    print(f"{args.result}: valid ({record.status.value}, {len(record.results)} vehicles)")
    return EXIT_OK


def _cmd_verify(args) -> int:
    from .io import read_result
    from .scenario import load_scenario
    from .verification import check_metrics, verify

    if args.result.lower().endswith(".csv"):
        return _verify_track(args)
    if args.plan is not None:
        raise ArgumentError("--plan", "is for a flown track (a .csv result)")
    kind = _document_kind(args.result)
    if kind == "fleet":
        return _verify_fleet(args)
    if kind == "flight":
        return _verify_flight(args)
    scenario = load_scenario(args.scenario)
    result = read_result(args.result)
    lines: list[str] = []
    if result.coarse.is_empty and result.refined.is_empty:
        print(f"{args.result}: no trajectory to verify (status {result.status})")
        return EXIT_FAILED
    for kind, traj in (("coarse", result.coarse), ("refined", result.refined)):
        if traj.is_empty:
            continue
        lines += [f"{kind}: {v.message}" for v in verify(scenario, traj, kind=kind).violations]
    lines += [f"metrics: {v.message}" for v in check_metrics(result, scenario)]
    if lines:
        print("\n".join(lines))
        return EXIT_FAILED
    print(f"{args.result}: valid ({result.status})")
    return EXIT_OK


#: a flown track's breaches listed by ``traj4d verify`` (the rest are counted)
TRACK_BREACHES_SHOWN = 5


def _verify_track(args) -> int:
    """A flown track (CSV) against every obstacle, and against its plan with ``--plan``:
    a table of the numbers; exit 0 when it keeps every margin."""
    from .scenario import load_scenario
    from .tracks import check_track, compare_with_plan, read_track

    scenario = load_scenario(args.scenario)
    track = read_track(args.result)
    check = check_track(scenario, track)
    u = scenario.units
    rows = [("samples", f"{len(track)} over {track.t[-1] - track.t[0]:.1f} s")]
    if check.clearance is None:
        rows.append(("clearance", "no obstacles"))
    else:
        rows.append(("clearance", f"{check.clearance:.2f} {u} from"
                                  f" {check.clearance_obstacle!r} at t"
                                  f" {check.clearance_time:.1f} s"))
    if args.plan is not None:
        from .io import read_result

        plan = read_result(args.plan).best
        if len(plan) < 2:
            raise InputError(args.plan, "trajectory", "the plan needs at least two samples")
        d = compare_with_plan(track, plan)
        rows += [("cross-track max", f"{d.cross_track:.2f} {u}"),
                 ("vertical max", f"{d.vertical:+.2f} {u}"),
                 ("along-track lag max", f"{d.lag:+.2f} {u} ({d.time_lag:+.2f} s)"),
                 ("arrival error", f"{d.arrival:+.2f} s (flown {track.t[-1]:.2f} s,"
                                   f" planned {plan.t[-1]:.2f} s)")]
    rows.append(("obstacles", "every margin kept" if check.ok
                 else f"{len(check.collisions)} breaches"))
    width = max(len(name) for name, _ in rows)
    print(f"{args.result}: flown track against {scenario.name}")
    print("\n".join(f"  {name:<{width}}  {value}" for name, value in rows))
    if not check.ok:
        shown = check.collisions[:TRACK_BREACHES_SHOWN]
        more = len(check.collisions) - len(shown)
        print("\n".join(shown) + (f"\n... and {more} more" if more else ""))
        return EXIT_FAILED
    return EXIT_OK


def _cmd_simulate(args) -> int:
    from .io import read_result
    from .scenario import load_scenario
    from .simulate import SimulationRefused, fly_in_bluesky, write_track

    scenario = load_scenario(args.scenario)
    _refuse_input_as_output(args.out, scenario, args.result)
    if args.scenario_out is not None:
        _refuse_input_as_output(args.scenario_out, scenario, args.result, args.out)
    result = read_result(args.result)
    try:
        track = fly_in_bluesky(result, scenario, aircraft=args.aircraft, dt=args.dt,
                               scenario_out=args.scenario_out)
    except SimulationRefused as exc:  # BlueSky missing, an aircraft type it has no model of
        print(f"traj4d: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    write_track(track, scenario, args.out)
    end = "passed its last waypoint" if track.arrived else "did not reach its last waypoint"
    print(f"Flown in BlueSky as {track.aircraft}: {end} at t {track.t[-1]:.2f} s (planned"
          f" {result.best.t[-1]:.2f} s); {len(track)} samples written to {args.out}.")
    return EXIT_OK if track.arrived else EXIT_FAILED


def _cmd_plot(args) -> int:
    from pathlib import Path

    if args.out is None and not args.show:
        raise ArgumentError("plot", "needs --out FILE, --show, or both")
    if args.out is not None:
        suffix = Path(args.out).suffix.lstrip(".").lower()
        if suffix not in _FIGURE_FORMATS:
            raise InputError(
                args.out, "--out", f"unsupported figure format (use {', '.join(_FIGURE_FORMATS)})"
            )
    if args.show and args.out is None:
        from .plotting.screen import no_display

        problem = no_display()
        if problem is not None:  # said before anything is read or drawn
            raise ArgumentError("--show", f"cannot open a window: {problem} (write the figure"
                                          " with --out instead)")
    from .io import read_result
    from .plotting import plot_result
    from .scenario import load_scenario

    kind = _document_kind(args.result)
    if kind == "fleet":
        return _plot_fleet(args)
    if kind == "flight":
        return _plot_flight(args)
    result = read_result(args.result)
    scenario = load_scenario(args.scenario) if args.scenario else None
    fig = plot_result(result, scenario)
    return _saved(fig, args)


def _saved(fig, args) -> int:
    """Write the figure to ``--out`` when given, then show it in a window for ``--show``
    (a window that cannot be opened: exit 2 without ``--out``, a warning with it)."""
    from .plotting import show_in_window

    if args.out is not None:
        fig.savefig(args.out, dpi=110, bbox_inches="tight")
        print(f"Figure written to {args.out}.")
    if not args.show:
        return EXIT_OK
    problem = show_in_window(fig)
    if problem is None:
        return EXIT_OK
    if args.out is None:
        raise ArgumentError("--show", f"cannot open a window: {problem} (write the figure"
                                      " with --out instead)")
    print(f"traj4d: warning: --show: cannot open a window: {problem}; the figure is only"
          f" written to {args.out}", file=sys.stderr)
    return EXIT_OK


def _plot_fleet(args) -> int:
    from .fleet import load_fleet, read_fleet_result
    from .plotting import plot_fleet

    record = read_fleet_result(args.result)
    world = load_fleet(args.scenario).world if args.scenario else None
    fig = plot_fleet(record.results, world, pairs=record.pairs,
                     separation=(record.lateral, record.vertical),
                     title=f"{record.fleet} ({record.status.value})")
    return _saved(fig, args)


def _plot_flight(args) -> int:
    from .flight import read_flight
    from .plotting import plot_flight
    from .scenario import load_scenario

    flight = read_flight(args.result)
    scenario = load_scenario(args.scenario) if args.scenario else None
    fig = plot_flight(flight, scenario)
    return _saved(fig, args)


def _cmd_view(args) -> int:
    from pathlib import Path

    from .viewer import DEFAULT_FRAMES, view, write_view

    if Path(args.out).suffix.lower() not in (".html", ".htm"):
        raise InputError(args.out, "--out", "must be an .html file (a page, never an input)")
    kind = _document_kind(args.result)
    scenario: Any = None
    if kind == "fleet":
        from .fleet import load_fleet, read_fleet_result

        shown: Any = read_fleet_result(args.result)
        if args.scenario:
            scenario = load_fleet(args.scenario)
    elif kind == "flight":
        from .flight import read_flight

        shown = read_flight(args.result)
    else:
        from .io import read_result

        shown = read_result(args.result)
    if kind != "fleet" and args.scenario:
        from .scenario import load_scenario

        scenario = load_scenario(args.scenario)
    fig = view(shown, scenario, frames=DEFAULT_FRAMES if args.frames is None else args.frames)
    write_view(fig, args.out, open_browser=args.open)
    print(f"View ({kind}, {len(fig.frames)} frames) written to {args.out}.")
    return EXIT_OK


def _export_flight(args) -> int:
    from .export import ExportError, export_result
    from .flight import read_flight, verify_flight
    from .result import Result, Status
    from .scenario import load_scenario

    scenario = load_scenario(args.scenario)
    _refuse_input_as_output(args.out, scenario, args.result)
    flight = read_flight(args.result)
    check = verify_flight(scenario, flight)
    if not check.ok:
        raise ExportError(f"{args.result}: the flown trajectory fails verification against"
                          f" {args.scenario}, not exported: {check.violations[0].message}")
    flown = Result(flight.scenario, Status.OK, flight.message, refined=flight.flown)
    export_result(flown, scenario, args.format, args.out, check=False,
                  simplify=args.simplify, with_obstacles=args.with_obstacles,
                  aircraft=args.aircraft)
    print(f"{args.format} of the flown trajectory ({flight.status.value}) written to"
          f" {args.out}.")
    return EXIT_OK


def _cmd_export(args) -> int:
    from .export import export_result
    from .io import read_result
    from .scenario import load_scenario

    kind = _document_kind(args.result)
    if kind == "fleet":
        return _export_fleet(args)
    if kind == "flight":
        return _export_flight(args)
    scenario = load_scenario(args.scenario)
    _refuse_input_as_output(args.out, scenario, args.result)
    result = read_result(args.result)
    export_result(result, scenario, args.format, args.out, simplify=args.simplify,
                  with_obstacles=args.with_obstacles, aircraft=args.aircraft)
    print(f"{args.format} written to {args.out}.")
    return EXIT_OK


def _export_fleet(args) -> int:
    from .export import ExportError
    from .export.fleet import FleetFlight, prepare_fleet_export
    from .fleet import load_fleet, read_fleet_result, verify_fleet

    fleet = load_fleet(args.scenario)
    record = read_fleet_result(args.result)
    problems = verify_fleet(fleet, record)
    if problems:
        raise ExportError(f"{args.result}: fails verification against {args.scenario}, not"
                          f" exported: {problems[0]}"
                          + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""))
    flights = [FleetFlight(v.name, record.results[v.name], v.scenario) for v in fleet.vehicles]
    export = prepare_fleet_export(flights, args.format, args.out, name=fleet.name,
                                  simplify=args.simplify, with_obstacles=args.with_obstacles,
                                  aircraft=args.aircraft)
    for target in export.files:
        _refuse_input_as_output(str(target), fleet.world, *fleet.input_files, args.result)
    export.write()
    where = args.out if export.directory is None else f"{args.out} (one file per vehicle)"
    print(f"{args.format} of {len(export.exported)} vehicles written to {where}."
          + (" Not planned, not exported: " + ", ".join(f"{n} ({s})" for n, s in
                                                     export.skipped.items()) + "."
             if export.skipped else ""))
    return EXIT_OK


def _cmd_scenarios(args) -> int:
    from .scenario import builtin_scenarios

    found = sorted(builtin_scenarios().items())
    width = max((len(name) for name, _ in found), default=0)
    for name, path in found:
        print(f"{name:<{width}}  {path.name}")
    return EXIT_OK


def _cmd_info(args) -> int:
    from .scenario import format_scenario_summary, load_scenario

    t0 = time.perf_counter()
    s = load_scenario(args.scenario)
    print(format_scenario_summary(s))
    print(f"(valid; loaded in {time.perf_counter() - t0:.3f} s)")
    return EXIT_OK


def _cmd_schema(args) -> int:
    from .schema import scenario_schema_text, write_scenario_schema

    if args.out is None or args.out == "-":
        sys.stdout.write(scenario_schema_text())
    else:
        write_scenario_schema(args.out)
        print(f"Schema written to {args.out}.")
    return EXIT_OK


def _cmd_batch(args) -> int:
    from .batch import batch

    if args.workers == 0 and args.scheduler:  # named as the command line names it
        raise ArgumentError("--workers", "0 runs every run in this process: it takes no"
                                         " --scheduler")
    summary = batch(args.spec, args.out, workers=args.workers, scheduler=args.scheduler,
                    chunk=args.chunk, memory_limit=args.memory_limit,
                    show_progress=not args.quiet)
    if not args.quiet:
        print(f"{args.spec}: {summary.recorded} runs recorded in {summary.seconds:.1f} s"
              + (f" on {summary.workers} workers" if summary.workers else " in this process")
              + f" ({summary.skipped} of {summary.total} recorded"
              f" before), {summary.failed} failed"
              + (", interrupted: the rest runs when the batch is started again"
                 if summary.interrupted else "") + f". Written to {args.out}.")
    if summary.interrupted:
        return 130
    return EXIT_FAILED if summary.failed else EXIT_OK


def _cmd_report(args) -> int:
    from .batch.report import write_report

    count = write_report(args.database, args.out)
    print(f"Report of {count} runs written to {args.out}.")
    return EXIT_OK


#: ``traj4d export --format`` (traj4d.export.FORMATS, named here so --help stays light)
_EXPORT_FORMATS = ("csv", "geojson", "kml", "wpl", "qgc", "f3548", "bluesky")

_FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")

_COMMANDS = {
    "plan": _cmd_plan,
    "fleet": _cmd_fleet,
    "fly": _cmd_fly,
    "verify": _cmd_verify,
    "simulate": _cmd_simulate,
    "plot": _cmd_plot,
    "export": _cmd_export,
    "view": _cmd_view,
    "scenarios": _cmd_scenarios,
    "info": _cmd_info,
    "schema": _cmd_schema,
    "batch": _cmd_batch,
    "report": _cmd_report,
}
