"""
Computing one chunk: the worst peak of each cell over the map's sighting times.

Each cell is a sighting at every sighting time, with the scenario's default sighting
covariance, assessed by :func:`drone_risk_ros.core.sighting_peaks` (what ``drone-risk
assess`` gives for the scenario with that one sighting).  A worker keeps one Assessor per
scenario, so that every chunk it computes shares the flight plan's precomputation.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from .cells import positions
from ...core import Assessor, COLLISION_COURSE, Scenario, Sighting, sighting_peaks
from ...core import CLOSEST_APPROACH, ENVELOPE, GIVEN, MIXED, OUT_OF_REACH

#: The planning modes by code, as the outputs store them.
MODES = (COLLISION_COURSE, ENVELOPE, CLOSEST_APPROACH, GIVEN, MIXED, OUT_OF_REACH)
_CODES = {m: k for k, m in enumerate(MODES)}

#: A chunk's result: arrays over its cells.
FIELDS = ('peak', 'peak_time', 'mode', 'sighting_time')

_assessors: dict[str, Assessor] = {}
_lock = threading.Lock()


def assessor_for(key: str, scenario: Scenario) -> Assessor:
    """Return this process's Assessor of the scenario ``key`` (made once)."""
    with _lock:
        if key not in _assessors:
            _assessors.clear()          # one map at a time: keep no stale flight plan
            _assessors[key] = Assessor(scenario)
        return _assessors[key]


def compute_chunk(assessor: Assessor, start: int, stop: int) -> dict[str, np.ndarray]:
    """
    Return the worst over the sighting times of the cells ``start`` .. ``stop - 1``.

    The worst is the largest peak; of equal peaks (0 far out) the earliest sighting time
    in the map's list.
    """
    scenario = assessor.scenario
    grid = scenario.map_grid
    points = positions(grid, start, stop)
    times = grid.sighting_times
    cov = scenario.drone.sighting_covariance
    sightings = [Sighting(t, p, cov) for p in points for t in times]
    peaks = sighting_peaks(assessor, sightings)
    shape = (len(points), len(times))
    p = peaks.probability.reshape(shape)
    worst = np.argmax(p, axis=1)          # the first of equal maxima
    rows = np.arange(len(points))
    codes = np.array([_CODES[m] for m in peaks.modes], dtype=np.int8).reshape(shape)
    return {'peak': p[rows, worst], 'peak_time': peaks.t.reshape(shape)[rows, worst],
            'mode': codes[rows, worst], 'sighting_time': np.asarray(times)[worst]}


def run_chunk(key: str, scenario: Any, start: int, stop: int) -> dict[str, np.ndarray]:
    """Compute a chunk with this process's Assessor of ``scenario`` (a task's entry)."""
    return compute_chunk(assessor_for(key, scenario), start, stop)
