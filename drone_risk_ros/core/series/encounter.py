"""
What the probability of one drone's courses is built from, on the output time grid.

:class:`AircraftGrid` holds what depends only on the flight plan: the CA's nominal position
and its covariance at every sample from liftoff to the horizon, computed once per plan.
:class:`Encounter` adds one sighting: the samples from it to the horizon; it evaluates the
collision probability of straight courses or of a known path there, in blocks of bounded
size; :func:`straight_probabilities` evaluates several sightings' courses in shared blocks.
"""

from __future__ import annotations

from typing import Iterator, NamedTuple

import numpy as np

from ..jit import kernel
from ..probability.cylinder import collision_probability_of_planes, covariance_planes
from ..scenario.checks import model_covariance
from ..scenario.model import CollisionZone, Scenario, Sighting
from ..scenario.time_grid import output_times, sample_range, sample_times
from ..vehicles.diffusion import noise_covariance_planes, straight_leg_planes
from ..vehicles.trajectory import PiecewiseTrajectory

# (course, time) cases evaluated per block: bounds the temporaries of the covariances and
# of P_H (a few hundred bytes per case) whatever the number of courses and samples.
BLOCK_CASES = 16384


class _Cases(NamedTuple):
    """A block of (course, sample) cases: where they go in the series, their planes."""

    courses: slice
    samples: slice
    mean: np.ndarray     # (3, m, n)
    cov: np.ndarray      # (5, m, n)


class AircraftGrid:
    """
    The CA's nominal position and covariance at ``k * time_step``, k = 0 .. last.

    Held as planes of entries, what the probability takes: ``mean_planes`` (3, K) holds x,
    y, z and ``cov_planes`` (5, K) xx, xy, yx, yy, zz (the other entries are 0).
    """

    def __init__(self, scenario: Scenario):
        aircraft = scenario.aircraft
        plan = aircraft.flight_plan
        self.times = output_times(0.0, scenario.time_step, scenario.horizon)
        self.mean_planes = np.ascontiguousarray(plan.position(self.times).T)
        # The CA's noise starts at liftoff; before it the CA is on the ground and P = 0.
        # In blocks: the temporaries of the covariance sums stay small.
        self.cov_planes = np.empty((5, len(self.times)))
        initial = covariance_planes(model_covariance(aircraft.initial_covariance))[:, None]
        for i in range(0, len(self.times), BLOCK_CASES):
            rows = slice(i, i + BLOCK_CASES)
            np.add(initial, noise_covariance_planes(plan.trajectory, aircraft.uncertainty, 0.0,
                                                    self.times[rows]),
                   out=self.cov_planes[:, rows])


