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
"""

from __future__ import annotations

import numpy as np
from scipy.special import erfc, ndtr

from . import double_double as dd

__all__ = ['by_rows', 'finish', 'Geometry', 'h_minus_m1', 'principal_axes',
           'principal_axes_of_planes', 'QUOTIENT_SIGMA', 'take_columns', 'twice_inner_factor']

_SQRT1_2 = np.sqrt(0.5)
# Below s1 = 0.01 r, h - m1 is also formed as the quotient (h**2 - m1**2)/(h + m1).
QUOTIENT_SIGMA = 1e-2
# A covariance with s2 <= 1e-24 s1 min(s1/r, 1) is treated as rank 1 (the line formula is then
# exact to 1e-12; see disc_probability).
_LINE_ASPECT = 1e-24
# From this many cases on, by_rows loops over the node rows (below, one broadcast call).
_ROW_LOOP_CASES = 512


class Geometry:
    """
    Cases in their principal frame, one column each (scaled so that r is in [1, 2)).

    Rows: r, m1, m2, s1, s2, d_top = r - m2, d0 = r**2 - |mean|**2 (NaN where no formula
    uses it: only the rank-1 and the quotient rows need it) and dist = |mean|.  The masks and
    signs derived from them are computed once and shared with the slices of the cases
    (``take`` with a slice), so they must not be modified.
    """

    def __init__(self, rows: np.ndarray, derived: dict | None = None):
        self.rows = rows
        (self.r, self.m1, self.m2, self.s1, self.s2, self.d_top, self.d0,
         self.dist) = rows
        self._derived = {} if derived is None else derived

    def __len__(self) -> int:
        return self.rows.shape[1]

    def take(self, index: np.ndarray | slice) -> Geometry:
        """Return the cases selected by ``index`` (boolean mask, indices or a slice: a view)."""
        if isinstance(index, slice):
            return Geometry(self.rows[:, index],
                            {name: value[index] for name, value in self._derived.items()})
        return Geometry(take_columns(self.rows, index))

    def with_derived_rows(self) -> Geometry:
        """Return this geometry with ``sign`` and ``quotient`` computed: its slices share them."""
        for name in ('sign', 'quotient'):
            getattr(self, name)
        return self

    def _once(self, name: str, compute) -> np.ndarray:
        """Return the derived row ``name``, computed on first use."""
        value = self._derived.get(name)
        if value is None:
            value = self._derived[name] = compute()
        return value

    @property
    def inside(self) -> np.ndarray:
        """Return whether the mean is inside the disc (the quadratures integrate 1 - F)."""
        return self._once('inside', lambda: self.dist < self.r)

    @property
    def sign(self) -> np.ndarray:
        """Return -1.0 where the mean is inside the disc, else 1.0 (see ``inside``)."""
        return self._once('sign', self._sign)

    def _sign(self) -> np.ndarray:
        sign = self.inside.astype(float)
        sign *= -2.0
        sign += 1.0
        return sign

    @property
    def line(self) -> np.ndarray:
        """Return whether the covariance is taken as rank 1 (s2 negligible)."""
        return _is_line(self.r, self.s1, self.s2)

    @property
    def quotient(self) -> np.ndarray:
        """Return whether h - m1 is also formed as a quotient, where s1 is small against r."""
        return self._once('quotient', lambda: self.s1 < QUOTIENT_SIGMA * self.r)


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


def _is_line(r, s1, s2):
    bound = _LINE_ASPECT * s1
    line = s2 <= bound
    if line.any():                               # (the factor below is at most 1)
        bound *= np.minimum(s1 / r, 1.0)
        line = s2 <= bound
    return line


_EXPONENT_BITS = 0x7FF0000000000000
_SMALLEST_NORMAL = np.finfo(float).tiny


def _pow2_scale(x: np.ndarray) -> np.ndarray:
    """Return the power of two in (x/2, x] for finite x > 0 (exact rescaling)."""
    if x.min() >= _SMALLEST_NORMAL:              # normal: x with its mantissa bits cleared
        return np.bitwise_and(x.view(np.int64), _EXPONENT_BITS).view(float)
    return np.ldexp(0.5, np.frexp(x)[1])


def principal_axes(mean: np.ndarray, cov: np.ndarray, radius: np.ndarray) -> Geometry:
    """
    Reduce each case (mean (m, 2), symmetric PSD cov (m, 2, 2), radius (m,)) to its frame.

    For the cases that are not trivial: radius > 0 and cov not zero.  See
    :func:`principal_axes_of_planes`.
    """
    return principal_axes_of_planes(np.asarray(mean, dtype=float).T,
                                    np.asarray(cov, dtype=float).reshape(-1, 4).T,
                                    np.asarray(radius, dtype=float))


def principal_axes_of_planes(mean: np.ndarray, cov: np.ndarray,
                             radius: np.ndarray) -> Geometry:
    """
    Reduce each case (mean planes x, y (2, m), cov planes xx, xy, yx, yy (4, m)) to its frame.

    For the cases that are not trivial: radius (m,) > 0 and cov not zero.

    The small eigenvalue comes from the determinant with error-free products; the minor
    eigenvector ``(b, lam2 - a)`` (or ``(lam2 - c, b)``) is exact in double-double, and so
    are its product with the mean and its length.  An exactly round covariance takes the
    mean along the major axis.
    """
    # Row by row into stacked arrays: stacked, the double-double splits take one pass each;
    # row by row, no operand is broadcast (see by_rows).
    rows = np.empty((8, mean.shape[1]))          # the rows of the Geometry, filled in place
    r_row, m1_row, m2_row, s1_row, s2_row, d_top_row, d0_row, dist_row = rows
    rs = _pow2_scale(radius)                     # r in [1, 2)
    r = np.divide(radius, rs, out=r_row)
    mxy = np.empty((2, len(r)))
    np.divide(mean[0], rs, out=mxy[0])
    np.divide(mean[1], rs, out=mxy[1])
    ac, b, cs = _scaled_covariance(cov)
    lam1, lam2, b_parts, bb = _eigenvalues(ac, b)
    scale = np.sqrt(cs)
    scale /= rs
    s1 = np.sqrt(lam1, out=s1_row)
    s1 *= scale
    s2 = np.sqrt(lam2, out=s2_row)
    s2 *= scale
    m2h, m2l = _mean_in_frame(mxy, ac, b, b_parts, bb, lam2, m1_row, dist_row)
    m2_row[...] = m2h
    top, err = dd.two_sum(r, -m2h)
    err -= m2l
    np.add(top, err, out=d_top_row)              # r - m2
    d0_row.fill(np.nan)
    need = s1 < QUOTIENT_SIGMA * r
    need |= _is_line(r, s1, s2)
    if need.any():
        d0_row[need] = _r2_minus_mean2(r[need], mxy[0][need], mxy[1][need])
    return Geometry(rows)


def _scaled_covariance(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the rows a, c (2, m) and b of the covariance over its power-of-two scale cs."""
    c00, _, _, c11 = cov
    cs = _pow2_scale(np.maximum(c00, c11))
    ac = np.empty((2, len(cs)))
    np.divide(c00, cs, out=ac[0])                # a, c in [0, 2]: nothing overflows
    np.divide(c11, cs, out=ac[1])
    halves = 0.5 * cov[1:3]
    b = halves[0] + halves[1]
    b /= cs                                      # (0.5 c01 + 0.5 c10) / cs
    return ac, b, cs


