"""
The restricted-area map a scenario describes (its ``map:`` section) and the airport's place.

``map:`` gives the grid of drone positions in the scenario frame (``x`` and ``y``: [first,
last] in m, ``step``), the altitude ``levels`` (m, the scenario frame's z), the
``sighting_times`` (s since liftoff; each cell is assessed at each and the worst kept) and
the ``threshold`` (null: the alert threshold, :data:`ALERT_THRESHOLD`).  The grid points are
``first + i * step`` up to ``last`` (within 1e-9 of a step).  ``airport:`` places the frame
on the Earth: its origin at ``latitude``, ``longitude`` (WGS84 deg; both null: the outputs
stay in the local frame) and ``elevation`` (m above the WGS84 ellipsoid), x east, y north,
z up (the local east-north-up frame there); and the ``runway``'s two ends in the frame.

Checked here, with the bounds of :mod:`.limits`; :func:`check_map_work` checks the map
against the rest of the scenario (times before the horizon, the work of each update).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, TYPE_CHECKING

import numpy as np

from .checks import number, ScenarioError, Section, shown
from .limits import (ALERT_THRESHOLD, MAX_MAP_ASSESSMENTS, MAX_MAP_CELLS, MAX_MAP_LEVELS,
                     MAX_MAP_TIMES, NUMBER_BOUNDS)
from .time_grid import SNAP
from .work import check_work

if TYPE_CHECKING:
    from .model import Scenario

__all__ = ['Airport', 'AIRPORT_KEYS', 'build_airport', 'build_map', 'check_map_work',
           'MAP_KEYS', 'MapGrid']

MAP_KEYS = {'x', 'y', 'step', 'levels', 'sighting_times', 'threshold'}
AIRPORT_KEYS = {'latitude', 'longitude', 'elevation', 'runway'}


@dataclass(frozen=True)
class MapGrid:
    """The cells of a map: grid points x levels, each assessed at every sighting time."""

    x: tuple[float, float]
    y: tuple[float, float]
    step: float
    levels: tuple[float, ...]
    sighting_times: tuple[float, ...]
    threshold: float

    @staticmethod
    def _points(first: float, last: float, step: float) -> np.ndarray:
        return first + step * np.arange(_count(first, last, step), dtype=float)

    @property
    def xs(self) -> np.ndarray:
        """Return the grid's x coordinates (m), increasing."""
        return self._points(*self.x, self.step)

    @property
    def ys(self) -> np.ndarray:
        """Return the grid's y coordinates (m), increasing."""
        return self._points(*self.y, self.step)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Return (levels, y points, x points): the shape of every per-cell array."""
        return (len(self.levels), _count(*self.y, self.step), _count(*self.x, self.step))

    @property
    def cells(self) -> int:
        """Return the number of cells: grid points x levels."""
        return int(np.prod(self.shape))


@dataclass(frozen=True)
class Airport:
    """Where the scenario frame lies: its origin's WGS84 position (or None) and the runway."""

    latitude: float | None
    longitude: float | None
    elevation: float
    runway: tuple[tuple[float, float], tuple[float, float]]

    @property
    def geodetic(self) -> bool:
        """Return whether the frame has a place on the Earth (outputs also in WGS84)."""
        return self.latitude is not None


def _count(first: float, last: float, step: float) -> int:
    return int(math.floor((last - first) / step + SNAP)) + 1


def _numbers(section: Section, name: str, least: int, most: int) -> tuple[float, ...]:
    """Return the list of numbers ``name``, with ``least`` to ``most`` items."""
    raw, key = section.raw(name), section.key(name)
    if not isinstance(raw, (list, tuple)) or not least <= len(raw) <= most:
        count = f'{least}' if least == most else f'{least} to {most}'
        raise ScenarioError(f'{key}: must be a list of {count} numbers (got {shown(raw)})')
    bounds = NUMBER_BOUNDS[section.rule(name) + '[]']
    return tuple(number(v, f'{key}[{i}]', bounds) for i, v in enumerate(raw))


