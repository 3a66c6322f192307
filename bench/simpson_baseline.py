"""
The paper's composite-Simpson P_H (Eq. 33-36): the baseline of bench_disc_probability.py.

Not used by the product (drone_risk_ros.core.probability.disc replaces it).  The covariance
is rotated to its principal axes (sigma_x the larger, Eq. 30-32), the disc centre (a, b)
is the mean in that frame, and the outer variable x' runs over [a - r, a + r] in 2w equal
steps s = r / w (Eq. 35) with the inner integral (Eq. 34) in closed form:

    f(x') = phi(x' / sigma_x) / sigma_x
            * [Phi((b + sqrt(r^2 - (x' - a)^2)) / sigma_y)
               - Phi((b - sqrt(r^2 - (x' - a)^2)) / sigma_y)],
    P_H = s/3 [f_0 + 4 f_1 + 2 f_2 + ... + 4 f_{2w-1} + f_{2w}].

A zero sigma_y (singular covariance) is outside the paper's method: the result is NaN.
Running this file prints one value against disc_probability.
"""

import numpy as np
from scipy.special import ndtr

_MAX_NODES = 2_000_000      # nodes per block of cases (memory)


def simpson_disc_probability(mean: np.ndarray, cov: np.ndarray, radius, intervals: int
                             ) -> np.ndarray:
    """
    Return P_H by the paper's composite Simpson rule with 2 * ``intervals`` steps.

    ``mean`` (..., 2), ``cov`` (..., 2, 2), ``radius`` broadcastable to (...);
    ``intervals`` is the paper's w (the step is r / w).
    """
    w = int(intervals)
    if w < 1:
        raise ValueError('intervals must be >= 1')
    mean = np.asarray(mean, dtype=float)
    cov = np.asarray(cov, dtype=float)
    radius = np.asarray(radius, dtype=float)
    shape = np.broadcast_shapes(mean.shape[:-1], cov.shape[:-2], radius.shape)
    mean = np.broadcast_to(mean, shape + (2,)).reshape(-1, 2)
    cov = np.broadcast_to(cov, shape + (2, 2)).reshape(-1, 2, 2)
    radius = np.broadcast_to(radius, shape).reshape(-1)
    lam, vec = np.linalg.eigh(cov)                   # ascending eigenvalues
    sx = np.sqrt(lam[:, 1])
    with np.errstate(invalid='ignore'):
        sy = np.sqrt(lam[:, 0])
    a = np.einsum('ni,ni->n', mean, vec[:, :, 1])
    b = np.einsum('ni,ni->n', mean, vec[:, :, 0])
    k = np.arange(2 * w + 1)
    weights = np.where(k % 2 == 1, 4.0, 2.0)
    weights[0] = weights[-1] = 1.0
    out = np.empty(radius.size)
    block = max(1, _MAX_NODES // k.size)
    for i in range(0, radius.size, block):
        sl = slice(i, i + block)
        r = radius[sl, None]
        step = r / w                                  # Eq. 35
        u = -r + step * k                             # x' - a
        x = a[sl, None] + u
        half = np.sqrt(np.maximum(r * r - u * u, 0.0))
        with np.errstate(divide='ignore', invalid='ignore'):
            inner = (ndtr((b[sl, None] + half) / sy[sl, None])
                     - ndtr((b[sl, None] - half) / sy[sl, None]))
            f = (np.exp(-0.5 * (x / sx[sl, None]) ** 2) / (np.sqrt(2 * np.pi) * sx[sl, None])
                 * inner)
        out[sl] = (f @ weights) * step[:, 0] / 3.0
    return out.reshape(shape)


if __name__ == '__main__':
    from drone_risk_ros.core.probability.disc import disc_probability

    m = np.array([400.0, 250.0])
    c = np.array([[150.0 ** 2, 2000.0], [2000.0, 40.0 ** 2]])
    exact = disc_probability(m, c, 500.0)
    for w_ in (10, 100, 1000):
        p = simpson_disc_probability(m, c, 500.0, w_)
        print(f'w = {w_:5d}: Simpson {p:.15f}  error {p - exact:+.2e}')
