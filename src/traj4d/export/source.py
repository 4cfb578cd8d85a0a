"""What every export format reads: the scenario, the trajectory to fly, its dense samples."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from functools import cached_property

from ..geography import Origin
from ..scenario import Scenario
from ..trajectory import Trajectory
from .samples import TrackSamples, dense_samples


@dataclass(frozen=True)
class Source:
    """The trajectory to export (``kind`` says which of the result's) and its scenario.

    The formats ask for ``origin`` and ``start_time`` only when they declared
    needing them (``NEEDS``), which :func:`traj4d.export.export_text` checked."""

    scenario: Scenario
    trajectory: Trajectory
    kind: str  # "refined" or "coarse"
    tolerance: float

    @cached_property
    def samples(self) -> TrackSamples:
        """The dense samples (:mod:`.samples`), with latitudes when there is an origin."""
        return dense_samples(self.trajectory, self.scenario.units, self.scenario.origin,
                             self.tolerance)

    @property
    def origin(self) -> Origin:
        assert self.scenario.origin is not None, "the format declared it needs an origin"
        return self.scenario.origin

    @property
    def start_time(self) -> datetime:
        assert self.scenario.start_time is not None, "the format declared it needs start_time"
        return self.scenario.start_time

    @property
    def name(self) -> str:
        return self.scenario.name
