"""The map's short summary: cells, levels, area and reach per level, time, cells per second."""

from __future__ import annotations

from typing import Any, TYPE_CHECKING

import numpy as np

from . import uk_zone

if TYPE_CHECKING:
    from .result import RiskMap


def summary(result: RiskMap) -> dict[str, Any]:
    """Return the summary as a JSON-ready dict."""
    grid = result.grid
    x, y = np.meshgrid(grid.xs, grid.ys)
    frz = uk_zone.inside(result.scenario.airport.runway, x, y)
    area = grid.step ** 2 / 1e6
    levels = []
    for k, stats in enumerate(result.level_stats()):
        above = result.above[k]
        levels.append({**stats,
                       'area_outside_uk_frz_km2': float((above & ~frz).sum() * area),
                       'uk_frz_area_below_km2': float((frz & ~above).sum() * area)})
    return {
        'cells': grid.cells, 'grid_points': int(grid.cells // len(grid.levels)),
        'levels_m': list(grid.levels), 'step_m': grid.step,
        'x_m': list(grid.x), 'y_m': list(grid.y),
        'sighting_times_s': list(grid.sighting_times), 'threshold': grid.threshold,
        'frame': result.frame.describe(),
        'uk_frz_area_in_grid_km2': float(frz.sum() * area),
        'per_level': levels,
        'computed_cells': result.computed_cells, 'seconds': result.seconds,
        'cells_per_second': (result.computed_cells / result.seconds
                             if result.seconds > 0 else None),
        'executor': result.executor,
        'files': dict(result.files),
    }


def summary_text(data: dict[str, Any]) -> str:
    """Return the summary as a few lines of text."""
    rate = data['cells_per_second']
    lines = [f'{data["cells"]} cells: {data["grid_points"]} grid points ({data["step_m"]:g} m) '
             f'x {len(data["levels_m"])} levels, sighting times '
             f'{", ".join(f"{t:g}" for t in data["sighting_times_s"])} s; threshold '
             f'{data["threshold"]:g}',
             data['frame'],
             f'{"level [m]":>9}  {"area [km2]":>10}  {"reach [km]":>10}  {"max peak":>9}'
             f'  {"outside UK FRZ [km2]":>20}']
    for s in data['per_level']:
        lines.append(f'{s["level_m"]:9g}  {s["area_km2"]:10.2f}  {s["reach_km"]:10.2f}  '
                     f'{s["max_peak"]:9.3g}  {s["area_outside_uk_frz_km2"]:20.2f}')
    cut = [f'{s["level_m"]:g}' for s in data['per_level'] if s['reaches_grid_edge']]
    if cut:
        lines.append(f'at {", ".join(cut)} m the area reaches the grid\'s edge: area and reach '
                     'there are lower bounds (widen map.x / map.y)')
    lines.append(f'computed {data["computed_cells"]} cells in {data["seconds"]:.1f} s'
                 + (f' ({rate:.0f} cells/s, {data["executor"]})' if rate else ''))
    return '\n'.join(lines)
