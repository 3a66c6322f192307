"""
The family of drone courses from one sighting and the weight of each (paper Eq. 19-20).

The collision tolerance L runs over [0, r_min] and every L gives one worst-case course;
the probability series is the mean of the courses' P(t; L) over L.

``paper_family`` is Eq. 19-20 as printed: the plain mean over an even grid of M courses,
M grown 2, 3, 5, 9, ... until the mean changes by at most epsilon of its peak.  Its limit
for M -> infinity is the integral that :mod:`.tolerance_quadrature` computes directly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .encounter import Encounter
from ..planning.planner import CoursePlanner, Courses, DronePerformance
from ..planning.tolerance_pieces import mode_changes, ModeChange, tolerance_pieces
from ..scenario.model import Scenario, Sighting


@dataclass(frozen=True, eq=False)
class Family:
    """Courses, their weights (summing to 1), the weighted series, the courses at the ends."""

    courses: Courses
    weights: np.ndarray
    probability: np.ndarray
    converged: bool
    ends: Courses          # the courses at L = 0 and L = r_min (paper: gamma_0, gamma_rmin)
    mode_changes: tuple[ModeChange, ...] = ()   # where the mode changes along L (see Update)


def course_planner(scenario: Scenario, sighting: Sighting) -> CoursePlanner:
    """Return the planner of the courses from one sighting."""
    d = scenario.drone
    return CoursePlanner(scenario.aircraft.flight_plan, sighting.t, sighting.position,
                         DronePerformance(d.speed, d.max_climb_rate, d.max_descent_rate),
                         scenario.horizon, scenario.min_collision_radius)


def tolerance_levels(r_min: float, max_trajectories: int) -> list[np.ndarray]:
    """
    Nested tolerance grids over [0, r_min]: 2, 3, 5, 9, ... points, capped at the maximum.

    Each level adds the midpoints of the previous one: a coarser level is a subset of the
    finer ones, so growing M never evaluates a course twice.
    """
    if max_trajectories == 1 or r_min == 0:
        return [np.zeros(1)]
    levels, m = [], 2
    while m <= max_trajectories:
        levels.append(np.linspace(0.0, r_min, m))
        m = 2 * m - 1
    return levels


def paper_family(scenario: Scenario, sighting: Sighting, encounter: Encounter) -> Family:
    """
    Grow the course family until the mean P(t) settles (paper Eq. 19-20).

    All courses of the finest level are planned in one vectorised call (planning is cheap);
    the probabilities, which are not, are evaluated level by level and only for courses
    not seen before; identical courses (closest approach is the same for every tolerance)
    once.
    """
    planner = course_planner(scenario, sighting)
    levels = tolerance_levels(scenario.min_collision_radius,
                              scenario.planning.max_trajectories)
    finest = levels[-1]
    every = planner.plan_courses(finest)
    unique_v, course_of = np.unique(every.velocities, axis=0, return_inverse=True)
    course_of = course_of.reshape(-1)
    p_unique = np.zeros((len(unique_v), len(encounter.times)))
    done = np.zeros(len(unique_v), dtype=bool)
    mean, converged = None, len(levels) == 1
    for level in levels:
        step = (len(finest) - 1) // (len(level) - 1) if len(level) > 1 else 1
        members = np.arange(0, len(finest), step)
        todo = np.unique(course_of[members])
        todo = todo[~done[todo]]
        if len(todo):
            p_unique[todo] = encounter.straight_probability(unique_v[todo])
            done[todo] = True
        previous, mean = mean, p_unique[course_of[members]].mean(axis=0)
        if previous is not None:
            peak = float(np.max(mean, initial=0.0))
            if np.max(np.abs(mean - previous), initial=0.0) <= scenario.planning.epsilon * peak:
                converged = True
                break
    used = every.subset(members)
    # The grid tells that the mode changes; the split of [0, r_min] tells where, exactly.
    changes = (mode_changes(tolerance_pieces(planner, scenario.min_collision_radius).pieces)
               if len(set(used.modes)) > 1 else ())
    return Family(used, np.full(len(members), 1.0 / len(members)), mean,
                  converged, every.subset(np.array([0, len(finest) - 1])), changes)
