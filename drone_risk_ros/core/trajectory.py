"""Piecewise constant-acceleration trajectories, evaluated in closed form."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True, eq=False)
class PiecewiseTrajectory:
    """
    A path made of segments of constant acceleration.

    Segment ``k`` starts at ``start_times[k]`` with position ``positions[k]`` and velocity
    ``velocities[k]`` and accelerates at ``accelerations[k]`` until the next segment starts;
    the last segment goes on for ever.  Before the first segment the vehicle stands still
    at ``positions[0]`` (an aircraft before liftoff, in this model).  Every acceleration
    is parallel to its segment's velocity, so each segment is a straight line flown at a
    speed that changes linearly in time.
    """

    start_times: np.ndarray      # (K,) increasing
    positions: np.ndarray        # (K, 3)
    velocities: np.ndarray       # (K, 3)
    accelerations: np.ndarray    # (K, 3)

    @property
    def segment_count(self) -> int:
        """Return the number of segments."""
        return len(self.start_times)

    def segment_index(self, t: np.ndarray) -> np.ndarray:
        """Index of the segment that holds each time (``-1`` before the first)."""
        return self.start_times.searchsorted(t, side='right') - 1

    def _local(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index of ``t`` and the time into it, both 0 before the first segment."""
        t = np.asarray(t, dtype=float)
        # Searching the later starts gives the index already clamped at 0, and a time held
        # at the first start has 0 time into it: no correction of either is needed.
        first, later = self._starts
        k = later.searchsorted(t, side='right')
        return k, np.maximum(t, first) - self.start_times.take(k)

    @cached_property
    def _starts(self) -> tuple[float, np.ndarray]:
        """Return the first segment's start and the later segments' starts."""
        return float(self.start_times[0]), self.start_times[1:]

    # The row gathers use ndarray.take: several times quicker than fancy indexing here.

    @cached_property
    def _coefficients(self) -> np.ndarray:
        """Each segment's position, velocity, half acceleration, acceleration: (K, 12)."""
        return np.concatenate((self.positions, self.velocities, 0.5 * self.accelerations,
                               self.accelerations), axis=1)

    def position(self, t: np.ndarray | float) -> np.ndarray:
        """Nominal position at times ``t`` (any shape), shape ``t.shape + (3,)``."""
        return self.segment_and_position(t)[1]

    def segment_and_position(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Return the segment that holds each time (0 before the first) and the position."""
        k, tau = self._local(t)
        return k, self._position_at(self._coefficients.take(k, axis=0), tau[..., None])

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Nominal velocity at times ``t``; zero before the first segment."""
        k, tau = self._local(t)
        return self._velocity_at(self._coefficients.take(k, axis=0), tau[..., None],
                                 self._before(t))

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Return the nominal position and velocity at ``t``, from one segment look-up."""
        k, tau = self._local(t)
        rows, tau = self._coefficients.take(k, axis=0), tau[..., None]
        return self._position_at(rows, tau), self._velocity_at(rows, tau, self._before(t))

    def _before(self, t: np.ndarray | float) -> np.ndarray | None:
        """Whether each time lies before the first segment (None: none does)."""
        before = np.asarray(t, dtype=float) < self._starts[0]
        return before if before.any() else None

    @staticmethod
    def _position_at(rows: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Position from gathered segment coefficients and the time into the segment."""
        return rows[..., 0:3] + rows[..., 3:6] * tau + rows[..., 6:9] * tau ** 2

    @staticmethod
    def _velocity_at(rows: np.ndarray, tau: np.ndarray, before: np.ndarray | None
                     ) -> np.ndarray:
        """Velocity from gathered segment coefficients; zero where ``before``."""
        v = rows[..., 3:6] + rows[..., 9:12] * tau
        return v if before is None else np.where(before[..., None], 0.0, v)

    def headings(self) -> np.ndarray:
        """
        Heading of each segment's horizontal velocity (rad, from +x towards +y).

        A segment that moves only vertically takes the heading of its acceleration, or 0:
        the rotation then only matters for anisotropic horizontal noise, which has no
        preferred axis to follow in that case anyway.
        """
        v = self.velocities[:, :2]
        a = self.accelerations[:, :2]
        use_a = np.hypot(v[:, 0], v[:, 1]) == 0.0
        d = np.where(use_a[:, None], a, v)
        return np.arctan2(d[:, 1], d[:, 0])

    @cached_property
    def _flown(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path length flown by each segment's start, its start speed and along-track rate."""
        speed0 = np.linalg.norm(self.velocities, axis=1)
        direction = unit_rows(self.velocities, self.accelerations)
        along = np.einsum('ki,ki->k', self.accelerations, direction)
        durations = np.diff(self.start_times)
        lengths = speed0[:-1] * durations + 0.5 * along[:-1] * durations ** 2
        return np.concatenate(([0.0], np.cumsum(lengths))), speed0, along

    def distance_flown(self, t: np.ndarray | float) -> np.ndarray:
        """Path length flown from the first segment's start to ``t`` (0 before it)."""
        cumulative, speed0, along = self._flown
        k, tau = self._local(t)
        return cumulative[k] + speed0[k] * tau + 0.5 * along[k] * tau ** 2


def unit_rows(primary: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Return unit vectors along ``primary`` rows, along ``fallback`` where a row is 0."""
    n = np.linalg.norm(primary, axis=1, keepdims=True)
    nf = np.linalg.norm(fallback, axis=1, keepdims=True)
    out = np.zeros_like(primary)
    np.divide(primary, n, out=out, where=n > 0)
    use_f = (n[:, 0] == 0) & (nf[:, 0] > 0)
    out[use_f] = fallback[use_f] / nf[use_f]
    return out


def constant_velocity(start_time: float, position: np.ndarray,
                      velocity: np.ndarray) -> PiecewiseTrajectory:
    """One straight leg flown at constant velocity from ``start_time`` on."""
    return PiecewiseTrajectory(
        start_times=np.array([float(start_time)]),
        positions=np.asarray(position, dtype=float).reshape(1, 3),
        velocities=np.asarray(velocity, dtype=float).reshape(1, 3),
        accelerations=np.zeros((1, 3)))


def piecewise_velocity(start_time: float, position: np.ndarray, times: np.ndarray,
                       velocities: np.ndarray) -> PiecewiseTrajectory:
    """
    Legs of constant velocity: ``velocities[i]`` from ``times[i]`` on, from ``position``.

    The legs that end before ``start_time`` are dropped; the leg in force at
    ``start_time`` (the first one if none has started yet) is flown from there.
    """
    times = np.asarray(times, dtype=float)
    velocities = np.asarray(velocities, dtype=float).reshape(-1, 3)
    first = max(int(np.searchsorted(times, start_time, side='right')) - 1, 0)
    starts = np.concatenate(([float(start_time)], times[first + 1:]))
    vel = velocities[first:]
    durations = np.diff(starts)
    pos = np.asarray(position, dtype=float) + np.concatenate(
        (np.zeros((1, 3)), np.cumsum(vel[:-1] * durations[:, None], axis=0)))
    return PiecewiseTrajectory(starts, pos, vel, np.zeros_like(vel))
