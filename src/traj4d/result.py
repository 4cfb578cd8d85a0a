"""The outcome of planning: status, message, coarse and refined trajectories, metrics.

``status`` is one of ``ok``, ``no_path``, ``timeout``, ``refine_failed``
(RESULT-FORMAT.md). A Result is truthy only when ``status == "ok"`` (like OMPL's
PlannerStatus), so ``if traj4d.plan(s): ...`` reads naturally.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .trajectory import Trajectory

STATUSES = ("ok", "no_path", "timeout", "refine_failed")


@dataclass(frozen=True)
class Result:
    scenario: str
    status: str
    message: str = ""
    coarse: Trajectory = field(default_factory=Trajectory.empty)
    refined: Trajectory = field(default_factory=Trajectory.empty)
    metrics: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")

    def __bool__(self) -> bool:
        return self.status == "ok"

    @property
    def best(self) -> Trajectory:
        """The trajectory to fly: the refined one when there is one and it is not
        costlier than the coarse one (``metrics["refine_preferred"]``), else the coarse."""
        if self.refined.is_empty or self.metrics.get("refine_preferred") == "coarse":
            return self.coarse
        return self.refined
