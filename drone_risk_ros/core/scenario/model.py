"""
The scenario model: one encounter described in full, as frozen dataclasses.

Built and checked by :mod:`.building` from a YAML file or a mapping; every other part of the
core reads these.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .map_spec import Airport, MapGrid
from ..vehicles.diffusion import Diffusion
from ..vehicles.flight_plan import FlightPlan
from ..vehicles.trajectory import piecewise_velocity, PiecewiseTrajectory

__all__ = ['Aircraft', 'CollisionZone', 'Drone', 'KnownTrajectory', 'Planning', 'Scenario',
           'Sighting']


@dataclass(frozen=True)
class CollisionZone:
    """The cylinder around the CA that counts as a collision."""

    radius: float
    height: float


@dataclass(frozen=True, eq=False)
class Sighting:
    """A drone position fix at ``t`` (s since liftoff) with its covariance (m^2)."""

    t: float
    position: np.ndarray
    covariance: np.ndarray


@dataclass(frozen=True, eq=False)
class KnownTrajectory:
    """A known drone path: velocity ``velocities[i]`` from ``times[i]`` on."""

    times: np.ndarray
    velocities: np.ndarray

    def path_from(self, sighting: Sighting) -> PiecewiseTrajectory:
        """Return the path flown from the sighting's time and position on."""
        return piecewise_velocity(sighting.t, sighting.position, self.times, self.velocities)


@dataclass(frozen=True, eq=False)
class Aircraft:
    """The commercial aircraft: flight plan, error model and size."""

    flight_plan: FlightPlan
    initial_covariance: np.ndarray
    uncertainty: Diffusion
    dimensions: tuple[float, float, float]     # length, wingspan, height


@dataclass(frozen=True, eq=False)
class Drone:
    """The intruder: performance, error model, size, sightings and known path if any."""

    speed: float
    max_climb_rate: float
    max_descent_rate: float
    dimensions: tuple[float, float, float]     # length, width, height
    uncertainty: Diffusion
    sighting_covariance: np.ndarray
    sightings: tuple[Sighting, ...]
    trajectory: KnownTrajectory | None = None


@dataclass(frozen=True)
class Planning:
    """How the course family is evaluated (limits.PLANNING_METHODS) and when it has settled."""

    epsilon: float             # paper Eq. 20
    max_trajectories: int      # the cap on the number of courses, for either method
    method: str                # 'quadrature' or 'paper' (the plain mean of Eq. 19-20)


@dataclass(frozen=True, eq=False)
class Scenario:
    """One whole assessment."""

    time_step: float
    horizon: float
    collision_zone: CollisionZone
    aircraft: Aircraft
    drone: Drone
    planning: Planning
    map_grid: MapGrid | None = None     # the ``map:`` section (a restricted-area map)
    airport: Airport | None = None      # the ``airport:`` section (where the frame lies)

    @property
    def min_collision_radius(self) -> float:
        """r_min of paper Fig. 4: half the largest horizontal extents of both, added."""
        length, wingspan, _ = self.aircraft.dimensions
        d_length, d_width, _ = self.drone.dimensions
        return 0.5 * (max(length, wingspan) + max(d_length, d_width))
