"""
Many sightings against one flight plan: each one's peak, or each group's combined peak.

What a restricted-area map asks of every cell: the peak of the update of one sighting there
(what ``assess`` gives for a scenario with that one sighting), from an :class:`Assessor`
that shares the flight plan's precomputation with every call.  Sightings proved out of
reach (:mod:`.out_of_reach`) are not planned: their series is 0 throughout, their peak 0 at
their first output time, as ``assess`` gives it, and their mode :data:`OUT_OF_REACH`.  The
others are planned and evaluated together, in batches of ``batch`` sightings.

What a departure's hold advice asks (:func:`combined_peaks`): groups of sightings, one per
drone (the drones' fixes as seen for one liftoff delay), and the peak of each group's
:func:`.combine`; the groups' sightings are planned together in the same batches.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np

from .assessment import Assessor
from .combined_risk import combine
from .out_of_reach import out_of_reach
from .peak import Peak
from ..scenario.limits import MAX_SAMPLES
from ..scenario.model import Sighting
from ..scenario.time_grid import sample_range, sample_times

OUT_OF_REACH = 'out_of_reach'
BATCH = 64      # sightings planned and evaluated together (bounds the series held at once)
#: combined_peaks: the most output samples of one batch's series, as many as one update may
#: have (a sighting long before liftoff has many, its samples on the ground included).
BATCH_SAMPLES = MAX_SAMPLES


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


class _ZeroSeries(NamedTuple):
    """The series of a sighting proved out of reach: 0 at every output time (as combined)."""

    t: np.ndarray
    probability: np.ndarray
    first_sample: int


def combined_peaks(assessor: Assessor, groups: Sequence[Sequence[Sighting]],
                   batch: int = BATCH, batch_samples: int = BATCH_SAMPLES) -> list[Peak]:
    """
    Return per group the peak of :func:`.combine` of its sightings' updates.

    Each group is the sightings of independent drones, each update what ``assess`` gives
    for that one sighting; ``Peak(None, None)`` for a group whose combination has no sample
    (a sighting after the last output time). Sightings proved out of reach count as their
    exact series, 0 throughout; the others are planned and evaluated together, whole groups
    at a time, at most ``batch`` sightings and ``batch_samples`` output samples a batch
    (or one group). Raises ValueError for an empty group, and whatever
    :meth:`Assessor.updates` raises.
    """
    if any(not group for group in groups):
        raise ValueError('a group without sightings has no combination')
    scenario = assessor.scenario
    flat = [s for group in groups for s in group]
    far = out_of_reach(scenario, assessor.aircraft, flat)
    samples = [sum(max(last - first + 1, 0) for first, last in (
        sample_range(s.t, scenario.time_step, scenario.horizon) for s in group))
        for group in groups]
    peaks: list[Peak] = []
    start = offset = 0
    while start < len(groups):
        stop, size, held = start, 0, 0
        while stop < len(groups) and (size == 0 or (size + len(groups[stop]) <= batch and
                                                    held + samples[stop] <= batch_samples)):
            size, held = size + len(groups[stop]), held + samples[stop]
            stop += 1
        peaks += _batch_peaks(assessor, groups[start:stop], far[offset:offset + size])
        start, offset = stop, offset + size
    return peaks


def _batch_peaks(assessor: Assessor, groups: Sequence[Sequence[Sighting]],
                 far: np.ndarray) -> list[Peak]:
    """Return :func:`combined_peaks` of some groups, ``far`` their flat out-of-reach flags."""
    flat = [s for group in groups for s in group]
    near = np.flatnonzero(~far)
    series: list = [None] * len(flat)
    for i, update in zip(near, assessor.updates([flat[i] for i in near])):
        series[i] = update
    scenario = assessor.scenario
    for i in np.flatnonzero(far):
        first, last = sample_range(flat[i].t, scenario.time_step, scenario.horizon)
        t = sample_times(first, last, scenario.time_step)
        series[i] = _ZeroSeries(t, np.zeros(len(t)), first)
    peaks, k = [], 0
    for group in groups:
        peaks.append(combine(series[k:k + len(group)]).peak)
        k += len(group)
    return peaks
