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

    def _local(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index of ``t`` and the time into it, both 0 before the first segment."""
        k = self._segment(t)
        return k, self._into(t, self.start_times.take(k))

    def _segment(self, t: np.ndarray | float) -> np.ndarray:
        """Index of the segment that holds each time, 0 before the first."""
        # Searching the later starts gives the index already clamped at 0, and a time held
        # at the first start has 0 time into it (see :meth:`_into`): no correction needed.
        return self._starts[1].searchsorted(t, side='right')

    def _into(self, t: np.ndarray | float, start: np.ndarray) -> np.ndarray:
        """Time into the segments that start at ``start`` (0 before the first segment)."""
        return np.maximum(t, self._starts[0]) - start

    @cached_property
    def _starts(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the first segment's start (0-d: quicker in ufuncs) and the later starts."""
        return self.start_times[:1].reshape(()), self.start_times[1:]

    # Evaluated component by component: the segments' coefficients are gathered (take:
    # several times quicker than fancy indexing) as rows of all the times, so numpy's
    # loops run along the times instead of over one short triple per time; the results
    # come back in the usual layout, times first, components last.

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

    @cached_property
    def _position_columns(self) -> np.ndarray:
        """Position, velocity, half acceleration by component, then the start time: (10, K)."""
        return np.ascontiguousarray(np.concatenate((self._columns[:9], self.start_times[None])))

    def position(self, t: np.ndarray | float, origin: np.ndarray | None = None
                 ) -> np.ndarray:
        """Nominal position at times ``t`` (any shape), less ``origin`` if given: (..., 3)."""
        return self.segment_and_position(t, origin)[1]

    def segment_and_position(self, t: np.ndarray | float, origin: np.ndarray | None = None
                             ) -> tuple[np.ndarray, np.ndarray]:
        """Return the segment that holds each time (0 before the first) and the position."""
        k = self._segment(t)
        rows = self._position_columns.take(k, axis=1)
        tau = self._into(t, rows[9])
        position = _position_rows(rows, tau)
        if origin is not None:
            position -= origin.reshape((3,) + (1,) * tau.ndim)
        return k, _components_last(position)

    def velocity(self, t: np.ndarray | float) -> np.ndarray:
        """Nominal velocity at times ``t``; zero before the first segment."""
        k, tau = self._local(t)
        return _components_last(self._velocity_rows(self._columns.take(k, axis=1), tau, t))

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Return the nominal position and velocity at ``t``, from one segment look-up."""
        k, tau = self._local(t)
        rows = self._columns.take(k, axis=1)
        return (_components_last(_position_rows(rows, tau)),
                _components_last(self._velocity_rows(rows, tau, t)))

    def _velocity_rows(self, rows: np.ndarray, tau: np.ndarray, t: np.ndarray | float
                       ) -> np.ndarray:
        """Velocity by component from gathered coefficients; zero before the first segment."""
        v = rows[3:6] + rows[9:12] * tau
        # Whether each time lies before the first segment (the vehicle stands still there).
        before = np.less(t, self._starts[0])
        return np.where(before, 0.0, v) if np.count_nonzero(before) else v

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
        cumulative, speed0, along = self._flown
        k, tau = self._local(t)
        return cumulative.take(k) + speed0.take(k) * tau + 0.5 * along.take(k) * tau ** 2


@kernel
def state_at(t, starts, rows):
    """
    Return the position and velocity at time ``t`` (six doubles), as ``state`` does.

    ``starts`` are the segments' start times, ``rows`` their ``coefficient_rows``.
    """
    lo, hi = 1, starts.size                      # the segment: starts[k] <= t < starts[k + 1]
    while lo < hi:
        mid = (lo + hi) // 2
        if starts[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    k = lo - 1
    tau = max(t, starts[0]) - starts[k]
    tau2 = tau * tau
    still = t < starts[0]                        # before the first segment: standing still
    return ((rows[0, k] + rows[3, k] * tau) + rows[6, k] * tau2,
            (rows[1, k] + rows[4, k] * tau) + rows[7, k] * tau2,
            (rows[2, k] + rows[5, k] * tau) + rows[8, k] * tau2,
            0.0 if still else rows[3, k] + rows[9, k] * tau,
            0.0 if still else rows[4, k] + rows[10, k] * tau,
            0.0 if still else rows[5, k] + rows[11, k] * tau)


def _position_rows(rows: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Position by component from gathered coefficients and the times into the segments."""
    return rows[0:3] + rows[3:6] * tau + rows[6:9] * tau ** 2


def _components_last(rows: np.ndarray) -> np.ndarray:
    """Return ``(3,) + shape`` component rows as a C-contiguous ``shape + (3,)`` array."""
    return rows.transpose(tuple(range(1, rows.ndim)) + (0,)).copy()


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
