"""
The collision-course equation solved exactly: one quartic per CA segment and tolerance.

``|X_CA(t) - X_D| = V (t - t_s) + L``: on a segment of constant acceleration ``X_CA`` is
quadratic in time, so squaring gives a quartic in the segment's local time.  Its real roots
come from batched companion-matrix eigenvalues, polished by Newton steps, for all segments
and tolerances in batches of bounded size.
"""

from __future__ import annotations

import numpy as np

from .flight_plan import FlightPlan
from .trajectory import PiecewiseTrajectory

QUARTIC_BLOCK = 65536  # (segment, tolerance) quartics solved per batch: bounds memory


def first_roots(plan: FlightPlan, t_s: float, t0: float, x_d: np.ndarray, speed: float,
                tol: np.ndarray, horizon: float) -> np.ndarray:
    """
    Earliest root of |X_CA(t) - x_d| = speed (t - t_s) + L in (t0, horizon], or nan.

    One quartic per (CA segment, tolerance), solved in batches of bounded size: a waypoint
    plan has one segment per waypoint, and no Python loop runs over single segments.
    """
    traj = plan.trajectory
    ends = np.append(traj.start_times[1:], np.inf)
    lo = np.maximum(t0, traj.start_times)
    hi = np.minimum(ends, horizon)
    live = np.flatnonzero(hi > lo)
    first = np.full(tol.shape, np.inf)
    per_batch = max(QUARTIC_BLOCK // max(len(tol), 1), 1)
    for b in range(0, len(live), per_batch):
        k = live[b:b + per_batch]
        roots = _segment_roots(traj, k, t_s, x_d, speed, tol)        # (K, M, 4)
        inside = (roots > lo[k][:, None, None]) & (roots <= hi[k][:, None, None])
        first = np.minimum(first, np.min(np.where(inside, roots, np.inf), axis=(0, 2)))
    return np.where(np.isfinite(first), first, np.nan)


def _segment_roots(traj: PiecewiseTrajectory, k: np.ndarray, t_s: float, x_d: np.ndarray,
                   speed: float, tol: np.ndarray) -> np.ndarray:
    """Real roots (absolute times, nan-padded) of the quartics of segments ``k``: (K, M, 4)."""
    start = traj.start_times[k]
    d0 = traj.positions[k] - x_d                                # (K, 3)
    v0, a = traj.velocities[k], traj.accelerations[k]
    c = speed * (start - t_s)[:, None] + tol[None, :]           # (K, M)
    coeffs = np.empty(c.shape + (5,))
    coeffs[..., 0] = (np.einsum('ki,ki->k', a, a) / 4.0)[:, None]
    coeffs[..., 1] = np.einsum('ki,ki->k', v0, a)[:, None]
    coeffs[..., 2] = (np.einsum('ki,ki->k', v0, v0) + np.einsum('ki,ki->k', d0, a)
                      - speed ** 2)[:, None]
    coeffs[..., 3] = 2.0 * np.einsum('ki,ki->k', d0, v0)[:, None] - 2.0 * speed * c
    coeffs[..., 4] = np.einsum('ki,ki->k', d0, d0)[:, None] - c ** 2
    return _real_roots(coeffs.reshape(-1, 5)).reshape(c.shape + (4,)) + start[:, None, None]


def _real_roots(coeffs: np.ndarray) -> np.ndarray:
    """
    Real roots of the polynomials ``coeffs[m]`` (degree <= 4, highest first), nan-padded.

    Leading zero coefficients are allowed (constant-velocity segments give quadratics).
    Roots come from batched companion-matrix eigenvalues and are then polished with
    Newton steps on the original polynomial, to full double precision.
    """
    m = coeffs.shape[0]
    out = np.full((m, 4), np.nan)
    scale = np.max(np.abs(coeffs), axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    c = coeffs / scale
    # The degree of each row: its first coefficient above eps leads (none: no root).
    significant = np.abs(c) > 1e-14
    lead = np.where(significant.any(axis=1), significant.argmax(axis=1), 4)
    for degree in (4, 3, 2, 1):
        rows = lead == 4 - degree
        if not rows.any():
            continue
        p = c[rows, 4 - degree:]
        p = p / p[:, :1]
        comp = np.zeros((p.shape[0], degree, degree))
        comp[:, 0, :] = -p[:, 1:]
        if degree > 1:
            comp[:, np.arange(1, degree), np.arange(degree - 1)] = 1.0
        z = np.linalg.eigvals(comp)
        real = np.abs(z.imag) <= 1e-6 * (1.0 + np.abs(z.real))
        out[rows, :degree] = np.where(real, _polished(p, z.real), np.nan)
    return out


def _polished(p: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Three Newton steps on each root ``r[m]`` of the monic polynomial ``p[m]``."""
    for _ in range(3):
        # Horner's scheme for the value and the derivative, from the leading 1.
        val, der = p[:, :1], 0.0
        for j in range(1, p.shape[1]):
            der = der * r + val
            val = val * r + p[:, j:j + 1]
        step = np.divide(val, der, out=np.zeros_like(val), where=der != 0)
        r = r - step
    return r
