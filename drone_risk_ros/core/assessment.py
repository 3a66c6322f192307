"""
The assessment: collision probability over time after each sighting (DESIGN 2.2-2.4).

``assess`` plans the drone's courses from every sighting, turns each course into the
Gaussian relative position of DESIGN 2.3 (mean and covariance in closed form) and
averages the per-course probabilities (paper Eq. 19), growing the number of courses
until that mean settles (Eq. 20).  The series is piecewise: each stretch comes from the
latest sighting before it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .diffusion import noise_covariance, straight_leg_covariance
from .planner import CoursePlanner, Courses, DronePerformance, given_courses
from .probability import collision_probability
from .scenario import Scenario, Sighting
from .trajectory import PiecewiseTrajectory


@dataclass(frozen=True, eq=False)
class Update:
    """The planning result of one sighting and its probability series."""

    sighting: Sighting
    courses: Courses
    t: np.ndarray
    probability: np.ndarray
    converged: bool = True      # False: max_trajectories reached before Eq. 20 held

    @property
    def mode(self) -> str:
        """Planning mode of the update (collision_course, envelope, closest_approach, given)."""
        return self.courses.mode

    @property
    def trajectories(self) -> int:
        """M, the number of courses averaged."""
        return len(self.courses.tolerances)

    @property
    def collision_angle_deg(self) -> tuple[float, float] | None:
        """Range [lo, hi] of the collision angle over the courses (None for a given path)."""
        a = self.courses.angles_deg[np.isfinite(self.courses.angles_deg)]
        if not a.size:      # a given path has no angle (nan), nor has a zero-speed course
            return None
        return float(np.min(a)), float(np.max(a))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready planning result (DESIGN 3.1 ``updates`` entry)."""
        c = self.courses
        angle = self.collision_angle_deg
        return {
            't': self.sighting.t,
            'position': self.sighting.position.tolist(),
            'mode': self.mode,
            'trajectories': self.trajectories,
            'converged': self.converged,
            'collision_angle_deg': list(angle) if angle else None,
            'courses': [{
                'tolerance': _opt(c.tolerances[i]),
                'velocity': c.velocities[i].tolist(),
                'collision_time': _opt(c.collision_times[i]),
                'collision_angle_deg': _opt(c.angles_deg[i]),
                'mode': c.modes[i],
                'target_time': _opt(c.target_times[i]),
                'miss_distance': _opt(c.miss_distances[i]),
            } for i in range(len(c.tolerances))],
        }


