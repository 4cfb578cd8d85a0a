"""The independent check of a fleet result: every vehicle against the world and its
limits, every pair against the separation, recomputed from the trajectories alone."""

from __future__ import annotations

from typing import Literal

from ..geometry.traffic import Separation, pairwise_approaches
from ..result import Status
from ..trajectory import Trajectory
from ..verification import verify
from .record import FleetRecord
from .spec import Fleet


def verify_fleet(fleet: Fleet, record: FleetRecord) -> list[str]:
    """Every broken promise of ``record`` (a fleet result of ``fleet``), one line each:
    a vehicle missing or unknown, a planned trajectory that fails its own scenario's
    verifier, two flights that lose the fleet's separation (exact, whatever the
    record's own pair table says). Empty when the record is good."""
    problems: list[str] = []
    known = {v.name: v for v in fleet.vehicles}
    for name in record.results:
        if name not in known:
            problems.append(f"{name}: not a vehicle of the fleet")
    for name in known:
        if name not in record.results:
            problems.append(f"{name}: missing from the result")
    if (record.lateral, record.vertical) != (fleet.lateral, fleet.vertical):
        problems.append(f"separation: the result keeps {record.lateral:g} lateral and"
                        f" {record.vertical:g} vertical, the fleet asks for"
                        f" {fleet.lateral:g} and {fleet.vertical:g}")
    flights, names = [], []
    for name, result in record.results.items():
        veh = known.get(name)
        if veh is None or result.status not in (Status.OK, Status.REFINE_FAILED):
            continue
        kinds: tuple[tuple[Trajectory, Literal["coarse", "refined"]], ...] = (
            (result.coarse, "coarse"), (result.refined, "refined"))
        for traj, kind in kinds:
            if traj.is_empty:
                continue
            check = verify(veh.scenario, traj, kind=kind)
            problems.extend(f"{name}: {v.message}" for v in check.violations)
        flights.append(result.best)
        names.append(name)
    separation = Separation(lateral=fleet.lateral, vertical=fleet.vertical)
    for i, j, ap in pairwise_approaches(flights, separation, hold_start=False,
                                        hold_end=False):
        if ap.lost:
            problems.append(f"{names[i]} and {names[j]} lose separation at t = {ap.time:.3f} s"
                            f" ({ap.horizontal:.3f} apart horizontally, {ap.vertical:.3f}"
                            " vertically)")
    return problems
