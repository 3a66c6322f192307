"""
Horizontal collision probability P_H: the mass of a 2-D Gaussian in a disc.

``disc_probability(mean, cov, r)`` is P(|X| < r) for X ~ N(mean, cov) in the plane (the
"2D Pc" of conjunction assessment).  It is exact to about 1e-14 absolute (bound below; the
tests ask for 1e-10 against a 30-digit reference) over the whole range of geometry: sigma/r
from 1e-6 to 1e6, aspect ratios up to 1e6 and beyond, singular covariances, means far away
or on the edge of the disc.  Everything is vectorised over the cases.

Method
------
1.  Trivial cases first, in plain double.  With u the direction of the mean and ``su**2 =
    u' C u``: ``P <= Phi((r - |m|) / su)``, ``1 - P <= exp(-(r - |m|)**2 / (2 s1**2))`` and
    ``P <= 0.8 r / s1``; beyond 9 sigma (or r < 1e-17 s1) these bounds are below 1e-17 and
    0 or 1 is returned.  A zero covariance gives the indicator of the open disc.
2.  Principal axes (``disc_geometry``), for the remaining cases only.  The covariance is
    diagonalised in closed form; the mean's coordinate along the minor axis, ``m2``, and
    ``r - m2`` are computed in double-double arithmetic (``double_double``), since for a thin
    ellipse near the edge the answer depends on ``r - m2`` at the scale of the minor sigma.
    By symmetry ``m1, m2 >= 0``; ``s1 >= s2`` are the major and minor sigmas.
3.  Rank 1 (s2 negligible): the 1-D Gaussian on the line ``y = m2``, in closed form through
    the chord: ``Phi((h - m1)/s1) - Phi((-h - m1)/s1)``, ``h = sqrt(r**2 - m2**2)``.
4.  Otherwise the integral along the minor axis of the density times the major-axis integral
    in closed form, F(h(y)) with h the half chord (or of 1 - F when the mean is inside, so
    that the small one of P and 1 - P is computed directly):
    a.  Gauss-Hermite in z = (y - m2)/s2 (``disc_hermite``), with the fewest of 4 ... 32
        nodes for which an a-priori bound proves the error below 1e-15: the Taylor
        remainder of F(h(y(z))) on a disc where it is analytic, with the rule's exact
        errors on the monomials and a Cauchy bound of |F| in the complex plane.  This
        takes the cases whose chord ends are at least about 9.5 minor sigmas from the
        mean and whose inner factor is smooth at that scale: the realistic encounters
        (4-8 nodes there).
    b.  Gauss-Legendre panels in y = r sin(theta) elsewhere (``disc_panels``): the
        substitution makes the integrand entire in theta; panels are broken where the
        outer and the inner normal arguments cross -8, 0, 8 and repeated until each part
        is within the reach of its 12-, 16- or 24-point rule.

Error bound
-----------
Pruning: below 1e-17 (the bounds in 1.).  Rank 1: the line formula is also used when s2 <=
1e-24 s1 min(s1/r, 1), where F is Lipschitz in h (0.8/s1) and h Hoelder-1/2 in y (``|dh|
<= sqrt(2 r |dy|)``), so its error is below ``sqrt(r s2) / s1 <= 1e-12``.  Gauss-Hermite:
the a-priori bound, below 1e-15 where a rule is used.  Panels: the window |z| <= 8 loses
the density mass 2 Phi(-8) = 1.2e-15; left-out panels 1e-18 each, outside the inner zone
2.6e-15 in all; the reflected term, left out where b < -8.5 throughout, Phi(-8.5) = 1e-17;
the Gauss-Legendre rules integrate a Gaussian over 3, 5, 9 units to 7e-16, 1e-15, 1e-15 of
its scale, and the panel criteria keep the products met here near that.  Rounding: about
1e-16 per panel or rule, plus the conditioning of the problem itself: the normal arguments
carry errors of eps r / s1 (at most 2e-14, with the quotient form of ``h - m1`` below s1 =
0.01 r).  Measured against a 30-digit mpmath reference: 1.0e-14 worst over 3000 adversarial
cases (the generator of the tests' stress set; that worst one, integrated by Gauss-Hermite,
is a mean on the edge along the major axis with s1 = 0.011 r, where eps r / s1 = 1e-14),
2e-15 at the admission thresholds of the Gauss-Hermite rules (the rules just refused there
err up to 3e-7), 4e-16 on 800 cases of the default scenario.  The tests check 1e-10
absolute against the reference everywhere, 1e-14 on the fast paths.

Input
-----
Non-finite input, a negative radius, a covariance that is not symmetric (mismatch above
1e-9 of the diagonal) or not positive semi-definite (a negative variance or an
eigenvalue below -1e-10 times the largest) raise ``ValueError``; rounding-level negative
eigenvalues are taken as 0.  The disc is open: a point mass on the circle gives P = 0,
radius 0 gives P = 0.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from .disc_geometry import finish, Geometry, principal_axes_of_planes, take_columns
from .hermite import choose_rules, hermite_integral, reflected_term_needed, RULES
from .panels import panel_integral

__all__ = ['disc_probability', 'disc_probability_of_planes']

_PRUNE = 9.0          # sigmas beyond which 0 or 1 is returned (error < 1e-17)
_HUGE_SIGMA = 1e-17   # r / s1 below which 0 is returned (P <= 0.8 r / s1)
_SYM_TOL = 1e-9
_PSD_TOL = 1e-10
# The largest node of each rule, and 0 for the panels (index -1).
_LAST_NODE = np.array([rule.x[-1] for rule in RULES] + [0.0])
# Where the cases of each rule start and end among the cases sorted by rule (-1: panels).
_RULE_BOUNDS = np.arange(-1, len(RULES) + 1)


def disc_probability(mean: np.ndarray, cov: np.ndarray,
                     radius: float | np.ndarray) -> np.ndarray:
    """
    Return P(|X| < radius) for X ~ N(mean, cov) in the plane.

    ``mean`` has shape (..., 2), ``cov`` (..., 2, 2) (symmetric positive semi-definite),
    ``radius`` is a scalar or broadcastable to the leading shape (...).  The result has
    the broadcast leading shape.  Raises ``ValueError`` for non-finite input, a negative
    radius or a covariance that is not symmetric PSD.
    """
    mean = np.asarray(mean, dtype=float)
    cov = np.asarray(cov, dtype=float)
    radius = np.asarray(radius, dtype=float)
    if mean.ndim < 1 or mean.shape[-1] != 2:
        raise ValueError(f'mean must have shape (..., 2), got {mean.shape}')
    if cov.ndim < 2 or cov.shape[-2:] != (2, 2):
        raise ValueError(f'cov must have shape (..., 2, 2), got {cov.shape}')
    shape = np.broadcast_shapes(mean.shape[:-1], cov.shape[:-2], radius.shape)
    mean = np.broadcast_to(mean, shape + (2,)).reshape(-1, 2)
    cov = np.broadcast_to(cov, shape + (2, 2)).reshape(-1, 4)
    radius = np.broadcast_to(radius, shape).reshape(-1)
    return disc_probability_of_planes(mean.T, cov.T, radius).reshape(shape)


def disc_probability_of_planes(mean: np.ndarray, cov: np.ndarray,
                               radius: float | np.ndarray) -> np.ndarray:
    """
    Return :func:`disc_probability` of m cases given as planes of entries, shape (m,).

    ``mean`` (2, m) holds x, y and ``cov`` (4, m) xx, xy, yx, yy; ``radius`` is a scalar
    or has shape (m,).  The same checks and errors as :func:`disc_probability`.
    """
    radius = np.asarray(radius, dtype=float)     # a scalar stays one: no broadcast operand
    if radius.ndim:
        radius = np.broadcast_to(radius, mean.shape[1:])
    if not (np.isfinite(mean).all() and np.isfinite(cov).all()
            and np.isfinite(radius).all()):
        raise ValueError('disc_probability: mean, cov and radius must be finite')
    if (radius < 0).any():
        raise ValueError('disc_probability: radius must be >= 0')
    return _disc_probability_flat(mean, cov, radius)


def _check_cov(cov):
    """
    Raise ValueError unless every covariance (planes xx, xy, yx, yy) is symmetric PSD.

    Return the entries divided by ``big`` = the larger variance (1 where both are 0), and
    ``big``, so that nothing overflows.
    """
    c00, c01, c10, c11 = cov
    asym = c01 - c10
    np.abs(asym, out=asym)
    scale = np.maximum(np.abs(c00), np.abs(c11))
    scale *= _SYM_TOL
    if (asym > scale).any():
        raise ValueError('disc_probability: cov must be symmetric')
    if (c00 < 0).any() or (c11 < 0).any():
        raise ValueError('disc_probability: cov is not positive semi-definite '
                         '(negative variance)')
    big = np.maximum(c00, c11)
    positive = big > 0
    if not positive.all():
        big = np.where(positive, big, 1.0)
    a = c00 / big
    c = c11 / big
    b = c01 / big
    b += c10 / big
    b *= 0.5                                     # 0.5 (c01 / big + c10 / big)
    # det = lam1 lam2 >= -tol lam1**2 (with lam1 <= 2 big); the rounding error of det is
    # far below the tolerance.
    det = a * c
    det -= b * b
    if (det < -2.0 * _PSD_TOL).any():
        raise ValueError('disc_probability: cov is not positive semi-definite '
                         '(negative eigenvalue)')
    return a, b, c, big


def _trivial(mean, radius, a, b, c, big):
    """
    Return the masks of the cases with P = 0 and with P = 1 to 1e-17 (step 1).

    In the caller's units (mean as planes x, y), from the scaled covariance entries of
    ``_check_cov``.
    """
    mx, my = mean
    dist = np.hypot(mx, my)
    sbig = np.sqrt(big)
    half_diff = a - c
    half_diff *= 0.5                             # |a|, |b|, |c| <= 1: no overflow
    s1 = half_diff * half_diff
    s1 += b * b
    np.sqrt(s1, out=s1)
    s1 += 0.5 * (a + c)
    np.sqrt(s1, out=s1)
    s1 *= sbig
    away = dist > 0
    if away.all():
        ux = mx / dist
        uy = my / dist
    else:
        with np.errstate(divide='ignore', invalid='ignore'):
            ux = np.where(away, mx / dist, 1.0)
            uy = np.where(away, my / dist, 0.0)
    su = ux * ux
    su *= a
    su += 2.0 * ux * uy * b
    uy *= uy
    uy *= c
    su += uy
    np.maximum(su, 0.0, out=su)
    np.sqrt(su, out=su)
    su *= sbig
    su *= _PRUNE
    zero = dist - radius > su                    # includes zero covariance outside
    zero |= radius <= 0
    zero |= radius < _HUGE_SIGMA * s1            # P <= 2 r / (sqrt(2 pi) s1) < 1e-17
    one = radius - dist > _PRUNE * s1            # includes zero covariance inside
    one &= ~zero
    degenerate = s1 == 0                         # zero covariance on the circle: 0
    if degenerate.any():
        zero |= degenerate & ~one
    return zero, one


def _disc_probability_flat(mean, cov, radius):
    zero, one = _trivial(mean, radius, *_check_cov(cov))
    out = one.astype(float)
    rest = zero | one
    np.logical_not(rest, out=rest)
    idx = np.flatnonzero(rest)
    if idx.size == 0:
        return out
    geo = principal_axes_of_planes(take_columns(mean, idx), take_columns(cov, idx),
                                   np.take(radius, idx) if radius.ndim
                                   else np.full(idx.size, radius))
    line = geo.line
    if line.any():
        out[idx[line]] = _line_probability(geo.take(line))
        idx, geo = idx[~line], geo.take(~line)
    if idx.size:
        _quadrature(geo, out, idx)
    return out


def _line_probability(geo: Geometry) -> np.ndarray:
    """Rank-1 covariance: the 1-D Gaussian on the line y = m2 through the disc (step 3)."""
    chord = geo.d_top > 0
    h = np.sqrt(np.maximum(geo.d_top, 0.0) * (geo.r + geo.m2))
    hpm = h + geo.m1
    with np.errstate(divide='ignore', invalid='ignore'):
        a = np.where(hpm > 0, geo.d0 / hpm, 0.0) / geo.s1   # (h - m1)/s1, no cancellation
    b = -hpm / geo.s1
    p = np.where(a > 0, 1.0 - ndtr(-a) - ndtr(b), ndtr(a) - ndtr(b))
    return np.where(chord, np.clip(p, 0.0, 1.0), 0.0)


def _quadrature(geo: Geometry, out: np.ndarray, idx: np.ndarray) -> None:
    """Set ``out[idx]``: Gauss-Hermite where a bound proves it (step 4a), panels elsewhere (4b)."""
    rule = choose_rules(geo)
    # Each rule's cases contiguous, those that keep the reflected term last: views.  (The
    # panels' cases may have no chord at the node 0: NaN there, and False.)
    with np.errstate(invalid='ignore'):
        reflected = reflected_term_needed(geo, _LAST_NODE[rule])
    reflected &= rule >= 0
    key = 2 * rule
    key += reflected
    order = np.argsort(key, kind='stable')
    ranked, reflected = geo.take(order).with_derived_rows(), reflected[order]
    ends = np.searchsorted(rule[order], _RULE_BOUNDS)
    total = np.empty(len(geo))
    for k, (lo, hi) in enumerate(zip(ends[:-1].tolist(), ends[1:].tolist()), start=-1):
        if hi > lo:
            part = ranked.take(slice(lo, hi))
            total[lo:hi] = (panel_integral(part) if k < 0
                            else hermite_integral(part, RULES[k], reflected[lo:hi]))
    out[idx[order]] = finish(ranked, total)
