"""Run one fuzz example and check every property of issue 10 on its answer.

:func:`run_example` plans the example in a forked child process (the parent
has imported and loaded the compiled search code once, so a fork costs
milliseconds) and watches it from outside: a run that hangs, crashes or
blows up is killed and reported instead of stopping the fuzzer.

The properties (``Outcome.failures`` names the broken ones, by kind):

* ``exception``: anything other than an InputError escaped ``traj4d.plan``;
  an InputError is counted apart (``Outcome.invalid``: the generator made a bad scenario);
* ``status``: the status is not one of the known ones; ``error`` (the planner's own
  bug report) is a failure too;
* ``internal``: a ``no_path`` whose message says the search's path failed verification;
* ``verify_coarse`` / ``verify_refined``: an ``ok`` or ``refine_failed`` trajectory broke a
  rule of ``traj4d.verify`` (coarse kind "coarse", refined kind "refined");
* ``sampled``: a trajectory point, sampled densely along its time law, is inside an
  obstacle at its time (``World.points_free``, a code path apart from the segment
  tests; an obstacle with a window exists only in it, where extra samples go);
* ``seam``: a densely sampled trajectory point lies on a seam: in no obstacle, yet
  every probe a tenth of the contact tolerance around it (the eight diagonal
  directions) is inside an obstacle or below the ground, so the point is inside
  the closure of the union of the obstacles and the ground (two abutting
  obstacles' shared face, a floor on the ground): a passage through a wall;
* ``no_path``: the exhaustive reference search (tests/search/reference.py) reaches the
  goal although the planner answered ``no_path``;
* ``cost``: an ``ok`` cost below the reference optimum, or above its reported bound
  times the optimum over every arrival (without a bound: above W times the optimum);
* ``overrun``: the run took longer than 1.5 x its time limit + 1 s (compile time apart);
* ``hang`` / ``crash``: the child had to be killed, or died without an answer;
* ``refine``: a ``refine_failed`` whose every IPOPT attempt stopped after 0 iterations (an
  NLP infeasible by construction, not a hard problem);
* ``cli``: ``traj4d plan`` exited with a code outside 0-3, printed a traceback, or wrote a
  result whose trajectories do not verify.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import re
import resource
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .generate import Example, RunOptions

KNOWN_STATUSES = ("ok", "no_path", "timeout", "refine_failed", "error")
FAILURE_KINDS = (
    "exception", "status", "internal", "verify_coarse", "verify_refined", "sampled",
    "seam", "no_path", "cost", "overrun", "hang", "crash", "cli", "refine",
)

@dataclass(frozen=True)
class Budget:
    """How much checking an example gets: the reference search is plain Python and slow.

    ``no_path`` answers are always checked (up to ``reference_states`` closed states and
    ``reference_seconds``); ``ok`` costs only when ``cost_check`` is on and the run's
    weight is 1 (the optimum) or W (the W-bound).
    """

    reference_states: int = 150_000
    reference_seconds: float = 60.0
    cost_check: bool = True
    hang_slack: float = 30.0  # a plan is killed after 3 x its time limit + this


DEFAULT_BUDGET = Budget()
MEMORY_LIMIT = 4 * 2**30  # address space of a child: a memory blow-up fails, not the machine
SAMPLES = 400  # points per trajectory in the sampled collision check
WINDOW_SAMPLES = 50  # more in each obstacle's time window met by the trajectory


@dataclass
class Outcome:
    """What one example did: its status, the broken properties, and a few facts."""

    status: str | None = None
    message: str = ""
    failures: list[tuple[str, str]] = field(default_factory=list)
    invalid: str | None = None  # the InputError line, when the scenario was refused
    seconds: float = 0.0
    reference: str = ""  # "", "agrees", "skipped: ...", "too large"
    cli_exit: int | None = None

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(sorted({k for k, _ in self.failures}))

    def fail(self, kind: str, message: str) -> None:
        self.failures.append((kind, message))


def time_allowed(limit: float) -> float:
    """The longest a run with time limit ``limit`` may take (issue 10: 1.5 x + 1 s)."""
    return 1.5 * limit + 1.0


def dump_yaml(doc: dict[str, Any]) -> str:
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)


def absolute_meshes(doc: dict[str, Any], base_dir: str | Path) -> dict[str, Any]:
    """A copy of ``doc`` whose mesh files are absolute paths (resolved against ``base_dir``)."""
    out = dict(doc)
    out["obstacles"] = [
        dict(ob, file=str((Path(base_dir) / ob["file"]).resolve()))
        if ob.get("type") == "mesh" else ob
        for ob in doc.get("obstacles") or []
    ]
    return out


# --------------------------------------------------------------------- in the child


def _effective_weight(scenario, options: RunOptions) -> float | None:
    """W of the run, or None under dynamic weighting (then the bound is its far weight)."""
    if options.weight is not None:
        return float(options.weight)
    dw = scenario.search.dynamic_weight
    return None if dw is not None else float(scenario.search.weight)


def _sampled_collisions(scenario, traj) -> str | None:
    """The first densely sampled point of ``traj`` inside an obstacle, or None."""
    if len(traj) < 2 or not scenario.obstacles:
        return None
    times = _sample_times(scenario, traj.t[0], traj.t[-1])
    pts = traj.position_at(times)
    free = np.asarray(scenario.world.points_free(pts, times), dtype=bool)
    if free.all():
        return None
    k = int(np.argmin(free))
    p = pts[k]
    return f"t {times[k]:.3f} s at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) is inside an obstacle"


#: the eight diagonal directions a seam probe looks in: off any face, edge or line
SEAM_PROBES = np.array([[a, b, c] for a in (-1.0, 1.0) for b in (-1.0, 1.0)
                        for c in (-1.0, 1.0)]) / math.sqrt(3.0)


def _seam_crossing(scenario, traj) -> str | None:
    """The first densely sampled point of ``traj`` on a seam, or None: in no obstacle
    (margins apart), but with every probe around it inside one or below the ground."""
    if len(traj) < 2 or not scenario.obstacles:
        return None
    from dataclasses import replace

    from traj4d.geometry.contact import contact_tolerance
    from traj4d.geometry.world import World

    bare = World(tuple(replace(o, margin=0.0) for o in scenario.obstacles))
    eps = 0.1 * contact_tolerance(scenario.space.length, scenario.space.width,
                                  scenario.space.height)
    times = _sample_times(scenario, traj.t[0], traj.t[-1])
    pts = traj.position_at(times)
    rows = np.flatnonzero(np.asarray(bare.points_free(pts, times), dtype=bool))
    closed = np.ones(rows.size, bool)
    for d in SEAM_PROBES:
        if not closed.any():
            return None
        q = pts[rows] + eps * d
        closed &= (q[:, 2] < 0) | ~np.asarray(bare.points_free(q, times[rows]), dtype=bool)
    if not closed.any():
        return None
    k = rows[int(np.argmax(closed))]
    p = pts[k]
    return (f"t {times[k]:.3f} s at ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) is on a seam: in no"
            " obstacle, but inside the closure of their union with the ground")


def _sample_times(scenario, t0: float, t1: float) -> np.ndarray:
    """``SAMPLES`` instants over ``[t0, t1]``, and ``WINDOW_SAMPLES`` more inside each
    obstacle's time window (its edges included): a window shorter than the spacing
    of the even samples is still looked at."""
    times = [np.linspace(t0, t1, SAMPLES)]
    for spec in scenario.obstacles:
        if spec.active is None:
            continue
        lo, hi = max(t0, spec.active[0]), min(t1, spec.active[1])
        if lo <= hi:
            times.append(np.linspace(lo, hi, WINDOW_SAMPLES))
    return np.unique(np.concatenate(times))


def _never_started(message: str) -> bool:
    """True when every attempt named in ``message`` is IPOPT stopping after 0 iterations.

    The NLP is then infeasible by construction (issue 10, item 2: a start speed
    fixed at v_max above the bound every node keeps); a real failure to converge
    takes at least one step, and an attempt that converged (to a path the
    verifier refused, say) shows the problem could be solved.
    """
    attempts = re.findall(r"attempt \d+: ", message)
    counts = re.findall(r"attempt \d+: IPOPT did not converge \([^()]+, (\d+) iterations\)",
                        message)
    return bool(counts) and len(counts) == len(attempts) and all(c == "0" for c in counts)


def _check_result(scenario, result, options: RunOptions, out: Outcome, send,
                  budget: Budget) -> None:
    from traj4d.verification import verify

    out.status, out.message = result.status, result.message
    if result.status not in KNOWN_STATUSES:
        out.fail("status", f"unknown status {result.status!r}")
    elif result.status == "error":
        out.fail("status", f"error: {result.message}")
    if result.status == "no_path" and "internal error" in result.message:
        out.fail("internal", result.message)
    if result.status in ("ok", "refine_failed"):
        if result.coarse.is_empty:
            out.fail("verify_coarse", f"{result.status} without a coarse trajectory")
        for kind in ("coarse", "refined"):
            traj = getattr(result, kind)
            if traj.is_empty:
                continue
            check = verify(scenario, traj, kind=kind)
            if not check.ok:
                out.fail(f"verify_{kind}", f"{kind}: {check.violations[0].message}")
            hit = _sampled_collisions(scenario, traj)
            if hit is not None:
                out.fail("sampled", f"{kind}: {hit}")
            seam = _seam_crossing(scenario, traj)
            if seam is not None:
                out.fail("seam", f"{kind}: {seam}")
        if result.status == "refine_failed" and _never_started(result.message):
            out.fail("refine", f"every attempt stopped after 0 iterations: {result.message}")
        if result.status == "ok" and options.refine and result.refined.is_empty:
            out.fail("verify_refined", "ok after refinement without a refined trajectory")
    needs_reference = result.status == "no_path" or (
        budget.cost_check
        and result.status in ("ok", "refine_failed")
        and not result.coarse.is_empty
    )
    if needs_reference:
        send(("phase", "reference"))
        _check_against_reference(scenario, result, options, out, budget)


def _check_against_reference(scenario, result, options: RunOptions, out: Outcome,
                             budget: Budget) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from tests.search.reference import uniform_cost

    try:
        # first the reference keeping one arrival per state, as the search does: a path
        # it finds is a real one; "none" is confirmed by the one keeping every arrival
        # (a proof: docs/paper-notes.md, note 10), which also judges a path the first
        # cannot find
        best, _ = uniform_cost(scenario, max_states=budget.reference_states)
        if math.isinf(best):
            best, _ = uniform_cost(scenario, max_states=budget.reference_states, complete=True)
    except RuntimeError:
        out.reference = "too large"
        return
    if result.status == "no_path":
        if math.isinf(best):
            out.reference = "agrees"
        else:
            out.fail("no_path", f"no_path ({result.message}) but the reference search reaches"
                     f" the goal at cost {best:.6g}")
        return
    cost = result.metrics["coarse"]["cost"]
    if math.isinf(best):
        out.fail("cost", f"{result.status} at cost {cost:.6g} but the reference search finds"
                 " no path")
        return
    rel = 1e-6
    full: float | None = None  # the optimum keeping every arrival, when it is needed

    def complete_optimum() -> float | None:
        """The optimum over every trajectory the grid holds, or None when the complete
        reference is too large."""
        nonlocal full
        if full is None:
            try:
                full, _ = uniform_cost(scenario, max_states=budget.reference_states,
                                       complete=True)
            except (RuntimeError, MemoryError):  # over its states, or over the child's memory
                return None
        return full

    if cost < best * (1 - rel) - 1e-9:
        # below the optimum of one arrival per state: judged by the true optimum, that
        # of every arrival (the one-per-state reference may drop the cheaper arrival)
        if complete_optimum() is None:
            out.reference = "too large"
            return
        if cost < full * (1 - rel) - 1e-9:
            out.fail("cost", f"cost {cost:.9g} below the reference optimum {full:.9g}"
                     " (every arrival kept)")
            return
    bound = result.metrics.get("bound")
    if bound is not None and complete_optimum() is not None:
        # the promise a result makes: cost <= bound x the optimum over every trajectory
        # the grid holds (docs/paper-notes.md, note 15)
        if cost > bound * full * (1 + rel) + 1e-9:
            out.fail("cost", f"cost {cost:.9g} above its reported bound {bound:.9g} times the"
                     f" optimum {full:.9g} (every arrival kept)")
        else:
            out.reference = "agrees"
        return
    # no bound, or the complete reference too large to judge it: the weight's promise
    # against the one-per-state reference
    w = _effective_weight(scenario, options)
    if w is None:
        w = float(scenario.search.dynamic_weight.far)
    if cost <= w * best * (1 + rel) + 1e-9:
        out.reference = "agrees"
    elif bound is not None:
        # eq. 59 may keep a W = 1 search above the one-per-state optimum, which its
        # bound allows for; that bound needs the complete reference to be judged
        out.reference = "too large"
    else:
        out.fail("cost", f"cost {cost:.9g} above W = {w:g} times the optimum {best:.9g}"
                 " and no bound reported")


def _run_cli(ex: Example, workdir: Path, out: Outcome) -> None:
    from traj4d.io import read_result
    from traj4d.scenario import load_scenario
    from traj4d.verification import verify

    scn = workdir / "scenario.yaml"
    scn.write_text(dump_yaml(absolute_meshes(ex.doc, ex.base_dir or workdir)))
    res = workdir / "result.json"
    cmd = [sys.executable, "-m", "traj4d", "plan", str(scn), "--out", str(res),
           *ex.options.cli_args]
    limit = time_allowed(ex.options.time_limit) + 30.0  # + the interpreter's start
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=limit,
                              cwd=workdir, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    except subprocess.TimeoutExpired:
        out.fail("cli", f"traj4d plan did not end within {limit:.0f} s")
        return
    out.cli_exit = proc.returncode
    if "Traceback" in proc.stderr or "Traceback" in proc.stdout:
        last = [ln for ln in proc.stderr.splitlines() if ln.strip()][-1:]
        out.fail("cli", f"traceback on stderr (exit {proc.returncode}): {' '.join(last)}")
    if proc.returncode not in (0, 1, 2, 3):
        out.fail("cli", f"exit code {proc.returncode}: {proc.stderr.strip()[-300:]}")
    if proc.returncode == 2 and len(proc.stderr.strip().splitlines()) != 1:
        out.fail("cli", f"bad input in more than one line: {proc.stderr.strip()[-300:]}")
    if proc.returncode == 0 and res.is_file():
        scenario = load_scenario(scn)
        r = read_result(res)
        for kind in ("coarse", "refined"):
            traj = getattr(r, kind)
            if not traj.is_empty and not verify(scenario, traj, kind=kind).ok:
                out.fail("cli", f"the written {kind} trajectory does not verify")


def _child(ex: Example, workdir: Path, conn, budget: Budget) -> None:
    """Plan ``ex``, check the answer, send the Outcome (phases first, for the watchdog)."""
    import traj4d
    from traj4d.errors import InputError
    from traj4d.scenario import load_scenario

    def send(msg) -> None:
        if msg[0] == "phase":  # the outcome so far goes along, for a kill in that phase
            msg = (*msg, out)
        conn.send(msg)

    try:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    except (ValueError, OSError):
        pass
    out = Outcome()
    o = ex.options
    try:
        try:
            scenario = load_scenario(ex.doc, source=f"fuzz-{ex.seed}-{ex.index}",
                                     base_dir=ex.base_dir or workdir)
        except InputError as exc:
            out.invalid = str(exc)
            send(("done", out))
            return
        send(("phase", "plan"))
        t0 = time.perf_counter()
        try:
            result = traj4d.plan(scenario, refine=o.refine, weight=o.weight,
                                 time_limit=o.time_limit, max_expansions=o.max_expansions)
        except InputError as exc:
            out.invalid = str(exc)
            send(("done", out))
            return
        except Exception as exc:  # the property: nothing else escapes
            out.fail("exception", f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
                     + " @ " + _where(exc))
            send(("done", out))
            return
        seconds = time.perf_counter() - t0
        seconds -= float(result.metrics.get("compile_seconds", 0.0))
        out.seconds = seconds
        if seconds > time_allowed(o.time_limit):
            m = result.metrics
            search, refine = m.get("search_seconds", 0.0), m.get("refine_seconds", 0.0)
            where = "the search" if search > time_allowed(o.time_limit) else (
                "search + refinement")
            out.fail("overrun", f"{result.status} after {seconds:.1f} s with time limit"
                     f" {o.time_limit:g} s (allowed {time_allowed(o.time_limit):.1f} s) in"
                     f" {where} (search {search:.1f} s, refinement {refine:.1f} s)")
        send(("phase", "check"))
        _check_result(scenario, result, o, out, send, budget)
        if o.cli:
            send(("phase", "cli"))
            _run_cli(ex, workdir, out)
    except Exception as exc:  # a bug of the fuzzer's checks, or of the verifier
        out.fail("exception", f"while checking: {type(exc).__name__}: {exc}"[:300]
                 + " @ " + _where(exc))
    send(("done", out))


def _where(exc: BaseException) -> str:
    """``file:line`` of the innermost frame inside traj4d (else the innermost of all)."""
    frames = traceback.extract_tb(exc.__traceback__)
    inside = [f for f in frames if "traj4d" in f.filename] or frames
    if not inside:
        return "?"
    f = inside[-1]
    return f"{Path(f.filename).name}:{f.lineno}"


# --------------------------------------------------------------------- in the parent


def phase_deadline(phase: str, options: RunOptions, budget: Budget = DEFAULT_BUDGET) -> float:
    """Seconds a phase may take before the child is killed."""
    if phase == "plan":
        return 3 * options.time_limit + budget.hang_slack
    if phase == "reference":
        return budget.reference_seconds
    if phase == "cli":
        return time_allowed(options.time_limit) + 60.0
    return 60.0


def run_example(ex: Example, workdir: Path, budget: Budget = DEFAULT_BUDGET) -> Outcome:
    """Plan and check ``ex`` in a forked child; a hang or a crash becomes a failure."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    ctx = mp.get_context("fork")
    recv, sendc = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(ex, workdir, sendc, budget), daemon=True)
    proc.start()
    sendc.close()
    phase, since = "load", time.monotonic()
    partial = Outcome()
    result: Outcome | None = None
    try:
        while True:
            left = phase_deadline(phase, ex.options, budget) - (time.monotonic() - since)
            if left <= 0:
                proc.kill()
                proc.join()
                out = partial
                if phase == "reference":  # the reference, not the planner, is too slow
                    out.reference = "too slow"
                    return out
                out.fail("hang", f"killed after {phase_deadline(phase, ex.options, budget):.0f} s"
                         f" in phase {phase!r} (time limit {ex.options.time_limit:g} s)")
                return out
            if recv.poll(min(left, 1.0)):
                try:
                    msg = recv.recv()
                except EOFError:
                    break
                if msg[0] == "phase":
                    phase, since, partial = msg[1], time.monotonic(), msg[2]
                else:
                    result = msg[1]
                    break
            elif not proc.is_alive() and not recv.poll(0):
                break
    finally:
        recv.close()
    proc.join(timeout=10)
    if proc.is_alive():
        proc.kill()
        proc.join()
    if result is None:
        out = partial
        out.fail("crash", f"the child died in phase {phase!r} (exit code {proc.exitcode})")
        return out
    return result
