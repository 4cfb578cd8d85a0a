"""The discretized 4-D search space (paper section V.C, eq. 26-35).

The grid itself (frame, spacings, the altitude rule, index <-> coordinates, the
goal's grid point, which grid points exist for odd and even ``ny``) is defined
once in :mod:`traj4d.grid`; :class:`SearchSpace` is that grid as the search
builds it from a scenario, and reads it through the same attributes.
"""

from __future__ import annotations

from ..grid import SearchGrid
from ..scenario import Scenario


class SearchSpace(SearchGrid):
    """The scenario's :class:`~traj4d.grid.SearchGrid`, as the search reads it."""

    __slots__ = ()

    @classmethod
    def from_scenario(cls, s: Scenario) -> SearchSpace:
        """The grid of ``s`` (the same one as ``s.search_grid``)."""
        return cls.build(s.start, s.goal, s.space, s.grid)