class Encounter:
    """One sighting against the aircraft grid: its samples and their shared terms."""

    def __init__(self, scenario: Scenario, sighting: Sighting, aircraft: AircraftGrid):
        self.scenario = scenario
        self.sighting = sighting
        first, last = sample_range(sighting.t, scenario.time_step, scenario.horizon)
        self.first_sample = first
        self.times = sample_times(first, last, scenario.time_step)
        # Samples before liftoff have P = 0; only the airborne ones are evaluated.
        self.ground = min(max(-first, 0), len(self.times))
        # Planes (see AircraftGrid), the whole grid's: nothing copied per sighting, and
        # contiguous (a view of some columns would compile relative_planes once more).
        self.ca_first = max(first, 0)
        self.ca_mean, self.ca_cov = aircraft.mean_planes, aircraft.cov_planes
        self.sighting_cov = covariance_planes(model_covariance(sighting.covariance))
        # A first sample up to SNAP of a step before the sighting counts as at it.
        self.tau = np.maximum(self.times[self.ground:] - sighting.t, 0.0)

    def _relative(self, drone_mean: np.ndarray, drone_cov: np.ndarray,
                  rows: slice) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the relative mean (3, M, n) and covariance (5, M, n) planes of courses.

        Written over the drone's planes (the callers' temporaries), which must have the
        full shape.
        """
        relative_planes(self.ca_mean, self.ca_cov, self.sighting_cov,
                        self.ca_first + rows.start, drone_mean, drone_cov)
        return drone_mean, drone_cov

    def _probability(self, drone_mean: np.ndarray, drone_cov: np.ndarray,
                     rows: slice) -> np.ndarray:
        """P of courses (planes: mean (3, M, n), cov (5, M, n)) at the samples ``rows``."""
        zone = self.scenario.collision_zone
        return collision_probability_of_planes(*self._relative(drone_mean, drone_cov, rows),
                                               zone.radius, zone.height)

    def _blocks(self, courses: int) -> list[tuple[slice, slice]]:
        """Course and time blocks of at most about BLOCK_CASES cases each (none: no samples)."""
        n = len(self.tau)
        if n == 0:      # no airborne sample from the sighting to the horizon: P is empty
            return []
        per_block = max(BLOCK_CASES // max(n, 1), 1)
        step = n if per_block > 1 else BLOCK_CASES
        return [(slice(m, min(m + per_block, courses)), slice(i, min(i + step, n)))
                for m in range(0, courses, per_block) for i in range(0, n, step)]

    def straight_cases(self, v: np.ndarray) -> Iterator[_Cases]:
        """
        Yield the (course, sample) cases of straight courses with velocities ``v`` (M, 3).

        Block by block (see :data:`BLOCK_CASES`), each with where it goes in the (M, N)
        series and its relative mean and covariance planes.
        """
        v = np.ascontiguousarray(v, dtype=float).reshape(-1, 3)
        start = np.asarray(self.sighting.position, dtype=float)
        heading = np.arctan2(v[:, 1], v[:, 0])
        speed = np.linalg.norm(v, axis=1)
        model = self.scenario.drone.uncertainty
        for courses, rows in self._blocks(len(v)):
            tau = np.ascontiguousarray(self.tau[rows])
            mean = course_positions(start, v[courses], tau)               # planes (3, M, n)
            cov = straight_leg_planes(heading[courses], speed[courses], model, tau)
            yield _Cases(courses, slice(self.ground + rows.start, self.ground + rows.stop),
                         *self._relative(mean, cov, rows))

    def straight_probability(self, v: np.ndarray) -> np.ndarray:
        """P_m(t) of straight courses from the sighting with velocities ``v`` (M, 3): (M, N)."""
        return straight_probabilities([(self, v)])[0]

    def given_probability(self, path: PiecewiseTrajectory) -> np.ndarray:
        """P(t) of a known piecewise path from the sighting, shape (N,)."""
        out = np.zeros(len(self.times))
        times = self.times[self.ground:]
        model = self.scenario.drone.uncertainty
        for _, rows in self._blocks(1):
            t = times[rows]
            cov = noise_covariance_planes(path, model, self.sighting.t, t)
            mean = np.ascontiguousarray(path.position(t).T)   # (a transpose: F order)
            out[self.ground + rows.start:self.ground + rows.stop] = self._probability(
                mean[:, None, :], cov[:, None, :], rows)[0]
        return out


@kernel
def course_positions(start, v, tau):
    """Return the positions ``start + v tau`` of courses ``v`` (M, 3) at ``tau``: (3, M, n)."""
    out = np.empty((3, v.shape[0], tau.size))
    for e in range(3):
        for m in range(v.shape[0]):
            for n in range(tau.size):
                out[e, m, n] = tau[n] * v[m, e] + start[e]
    return out


@kernel
def relative_planes(ca_mean, ca_cov, sighting_cov, first, mean, cov):
    """
    Turn a drone's planes (mean (3, M, n), cov (5, M, n)) into the relative ones, in place.

    The relative mean is the CA's less the drone's, the covariance the drone's plus the
    CA's (its samples from ``first`` on) plus the sighting's.
    """
    for m in range(mean.shape[1]):
        for n in range(mean.shape[2]):
            for e in range(3):
                mean[e, m, n] = ca_mean[e, first + n] - mean[e, m, n]
            for e in range(5):
                cov[e, m, n] = (cov[e, m, n] + ca_cov[e, first + n]) + sighting_cov[e]
    return mean, cov


def straight_probabilities(requests: list[tuple[Encounter, np.ndarray]]) -> list[np.ndarray]:
    """
    Return P_m(t) (M, N) of straight courses for several ``(encounter, v)`` pairs.

    The encounters share one scenario.  Their cases are evaluated together, up to
    BLOCK_CASES at a time: one call of the probability instead of one per encounter
    saves its fixed cost (the case-by-case results are the same).
    """
    out = [np.zeros((len(np.reshape(v, (-1, 3))), len(e.times))) for e, v in requests]
    zone = requests[0][0].scenario.collision_zone if requests else None
    batch: list[tuple[int, _Cases]] = []
    size = 0
    for k, (encounter, v) in enumerate(requests):
        for cases in encounter.straight_cases(v):
            if batch and size + cases.mean[0].size > BLOCK_CASES:
                _evaluate(batch, out, zone)
                batch, size = [], 0
            batch.append((k, cases))
            size += cases.mean[0].size
    if batch:
        _evaluate(batch, out, zone)
    return out


def _evaluate(batch: list[tuple[int, _Cases]], out: list[np.ndarray],
              zone: CollisionZone) -> None:
    """Evaluate a batch of case blocks in one call; write each into its series."""
    means = [c.mean.reshape(3, -1) for _, c in batch]
    covs = [c.cov.reshape(5, -1) for _, c in batch]
    p = collision_probability_of_planes(
        means[0] if len(batch) == 1 else np.concatenate(means, axis=1),
        covs[0] if len(batch) == 1 else np.concatenate(covs, axis=1), zone.radius, zone.height)
    start = 0
    for k, c in batch:
        m, n = c.mean.shape[1:]
        out[k][c.courses, c.samples] = p[start:start + m * n].reshape(m, n)
        start += m * n
