"""
What both quadratures of P_H share: each case in its principal frame, and the integrand.

A case is reduced to the principal axes of its covariance and scaled exactly (by powers of
two) to a radius r in [1, 2): the mean's coordinates m1 >= 0 along the major and m2 >= 0
along the minor axis, the sigmas s1 >= s2 and, without cancellation, ``d_top = r - m2`` and
``d0 = r**2 - |mean|**2``.  For a thin ellipse near the edge the answer depends on r - m2 at
the scale of s2, so the minor-axis coordinate and its distance to the edge are computed in
double-double arithmetic (to about eps**2 |mean|, not eps |mean|).

The inner factor of the integrand is the major-axis integral in closed form,

    F(h) = Phi((h - m1) / s1) - Phi((-h - m1) / s1),   h the half chord at height y,

or its complement ``1 - F = Phi((m1 - h)/s1) + Phi((-h - m1)/s1)`` when the mean is inside the
disc: then the quadratures integrate 1 - F and ``finish`` returns 1 - P(|y| > r) - integral,
so that the small quantity is computed directly in both cases.

The work is done case by case in numba kernels (``frame``, ``finish_case``, ...); the
functions on arrays of cases (``principal_axes``, ``finish``) loop over them.  A case is a
column of the rows of a ``Geometry``; the kernels take the rows and the column.
"""

from __future__ import annotations

import math

import numpy as np

from . import double_double as dd
from ..jit import kernel

__all__ = ['finish', 'finish_case', 'frame', 'Geometry', 'h_minus_m1', 'half_chord',
           'is_line', 'ndtr', 'principal_axes', 'principal_axes_of_planes', 'QUOTIENT_SIGMA',
           'set_case', 'sqrt_or_nan', 'take_columns', 'twice_inner_factor']

_SQRT1_2 = math.sqrt(0.5)
# Below s1 = 0.01 r, h - m1 is also formed as the quotient (h**2 - m1**2)/(h + m1).
QUOTIENT_SIGMA = 1e-2
# A covariance with s2 <= 1e-24 s1 min(s1/r, 1) is treated as rank 1 (the line formula is then
# exact to 1e-12; see disc_probability).
_LINE_ASPECT = 1e-24
# The rows of a Geometry, by name.
R, M1, M2, S1, S2, D_TOP, D0, DIST = range(8)


class Geometry:
    """
    Cases in their principal frame, one column each (scaled so that r is in [1, 2)).

    Rows: r, m1, m2, s1, s2, d_top = r - m2, d0 = r**2 - |mean|**2 (NaN where no formula
    uses it: only the rank-1 and the quotient rows need it) and dist = |mean|.
    """

    def __init__(self, rows: np.ndarray):
        self.rows = rows
        (self.r, self.m1, self.m2, self.s1, self.s2, self.d_top, self.d0,
         self.dist) = rows

    def __len__(self) -> int:
        return self.rows.shape[1]

    def take(self, index: np.ndarray | slice) -> Geometry:
        """Return the cases selected by ``index`` (boolean mask, indices or a slice)."""
        return Geometry(np.ascontiguousarray(take_columns(self.rows, index)))

    @property
    def line(self) -> np.ndarray:
        """Return whether the covariance is taken as rank 1 (s2 negligible)."""
        return _lines(self.rows)


def take_columns(rows: np.ndarray, index: np.ndarray | slice) -> np.ndarray:
    """
    Return ``rows[:, index]`` (a view for a slice).

    np.take and np.compress gather whole columns two to three times faster than the
    fancy indexing of a trailing axis, which iterates element by element.
    """
    if isinstance(index, slice):
        return rows[:, index]
    index = np.asarray(index)
    if index.dtype == bool:
        return np.compress(index, rows, axis=1)
    return np.take(rows, index, axis=1)


@kernel
def sqrt_or_nan(x):
    """Return sqrt(x), NaN for x < 0 or NaN (as numpy; plain Python's math.sqrt raises)."""
    return math.sqrt(x) if x >= 0.0 else math.nan


@kernel
def ndtr(x):
    """Return the normal CDF Phi(x), by erf near 0 and erfc in the tails (as Cephes)."""
    t = x * _SQRT1_2
    z = abs(t)
    if z < _SQRT1_2:
        return 0.5 + 0.5 * math.erf(t)
    y = 0.5 * math.erfc(z)
    return 1.0 - y if t > 0.0 else y


