"""
The map's cells and the chunks they are computed in.

Cells are numbered in the order (level, y, x) of the output arrays; a chunk is a run of
``chunk_cells`` consecutive cells.  The chunks depend only on the map and the chunk size,
never on the workers: the same chunk is the same computation wherever it runs, so results
are identical serial, local-parallel and on a cluster.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core import MapGrid

CHUNK_CELLS = 256       # about a second of work per chunk on one core


@dataclass(frozen=True)
class Chunk:
    """The cells ``start`` .. ``stop - 1`` of a map (flat (level, y, x) order)."""

    index: int
    start: int
    stop: int

    @property
    def cells(self) -> int:
        """Return how many cells it holds."""
        return self.stop - self.start


def chunks(grid: MapGrid, chunk_cells: int = CHUNK_CELLS) -> list[Chunk]:
    """Return the chunks of a map, in cell order."""
    total = grid.cells
    return [Chunk(k, start, min(start + chunk_cells, total))
            for k, start in enumerate(range(0, total, chunk_cells))]


def positions(grid: MapGrid, start: int, stop: int) -> np.ndarray:
    """Return the drone positions, (n, 3), of the cells ``start`` .. ``stop - 1``."""
    level, j, i = np.unravel_index(np.arange(start, stop), grid.shape)
    return np.column_stack((grid.xs[i], grid.ys[j], np.asarray(grid.levels)[level]))
