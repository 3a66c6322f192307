"""
What the probability of one drone's courses is built from, on the output time grid.

:class:`AircraftGrid` holds what depends only on the flight plan: the CA's nominal position
and its covariance at every sample from liftoff to the horizon, computed once per plan.
:class:`Encounter` adds one sighting: the samples from it to the horizon; it evaluates the
collision probability of straight courses or of a known path there, in blocks of bounded
size.
"""

from __future__ import annotations

import numpy as np

from .diffusion import noise_covariance, straight_leg_planes
from .probability import collision_probability_of_planes, covariance_planes
from .scenario import Scenario, Sighting
from .time_grid import output_times, sample_range, sample_times
from .trajectory import PiecewiseTrajectory

# (course, time) cases evaluated per block: bounds the temporaries of the covariances and
# of P_H (a few hundred bytes per case) whatever the number of courses and samples.
BLOCK_CASES = 16384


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
        for i in range(0, len(self.times), BLOCK_CASES):
            rows = slice(i, i + BLOCK_CASES)
            self.cov_planes[:, rows] = covariance_planes(
                aircraft.initial_covariance
                + noise_covariance(plan.trajectory, aircraft.uncertainty, 0.0, self.times[rows]))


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
        rows = slice(max(first, 0), last + 1)
        # Planes (see AircraftGrid), views: nothing copied per sighting.
        self.ca_mean = aircraft.mean_planes[:, rows]
        self.ca_cov = aircraft.cov_planes[:, rows]
        self.sighting_cov = covariance_planes(sighting.covariance)[:, None, None]
        # A first sample up to SNAP of a step before the sighting counts as at it.
        self.tau = np.maximum(self.times[self.ground:] - sighting.t, 0.0)

    def _probability(self, drone_mean: np.ndarray, drone_cov: np.ndarray,
                     rows: slice) -> np.ndarray:
        """P of courses (planes: mean (3, M, n), cov (5, M, n)) at the samples ``rows``."""
        zone = self.scenario.collision_zone
        # The covariance every course shares: the CA's and the sighting's.
        cov = drone_cov + self.ca_cov[:, None, rows]
        cov += self.sighting_cov
        return collision_probability_of_planes(self.ca_mean[:, None, rows] - drone_mean, cov,
                                               zone.radius, zone.height)

    def _blocks(self, courses: int) -> list[tuple[slice, slice]]:
        """Course and time blocks of at most about BLOCK_CASES cases each."""
        n = len(self.tau)
        per_block = max(BLOCK_CASES // max(n, 1), 1)
        step = n if per_block > 1 else BLOCK_CASES
        return [(slice(m, min(m + per_block, courses)), slice(i, min(i + step, n)))
                for m in range(0, courses, per_block) for i in range(0, n, step)]

    def straight_probability(self, v: np.ndarray) -> np.ndarray:
        """P_m(t) of straight courses from the sighting with velocities ``v`` (M, 3): (M, N)."""
        v = np.asarray(v, dtype=float).reshape(-1, 3)
        start = self.sighting.position[:, None, None]
        out = np.zeros((len(v), len(self.times)))
        heading = np.arctan2(v[:, 1], v[:, 0])
        speed = np.linalg.norm(v, axis=1)
        model = self.scenario.drone.uncertainty
        for courses, rows in self._blocks(len(v)):
            tau = self.tau[rows]
            mean = start + v[courses].T[:, :, None] * tau              # planes (3, M, n)
            cov = straight_leg_planes(heading[courses], speed[courses], model, tau)
            out[courses, self.ground + rows.start:self.ground + rows.stop] = (
                self._probability(mean, cov, rows))
        return out

    def given_probability(self, path: PiecewiseTrajectory) -> np.ndarray:
        """P(t) of a known piecewise path from the sighting, shape (N,)."""
        out = np.zeros(len(self.times))
        times = self.times[self.ground:]
        model = self.scenario.drone.uncertainty
        for _, rows in self._blocks(1):
            t = times[rows]
            cov = covariance_planes(noise_covariance(path, model, self.sighting.t, t))
            out[self.ground + rows.start:self.ground + rows.stop] = self._probability(
                path.position(t).T[:, None, :], cov[:, None, :], rows)[0]
        return out


def straight_probabilities(requests: list[tuple[Encounter, np.ndarray]]) -> list[np.ndarray]:
    """Return P_m(t) (M, N) of straight courses for several ``(encounter, v)`` pairs."""
    return [encounter.straight_probability(v) for encounter, v in requests]
