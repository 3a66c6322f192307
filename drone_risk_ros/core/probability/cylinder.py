"""
Collision probability of one Gaussian relative position (paper Eq. 21-28).

The collision zone is a vertical cylinder of radius ``r`` and height ``h`` centred on the
CA.  With no correlation between the horizontal and the vertical errors (the model of the
paper's Sec. 3 has none), ``P = P_H * P_V``: ``P_V`` in closed form here, ``P_H`` the
2-D Gaussian mass of a disc (:mod:`.disc_probability`).
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from .disc import disc_probability_of_planes
from .disc_geometry import take_columns

# Below this vertical probability P_H is not evaluated and P is set to 0: the absolute
# error of doing so is below this bound, since P_H <= 1.
NEGLIGIBLE = 1e-16


def vertical_probability(mean_z: np.ndarray, var_z: np.ndarray, height: float) -> np.ndarray:
    """
    P(|z| <= h/2) for z ~ N(mean_z, var_z), closed form (paper Eq. 28).

    Zero variance gives the indicator of ``|mean_z| <= h/2``.  The two normal-CDF values
    are taken on the side of the mean where they are small, so nothing cancels in the
    tails.
    """
    mean_z = np.asarray(mean_z, dtype=float)
    sd = np.sqrt(np.maximum(np.asarray(var_z, dtype=float), 0.0))
    half = 0.5 * height
    spread = sd > 0
    everywhere = spread.all()                  # (the common case: no np.where needed)
    safe = sd if everywhere else np.where(spread, sd, 1.0)
    m = np.abs(mean_z)     # symmetric interval: only |mean| matters
    upper = half - m
    upper /= safe
    lower = -half - m
    lower /= safe
    p = ndtr(upper)
    p -= ndtr(lower)
    return p if everywhere else np.where(spread, p, (m <= half).astype(float))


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
    horizontal-vertical terms are 0 in this model): each entry contiguous over the cases,
    and the cases P_H is needed for are gathered in one indexing of each.
    """
    p = vertical_probability(mean[2], cov[4], height)
    live = np.flatnonzero(p > NEGLIGIBLE)
    out = np.zeros(p.size)
    if live.size:
        horizontal = disc_probability_of_planes(take_columns(mean[:2].reshape(2, -1), live),
                                                take_columns(cov[:4].reshape(4, -1), live),
                                                radius)
        horizontal *= p.reshape(-1).take(live)
        out[live] = horizontal
    return out.reshape(p.shape)
