"""
A computed map: the per-cell arrays, what follows from them, and their xarray Dataset.

Arrays have the shape (level, y, x) of :attr:`MapGrid.shape`.  ``ceiling`` is per grid
point: the highest level up to which the peak stays below the threshold at every level
(0 where the lowest level is at or above it), in the spirit of the FAA's facility maps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .compute import MODES
from .geodesy import LocalFrame
from ...core import MapGrid, Scenario


@dataclass(eq=False)
class RiskMap:
    """The map of a scenario; :meth:`to_xarray` gives it as a CF Dataset."""

    scenario: Scenario
    peak: np.ndarray             # peak collision probability
    peak_time: np.ndarray        # its time, s since liftoff
    mode: np.ndarray             # planning mode, an index into MODES
    sighting_time: np.ndarray    # the sighting time (s since liftoff) of the worst peak
    frame: LocalFrame
    seconds: float = 0.0         # computing time of this run
    computed_cells: int = 0      # cells computed in this run (the others resumed)
    executor: str = 'serial'
    files: dict[str, str] = field(default_factory=dict)   # output name -> path

    @property
    def grid(self) -> MapGrid:
        """Return the map's grid."""
        return self.scenario.map_grid

    @property
    def threshold(self) -> float:
        """Return the boundary's probability."""
        return self.grid.threshold

    @property
    def above(self) -> np.ndarray:
        """Return where the peak is at or above the threshold (level, y, x)."""
        return self.peak >= self.threshold

    @property
    def ceiling(self) -> np.ndarray:
        """Return the safe ceiling of every grid point, in m, shape (y, x)."""
        below = np.cumprod(~self.above, axis=0).astype(bool)     # below at every level so far
        count = below.sum(axis=0)
        levels = np.concatenate(([0.0], np.asarray(self.grid.levels)))
        return levels[count]

    def runway_distance(self) -> np.ndarray:
        """Return each grid point's horizontal distance (m) from the runway (y, x)."""
        a, b = (np.asarray(e, dtype=float) for e in self.scenario.airport.runway)
        x, y = np.meshgrid(self.grid.xs, self.grid.ys)
        d = b - a
        s = np.clip(((x - a[0]) * d[0] + (y - a[1]) * d[1]) / float(d @ d), 0.0, 1.0)
        return np.hypot(x - a[0] - s * d[0], y - a[1] - s * d[1])

    def level_stats(self) -> list[dict[str, Any]]:
        """
        Return per level: cells at or above the threshold, their area, reach, the peak.

        Where those cells reach the grid's edge (``reaches_grid_edge``) the area and the
        reach are only lower bounds: the map is too small.
        """
        area = self.grid.step ** 2 / 1e6
        distance = self.runway_distance()
        out = []
        for k, level in enumerate(self.grid.levels):
            above = self.above[k]
            edge = bool(above[0].any() or above[-1].any() or above[:, 0].any()
                        or above[:, -1].any())
            out.append({'level_m': level, 'cells_above': int(above.sum()),
                        'area_km2': float(above.sum() * area),
                        'reach_km': float(distance[above].max() / 1e3) if above.any() else 0.0,
                        'max_peak': float(self.peak[k].max()),
                        'reaches_grid_edge': edge})
        return out

    def to_xarray(self) -> Any:
        """Return the map as an xarray Dataset following the CF conventions."""
        from .netcdf_out import dataset
        return dataset(self)


def mode_names(codes: np.ndarray) -> np.ndarray:
    """Return the planning modes' names of mode codes."""
    return np.asarray(MODES, dtype=object)[codes]
