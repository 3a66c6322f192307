"""The commercial aircraft's nominal flight plan: phases or timed waypoints, closed form."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .trajectory import PiecewiseTrajectory

#: What a plan is: a departure starts at rest (a roll from the gate or the runway) or climbs
#: (it ends higher than it starts: the paper's take-off starts at its liftoff speed), and its
#: start is its liftoff time; any other plan (an arrival, a level pass) is airborne at its
#: start.
DEPARTURE = 'departure'
AIRBORNE = 'airborne'


@dataclass(frozen=True)
class Phase:
    """One flight phase: constant acceleration along a fixed direction of flight."""

    duration: float        # s
    speed: float           # m/s at the phase start
    acceleration: float    # m/s^2 along track
    heading: float         # deg, from +x towards +y
    climb: float           # deg, flight-path angle

    def direction(self) -> np.ndarray:
        """Return the unit vector of the direction of flight."""
        h, c = np.radians(self.heading), np.radians(self.climb)
        return np.array([np.cos(c) * np.cos(h), np.cos(c) * np.sin(h), np.sin(c)])


@dataclass(frozen=True, eq=False)
class FlightPlan:
    """
    The CA's nominal trajectory, ``t = 0`` at liftoff, exact in closed form.

    After its last phase or waypoint the aircraft keeps its final velocity, so a horizon
    past the end of the plan still has a well-defined nominal path.
    """

    trajectory: PiecewiseTrajectory
    end_time: float

    @classmethod
    def from_phases(cls, start: Sequence[float], phases: Sequence[Phase]) -> FlightPlan:
        """Chain phases from ``start`` at liftoff; each phase starts at its given speed."""
        if not phases:
            raise ValueError('a flight plan needs at least one phase')
        durations = np.array([p.duration for p in phases], dtype=float)
        units = np.array([p.direction() for p in phases])
        speeds = np.array([p.speed for p in phases], dtype=float)
        accs = np.array([p.acceleration for p in phases], dtype=float)
        lengths = speeds * durations + 0.5 * accs * durations ** 2
        starts = np.concatenate(([0.0], np.cumsum(durations)))
        pos = np.asarray(start, dtype=float) + np.concatenate(
            (np.zeros((1, 3)), np.cumsum(units * lengths[:, None], axis=0)))
        end_speed = speeds[-1] + accs[-1] * durations[-1]
        vel = np.vstack((units * speeds[:, None], units[-1] * end_speed))
        acc = np.vstack((units * accs[:, None], np.zeros(3)))
        return cls(PiecewiseTrajectory(starts, pos, vel, acc), float(starts[-1]))

    @classmethod
    def from_waypoints(cls, times: Sequence[float], positions: Sequence[Sequence[float]]
                       ) -> FlightPlan:
        """Constant velocity between consecutive timed waypoints (first time = liftoff)."""
        times = np.asarray(times, dtype=float)
        positions = np.asarray(positions, dtype=float).reshape(-1, 3)
        if len(times) < 2:
            raise ValueError('a flight plan needs at least two waypoints')
        if np.any(np.diff(times) <= 0):
            raise ValueError('waypoint times must increase strictly')
        vel = np.diff(positions, axis=0) / np.diff(times)[:, None]
        vel = np.vstack((vel, vel[-1]))
        return cls(PiecewiseTrajectory(times.copy(), positions.copy(), vel,
                                       np.zeros_like(vel)), float(times[-1]))

    @property
    def kind(self) -> str:
        """Return DEPARTURE if the plan starts at rest or ends higher than it starts."""
        at_rest = not np.any(self.trajectory.velocities[0])
        climbs = float(self.position(self.end_time)[2]) > float(self.position(0.0)[2])
        return DEPARTURE if at_rest or climbs else AIRBORNE

    @property
    def start_name(self) -> str:
        """Name t = 0 in words: 'liftoff' for a departure, "the plan's start" otherwise."""
        return 'liftoff' if self.kind == DEPARTURE else "the plan's start"

    def position(self, t: np.ndarray | float, origin: np.ndarray | None = None
                 ) -> np.ndarray:
        """Nominal position at ``t`` (s since liftoff), less ``origin`` if given."""
        return self.trajectory.position(t, origin)

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Nominal velocity at ``t`` (s since liftoff)."""
        return self.trajectory.velocity(t)

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Nominal position and velocity at ``t`` (s since liftoff), in one evaluation."""
        return self.trajectory.state(t)
