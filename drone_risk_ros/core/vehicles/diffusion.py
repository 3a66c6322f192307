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
import math

import numpy as np

from .trajectory import flown_at, PiecewiseTrajectory, segment_at
from ..jit import kernel

_BROWNIAN, _PAIELLI_ERZBERGER = 0.0, 1.0    # the models' codes in their kernel parameters


@dataclass(frozen=True)
class BrownianDiffusion:
    """Constant diffusion ``Q = diag(q_a, q_c, q_v)`` in m^2/s: variances grow linearly."""

    diffusion: tuple[float, float, float]

    name = 'brownian'

    @property
    def parameters(self) -> tuple[float, float, float, float, float]:
        """Return what the kernels take (:func:`body_variance_at`)."""
        return (_BROWNIAN, *map(float, self.diffusion), 0.0)

    def body_variance(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Variance built up per body axis, shape ``tau.shape + (3,)``."""
        return np.moveaxis(self.body_variance_planes(tau, s), 0, -1)

    def body_variance_planes(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Return ``body_variance`` axis first, shape ``(3,) + tau.shape`` (contiguous)."""
        return body_variance_planes(self.parameters, tau, s)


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

    @property
    def parameters(self) -> tuple[float, float, float, float, float]:
        """Return what the kernels take (:func:`body_variance_at`)."""
        return (_PAIELLI_ERZBERGER, float(self.along_rate), float(self.cross_rate),
                float(self.cross_max), float(self.vertical_rate))

    def body_variance(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Variance built up per body axis, shape ``tau.shape + (3,)``."""
        return np.moveaxis(self.body_variance_planes(tau, s), 0, -1)

    def body_variance_planes(self, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Return ``body_variance`` axis first, shape ``(3,) + tau.shape`` (contiguous)."""
        return body_variance_planes(self.parameters, tau, s)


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
    planes = _noise_planes(np.ascontiguousarray(times).reshape(-1), float(start),
                           trajectory.start_times, trajectory.flown_terms,
                           trajectory.headings(), model.parameters)
    return planes.reshape((5,) + times.shape)


@kernel
def _noise_planes(times, start, starts, flown, headings, model):
    """
    Return the planes of :func:`noise_covariance_planes` at ``times`` (n,): (5, n).

    The segments' bounds are clipped to ``start``; each whole segment before a time adds
    its rotated variance (a prefix sum), the segment that holds it the part up to it.
    """
    segments = starts.size
    bounds = np.empty(segments + 1)
    for j in range(segments):
        bounds[j] = max(starts[j], start)
    bounds[segments] = math.inf
    s0 = flown_at(start, starts, *flown)
    variance = np.empty((3, segments))
    for j in range(segments):
        variance[0, j], variance[1, j], variance[2, j] = body_variance_at(
            model, bounds[j] - start, flown_at(bounds[j], starts, *flown) - s0)
    before = np.empty((5, segments))              # prefix sums over the whole segments
    for e in range(5):                            # (np.zeros: three more kernels to compile)
        before[e, 0] = 0.0
    for j in range(segments - 1):
        va, vc, vv = body_variance_at(model, bounds[j + 1] - start,
                                      flown_at(bounds[j + 1], starts, *flown) - s0)
        whole = rotated_diagonal(headings[j], va - variance[0, j], vc - variance[1, j],
                                 vv - variance[2, j])
        for e in range(5):
            before[e, j + 1] = before[e, j] + whole[e]
    out = np.empty((5, times.size))
    for i in range(times.size):
        flat = max(times[i], start)
        k = min(segment_at(flat, bounds), segments - 1)
        va, vc, vv = body_variance_at(model, flat - start, flown_at(flat, starts, *flown) - s0)
        part = rotated_diagonal(headings[k], va - variance[0, k], vc - variance[1, k],
                                vv - variance[2, k])
        for e in range(5):
            out[e, i] = part[e] + before[e, k]
    return out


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
    return straight_leg_rows(np.ascontiguousarray(headings, dtype=float),
                             np.ascontiguousarray(speeds, dtype=float), model.parameters,
                             np.ascontiguousarray(tau, dtype=float))


@kernel
def straight_leg_rows(headings, speeds, model, tau):
    """Return the planes of :func:`straight_leg_planes`: headings, speeds (M,), tau (N,)."""
    out = np.empty((5, speeds.size, tau.size))
    for m in range(speeds.size):
        c, s = math.cos(headings[m]), math.sin(headings[m])
        for n in range(tau.size):
            va, vc, vv = body_variance_at(model, tau[n], tau[n] * speeds[m])
            (out[0, m, n], out[1, m, n], out[2, m, n], out[3, m, n],
             out[4, m, n]) = rotated_at(c, s, va, vc, vv)
    return out


@kernel
def rotated_diagonal(heading, va, vc, vv):
    """Return the entries xx, xy, yx, yy, zz of ``R(heading) diag(va, vc, vv) R^T``."""
    return rotated_at(math.cos(heading), math.sin(heading), va, vc, vv)


@kernel
def rotated_at(c, s, va, vc, vv):
    """Return :func:`rotated_diagonal` from the heading's cosine ``c`` and sine ``s``."""
    xy = ((va - vc) * s) * c
    return ((va * c) * c + (vc * s) * s, xy, xy, (va * s) * s + (vc * c) * c, vv)


@kernel
def body_variance_at(model, tau, s):
    """
    Return the body-axis variances after ``tau`` seconds and ``s`` metres flown.

    ``model`` is a model's ``parameters``: its code, then its four numbers.
    """
    code, p0, p1, p2, p3 = model
    if code == _BROWNIAN:
        return p0 * tau, p1 * tau, p2 * tau
    along, cross = p0 * tau, min(p1 * s, p2)
    vertical = p3 * tau
    return along * along, cross * cross, vertical * vertical


def body_variance_planes(model: tuple, tau: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Return :func:`body_variance_at` of ``model`` at ``tau`` and ``s``: ``(3,) + shape``."""
    tau, s = np.broadcast_arrays(np.asarray(tau, dtype=float), np.asarray(s, dtype=float))
    out = _body_variance_rows(model, np.ascontiguousarray(tau).reshape(-1),
                              np.ascontiguousarray(s).reshape(-1))
    return out.reshape((3,) + tau.shape)


@kernel
def _body_variance_rows(model, tau, s):
    out = np.empty((3, tau.size))
    for i in range(tau.size):
        out[0, i], out[1, i], out[2, i] = body_variance_at(model, tau[i], s[i])
    return out


def planes_to_matrices(planes: np.ndarray) -> np.ndarray:
    """Return the 3x3 matrices (..., 3, 3) of the planes xx, xy, yx, yy, zz (5, ...)."""
    out = np.zeros(planes.shape[1:] + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 1, 0], out[..., 1, 1], out[..., 2, 2] = planes
    return out
