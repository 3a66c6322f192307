"""Piecewise constant-acceleration trajectories, evaluated in closed form."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..jit import kernel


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

    @cached_property
    def _columns(self) -> np.ndarray:
        """Position, velocity, half acceleration, acceleration by component: (12, K)."""
        return np.ascontiguousarray(np.concatenate(
            (self.positions, self.velocities, 0.5 * self.accelerations, self.accelerations),
            axis=1).T)

    @property
    def coefficient_rows(self) -> np.ndarray:
        """Return what ``state_at`` takes: the rows of ``_columns`` (12, K), C-contiguous."""
        return self._columns

    def _states(self, t: np.ndarray | float) -> tuple[np.ndarray, ...]:
        """Return :func:`states` at the times ``t`` (any shape), each reshaped to it."""
        t = np.asarray(t, dtype=float)
        k, position, velocity = states(np.ascontiguousarray(t).reshape(-1), self.start_times,
                                       self._columns)
        return (k.reshape(t.shape), position.reshape(t.shape + (3,)),
                velocity.reshape(t.shape + (3,)))

    def position(self, t: np.ndarray | float, origin: np.ndarray | None = None
                 ) -> np.ndarray:
        """Nominal position at times ``t`` (any shape), less ``origin`` if given: (..., 3)."""
        return self.segment_and_position(t, origin)[1]

    def segment_and_position(self, t: np.ndarray | float, origin: np.ndarray | None = None
                             ) -> tuple[np.ndarray, np.ndarray]:
        """Return the segment that holds each time (0 before the first) and the position."""
        k, position, _ = self._states(t)
        if origin is not None:
            position -= origin
        return k, position

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Nominal velocity at times ``t``; zero before the first segment."""
        return self._states(t)[2]

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Return the nominal position and velocity at ``t``, from one segment look-up."""
        return self._states(t)[1:]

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
    def directions(self) -> np.ndarray:
        """Each segment's unit direction of flight (of its acceleration if it starts still)."""
        return unit_rows(self.velocities, self.accelerations)

    @cached_property
    def max_speed(self) -> float:
        """Return the largest speed on the path (the extremes are at the segments' ends)."""
        ends = np.append(np.diff(self.start_times), 0.0)
        end_speeds = norm(self.velocities + self.accelerations * ends[:, None])
        return max(float(np.max(norm(self.velocities))), float(np.max(end_speeds)))

    @cached_property
    def _flown(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path length flown by each segment's start, its start speed and along-track rate."""
        speed0 = np.linalg.norm(self.velocities, axis=1)
        direction = self.directions
        along = np.einsum('ki,ki->k', self.accelerations, direction)
        durations = np.diff(self.start_times)
        lengths = speed0[:-1] * durations + 0.5 * along[:-1] * durations ** 2
        return np.concatenate(([0.0], np.cumsum(lengths))), speed0, along

    def distance_flown(self, t: np.ndarray | float) -> np.ndarray:
        """Path length flown from the first segment's start to ``t`` (0 before it)."""
        t = np.asarray(t, dtype=float)
        return flown_rows(np.ascontiguousarray(t).reshape(-1), self.start_times,
                          *self._flown).reshape(t.shape)

    @property
    def flown_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return what ``flown_at`` takes besides the starts (see :meth:`distance_flown`)."""
        return self._flown


@kernel
def flown_at(t, starts, cumulative, speed0, along):
    """Return the path length flown by time ``t`` (0 before the first segment)."""
    k = segment_at(t, starts)
    tau = max(t, starts[0]) - starts[k]
    return (cumulative[k] + speed0[k] * tau) + (0.5 * along[k]) * (tau * tau)


@kernel
def flown_rows(t, starts, cumulative, speed0, along):
    """Return :func:`flown_at` at each of the times ``t`` (n,)."""
    out = np.empty(t.size)
    for i in range(t.size):
        out[i] = flown_at(t[i], starts, cumulative, speed0, along)
    return out


@kernel
def segment_at(t, starts):
    """Return the segment that holds time ``t``: starts[k] <= t < starts[k + 1], 0 before."""
    lo, hi = 1, starts.size
    while lo < hi:
        mid = (lo + hi) // 2
        if starts[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    return lo - 1


@kernel
def state_at(t, starts, rows):
    """
    Return the position and velocity at time ``t`` (six doubles): the one evaluation.

    ``starts`` are the segments' start times, ``rows`` their ``coefficient_rows``.
    """
    k = segment_at(t, starts)
    tau = max(t, starts[0]) - starts[k]
    tau2 = tau * tau
    still = t < starts[0]                        # before the first segment: standing still
    return ((rows[0, k] + rows[3, k] * tau) + rows[6, k] * tau2,
            (rows[1, k] + rows[4, k] * tau) + rows[7, k] * tau2,
            (rows[2, k] + rows[5, k] * tau) + rows[8, k] * tau2,
            0.0 if still else rows[3, k] + rows[9, k] * tau,
            0.0 if still else rows[4, k] + rows[10, k] * tau,
            0.0 if still else rows[5, k] + rows[11, k] * tau)


@kernel
def states(t, starts, rows):
    """
    Return the segment (0 before the first), position (n, 3) and velocity (n, 3) at ``t``.

    ``t`` (n,); ``starts`` and ``rows`` as :func:`state_at` takes them.
    """
    n = t.size
    k = np.empty(n, np.int64)
    position, velocity = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        k[i] = segment_at(t[i], starts)
        (position[i, 0], position[i, 1], position[i, 2],
         velocity[i, 0], velocity[i, 1], velocity[i, 2]) = state_at(t[i], starts, rows)
    return k, position, velocity


def norm(rows: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis (quicker than np.linalg.norm for 3-vectors)."""
    if rows.shape[-1] == 3 and rows.size >= 3 * _LONG:
        # The sum over a length-3 axis adds (x^2 + y^2) + z^2, one short loop per row: on
        # many rows the same sums component by component run as three long loops.
        x, y, z = rows[..., 0], rows[..., 1], rows[..., 2]
        return np.sqrt((x * x + y * y) + z * z)
    return np.sqrt((rows * rows).sum(axis=-1))


_LONG = 64      # rows from which norm() sums component by component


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
