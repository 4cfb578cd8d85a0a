"""Checking a flight: the flown trajectory against the truth, across every splice.

:func:`verify_flight` re-derives everything from the flight's samples:

* the pieces tile the flown trajectory: the first starts at the scenario's start,
  each next one where the one before ends, each at one of its samples, the last at
  its end;
* each piece is verified by :func:`traj4d.verification.verify` under its own rules
  (a coarse plan's, or the refined ones; a fallback is flown under the refined
  rules) against the **truth** world, as a flight from the state at its first
  sample: position, speed and time from the flown samples there, and the heading
  of the vehicle's last horizontal motion before it, so the first turn of every
  spliced plan is limited from the heading the vehicle really had. The goal rule
  applies to the last piece of a flight that says it arrived;
* every flown sample of a piece lies on the plan it comes from (the plan's time law
  at that instant), so what was flown is what was planned and verified;
* the status agrees: ``collision`` only with a breach of the truth, ``arrived`` only
  ending at the goal on a plan (not a fallback), ``held`` only on a fallback or on
  the ground.

Position and speed continuity at a splice need no rule of their own: the flown
trajectory is one list of samples, and each splice is one sample shared by the two
pieces.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..scenario import Scenario
from ..trajectory import Trajectory
from ..verification import POSITION_TOL, Kind, Verification, Violation, verify
from .model import Flight, FlightStatus, Piece, PlanRecord
from .splice import sample_state, started_at

__all__ = ["flight_metrics", "latency_summary", "verify_flight"]


def _part(flown: Trajectory, a: int, b: int) -> Trajectory:
    return Trajectory(*(getattr(flown, k)[a:b + 1] for k in ("t", "x", "y", "h", "v")))


def verify_flight(scenario: Scenario, flight: Flight, *, world: Any = None) -> Verification:
    """Check ``flight`` against ``scenario``'s truth (module docstring). ``world``
    overrides the scenario's obstacles (other traffic added, for instance)."""
    out: list[Violation] = []
    flown = flight.flown
    if flown.is_empty:
        return Verification((Violation("shape", None, "the flown trajectory is empty"),))
    t = flown.t
    if not flight.pieces:
        if len(flown) != 1 or flight.status not in (FlightStatus.HELD, FlightStatus.ERROR):
            out.append(Violation("pieces", None, "a flight with no pieces must be held on the"
                                                 " ground (one sample at the start)"))
        return Verification(tuple(out))
    bounds: list[tuple[int, int]] = []
    for i, piece in enumerate(flight.pieces):
        at0, at1 = np.flatnonzero(t == piece.t0), np.flatnonzero(t == piece.t1)
        if at0.size == 0 or at1.size == 0 or at1[-1] < at0[0]:
            out.append(Violation("pieces", None, f"piece {i} ({piece.t0:g}-{piece.t1:g} s)"
                                                 " does not start and end at flown samples"))
            return Verification(tuple(out))
        bounds.append((int(at0[0]), int(at1[-1])))
        if not 0 <= piece.plan < len(flight.plans):
            out.append(Violation("pieces", None, f"piece {i}: no plan {piece.plan}"))
            return Verification(tuple(out))
    if bounds[0][0] != 0 or bounds[-1][1] != len(flown) - 1 or any(
            bounds[i][1] != bounds[i + 1][0] for i in range(len(bounds) - 1)):
        out.append(Violation("pieces", None, "the pieces do not tile the flown trajectory"))
        return Verification(tuple(out))
    arrived = flight.status is FlightStatus.ARRIVED
    for i, (piece, (a, b)) in enumerate(zip(flight.pieces, bounds, strict=True)):
        part = _part(flown, a, b)
        start = scenario.start if i == 0 else sample_state(flown, a)
        kind: Kind = "coarse" if piece.kind == "coarse" else "refined"
        last = i == len(flight.pieces) - 1
        check = verify(started_at(scenario, start), part, kind=kind, world=world,
                       to_goal=last and arrived)
        for v in check.violations:
            index = None if v.index is None else v.index + a
            out.append(Violation(v.rule, index, f"piece {i} (plan {piece.plan}, {kind}):"
                                                f" {v.message}"))
        out += _on_plan(i, piece, part, flight.plans[piece.plan])
    out += _status_claims(flight, out)
    return Verification(tuple(out))