@kernel
def is_line(r, s1, s2):
    """Return whether the covariance is taken as rank 1: s2 <= 1e-24 s1 min(s1/r, 1)."""
    bound = _LINE_ASPECT * s1
    return s2 <= bound and s2 <= bound * min(s1 / r, 1.0)


@kernel
def _lines(rows):
    out = np.empty(rows.shape[1], np.bool_)
    for i in range(rows.shape[1]):
        out[i] = is_line(rows[R, i], rows[S1, i], rows[S2, i])
    return out


@kernel
def _pow2_scale(x):
    """Return the power of two in (x/2, x] for finite x > 0 (exact rescaling)."""
    return math.ldexp(0.5, math.frexp(x)[1])


@kernel
def _eigenvalues(a, b, c):
    """Return lam1 >= lam2 >= 0 of [[a, b], [b, c]] and b*b (double-double)."""
    bb = dd.two_square(b)
    half_diff = (a - c) * 0.5
    lam1 = math.sqrt(half_diff * half_diff + bb[0]) + 0.5 * (a + c)
    prod = dd.two_prod(a, c)
    det = (prod[0] - bb[0]) + (prod[1] - bb[1])
    return lam1, min(max(det / lam1, 0.0), lam1), bb      # rounding below 0: 0


@kernel
def _mean_in_frame(mx, my, a, b, c, lam2, bb):
    """
    Return |m1|, m2 >= 0 as a double-double and |mean|.

    In the coordinates (p, q) = (x, y) if a >= c, else (y, x), the minor eigenvector is
    (b, w) with w = lam2 - (a or c) exact as a double-double; an exactly round covariance
    takes the mean along the major axis.
    """
    first = a >= c
    p, q = (mx, my) if first else (my, mx)
    w = dd.two_sum(lam2, -(a if first else c))
    proj = dd.add(dd.two_prod(b, p), dd.mul_double(w, q))           # mean . (b, w)
    norm = dd.sqrt(dd.add(bb, dd.square(w)))                       # |(b, w)|
    dist = math.sqrt(mx * mx + my * my)          # |mean| < 2e18 r here: no overflow
    if norm[0] == 0.0:                           # round: any frame
        return dist, 0.0, 0.0, dist
    if proj[0] < 0.0:                            # m2 >= 0: flip the eigenvector there
        proj = (-proj[0], -proj[1])
    m2h, m2l = dd.div(proj, norm)
    return abs(p * w[0] - q * b) / norm[0], m2h, m2l, dist


@kernel
def frame(mx, my, c00, c01, c10, c11, radius):
    """
    Return one case in its frame: r, m1, m2, s1, s2, d_top, d0, dist (the Geometry rows).

    For a case that is not trivial: radius > 0 and cov not zero.  The small eigenvalue
    comes from the determinant with error-free products; the minor eigenvector ``(b, lam2 -
    a)`` (or ``(lam2 - c, b)``) is exact in double-double, and so are its product with the
    mean and its length.
    """
    rs = _pow2_scale(radius)                     # r in [1, 2)
    r = radius / rs
    mx = mx / rs
    my = my / rs
    cs = _pow2_scale(max(c00, c11))
    a = c00 / cs                                 # a, c in [0, 2]: nothing overflows
    c = c11 / cs
    b = (0.5 * c01 + 0.5 * c10) / cs
    lam1, lam2, bb = _eigenvalues(a, b, c)
    scale = math.sqrt(cs) / rs
    s1 = math.sqrt(lam1) * scale
    s2 = math.sqrt(lam2) * scale
    m1, m2h, m2l, dist = _mean_in_frame(mx, my, a, b, c, lam2, bb)
    top, err = dd.two_sum(r, -m2h)
    d_top = top + (err - m2l)                    # r - m2
    d0 = math.nan
    if s1 < QUOTIENT_SIGMA * r or is_line(r, s1, s2):
        d0 = _r2_minus_mean2(r, mx, my)
    return r, m1, m2h, s1, s2, d_top, d0, dist


@kernel
def _r2_minus_mean2(r, mx, my):
    """Return r**2 - mx**2 - my**2 without cancellation (double-double)."""
    x2 = dd.two_square(mx)
    y2 = dd.two_square(my)
    return dd.add(dd.add(dd.two_square(r), (-x2[0], -x2[1])), (-y2[0], -y2[1]))[0]


