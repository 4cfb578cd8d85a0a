"""A table with one row per grid point the search reaches: compact, not over the 4-D grid."""

from __future__ import annotations

import numpy as np


class CellTable:
    """``data[rows(cells), column]``: a 2-D array of ``width`` columns, filled with
    ``fill``, whose rows are handed out to grid points on first use (a dense int32
    map from grid point to row), and which doubles when it runs out of rows."""

    def __init__(self, n_cells: int, width: int, fill: int, dtype) -> None:
        self.row_of_cell = np.full(n_cells, -1, dtype=np.int32)
        self.data = np.full((64, width), fill, dtype=dtype)
        self.fill = fill
        self.n_rows = 0

    def rows(self, cells: np.ndarray) -> np.ndarray:
        """The rows of ``cells``, allocating them for grid points seen the first time."""
        r = self.row_of_cell[cells]
        new = r < 0
        if new.any():
            fresh = np.unique(cells[new])
            k = fresh.size
            while self.n_rows + k > self.data.shape[0]:
                self.data = np.concatenate([self.data, np.full_like(self.data, self.fill)])
            self.row_of_cell[fresh] = np.arange(self.n_rows, self.n_rows + k, dtype=np.int32)
            self.n_rows += k
            r = self.row_of_cell[cells]
        return r