def _on_plan(i: int, piece: Piece, part: Trajectory, plan: PlanRecord) -> list[Violation]:
    """The flown samples of ``piece`` lie on its plan's trajectory."""
    traj = plan.trajectory
    if traj.is_empty:
        return [Violation("plan", None, f"piece {i}: plan {piece.plan} has no trajectory")]
    lo, hi = float(traj.t[0]), float(traj.t[-1])
    tol_t = 1e-9 * max(1.0, abs(hi))
    if part.t[0] < lo - tol_t or part.t[-1] > hi + tol_t:
        return [Violation("plan", None, f"piece {i} is flown at {part.t[0]:g}-{part.t[-1]:g} s,"
                                        f" outside its plan's {lo:g}-{hi:g} s")]
    at = traj.position_at(np.clip(part.t, lo, hi))
    off = np.linalg.norm(at - part.points, axis=1)
    worst = int(np.argmax(off))
    if off[worst] > POSITION_TOL:
        return [Violation("plan", None, f"piece {i}: the flown position at t {part.t[worst]:g} s"
                                        f" is {off[worst]:.6g} from its plan's")]
    return []


def _status_claims(flight: Flight, found: list[Violation]) -> list[Violation]:
    hit = any(v.rule == "collision" for v in found)
    status = flight.status
    if status is FlightStatus.COLLISION and not hit:
        return [Violation("status", None, "the flight says collision, but the flown trajectory"
                                          " breaches nothing")]
    if status is FlightStatus.HELD and flight.plans[flight.pieces[-1].plan].kind != "fallback":
        return [Violation("status", None, "the flight says held, but it ends on a plan to the"
                                          " goal, not on a fallback")]
    if status is FlightStatus.ARRIVED and flight.plans[flight.pieces[-1].plan].kind == "fallback":
        return [Violation("status", None, "the flight says arrived, but it ends on a fallback")]
    return []


def latency_summary(plans: list[PlanRecord] | tuple[PlanRecord, ...]) -> dict[str, Any]:
    """The compute seconds of the plans made in flight: count, median, p95 and max, and
    ``late``: how many of those spliced in took longer than the time from their event
    to the instant they start (on this machine they would not have been ready then;
    the simulation flies them from that instant all the same)."""
    made = plans[1:]
    seconds = np.array([p.compute_seconds for p in made], float)
    if seconds.size == 0:
        return {"replans": 0, "p50": None, "p95": None, "max": None, "late": 0}
    late = sum(1 for p in made if p.used and p.made_at + p.compute_seconds > p.start.t)
    return {"replans": int(seconds.size), "p50": float(np.percentile(seconds, 50)),
            "p95": float(np.percentile(seconds, 95)), "max": float(seconds.max()),
            "late": late}


def flight_metrics(scenario: Scenario, flown: Trajectory, plans: list[PlanRecord]
                   | tuple[PlanRecord, ...], pieces: tuple[Piece, ...]) -> dict[str, Any]:
    """Distance, time and cost (eq. 1) of the flown trajectory, its clearance from the
    truth, and the plans: how many were made in flight, used, fallbacks, and the
    replanning latency."""
    from ..geometry.clearance import clearance_metrics

    out: dict[str, Any] = dict(flown.metrics(scenario.cost.kd, scenario.cost.kt))
    if scenario.obstacles:
        out.update(clearance_metrics(scenario.world, flown.t, flown.points, flown.v))
    used = {p.plan for p in pieces}
    out.update({
        "plans_used": len(used),
        "fallbacks": sum(1 for i in used if plans[i].kind == "fallback"),
        "replan_latency": latency_summary(tuple(plans)),
    })
    return out
