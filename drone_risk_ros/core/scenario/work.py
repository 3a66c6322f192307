"""
How much an assessment computes, estimated and refused before any computing starts.

The output times are the multiples of ``time_step`` since liftoff from the first one at or
after the start (a sighting) to the horizon, included within 1e-9 of a step.  Every course
is evaluated at every airborne output time (P = 0 on the ground), so the work of one update
is its airborne samples times the number of courses planned, at most
``planning.max_trajectories`` (one for a known drone trajectory).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .checks import ScenarioError
from .limits import (MAX_COURSE_SAMPLES, MAX_SAMPLES, MAX_TOTAL_COURSE_SAMPLES,
                     MAX_TOTAL_COURSES, MAX_TOTAL_SAMPLES)
from .number_text import count_text, number_text
from .time_grid import sample_range

if TYPE_CHECKING:
    from .model import Scenario

_EXACT = 2.0 ** 52      # grid indices up to this are exact floats


def sample_count(start: float, time_step: float, horizon: float) -> float:
    """
    Return the number of output samples from ``start`` to ``horizon``.

    A float: for a tiny time step the count can be far beyond any integer worth holding
    (even inf), and is then computed without rounding to the grid.
    """
    if abs(horizon / time_step) >= _EXACT or abs(start / time_step) >= _EXACT:
        return max((horizon - start) / time_step, 0.0)
    first, last = sample_range(start, time_step, horizon)
    return float(max(last - first + 1, 0))


def courses_at_most(scenario: Scenario) -> tuple[int, str]:
    """Return the most courses one update plans, and what sets that number."""
    if scenario.drone.trajectory is not None:
        return 1, "the drone's known trajectory"
    return scenario.planning.max_trajectories, 'planning.max_trajectories'


def update_work(scenario: Scenario, start: float) -> tuple[float, float, float]:
    """Return (output samples, airborne samples, course-samples) of an update at ``start``."""
    samples = sample_count(start, scenario.time_step, scenario.horizon)
    airborne = sample_count(max(start, 0.0), scenario.time_step, scenario.horizon)
    return samples, airborne, airborne * courses_at_most(scenario)[0]


def check_work(scenario: Scenario, start: float) -> None:
    """Refuse (ScenarioError) an update from ``start`` (s since liftoff) beyond the limits."""
    samples, airborne, work = update_work(scenario, start)
    to_horizon = f'to the horizon ({number_text(scenario.horizon)} s)'
    if samples > MAX_SAMPLES:
        raise ScenarioError(
            f'time_step: {count_text(samples)} output samples from t = {number_text(start)} s '
            f'{to_horizon}, above the limit of {number_text(MAX_SAMPLES)}: raise time_step or '
            'shorten the horizon')
    if work > MAX_COURSE_SAMPLES:
        courses, why = courses_at_most(scenario)
        raise ScenarioError(
            f'time_step: {count_text(airborne)} output samples from t = '
            f'{number_text(max(start, 0.0))} s {to_horizon} x up to {courses} courses ({why}) '
            f'= {count_text(work)} course-samples, above the limit of '
            f'{number_text(MAX_COURSE_SAMPLES)}: raise time_step, shorten the '
            'horizon or lower planning.max_trajectories')


def check_total_work(scenario: Scenario) -> None:
    """
    Refuse (ScenarioError) a scenario whose updates together exceed the total limits.

    Each sighting is an update evaluated from itself to the horizon, with its own courses,
    so many sightings multiply the work even when each update is within the limits of
    :func:`check_work`.
    """
    sightings = scenario.drone.sightings
    if len(sightings) < 2:
        return
    works = [update_work(scenario, s.t) for s in sightings]
    courses, why = courses_at_most(scenario)
    totals = ((sum(w[0] for w in works), MAX_TOTAL_SAMPLES, 'output samples'),
              (sum(w[2] for w in works), MAX_TOTAL_COURSE_SAMPLES, 'course-samples'),
              (len(sightings) * courses, MAX_TOTAL_COURSES, f'courses (up to {courses} each, '
                                                            f'{why})'))
    for total, limit, what in totals:
        if total > limit:
            raise ScenarioError(
                f'drone.sightings: {len(sightings)} sightings, each evaluated to the horizon, '
                f'make {count_text(total)} {what} in all, above the limit of '
                f'{number_text(limit)}: give fewer '
                'sightings, raise time_step, shorten the horizon or lower '
                'planning.max_trajectories')