@dataclass(frozen=True, eq=False)
class Assessment:
    """The whole result: the piecewise series, its peak and one Update per sighting."""

    t: np.ndarray
    probability: np.ndarray
    updates: list[Update]

    @property
    def peak(self) -> dict[str, float | None]:
        """Largest probability and its (first) time; ``None`` values for an empty series."""
        if len(self.t) == 0:
            return {'t': None, 'probability': None}
        i = int(np.argmax(self.probability))
        return {'t': float(self.t[i]), 'probability': float(self.probability[i])}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready result (DESIGN 3.1)."""
        return {'t': self.t.tolist(), 'probability': self.probability.tolist(),
                'peak': self.peak, 'updates': [u.to_dict() for u in self.updates]}


def _opt(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def output_times(start: float, time_step: float, horizon: float) -> np.ndarray:
    """Sample ``start, start + dt, ...`` up to the horizon (included within 1e-9 dt)."""
    n = int(np.floor((horizon - start) / time_step + 1e-9)) + 1
    return start + time_step * np.arange(max(n, 0))


def assess(scenario: Scenario) -> Assessment:
    """
    Evaluate the scenario: every sighting re-plans from itself (paper Fig. 3, 14).

    Each update is evaluated from its sighting to the horizon, as the node publishes it,
    and its family converges on that whole series; the piecewise series takes from each
    update the stretch up to the next sighting.
    """
    sightings = scenario.drone.sightings
    if not sightings:
        return Assessment(np.empty(0), np.empty(0), [])
    t = output_times(sightings[0].t, scenario.time_step, scenario.horizon)
    probability = np.zeros_like(t)
    updates = []
    starts = [s.t for s in sightings]
    owner = np.searchsorted(starts, t + 1e-9 * scenario.time_step, side='right') - 1
    for j, sighting in enumerate(sightings):
        later = owner >= j
        update = assess_sighting(scenario, sighting, t[later])
        probability[owner == j] = update.probability[owner[later] == j]
        updates.append(update)
    return Assessment(t, probability, updates)


def assess_sighting(scenario: Scenario, sighting: Sighting,
                    times: np.ndarray | None = None) -> Update:
    """Plan from one sighting and evaluate P(t) at ``times`` (default: to the horizon)."""
    if times is None:
        times = output_times(sighting.t, scenario.time_step, scenario.horizon)
    encounter = _Encounter(scenario, sighting, np.asarray(times, dtype=float))
    drone = scenario.drone
    if drone.trajectory is not None:
        path = drone.trajectory.path_from(sighting)
        courses = given_courses(scenario.aircraft.flight_plan, path, scenario.horizon)
        return Update(sighting, courses, encounter.times, encounter.given_probability(path))
    courses, probability, converged = _converged_family(scenario, sighting, encounter)
    return Update(sighting, courses, encounter.times, probability, converged)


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


def _converged_family(scenario: Scenario, sighting: Sighting, encounter: '_Encounter'
                      ) -> tuple[Courses, np.ndarray, bool]:
    """
    Grow the course family until the mean P(t) settles (paper Eq. 19-20).

    All courses of the finest level are planned in one vectorised call (planning is cheap);
    the probabilities, which are not, are evaluated level by level and only for courses
    not seen before; identical courses (closest approach is the same for every tolerance)
    once.
    """
    d = scenario.drone
    planner = CoursePlanner(scenario.aircraft.flight_plan, sighting.t, sighting.position,
                            DronePerformance(d.speed, d.max_climb_rate, d.max_descent_rate),
                            scenario.horizon)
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
    return every.subset(members), mean, converged


class _Encounter:
    """What all courses from one sighting share: times, the CA's mean and covariance."""

    def __init__(self, scenario: Scenario, sighting: Sighting, times: np.ndarray):
        self.scenario = scenario
        self.sighting = sighting
        self.times = times
        aircraft = scenario.aircraft
        plan = aircraft.flight_plan
        self.airborne = times >= 0.0
        self.ca_mean = plan.position(times)
        # The CA's noise starts at liftoff; before it the CA is on the ground and P = 0.
        ca_cov = aircraft.initial_covariance + noise_covariance(
            plan.trajectory, aircraft.uncertainty, 0.0, times)
        # The covariance every course shares: the CA's and the sighting's (N, 3, 3).
        self.shared_cov = ca_cov + sighting.covariance
        self.tau = times - sighting.t

    def _probability(self, drone_mean: np.ndarray, drone_cov: np.ndarray) -> np.ndarray:
        zone = self.scenario.collision_zone
        p = collision_probability(self.ca_mean - drone_mean, self.shared_cov + drone_cov,
                                  zone.radius, zone.height)
        return np.where(self.airborne, p, 0.0)

    def straight_probability(self, v: np.ndarray) -> np.ndarray:
        """P_m(t) of straight courses from the sighting with velocities ``v`` (M, 3): (M, N)."""
        mean = self.sighting.position + v[:, None, :] * self.tau[None, :, None]
        cov = straight_leg_covariance(np.arctan2(v[:, 1], v[:, 0]), np.linalg.norm(v, axis=1),
                                      self.scenario.drone.uncertainty, self.tau)
        return self._probability(mean, cov)

    def given_probability(self, path: PiecewiseTrajectory) -> np.ndarray:
        """P(t) of a known piecewise path from the sighting, shape (N,)."""
        cov = noise_covariance(path, self.scenario.drone.uncertainty, self.sighting.t,
                               self.times)
        return self._probability(path.position(self.times), cov)