def _eigenvalues(ac: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, ...]:
    """Return lam1 >= lam2 >= 0 of [[a, b], [b, c]], the splits of b and b*b (double-double)."""
    a, c = ac
    b_parts = dd.split(b)
    bb = dd.two_square(b, b_parts)
    lam1 = a - c
    lam1 *= 0.5
    lam1 *= lam1
    lam1 += bb[0]                                # bb[0] = b * b
    np.sqrt(lam1, out=lam1)
    lam1 += 0.5 * (a + c)
    ac_high, ac_low = dd.split(ac)              # both splits in one pass
    prod = dd.two_prod(a, c, (ac_high[0], ac_low[0]), (ac_high[1], ac_low[1]))
    det = prod[0] - bb[0]
    det += prod[1] - bb[1]
    lam2 = det
    lam2 /= lam1
    np.maximum(lam2, 0.0, out=lam2)              # rounding below 0: 0
    np.minimum(lam2, lam1, out=lam2)
    return lam1, lam2, b_parts, bb


def _mean_in_frame(mxy: np.ndarray, ac: np.ndarray, b: np.ndarray, b_parts: tuple,
                   bb: tuple, lam2: np.ndarray, m1_row: np.ndarray, dist_row: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """
    Write |m1| and |mean| into their rows; return m2 >= 0 as a double-double.

    In the coordinates (p, q) = (x, y) if a >= c, else (y, x), the minor eigenvector is
    (b, w) with w = lam2 - (a or c) exact as a double-double.
    """
    a, c = ac
    first = a >= c
    pq = np.where(first, mxy, mxy[::-1])
    p, q = pq
    pq_high, pq_low = dd.split(pq)
    on_axis = np.where(first, a, c)
    w = dd.two_sum(lam2, np.negative(on_axis, out=on_axis))
    w_parts = dd.split(w[0])
    proj = dd.add(dd.two_prod(b, p, b_parts, (pq_high[0], pq_low[0])),
                  dd.mul_double(w, q, w_parts, (pq_high[1], pq_low[1])))     # mean . (b, w)
    norm = dd.sqrt(dd.add(bb, dd.square(w, w_parts)))                         # |(b, w)|
    isotropic = not norm[0].all()                # round: any frame
    if isotropic:
        round_ = norm[0] == 0.0
        safe = np.where(round_, 1.0, norm[0])
    else:
        safe = norm[0]
    negative = proj[0] < 0                       # m2 >= 0: flip the eigenvector there
    if negative.any():
        for part in proj:
            np.negative(part, out=part, where=negative)
    m2h, m2l = dd.div(proj, (safe, norm[1]))
    squares = mxy * mxy
    dist = np.add(squares[0], squares[1], out=dist_row)
    np.sqrt(dist, out=dist)                      # |mean| < 2e18 r here: no overflow
    m1 = np.multiply(p, w[0], out=m1_row)
    m1 -= q * b
    np.abs(m1, out=m1)
    m1 /= safe
    if isotropic:
        m2h[round_] = 0.0
        m2l[round_] = 0.0
        m1[round_] = dist[round_]
    return m2h, m2l


def _r2_minus_mean2(r, mx, my):
    """Return r**2 - mx**2 - my**2 without cancellation (double-double)."""
    r2 = dd.two_square(r)
    x2 = dd.two_square(mx)
    y2 = dd.two_square(my)
    return dd.add(dd.add(r2, (-x2[0], -x2[1])), (-y2[0], -y2[1]))[0]


def by_rows(ufunc: np.ufunc, first: np.ndarray, second: np.ndarray,
            out: np.ndarray) -> np.ndarray:
    """
    Return ``ufunc(first, second, out=out)`` on (nodes, cases), operands 2-D or per case.

    An operand of one column holds one value per node.  The same values as the one
    broadcast call: numpy iterates a broadcast operand through buffers, several times
    slower per element, so for many cases the rows go one by one, each a contiguous loop.
    """
    if out.shape[-1] < _ROW_LOOP_CASES:
        return ufunc(first, second, out=out)
    for a, b, row in zip(_rows_of(first, len(out)), _rows_of(second, len(out)), out):
        ufunc(a, b, out=row)
    return out


def _rows_of(operand: np.ndarray, rows: int):
    """Return the rows of a by_rows operand: itself 2-D, a scalar per node, or per case."""
    if np.ndim(operand) < 2:
        return (operand,) * rows
    return operand[:, 0].tolist() if operand.shape[1] == 1 else operand


def h_minus_m1(h: np.ndarray, t: np.ndarray, m1: np.ndarray, m2: np.ndarray,
               d0: np.ndarray, cases: np.ndarray) -> np.ndarray:
    """
    Return h - m1 at the nodes (rows: nodes, columns: cases), accurately where it cancels.

    h - m1 loses eps (h + m1) to cancellation; on the ``cases`` (s1 small against r) it is
    taken as (h**2 - m1**2) / (h + m1) with h**2 - m1**2 = (r**2 - |m|**2) - t (2 m2 + t)
    (error eps (|d0| + |t| (2 m2 + |t|))) at the nodes where that is more accurate.  ``t``
    is y - m2 at the nodes; ``m1``, ``m2``, ``d0`` hold one value per case.
    """
    hmm = by_rows(np.subtract, h, m1, np.empty_like(h))
    if cases.any():
        tc = t[:, cases]
        hpm = h[:, cases] + m1[cases]
        tq = tc * (2.0 * m2[cases] + tc)
        d0c = d0[cases]
        with np.errstate(divide='ignore', invalid='ignore'):
            hmm[:, cases] = np.where(np.abs(d0c) + np.abs(tq) < hpm * hpm, (d0c - tq) / hpm,
                                     hmm[:, cases])
    return hmm


def twice_inner_factor(h: np.ndarray, hmm: np.ndarray, m1: np.ndarray, s1: np.ndarray,
                       sign: np.ndarray, reflected: bool | slice | np.ndarray) -> np.ndarray:
    """
    Return 2 F at the nodes, or 2 (1 - F) for the cases where ``sign`` is -1 (in ``hmm``).

    With a = (h - m1)/s1 and b = -(h + m1)/s1, F = Phi(a) - Phi(b) and 1 - F = Phi(-a) +
    Phi(b), Phi(x) = erfc(-x / sqrt 2) / 2 evaluated in place (erfc is what ndtr calls,
    with the same accuracy; the direct call saves a pass).  ``hmm`` holds h - m1, ``h`` the
    half chord (rows: nodes, columns: cases); ``m1``, ``s1``, ``sign`` hold one value per
    case.  The term Phi(b) is kept for the cases ``reflected`` (True: all, False: none, or
    a slice or mask of the columns); the callers leave it out only where b < -8.5 at every
    node, Phi(-8.5) = 1e-17.
    """
    by_rows(np.multiply, hmm, sign * (-_SQRT1_2 / s1), hmm)
    val = erfc(hmm, out=hmm)
    if reflected is False:
        return val
    columns = isinstance(reflected, slice)
    if reflected is True or (not columns and reflected.all()):
        hb = by_rows(np.add, h, m1, np.empty_like(h))
        by_rows(np.multiply, hb, _SQRT1_2 / s1, hb)
        refl = erfc(hb, out=hb)
        if (sign < 0).any():
            by_rows(np.multiply, refl, sign, refl)
        val -= refl
    elif columns or reflected.any():
        part = h[:, reflected]
        hb = by_rows(np.add, part, m1[reflected], np.empty(part.shape))
        by_rows(np.multiply, hb, _SQRT1_2 / s1[reflected], hb)
        refl = erfc(hb, out=hb)
        by_rows(np.multiply, refl, sign[reflected], refl)
        val[:, reflected] -= refl
    return val


def finish(geo: Geometry, total: np.ndarray) -> np.ndarray:
    """
    Return P from the integral over the chord of F, or of 1 - F where the mean is inside.

    Inside, P = 1 - P(|y| > r) - total; the result is clipped to [0, 1].  It is written
    over ``total`` (the callers' temporary: no copy).
    """
    p = total
    inside = np.flatnonzero(geo.inside)          # (indices: gathered faster than by a mask)
    if inside.size:
        d_top, r, m2, s2 = (row.take(inside) for row in (geo.d_top, geo.r, geo.m2, geo.s2))
        beyond = -d_top
        beyond /= s2
        below = r + m2
        np.negative(below, out=below)
        below /= s2
        beyond = ndtr(beyond, out=beyond)
        beyond += ndtr(below, out=below)         # P(|y| > r)
        np.subtract(1.0, beyond, out=beyond)
        beyond -= total.take(inside)
        p[inside] = beyond
    return p.clip(0.0, 1.0, out=p)
