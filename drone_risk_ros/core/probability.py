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

from .disc_probability import disc_probability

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
    safe = np.where(sd > 0, sd, 1.0)
    m = np.abs(mean_z)     # symmetric interval: only |mean| matters
    p = ndtr((half - m) / safe) - ndtr((-half - m) / safe)
    return np.where(sd > 0, p, (m <= half).astype(float))


def collision_probability(mean: np.ndarray, cov: np.ndarray, radius: float,
                          height: float) -> np.ndarray:
    """P that ``N(mean, cov)`` (relative position, shape (..., 3)) lies in the cylinder."""
    mean = np.asarray(mean, dtype=float)
    cov = np.asarray(cov, dtype=float)
    p = vertical_probability(mean[..., 2], cov[..., 2, 2], height)
    live = p > NEGLIGIBLE
    out = np.zeros(p.shape)
    if np.any(live):
        out[live] = p[live] * disc_probability(mean[live][:, :2], cov[live][:, :2, :2], radius)
    return out
