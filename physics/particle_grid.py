"""ParticleGrid: where a panel's particles sit in its grid of thread crossings.

A panel is meshed as a grid of ``rows × cols`` thread crossings in its flat pattern (a Coons
patch, a rectangle, or a rectangle clipped to an outline, e.g. the Cusick drape's circular
specimen cut from straight threads). The grid keeps, for every crossing, the global index
of its particle, or −1 where the clipped outline leaves none. The thread-line preconditioner
(physics.linalg.lines) and the coarse level (physics.linalg.coarse) read the grids' layout
from here.
"""

from typing import NamedTuple

import numpy as np


class ParticleGrid(NamedTuple):
    """``ids`` : (rows, cols) int, the global particle index at each crossing, −1 where the grid
    has no particle; the builder numbers a grid's particles consecutively in row-major order
    (a full grid: ``offset + r·cols + c``)."""

    ids: np.ndarray

    @property
    def rows(self) -> int:
        return self.ids.shape[0]

    @property
    def cols(self) -> int:
        return self.ids.shape[1]

    def row_runs(self) -> list[np.ndarray]:
        """The particle sequences along every row (a row that the outline interrupts gives
        one run per stretch of consecutive particles)."""
        return _runs(self.ids)

    def column_runs(self) -> list[np.ndarray]:
        """The particle sequences along every column, as :meth:`row_runs`."""
        return _runs(self.ids.T)


def _runs(lines: np.ndarray) -> list[np.ndarray]:
    runs = []
    for line in lines:
        present = np.concatenate([[0], (line >= 0).astype(np.int8), [0]])
        edges = np.flatnonzero(np.diff(present))
        runs.extend(line[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True))
    return runs


def cell_corners(cells: np.ndarray) -> np.ndarray:
    """(rows, cols) bool of the crossings at a corner of any cell marked in ``cells``, a
    (rows − 1, cols − 1) bool array."""
    cells = np.asarray(cells, dtype=bool)
    rows, cols = cells.shape[0] + 1, cells.shape[1] + 1
    corners = np.zeros((rows, cols), dtype=bool)
    for dr in (0, 1):
        for dc in (0, 1):
            corners[dr:rows - 1 + dr, dc:cols - 1 + dc] |= cells
    return corners
