"""
Position-error growth of one vehicle (paper Eq. 3-8 and Appendix A).

A vehicle's error is ``e0 + integral of R(theta) dW`` where ``dW`` has covariance
``Q(tau) dtau`` in the vehicle's along-track / cross-track / vertical axes.  Both models
below are described by their *body-axis variance* ``S(tau, s)``: the variance that the
noise alone has built up after ``tau`` seconds and ``s`` metres flown, per axis.  The
diffusion is ``Q = dS/dtau``; on a segment where the heading is constant the integral of
``R Q R^T`` is exactly ``R diag(S(end) - S(start)) R^T``, so the covariance is a finite
sum over segments, with no quadrature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory import PiecewiseTrajectory


@dataclass(frozen=True)
class BrownianDiffusion:
    """Constant diffusion ``Q = diag(q_a, q_c, q_v)`` in m^2/s: variances grow linearly."""

    diffusion: tuple[float, float, float]

    name = 'brownian'

    def body_variance(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Variance built up per body axis, shape ``tau.shape + (3,)``."""
        return np.moveaxis(self.body_variance_planes(tau, s), 0, -1)

    def body_variance_planes(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Return ``body_variance`` axis first, shape ``(3,) + tau.shape`` (contiguous)."""
        tau = np.asarray(tau, dtype=float)
        return np.reshape(self.diffusion, (3,) + (1,) * tau.ndim) * tau


@dataclass(frozen=True)
class PaielliErzbergerDiffusion:
    """
    Paielli and Erzberger's error growth (paper Eq. 6-8).

    sigma_a = along_rate * tau, sigma_c = min(cross_rate * s, cross_max),
    sigma_v = vertical_rate * tau; rates in m/s, m per m flown, and m/s.
    """

    along_rate: float
    cross_rate: float
    cross_max: float
    vertical_rate: float

    name = 'paielli_erzberger'

    def body_variance(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Variance built up per body axis, shape ``tau.shape + (3,)``."""
        return np.moveaxis(self.body_variance_planes(tau, s), 0, -1)

    def body_variance_planes(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Return ``body_variance`` axis first, shape ``(3,) + tau.shape`` (contiguous)."""
        tau = np.asarray(tau, dtype=float)
        s = np.asarray(s, dtype=float)
        return np.stack(((self.along_rate * tau) ** 2,
                         np.minimum(self.cross_rate * s, self.cross_max) ** 2,
                         (self.vertical_rate * tau) ** 2))


Diffusion = BrownianDiffusion | PaielliErzbergerDiffusion


def rotations(headings: np.ndarray) -> np.ndarray:
    """Rotations about z by ``headings`` (rad), shape ``headings.shape + (3, 3)`` (Eq. 4)."""
    c, s = np.cos(headings), np.sin(headings)
    r = np.zeros(np.shape(headings) + (3, 3))
    r[..., 0, 0] = c
    r[..., 0, 1] = -s
    r[..., 1, 0] = s
    r[..., 1, 1] = c
    r[..., 2, 2] = 1.0
    return r


def noise_covariance(trajectory: PiecewiseTrajectory, model: Diffusion, start: float,
                     times: np.ndarray) -> np.ndarray:
    """
    Covariance of the diffusion part of the error, started at ``start``, at ``times``.

    Exact for the piecewise-constant headings of ``trajectory``: each segment adds
    ``R_k diag(S(t_k,end) - S(t_k,start)) R_k^T``.  The whole segments before a time are
    a prefix sum, so the work is O(times + segments), not their product.  Zero at and
    before ``start``.  Returns shape ``times.shape + (3, 3)``.
    """
    return planes_to_matrices(noise_covariance_planes(trajectory, model, start, times))


def noise_covariance_planes(trajectory: PiecewiseTrajectory, model: Diffusion, start: float,
                            times: np.ndarray) -> np.ndarray:
    """
    Return :func:`noise_covariance` as the planes xx, xy, yx, yy, zz: ``(5,) + times.shape``.

    The other entries are 0; the probability takes the planes, without the 3x3 blocks.
    """
    times = np.asarray(times, dtype=float)
    bounds = np.clip(np.append(trajectory.start_times, np.inf), start, None)
    dist = trajectory.distance_flown
    s0 = dist(start)
    ends = bounds[1:-1]                                   # ends of all but the last segment
    variance = model.body_variance_planes(bounds[:-1] - start, dist(bounds[:-1]) - s0)  # (3, K)
    end_variance = model.body_variance_planes(ends - start, dist(ends) - s0)          # (3, K-1)
    headings = trajectory.headings()
    whole = rotated_diagonal_planes(headings[:-1], end_variance - variance[:, :-1])   # (5, K-1)
    before = np.zeros((5, len(headings)))                 # prefix sums over the segments
    np.cumsum(whole, axis=1, out=before[:, 1:])
    flat = np.maximum(times.reshape(-1), start)
    k = np.clip(np.searchsorted(bounds, flat, side='right') - 1, 0, len(headings) - 1)
    reached = model.body_variance_planes(flat - start, dist(flat) - s0)
    partial = rotated_diagonal_planes(headings[k], reached - variance.take(k, axis=1))
    partial += before.take(k, axis=1)                     # before + partial, entry by entry
    return partial.reshape((5,) + times.shape)


def straight_leg_covariance(headings: np.ndarray, speeds: np.ndarray, model: Diffusion,
                            tau: np.ndarray) -> np.ndarray:
    """
    Noise covariance of vehicles each flying one straight leg, ``tau`` after its start.

    ``headings`` and ``speeds`` have shape (M,), ``tau`` shape (N,) with ``tau >= 0``;
    returns (M, N, 3, 3).  The one-segment case of :func:`noise_covariance`, for many legs
    at once.
    """
    return planes_to_matrices(straight_leg_planes(headings, speeds, model, tau))


def straight_leg_planes(headings: np.ndarray, speeds: np.ndarray, model: Diffusion,
                        tau: np.ndarray) -> np.ndarray:
    """
    Return :func:`straight_leg_covariance` as the planes of its entries, shape (5, M, N).

    The planes are xx, xy, yx, yy, zz (the other entries are 0): one contiguous array per
    entry, which is what the probability needs, without the 3x3 blocks.
    """
    tau = np.asarray(tau, dtype=float)
    speeds = np.asarray(speeds, dtype=float)
    tau_rows = np.repeat(tau[None, :], len(speeds), axis=0)     # (M, N), contiguous
    distance = tau_rows * speeds[:, None]
    variance = model.body_variance_planes(tau_rows, distance)
    return rotated_diagonal_planes(np.asarray(headings, dtype=float)[:, None], variance)


def rotated_diagonal_planes(headings: np.ndarray, variance: np.ndarray) -> np.ndarray:
    """
    Return the entries xx, xy, yx, yy, zz of ``R(heading) diag(variance) R^T``: (5, ...).

    ``variance`` is given axis first, as (3, ...); the shapes broadcast.
    """
    c, s = np.cos(headings), np.sin(headings)
    va, vc, vv = variance
    shape = np.broadcast_shapes(np.shape(c), va.shape)
    if np.shape(c) != shape and va.shape == shape:
        # Copied to the variances' shape once: broadcast operands would take numpy's
        # buffered iteration in each of the products below, several times slower.
        c, s = (np.ascontiguousarray(np.broadcast_to(x, shape)) for x in (c, s))
    # Each plane computed in place: the same operations as va * c * c + vc * s * s and so
    # on, without a temporary copied into it.
    out = np.empty((5,) + shape)
    xx, xy, yx, yy, zz = out
    _add_weighted_squares(va, c, vc, s, xx)
    np.subtract(va, vc, out=xy)
    xy *= s
    xy *= c
    yx[...] = xy
    _add_weighted_squares(va, s, vc, c, yy)
    zz[...] = vv
    return out


def _add_weighted_squares(p: np.ndarray, x: np.ndarray, q: np.ndarray, y: np.ndarray,
                          out: np.ndarray) -> None:
    """Write p * x * x + q * y * y into ``out`` (evaluated in that order)."""
    np.multiply(p, x, out=out)
    out *= x
    qyy = q * y
    qyy *= y
    out += qyy


def planes_to_matrices(planes: np.ndarray) -> np.ndarray:
    """Return the 3x3 matrices (..., 3, 3) of the planes xx, xy, yx, yy, zz (5, ...)."""
    out = np.zeros(planes.shape[1:] + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1], out[..., 2, 2] = planes
    return out
