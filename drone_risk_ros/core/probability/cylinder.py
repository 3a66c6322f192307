"""
Collision probability of one Gaussian relative position (paper Eq. 21-28).

The collision zone is a vertical cylinder of radius ``r`` and height ``h`` centred on the
CA.  With no correlation between the horizontal and the vertical errors (the model of the
paper's Sec. 3 has none), ``P = P_H * P_V``: ``P_V`` in closed form here, ``P_H`` the
2-D Gaussian mass of a disc (:mod:`.disc_probability`).
"""

from __future__ import annotations

import math

import numpy as np

from .disc import check_case, disc_case, panel_probabilities, raise_for
from .disc_geometry import ndtr
from ..jit import kernel

# Below this vertical probability P_H is not evaluated and P is set to 0: the absolute
# error of doing so is below this bound, since P_H <= 1.
NEGLIGIBLE = 1e-16


@kernel
def vertical_case(mean_z, var_z, height):
    """
    P(|z| <= h/2) for z ~ N(mean_z, var_z), closed form (paper Eq. 28).

    Zero variance gives the indicator of ``|mean_z| <= h/2``.  The two normal-CDF values
    are taken on the side of the mean where they are small, so nothing cancels in the
    tails.
    """
    half = 0.5 * height
    m = abs(mean_z)        # symmetric interval: only |mean| matters
    if not var_z > 0.0:
        return 1.0 if m <= half else 0.0
    sd = math.sqrt(var_z)
    return ndtr((half - m) / sd) - ndtr((-half - m) / sd)


@kernel
def _vertical_all(mean_z, var_z, height):
    out = np.empty(mean_z.size)
    for i in range(mean_z.size):
        out[i] = vertical_case(mean_z[i], var_z[i], height)
    return out


def vertical_probability(mean_z: np.ndarray, var_z: np.ndarray, height: float) -> np.ndarray:
    """Return ``vertical_case`` elementwise (the arrays broadcast together)."""
    mean_z, var_z = np.broadcast_arrays(np.asarray(mean_z, dtype=float),
                                        np.asarray(var_z, dtype=float))
    p = _vertical_all(np.ascontiguousarray(mean_z).ravel(), np.ascontiguousarray(var_z).ravel(),
                      float(height))
    return p.reshape(mean_z.shape)


def collision_probability(mean: np.ndarray, cov: np.ndarray, radius: float,
                          height: float) -> np.ndarray:
    """P that ``N(mean, cov)`` (relative position, shape (..., 3)) lies in the cylinder."""
    mean = np.asarray(mean, dtype=float)
    return collision_probability_of_planes(np.moveaxis(mean, -1, 0),
                                           covariance_planes(cov), radius, height)


def covariance_planes(cov: np.ndarray) -> np.ndarray:
    """Return the entries xx, xy, yx, yy, zz of 3x3 covariances (..., 3, 3): (5, ...)."""
    cov = np.asarray(cov, dtype=float)
    return np.stack((cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 0], cov[..., 1, 1],
                     cov[..., 2, 2]))


def collision_probability_of_planes(mean: np.ndarray, cov: np.ndarray, radius: float,
                                    height: float) -> np.ndarray:
    """
    Return :func:`collision_probability` of cases given as planes of entries.

    ``mean`` (3, ...) holds x, y, z and ``cov`` (5, ...) xx, xy, yx, yy, zz (the
    horizontal-vertical terms are 0 in this model).  P_H is evaluated (and its input
    checked, as by disc_probability) only where P_V > NEGLIGIBLE.
    """
    shape = mean.shape[1:]
    p, rows, pending, error = _collision_all(
        np.ascontiguousarray(mean, dtype=float).reshape(3, -1),
        np.ascontiguousarray(cov, dtype=float).reshape(5, -1), float(radius), float(height))
    raise_for(error)
    if pending.size:
        p[pending] *= panel_probabilities(rows, pending)
    return p.reshape(shape)


@kernel
def _collision_all(mean, cov, radius, height):
    """
    Return P = P_V P_H of every case, the frames, the cases left to the panels and a refusal.

    The refusal is the first of ``check_case`` on the P_H input (0: none); the cases left to
    the panels (see ``disc_case``) hold P_V, to be multiplied by their P_H.
    """
    m = mean.shape[1]
    out = np.empty(m)
    rows = np.empty((8, m))
    pending = np.empty(m, np.intp)
    count = 0
    error = 0
    for i in range(m):
        out[i] = vertical_case(mean[2, i], cov[4, i], height)
        if out[i] > NEGLIGIBLE:
            code = check_case(mean[0, i], mean[1, i], cov[0, i], cov[1, i], cov[2, i],
                              cov[3, i], radius)
            if code and (not error or code < error):
                error = code
    if error:
        return out, rows, pending[:0], error
    for i in range(m):
        if not out[i] > NEGLIGIBLE:
            out[i] = 0.0
            continue
        p = disc_case(mean[0, i], mean[1, i], cov[0, i], cov[1, i], cov[2, i], cov[3, i],
                      radius, rows, i)
        if p < 0.0:
            pending[count] = i
            count += 1
        else:
            out[i] *= p
    return out, rows, pending[:count], error