@kernel
def set_case(rows, i, case):
    """Write ``case`` (what ``frame`` returns) into column ``i`` of ``rows``."""
    (rows[R, i], rows[M1, i], rows[M2, i], rows[S1, i], rows[S2, i], rows[D_TOP, i],
     rows[D0, i], rows[DIST, i]) = case


@kernel
def _frames(mean, cov, radius):
    rows = np.empty((8, radius.size))
    for i in range(radius.size):
        set_case(rows, i, frame(mean[0, i], mean[1, i], cov[0, i], cov[1, i], cov[2, i],
                                cov[3, i], radius[i]))
    return rows


def principal_axes(mean: np.ndarray, cov: np.ndarray, radius: np.ndarray) -> Geometry:
    """
    Reduce each case (mean (m, 2), symmetric PSD cov (m, 2, 2), radius (m,)) to its frame.

    For the cases that are not trivial: radius > 0 and cov not zero (see ``frame``).
    """
    return principal_axes_of_planes(np.asarray(mean, dtype=float).T,
                                    np.asarray(cov, dtype=float).reshape(-1, 4).T,
                                    np.asarray(radius, dtype=float))


def principal_axes_of_planes(mean: np.ndarray, cov: np.ndarray,
                             radius: np.ndarray) -> Geometry:
    """Reduce each case (mean planes x, y (2, m), cov xx, xy, yx, yy (4, m)) to its frame."""
    return Geometry(_frames(np.ascontiguousarray(mean), np.ascontiguousarray(cov),
                            np.ascontiguousarray(np.broadcast_to(radius, mean.shape[1:]))))


@kernel
def half_chord(d_top, r_plus_m2, t):
    """Return h = sqrt((r - m2 - t)(r + m2 + t)) at y - m2 = t, from the accurate r - m2."""
    return sqrt_or_nan((d_top - t) * (r_plus_m2 + t))


@kernel
def h_minus_m1(h, t, m1, m2, d0, quotient):
    """
    Return h - m1 at a node, accurately where it cancels.

    h - m1 loses eps (h + m1) to cancellation; where ``quotient`` (s1 small against r) it is
    taken as (h**2 - m1**2) / (h + m1) with h**2 - m1**2 = (r**2 - |m|**2) - t (2 m2 + t)
    (error eps (|d0| + |t| (2 m2 + |t|))) if that is more accurate.  ``t`` is y - m2.
    """
    if quotient:
        hpm = h + m1
        tq = t * (2.0 * m2 + t)
        if abs(d0) + abs(tq) < hpm * hpm:
            return (d0 - tq) / hpm
    return h - m1


@kernel
def twice_inner_factor(h, hmm, m1, s1, sign, reflected):
    """
    Return 2 F at a node, or 2 (1 - F) where ``sign`` is -1.

    With a = (h - m1)/s1 and b = -(h + m1)/s1, F = Phi(a) - Phi(b) and 1 - F = Phi(-a) +
    Phi(b), Phi(x) = erfc(-x / sqrt 2) / 2.  ``hmm`` holds h - m1, ``h`` the half chord.
    The term Phi(b) is kept where ``reflected``; the callers leave it out only where b <
    -8.5 at every node, Phi(-8.5) = 1e-17.
    """
    val = math.erfc(hmm * (sign * (-_SQRT1_2 / s1)))
    if reflected:
        val -= math.erfc((h + m1) * (_SQRT1_2 / s1)) * sign
    return val


@kernel
def finish_case(rows, i, total):
    """
    Return P of case ``i`` from the integral over the chord of F, or of 1 - F (inside).

    Inside, P = 1 - P(|y| > r) - total; the result is clipped to [0, 1].
    """
    p = total
    if rows[DIST, i] < rows[R, i]:
        s2 = rows[S2, i]
        beyond = ndtr(-rows[D_TOP, i] / s2) + ndtr(-(rows[R, i] + rows[M2, i]) / s2)
        p = (1.0 - beyond) - total
    return min(max(p, 0.0), 1.0)


@kernel
def _finish_all(rows, total):
    out = np.empty(total.size)
    for i in range(total.size):
        out[i] = finish_case(rows, i, total[i])
    return out


def finish(geo: Geometry, total: np.ndarray) -> np.ndarray:
    """Return P from the integrals over the chord (``finish_case`` for every case)."""
    return _finish_all(geo.rows, np.ascontiguousarray(total, dtype=float))
