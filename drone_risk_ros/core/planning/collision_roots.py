"""
The collision-course equation solved exactly: one quartic per CA segment and tolerance.

``|X_CA(t) - X_D| = V (t - t_s) + L``: on a segment of constant acceleration ``X_CA`` is
quadratic in time, so squaring gives a quartic in the segment's local time.  Its real roots
come from batched companion-matrix eigenvalues, polished by Newton steps, for all segments
and tolerances in batches of bounded size.  The quartics' terms that do not depend on L
are computed once per sighting and batch size (:class:`CollisionQuartics`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..vehicles.flight_plan import FlightPlan

QUARTIC_BLOCK = 65536  # (segment, tolerance) quartics solved per batch: bounds memory


class SegmentQuartics(NamedTuple):
    """The L-independent part of a batch of segments' quartics, one row per segment."""

    lo: np.ndarray          # (K, 1, 1) the window searched on the segment: (lo, hi]
    hi: np.ndarray          # (K, 1, 1)
    start: np.ndarray       # (K, 1, 1) the segment's start time
    reach: np.ndarray       # (K, 1) speed * (start - t_s): the reach at the segment's start
    fixed: np.ndarray       # (K, 1, 3) the coefficients of t^4, t^3, t^2
    linear: np.ndarray      # (K, 1) the L-free part of the coefficient of t
    constant: np.ndarray    # (K, 1) the L-free part of the constant coefficient


class CollisionQuartics:
    """The collision-course quartics of one sighting, over the CA segments that matter."""

    def __init__(self, plan: FlightPlan, t_s: float, t0: float, x_d: np.ndarray,
                 speed: float, horizon: float):
        traj = plan.trajectory
        ends = np.append(traj.start_times[1:], np.inf)
        self._lo = np.maximum(t0, traj.start_times)
        self._hi = np.minimum(ends, horizon)
        self._live = np.flatnonzero(self._hi > self._lo)
        self._traj, self._t_s, self._x_d, self._speed = traj, t_s, x_d, speed
        self._batches: dict[int, list[SegmentQuartics]] = {}

    def first_roots(self, tol: np.ndarray) -> np.ndarray:
        """
        Earliest root of |X_CA(t) - x_d| = speed (t - t_s) + L in (t0, horizon], or nan.

        One quartic per (CA segment, tolerance), solved in batches of bounded size: a
        waypoint plan has one segment per waypoint, and no Python loop runs over single
        segments.
        """
        first = np.full(tol.shape, np.inf)
        for part in self._batched(max(QUARTIC_BLOCK // max(len(tol), 1), 1)):
            roots = _segment_roots(part, self._speed, tol)              # (K, M, 4)
            inside = (roots > part.lo) & (roots <= part.hi)
            first = np.minimum(first, np.where(inside, roots, np.inf).min(axis=(0, 2)))
        return np.where(np.isfinite(first), first, np.nan)

    def _batched(self, per_batch: int) -> list[SegmentQuartics]:
        """Return the batches of ``per_batch`` segments, their L-free terms (cached)."""
        if per_batch not in self._batches:
            live = self._live
            self._batches[per_batch] = [
                self._quartics(live[b:b + per_batch]) for b in range(0, len(live), per_batch)]
        return self._batches[per_batch]

    def _quartics(self, k: np.ndarray) -> SegmentQuartics:
        """Return the L-independent terms of segments ``k``'s quartics."""
        traj, speed = self._traj, self._speed
        start = traj.start_times[k]
        d0 = traj.positions[k] - self._x_d                          # (K, 3)
        v0, a = traj.velocities[k], traj.accelerations[k]
        fixed = np.empty((len(k), 1, 3))
        fixed[:, 0, 0] = np.einsum('ki,ki->k', a, a) / 4.0
        fixed[:, 0, 1] = np.einsum('ki,ki->k', v0, a)
        fixed[:, 0, 2] = (np.einsum('ki,ki->k', v0, v0) + np.einsum('ki,ki->k', d0, a)
                          - speed ** 2)
        return SegmentQuartics(
            self._lo[k][:, None, None], self._hi[k][:, None, None], start[:, None, None],
            speed * (start - self._t_s)[:, None], fixed,
            2.0 * np.einsum('ki,ki->k', d0, v0)[:, None], np.einsum('ki,ki->k', d0, d0)[:, None])


def _segment_roots(quartics: SegmentQuartics, speed: float, tol: np.ndarray) -> np.ndarray:
    """Real roots (absolute times, nan-padded) of a batch's quartics: (K, M, 4)."""
    c = quartics.reach + tol[None, :]                           # (K, M)
    coeffs = np.empty(c.shape + (5,))
    coeffs[..., :3] = quartics.fixed
    coeffs[..., 3] = quartics.linear - 2.0 * speed * c
    coeffs[..., 4] = quartics.constant - c ** 2
    return _real_roots(coeffs.reshape(-1, 5)).reshape(c.shape + (4,)) + quartics.start


def _real_roots(coeffs: np.ndarray) -> np.ndarray:
    """
    Real roots of the polynomials ``coeffs[m]`` (degree <= 4, highest first), nan-padded.

    Leading zero coefficients are allowed (constant-velocity segments give quadratics).
    Roots come from batched companion-matrix eigenvalues and are then polished with
    Newton steps on the original polynomial, to full double precision.
    """
    m = coeffs.shape[0]
    out = np.full((m, 4), np.nan)
    scale = np.abs(coeffs).max(axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    c = coeffs / scale
    # The degree of each row: its first coefficient above eps leads (none: no root).
    significant = np.abs(c) > 1e-14
    lead = np.where(significant.any(axis=1), significant.argmax(axis=1), 4)
    present = np.bincount(lead, minlength=5).tolist()
    for degree in (4, 3, 2, 1):
        if not present[4 - degree]:
            continue
        rows = lead == 4 - degree
        p = c[rows, 4 - degree:]
        p = p / p[:, :1]
        comp = np.zeros((p.shape[0], degree, degree))
        comp[:, 0, :] = -p[:, 1:]
        if degree > 1:
            comp[(slice(None),) + _SUBDIAGONAL[degree]] = 1.0
        z = np.linalg.eigvals(comp)
        real = np.abs(z.imag) <= 1e-6 * (1.0 + np.abs(z.real))
        out[rows, :degree] = np.where(real, _polished(p, z.real), np.nan)
    return out


#: Row and column indices of the ones below the diagonal of a companion matrix, by degree.
_SUBDIAGONAL = {d: (np.arange(1, d), np.arange(d - 1)) for d in (2, 3, 4)}


def _polished(p: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Three Newton steps on each root ``r[m]`` of the monic polynomial ``p[m]``."""
    columns = [p[:, j:j + 1] for j in range(p.shape[1])]
    for _ in range(3):
        # Horner's scheme for the value and the derivative, from the leading 1.
        val, der = columns[0], 0.0
        for column in columns[1:]:
            der = der * r + val
            val = val * r + column
        step = np.divide(val, der, out=np.zeros(val.shape), where=der != 0)
        r = r - step
    return r
