"""
Position-error growth of one vehicle (DESIGN 2.3, paper Eq. 3-8 and Appendix A).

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
        return np.asarray(tau, dtype=float)[..., None] * np.asarray(self.diffusion)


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
        tau = np.asarray(tau, dtype=float)
        s = np.asarray(s, dtype=float)
        return np.stack(((self.along_rate * tau) ** 2,
                         np.minimum(self.cross_rate * s, self.cross_max) ** 2,
                         (self.vertical_rate * tau) ** 2), axis=-1)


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
    ``R_k diag(S(t_k,end) - S(t_k,start)) R_k^T``.  Zero at and before ``start``.
    Returns shape ``times.shape + (3, 3)``.
    """
    times = np.asarray(times, dtype=float)
    bounds = np.concatenate((trajectory.start_times, [np.inf]))
    bounds = np.clip(bounds, start, None)
    s0 = trajectory.distance_flown(start)
    clipped = np.clip(times[..., None], bounds[:-1], bounds[1:])   # (..., K)
    dist = trajectory.distance_flown
    reached = model.body_variance(clipped - start, dist(clipped) - s0)          # (..., K, 3)
    at_start = model.body_variance(bounds[:-1] - start, dist(bounds[:-1]) - s0)  # (K, 3)
    return rotated_diagonal(trajectory.headings(), reached - at_start).sum(axis=-3)


def straight_leg_covariance(headings: np.ndarray, speeds: np.ndarray, model: Diffusion,
                            tau: np.ndarray) -> np.ndarray:
    """
    Noise covariance of vehicles each flying one straight leg, ``tau`` after its start.

    ``headings`` and ``speeds`` have shape (M,), ``tau`` shape (N,) with ``tau >= 0``;
    returns (M, N, 3, 3).  The one-segment case of :func:`noise_covariance`, for many legs
    at once.
    """
    tau = np.asarray(tau, dtype=float)
    distance = np.asarray(speeds, dtype=float)[:, None] * tau[None, :]
    variance = model.body_variance(np.broadcast_to(tau, distance.shape), distance)
    return rotated_diagonal(np.asarray(headings, dtype=float)[:, None], variance)


def rotated_diagonal(headings: np.ndarray, variance: np.ndarray) -> np.ndarray:
    """``R(heading) diag(variance) R^T`` written out; shapes broadcast, (..., 3, 3) out."""
    c, s = np.cos(headings), np.sin(headings)
    va, vc, vv = variance[..., 0], variance[..., 1], variance[..., 2]
    out = np.zeros(variance.shape[:-1] + (3, 3))
    out[..., 0, 0] = va * c * c + vc * s * s
    out[..., 1, 1] = va * s * s + vc * c * c
    out[..., 0, 1] = out[..., 1, 0] = (va - vc) * s * c
    out[..., 2, 2] = vv
    return out
