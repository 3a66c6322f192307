"""
The map's picture: one panel per level, log10 of the peak, the threshold's boundary.

Each panel shows the runway, the departure's ground track, the boundary at the threshold
(the cells' union, as the GeoJSON has it), its area and its farthest reach from the
runway; the UK Flight Restriction Zone's outline when asked.  In the scenario frame (km).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import uk_zone
from .boundary import cell_polygons
from ...core import output_times

if TYPE_CHECKING:
    from .result import RiskMap

FLOOR = 1e-8        # peaks below this share the lowest colour


def draw(result: RiskMap, path: Path, show_uk_zone: bool = False) -> None:
    """Draw the map into ``path`` (PNG or SVG by its suffix)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    grid = result.grid
    n = len(grid.levels)
    columns = min(n, 3)
    rows = math.ceil(n / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(5.2 * columns, 4.4 * rows),
                             squeeze=False, constrained_layout=True)
    half = 0.5 * grid.step
    extent = np.array([grid.xs[0] - half, grid.xs[-1] + half,
                       grid.ys[0] - half, grid.ys[-1] + half]) / 1e3
    scenario = result.scenario
    track = scenario.aircraft.flight_plan.position(
        output_times(0.0, scenario.time_step, scenario.horizon))[:, :2] / 1e3
    runway = np.asarray(scenario.airport.runway) / 1e3
    image = None
    for k, stats in enumerate(result.level_stats()):
        ax = axes[k // columns][k % columns]
        values = np.log10(np.maximum(result.peak[k], FLOOR))
        image = ax.imshow(values, origin='lower', extent=extent, vmin=math.log10(FLOOR),
                          vmax=0.0, cmap='magma', interpolation='nearest')
        for polygon in cell_polygons(result.above[k], grid.xs, grid.ys, grid.step):
            for ring in polygon:
                ax.plot(ring[:, 0] / 1e3, ring[:, 1] / 1e3, color='tab:cyan', lw=1.0)
        if show_uk_zone:
            for part in uk_zone.outlines(scenario.airport.runway):
                ax.plot(part[:, 0] / 1e3, part[:, 1] / 1e3, color='lime', lw=1.0,
                        ls='--')
        ax.plot(track[:, 0], track[:, 1], color='white', lw=1.2)
        ax.plot(runway[:, 0], runway[:, 1], color='red', lw=3.0, solid_capstyle='butt')
        ax.set_title(f'z = {stats["level_m"]:g} m: {stats["area_km2"]:.1f} km$^2$, reach '
                     f'{stats["reach_km"]:.1f} km', fontsize=10)
        ax.set_xlabel('x, east (km)')
        ax.set_ylabel('y, north (km)')
        ax.set_xlim(extent[:2])
        ax.set_ylim(extent[2:])
        ax.set_aspect('equal')
    for k in range(n, rows * columns):
        axes[k // columns][k % columns].axis('off')
    bar = fig.colorbar(image, ax=axes, shrink=0.8)
    bar.set_label('log10 peak collision probability')
    zone = ', UK FRZ dashed' if show_uk_zone else ''
    fig.suptitle(f'Peak collision probability of a drone sighted at each point; boundary '
                 f'at P = {result.threshold:g} (cyan), departure (white), runway (red)'
                 f'{zone}', fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)