def _increasing(section: Section, name: str, values: tuple[float, ...]) -> None:
    for i in range(1, len(values)):
        if values[i] <= values[i - 1]:
            raise ScenarioError(f'{section.key(name)}[{i}]: must be above the one before '
                                '(the list increases strictly)')


def build_map(top: Section) -> MapGrid:
    """Check the ``map`` section of a merged scenario and return its grid."""
    m = top.child('map', MAP_KEYS)
    x, y = _numbers(m, 'x', 2, 2), _numbers(m, 'y', 2, 2)
    _increasing(m, 'x', x)
    _increasing(m, 'y', y)
    step = m.number('step')
    levels = _numbers(m, 'levels', 1, MAX_MAP_LEVELS)
    _increasing(m, 'levels', levels)
    times = _numbers(m, 'sighting_times', 1, MAX_MAP_TIMES)
    _increasing(m, 'sighting_times', times)
    threshold = m.number('threshold') if m.has('threshold') else ALERT_THRESHOLD
    nx, ny = ((last - first) / step + 1 for first, last in (x, y))
    cells = nx * ny * len(levels)      # floats: a tiny step must not build a huge integer
    if cells > MAX_MAP_CELLS:
        raise ScenarioError(
            f'map.step: {nx:.0f} x {ny:.0f} grid points x {len(levels)} levels = {cells:.3g} '
            f'cells, above the limit of {MAX_MAP_CELLS:g}: raise map.step, narrow map.x or '
            'map.y, or give fewer levels')
    if cells * len(times) > MAX_MAP_ASSESSMENTS:
        raise ScenarioError(
            f'map.sighting_times: {cells:.0f} cells x {len(times)} sighting times = '
            f'{cells * len(times):.3g} assessments, above the limit of '
            f'{MAX_MAP_ASSESSMENTS:g}: give fewer sighting times or cells')
    return MapGrid(x, y, step, levels, times, threshold)


def build_airport(top: Section) -> Airport:
    """Check the ``airport`` section of a merged scenario."""
    a = top.child('airport', AIRPORT_KEYS)
    given = [a.has(k) for k in ('latitude', 'longitude')]
    if given[0] != given[1]:
        raise ScenarioError(f'{a.key("longitude" if given[0] else "latitude")}: give both '
                            'latitude and longitude, or neither (null)')
    lat = a.number('latitude') if given[0] else None
    lon = a.number('longitude') if given[1] else None
    if lat is not None and abs(lat) > 89.0:
        raise ScenarioError(f'{a.key("latitude")}: within 1 deg of a pole the local '
                            f'east-north frame is ill-defined (got {lat:g})')
    elevation = a.number('elevation')
    raw, key = a.raw('runway'), a.key('runway')
    if not isinstance(raw, (list, tuple)) or len(raw) != 2:
        raise ScenarioError(f"{key}: must be the runway's two ends, [[x, y], [x, y]] (m) "
                            f'(got {shown(raw)})')
    ends = tuple(_pair(end, f'{key}[{i}]') for i, end in enumerate(raw))
    if ends[0] == ends[1]:
        raise ScenarioError(f'{key}: the two ends must differ')
    return Airport(lat, lon, elevation, ends)


def _pair(value: Any, key: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ScenarioError(f'{key}: must be [x, y] (m) (got {shown(value)})')
    bounds = NUMBER_BOUNDS['airport.runway[][]']
    return tuple(number(v, f'{key}[{i}]', bounds) for i, v in enumerate(value))


def check_map_work(scenario: Scenario, grid: MapGrid) -> None:
    """
    Refuse (ScenarioError) a map that the scenario cannot assess.

    A sighting time at or after the horizon, or an update from one beyond the work limits
    of one assessment.
    """
    for i, t in enumerate(grid.sighting_times):
        if t >= scenario.horizon:
            raise ScenarioError(f'map.sighting_times[{i}]: must be before the horizon '
                                f'({scenario.horizon:g} s; got {t:g})')
        check_work(scenario, t)
