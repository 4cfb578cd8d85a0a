"""Solve, verify, tighten and re-solve: never an unverified refined trajectory.

:func:`refine` runs the NLP of :mod:`.nlp` warm-started from the coarse path,
turns its node solution into docs/result-format.md samples (at most 1 s apart, each
interval a straight constant-acceleration segment with
``t[k+1] - t[k] = 2 |dp| / (v[k] + v[k+1])`` exactly), and checks them with
:func:`traj4d.verification.verify` (kind ``refined``). The nodes move within a
trust region around the warm start, and a verified solution held back by it is
the warm start of the next attempt. When verification fails it re-solves with
larger obstacle margins and more nodes, a bounded number of times; when IPOPT
does not converge or every attempt fails verification the outcome is
``refine_failed`` with the reason. Each attempt's IPOPT gets a share of the time
the plan has left. Other vehicles (``others``) get planes of their own
(:mod:`.traffic`) and are part of every attempt's verification.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..geometry.traffic import OtherVehicle, Traffic
from ..options import Stopwatch
from ..result import Status
from ..scenario import Scenario
from ..trajectory import Trajectory
from ..validity import Combined, MotionValidator
from .corridor import trust_centres
from .keepout import PairBudgetError
from .nlp import NlpOptions, NlpSolution, RefineNLP
from .pieces import node_count, samples_from_nodes
from .traffic import vehicles_of

STATUSES = (Status.OK, Status.REFINE_FAILED)  # what a refinement ends in


#: the share of the time left that one attempt's IPOPT may use: the rest is for its
#: build and verification and for the attempts after it
ATTEMPT_SHARE = 0.5

#: IPOPT's time cap when nothing bounds the refinement (its own default)
UNBOUNDED_SECONDS = 1e6


@dataclass(frozen=True, slots=True)
class RefineOptions:
    """How hard to try.

    ``nodes``: NLP intervals of the first attempt (``None``: about one per 2 s
    of the coarse flight, clipped to 30..70). ``margin``: obstacle clearance of
    the first attempt in length units (``None``: 5e-5 of the space's largest
    side). ``trust_radius``: each node stays within this fraction of the coarse
    path's length of its warm-start node, and exactly the obstacles that can bind
    there get planes (:mod:`.corridor`); halved until the planes number at most
    ``pairs_per_node`` per node. None: no trust region, the obstacles near the path
    (a neighbourhood, the verifier catching what it misses).

    A verified solution that presses against its trust region is the warm start
    of the next attempt (a step: the region moves with it), the cheapest verified
    one returned. After a failed verification the next attempt starts from that
    solution (without a trust region pairing obstacles near the coarse path too)
    and multiplies the margin by ``margin_growth``; the last attempt also has
    ``node_growth`` times the nodes (and, without a trust region, every pair).
    After IPOPT fails the next attempt restarts from the coarse path with more
    nodes (and, without a trust region, every pair).

    Time: each attempt's IPOPT gets ``ATTEMPT_SHARE`` of the time left when it
    starts (of ``time_limit`` and the plan's stopwatch), so a longer limit gives
    the refinement more; ``max_cpu_time`` (seconds, or None) caps it further.
    ``max_iter``: IPOPT's iteration cap per attempt.
    """

    nodes: int | None = None
    margin: float | None = None
    attempts: int = 3
    margin_growth: float = 4.0
    node_growth: float = 1.5
    max_iter: int = 400
    max_cpu_time: float | None = None
    trust_radius: float | None = 0.25
    pairs_per_node: float = 8.0

    def __post_init__(self) -> None:
        if self.attempts < 1:
            raise ValueError(f"attempts must be >= 1, got {self.attempts}")
        if self.max_iter < 0:
            raise ValueError(f"max_iter must be >= 0, got {self.max_iter}")
        if self.max_cpu_time is not None and not self.max_cpu_time > 0:
            raise ValueError(f"max_cpu_time must be > 0 or None, got {self.max_cpu_time}")
        if self.trust_radius is not None and not self.trust_radius > 0:
            raise ValueError(f"trust_radius must be > 0 or None, got {self.trust_radius}")
        if not self.pairs_per_node > 0:
            raise ValueError(f"pairs_per_node must be > 0, got {self.pairs_per_node}")


@dataclass(frozen=True, slots=True)
class RefineOutcome:
    """``status`` ``ok`` only with a verified ``trajectory``; else ``refine_failed``.

    ``stats``: ``ipopt_status``, ``iterations``, ``solve_seconds`` (IPOPT, summed
    over attempts), ``build_seconds``, ``attempts``, ``nodes``, ``pairs`` and,
    with status ok, ``preferred`` (``"refined"``, or ``"coarse"`` when the
    refined cost is higher than the coarse one).
    """

    status: Status
    trajectory: Trajectory = field(default_factory=Trajectory.empty)
    message: str = ""
    stats: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        object.__setattr__(self, "status", Status(self.status))

    def __bool__(self) -> bool:
        return self.status is Status.OK


def _to_trajectory(scenario: Scenario, sol: NlpSolution) -> Trajectory:
    """The node solution with start and goal snapped onto the scenario's, as samples."""
    p = np.array(sol.points, float)
    v = np.array(sol.speeds, float)
    st, gl = scenario.start, scenario.goal
    p[0] = (st.x, st.y, st.h)
    v[0] = st.v
    p[-1] = (gl.x, gl.y, gl.h)
    if gl.v is not None:
        v[-1] = gl.v
    return samples_from_nodes(p, v, sol.pieces)


def _default_nodes(coarse: Trajectory) -> int:
    return node_count(coarse.duration, int(np.clip(round(coarse.duration / 2.5), 24, 60)))


def refine(
    scenario: Scenario,
    coarse: Trajectory,
    *,
    time_limit: float | None = None,
    options: RefineOptions | None = None,
    stopwatch: Stopwatch | None = None,
    others: Traffic | Sequence[OtherVehicle] | MotionValidator | None = None,
) -> RefineOutcome:
    """Smooth ``coarse`` into a verified refined trajectory (or say why not).

    ``time_limit`` (seconds) bounds the whole refinement, IPOPT's time
    included; no new attempt starts after it. ``stopwatch``: the plan's running
    stop condition, whose cancel is honoured between attempts too. ``others``: other
    vehicles to keep their separation from (a :class:`Traffic`, its vehicles, or a
    problem's further validators): the NLP carries planes for the vehicles among them
    (:mod:`.traffic`) and every attempt is verified against all of them and the
    scenario's world together, so one that breaks a separation is retried, never
    returned.
    """
    from ..verification import verify

    opts = options or RefineOptions()
    vehicles = vehicles_of(others)
    world = _world_with(scenario, others)
    t_start = time.perf_counter()
    stats: dict[str, Any] = {
        "ipopt_status": "",
        "iterations": 0,
        "solve_seconds": 0.0,
        "build_seconds": 0.0,
        "attempts": 0,
        "nodes": 0,
        "pairs": 0,
    }
    if len(coarse) == 1:
        # the goal's nearest grid point is the start's, so the coarse path is the start
        # alone: the straight hop to the exact goal is the warm start and the yardstick
        coarse = _hop_to_goal(scenario)
        if coarse is None:
            return RefineOutcome(Status.REFINE_FAILED, message="the goal is the start itself:"
                                 " there is no flight to smooth", stats=stats)
    if len(coarse) < 2:
        return RefineOutcome(Status.REFINE_FAILED, message="the coarse path has no samples",
                             stats=stats)
    sp = scenario.space
    margin0 = opts.margin if opts.margin is not None else 5e-5 * max(sp.length, sp.width,
                                                                     sp.height, 1.0)
    nodes = opts.nodes or _default_nodes(coarse)
    trust = opts.trust_radius is not None
    nlp_opts = NlpOptions(nodes=nodes, margin=margin0, max_iter=opts.max_iter,
                          trust_radius=opts.trust_radius)
    reasons: list[str] = []
    guess, select_from = coarse, ()
    best: tuple[Trajectory, int] | None = None  # the cheapest verified result so far
    kd, kt = scenario.cost.kd, scenario.cost.kt
    overrun = 0.0  # the most a solve has run past its cap
    for attempt in range(1, opts.attempts + 1):
        stop = stopwatch.reason() if stopwatch is not None else ""
        if stop:
            reasons.append(stop)
            break
        budget = attempt_budget(time_limit, t_start, stopwatch, opts.max_cpu_time,
                                reserve=stats["build_seconds"] / max(attempt - 1, 1))
        if budget <= 0:
            reasons.append("time limit reached")
            break
        nlp_opts = replace(nlp_opts, max_cpu_time=budget)
        if trust:
            nlp_opts = replace(nlp_opts, max_pairs=int(opts.pairs_per_node * nlp_opts.nodes))
        try:
            nlp = RefineNLP(scenario, guess, nlp_opts, select_from, vehicles)
        except PairBudgetError as exc:
            reasons.append(f"attempt {attempt}: {exc}")
            if nlp_opts.neighbourhood is None:  # every pair was too many: back to the near ones
                nlp_opts = replace(nlp_opts, neighbourhood=NlpOptions().neighbourhood)
                continue
            break
        # the build took its own time: IPOPT gets its share of what is left now, less
        # what solves ran past their caps before (setting the solver up, a last
        # iteration); an attempt that would get less than that is not begun
        budget = attempt_budget(time_limit, t_start, stopwatch, opts.max_cpu_time)
        timed = time_limit is not None or (stopwatch is not None
                                           and math.isfinite(stopwatch.remaining()))
        if timed:
            budget -= overrun
            if budget <= overrun:
                reasons.append("time limit reached")
                break
        nlp.limit_seconds(budget)
        sol = nlp.solve()
        overrun = max(overrun, sol.solve_seconds - budget)
        stats.update(
            ipopt_status=sol.status,
            iterations=stats["iterations"] + sol.iterations,
            solve_seconds=stats["solve_seconds"] + sol.solve_seconds,
            build_seconds=stats["build_seconds"] + sol.build_seconds,
            attempts=attempt,
            nodes=nlp_opts.nodes,
            pairs=sol.pairs,
        )
        if nlp.trust_radius is not None:
            stats["trust_radius"] = nlp.trust_radius
        last = attempt == opts.attempts
        if not sol.success:
            reasons.append(
                f"attempt {attempt}: IPOPT did not converge ({sol.status}, "
                f"{sol.iterations} iterations)"
            )
            if best is not None:  # a step from a verified result: keep that one
                break
            # retry from the coarse path with more nodes (and, without a trust region,
            # every (segment, obstacle) pair)
            guess, select_from = coarse, ()
            nlp_opts = replace(nlp_opts, nodes=int(math.ceil(nlp_opts.nodes * opts.node_growth)),
                               neighbourhood=nlp_opts.neighbourhood if trust else None)
            continue
        try:
            traj = _to_trajectory(scenario, sol)
        except ValueError as exc:
            reasons.append(f"attempt {attempt}: {exc}")
            continue
        check = verify(scenario, traj, kind="refined", world=world)
        if check.ok:
            cheaper = traj.cost(kd, kt) <= coarse.cost(kd, kt)
            if cheaper and not last and _presses_on_trust_region(nlp, sol):
                # the region held the solution back: step on from it, the region with it
                best = _cheaper((traj, attempt), best, kd, kt)
                guess, select_from = traj, ()
                continue
            if cheaper or last:
                return _accepted(scenario, coarse, *_cheaper((traj, attempt), best, kd, kt),
                                 stats, reasons)
            # verified but no better than the coarse path: a poor local optimum; keep it
            # and try once more from the coarse path with a different node count
            best = _cheaper((traj, attempt), best, kd, kt)
            reasons.append(f"attempt {attempt}: verified, but costlier than the coarse path")
            guess, select_from = coarse, ()
            nlp_opts = replace(nlp_opts, nodes=int(math.ceil(nlp_opts.nodes * opts.node_growth)))
            continue
        first = check.violations[0].message
        reasons.append(
            f"attempt {attempt}: verification failed ({len(check.violations)} "
            f"violations, rules {', '.join(check.rules)}; first: {first})"
        )
        if last or best is not None:
            break
        # tighten: warm-start from this solution with planes near both it and the coarse
        # path (its nodes may have slid past the obstacles paired with them) and larger
        # margins; on the last attempt more nodes (and, without a trust region, every
        # (segment, obstacle) pair)
        guess, select_from = traj, (coarse,)
        nlp_opts = replace(nlp_opts, margin=nlp_opts.margin * opts.margin_growth)
        if attempt + 1 == opts.attempts:
            nlp_opts = replace(nlp_opts, nodes=int(math.ceil(nlp_opts.nodes * opts.node_growth)),
                               neighbourhood=nlp_opts.neighbourhood if trust else None)
    if best is not None:
        return _accepted(scenario, coarse, *best, stats, reasons)
    return RefineOutcome(Status.REFINE_FAILED, message="refinement failed: " + "; ".join(reasons),
                         stats=stats)


def _world_with(scenario: Scenario, others: Any) -> Combined | None:
    """What an attempt is verified against: the scenario's world and ``others`` (None:
    the scenario's own, the verifier's default)."""
    if others is None:
        return None
    if not isinstance(others, MotionValidator):
        others = Traffic(list(others))
    return Combined(scenario.world, others)


def attempt_budget(time_limit: float | None, t_start: float, stopwatch: Stopwatch | None,
                   cap: float | None, reserve: float = 0.0) -> float:
    """Seconds of IPOPT for the attempt starting now: ``ATTEMPT_SHARE`` of what is left
    of ``time_limit`` (counted from ``t_start``) and of the stopwatch once ``reserve``
    seconds (the time an NLP takes to build) are set aside, at most ``cap``;
    ``UNBOUNDED_SECONDS`` (or ``cap``) when nothing bounds the refinement; 0 when no
    time is left."""
    left = math.inf
    if time_limit is not None:
        left = time_limit - (time.perf_counter() - t_start)
    if stopwatch is not None:
        left = min(left, stopwatch.remaining())
    left -= reserve
    if left <= 0:
        return 0.0
    budget = ATTEMPT_SHARE * left if math.isfinite(left) else UNBOUNDED_SECONDS
    return budget if cap is None else min(budget, cap)


def _presses_on_trust_region(nlp: RefineNLP, sol: NlpSolution) -> bool:
    """Whether some node of ``sol`` ended on the boundary of ``nlp``'s trust region (so a
    step from it may lower the cost further)."""
    if nlp.trust_radius is None:
        return False
    centres = trust_centres(nlp) * nlp.L + nlp.start
    moved = np.linalg.norm(np.asarray(sol.points, float) - centres, axis=1)
    return bool(moved.max() >= (1 - 1e-3) * nlp.trust_radius)


def _hop_to_goal(scenario: Scenario) -> Trajectory | None:
    """The straight segment from the start to the exact goal under the eq. 57 time law
    (None when they coincide): the start speed, then the goal speed or the same again."""
    st, gl = scenario.start, scenario.goal
    a, b = np.array([st.x, st.y, st.h]), np.array([gl.x, gl.y, gl.h])
    if float(np.linalg.norm(b - a)) <= 1e-9 * max(1.0, float(np.abs(a).max())):
        return None
    v_end = gl.v if gl.v is not None else st.v
    if st.v + v_end <= 0:  # a hop from rest to rest: any speed between them times the guess
        v_end = 0.5 * float(scenario.vehicle.v_max.value(gl.x, gl.y, gl.h))
    return Trajectory.from_path(np.stack([a, b]), [st.v, v_end])


def _cheaper(a, b, kd, kt):
    if b is None:
        return a
    return a if a[0].cost(kd, kt) <= b[0].cost(kd, kt) else b


def _accepted(scenario, coarse, traj, attempt, stats, reasons=()) -> RefineOutcome:
    kd, kt = scenario.cost.kd, scenario.cost.kt
    c_ref, c_coarse = traj.cost(kd, kt), coarse.cost(kd, kt)
    stats["refined_cost"] = c_ref
    stats["coarse_cost"] = c_coarse
    msg = f"refined in attempt {attempt}"
    if reasons:
        msg += f" ({'; '.join(reasons)})"
    if c_ref > c_coarse:
        stats["preferred"] = "coarse"
        msg += (f"; the refined cost {c_ref:.6g} is higher than the coarse cost {c_coarse:.6g},"
                " so the coarse path is preferred")
    else:
        stats["preferred"] = "refined"
    return RefineOutcome(Status.OK, traj, msg, stats)
