"""
The assessment: collision probability over time after each sighting (paper Sec. 2-3).

``assess`` plans the drone's courses from every sighting, turns each course into the
Gaussian relative position of the paper's Sec. 3 (mean and covariance in closed form) and
takes the weighted mean of the per-course probabilities over the collision tolerance
(paper Eq. 19; see :mod:`.families` for how the family and its weights are chosen).  The
series is piecewise: each stretch comes from the latest sighting before it.  Every series
is sampled on the grid of :mod:`.time_grid`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .encounter import AircraftGrid, Encounter
from .families import paper_family
from .peak import Peak
from .tolerance_quadrature import quadrature_steps, run_together
from ..planning.planner import Courses, given_courses, MIXED
from ..scenario.limits import PAPER
from ..scenario.model import Scenario, Sighting
from ..scenario.time_grid import output_times, SNAP

__all__ = ['Assessment', 'Assessor', 'assess', 'assess_sighting', 'output_times', 'Update']


@dataclass(frozen=True, eq=False)
class Update:
    """The planning result of one sighting and its probability series."""

    sighting: Sighting
    courses: Courses
    weights: np.ndarray         # (M,) weight of each course in the series; they sum to 1
    t: np.ndarray
    probability: np.ndarray     # sum over the courses of weight * P_m(t)
    first_sample: int           # t[0] = first_sample * time_step
    converged: bool = True      # False: max_trajectories reached before the tolerance held
    ends: Courses | None = None  # the courses at L = 0 and r_min (None for a given path)
    #: Where the mode changes along the tolerance L: (L in m, mode below, mode from L on).
    mode_changes: tuple[tuple[float, str, str], ...] = ()

    @property
    def mode(self) -> str:
        """
        Planning mode of the update: collision_course, envelope, closest_approach, given.

        ``mixed`` when its courses have more than one: ``mode_changes`` says where.
        """
        return MIXED if self.mode_changes else self.courses.mode

    @property
    def trajectories(self) -> int:
        """M, the number of courses in the family."""
        return len(self.courses.tolerances)

    @property
    def collision_angle_deg(self) -> tuple[float, float] | None:
        """
        Range [lo, hi] of the collision angle over L in [0, r_min] (None for a given path).

        The paper's [gamma_rmin, gamma_0]: over the family's courses and the courses at
        both ends of the tolerance range.
        """
        angles = self.courses.angles_deg
        if self.ends is not None:
            angles = np.concatenate((angles, self.ends.angles_deg))
        a = angles[np.isfinite(angles)]
        if not a.size:      # a given path has no angle (nan), nor has a zero-speed course
            return None
        return float(np.min(a)), float(np.max(a))

    @property
    def peak(self) -> Peak:
        """Largest probability of this update's series and its (first) time."""
        return Peak.of(self.t, self.probability)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready planning result (an ``updates`` entry of ``drone-risk assess --json``)."""
        c = self.courses
        angle = self.collision_angle_deg
        return {
            't': self.sighting.t,
            'position': self.sighting.position.tolist(),
            'mode': self.mode,
            'trajectories': self.trajectories,
            'converged': self.converged,
            'collision_angle_deg': list(angle) if angle else None,
            **({'mode_changes': [{'tolerance': tol, 'below': below, 'above': above}
                                 for tol, below, above in self.mode_changes]}
               if self.mode_changes else {}),
            'courses': [{
                'tolerance': _opt(c.tolerances[i]),
                'weight': float(self.weights[i]),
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
    def peak(self) -> Peak:
        """Largest probability and its (first) time; ``None`` values for an empty series."""
        return Peak.of(self.t, self.probability)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready result (what ``drone-risk assess --json`` prints)."""
        return {'t': self.t.tolist(), 'probability': self.probability.tolist(),
                'peak': self.peak.to_dict(), 'updates': [u.to_dict() for u in self.updates]}


def _opt(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


class Assessor:
    """
    Assesses sightings against one scenario's flight plan.

    What depends only on the flight plan (the CA's mean and covariance on the output grid)
    is computed once, on first use, and shared by every sighting assessed here: the node
    keeps one Assessor per flight plan and settings.
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self._aircraft: AircraftGrid | None = None

    @property
    def aircraft(self) -> AircraftGrid:
        """Return the CA's nominal position and covariance on the output grid (built once)."""
        if self._aircraft is None:
            self._aircraft = AircraftGrid(self.scenario)
        return self._aircraft

    def update(self, sighting: Sighting) -> Update:
        """Plan from one sighting and evaluate P(t) from it to the horizon."""
        return self.updates([sighting])[0]

    def updates(self, sightings: Sequence[Sighting]) -> list[Update]:
        """
        Plan from each sighting and evaluate P(t) from it to the horizon.

        The quadrature's probabilities are evaluated for all sightings in shared batches.
        """
        scenario = self.scenario
        encounters = [Encounter(scenario, s, self.aircraft) for s in sightings]
        if scenario.drone.trajectory is not None:
            return [self._given(e) for e in encounters]
        if scenario.planning.method == PAPER:
            families = [paper_family(scenario, e.sighting, e) for e in encounters]
        else:
            families = run_together([quadrature_steps(scenario, e.sighting) for e in encounters],
                                    encounters)
        # The mean over the tolerance of probabilities in [0, 1], with weights that sum to 1
        # within rounding, can exceed 1 by an ulp or two: the true mean cannot.
        return [Update(e.sighting, f.courses, f.weights, e.times, np.minimum(f.probability, 1.0),
                       e.first_sample, f.converged, f.ends, f.mode_changes)
                for e, f in zip(encounters, families)]

    def _given(self, encounter: Encounter) -> Update:
        """Return the update of a drone flying a given path from the sighting."""
        path = self.scenario.drone.trajectory.path_from(encounter.sighting)
        courses = given_courses(self.scenario.aircraft.flight_plan, path, self.scenario.horizon)
        return Update(encounter.sighting, courses, np.ones(1), encounter.times,
                      encounter.given_probability(path), encounter.first_sample)

    def assess(self, sightings: Sequence[Sighting] | None = None) -> Assessment:
        """
        Evaluate the sightings (default: the scenario's): each re-plans from itself.

        Each update is evaluated from its sighting to the horizon, as the node publishes
        it; the piecewise series takes from each update the stretch up to the next
        sighting (paper Fig. 3, 14).
        """
        if sightings is None:
            sightings = self.scenario.drone.sightings
        if not sightings:
            return Assessment(np.empty(0), np.empty(0), [])
        updates = self.updates(sightings)
        t = updates[0].t
        probability = np.zeros_like(t)
        starts = [s.t for s in sightings]
        owner = np.searchsorted(starts, t + SNAP * self.scenario.time_step, side='right') - 1
        first = updates[0].first_sample
        for j, update in enumerate(updates):
            own = np.flatnonzero(owner == j)
            probability[own] = update.probability[own + first - update.first_sample]
        return Assessment(t, probability, updates)


def assess(scenario: Scenario) -> Assessment:
    """Evaluate the scenario: every sighting re-plans from itself (paper Fig. 3, 14)."""
    return Assessor(scenario).assess()


def assess_sighting(scenario: Scenario, sighting: Sighting) -> Update:
    """Plan from one sighting and evaluate P(t) from it to the horizon."""
    return Assessor(scenario).update(sighting)
