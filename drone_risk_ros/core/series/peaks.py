"""
Many sightings against one flight plan: each one's peak probability, its time and mode.

What a restricted-area map asks of every cell: the peak of the update of one sighting there
(what ``assess`` gives for a scenario with that one sighting), from an :class:`Assessor`
that shares the flight plan's precomputation with every call.  Sightings proved out of
reach (:mod:`.out_of_reach`) are not planned: their series is 0 throughout, their peak 0 at
their first output time, as ``assess`` gives it, and their mode :data:`OUT_OF_REACH`.  The
others are planned and evaluated together, in batches of ``batch`` sightings.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .assessment import Assessor
from .out_of_reach import out_of_reach
from ..scenario.time_grid import sample_range

OUT_OF_REACH = 'out_of_reach'
BATCH = 64      # sightings planned and evaluated together (bounds the series held at once)


@dataclass(frozen=True, eq=False)
class Peaks:
    """Per sighting: the peak probability, its (first) time (s since liftoff) and mode."""

    probability: np.ndarray
    t: np.ndarray
    modes: tuple[str, ...]

    @property
    def reached(self) -> np.ndarray:
        """Return where the sighting was planned (not proved out of reach)."""
        return np.array([m != OUT_OF_REACH for m in self.modes], dtype=bool)


def sighting_peaks(assessor: Assessor, sightings: Sequence, batch: int = BATCH) -> Peaks:
    """Return the peak of each sighting's update (see the module's docstring)."""
    scenario = assessor.scenario
    n = len(sightings)
    probability, t = np.zeros(n), np.empty(n)
    modes = [OUT_OF_REACH] * n
    far = out_of_reach(scenario, assessor.aircraft, sightings)
    for i in np.flatnonzero(far):
        first, _ = sample_range(sightings[i].t, scenario.time_step, scenario.horizon)
        t[i] = first * scenario.time_step      # the first output time, as sample_times has it
    near = np.flatnonzero(~far)
    for start in range(0, len(near), batch):
        chosen = near[start:start + batch]
        for i, update in zip(chosen, assessor.updates([sightings[i] for i in chosen])):
            peak = update.peak
            probability[i], t[i], modes[i] = peak.value, peak.time_or_nan, update.mode
    return Peaks(probability, t, tuple(modes))
