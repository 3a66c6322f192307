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
    b.  Where no rule is proven and the covariance is exactly isotropic (c01 = c10 = 0,
        c00 = c11: the paper's Brownian CA beside an isotropic drone), the closed form
        P = 1 - Q_1(|m|/s, r/s) as a difference of two Poisson counts (``isotropic``), for
        |m|**2 + r**2 <= 1200 s**2.
    c.  Gauss-Legendre panels in y = r sin(theta) elsewhere (``disc_panels``): the
        substitution makes the integrand entire in theta; panels are broken where the
        outer and the inner normal arguments cross -8, 0, 8 and repeated until each part
        is within the reach of its 12-, 16- or 24-point rule.

Error bound
-----------
Pruning: below 1e-17 (the bounds in 1.).  Rank 1: the line formula is also used when s2 <=
1e-24 s1 min(s1/r, 1), where F is Lipschitz in h (0.8/s1) and h Hoelder-1/2 in y (``|dh|
<= sqrt(2 r |dy|)``), so its error is below ``sqrt(r s2) / s1 <= 1e-12``.  Gauss-Hermite:
the a-priori bound, below 1e-15 where a rule is used.  Isotropic: truncation below 3e-17
relative (proven); measured at most 6.1e-16 absolute against the 30-digit reference, and the
series 2.3e-15 relative where P < 1e-3 (see ``isotropic``).  Panels: the window |z| <= 8 loses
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

Implementation
--------------
Each case goes through the steps on its own, in numba kernels (``disc_case``; the
quadratures in ``disc_hermite`` and ``disc_panels``); the functions on arrays loop over the
cases in one kernel call.

Input
-----
Non-finite input, a negative radius, a covariance that is not symmetric (mismatch above
1e-9 of the diagonal) or not positive semi-definite (a negative variance or an
eigenvalue below -1e-10 times the largest) raise ``ValueError``; rounding-level negative
eigenvalues are taken as 0.  The disc is open: a point mass on the circle gives P = 0,
radius 0 gives P = 0.
"""

from __future__ import annotations

import math

import numpy as np

from .disc_geometry import (D0, D_TOP, finish_case, frame, is_line, M1, M2, ndtr, R, S1,
                            S2, set_case)
from .hermite import choose_rule, hermite_case
from .isotropic import isotropic_probability
from .panels import panel_case
from ..jit import kernel

__all__ = ['check_case', 'disc_case', 'disc_probability', 'disc_probability_of_planes',
           'panel_probabilities', 'raise_for']

_PRUNE = 9.0          # sigmas beyond which 0 or 1 is returned (error < 1e-17)
_HUGE_SIGMA = 1e-17   # r / s1 below which 0 is returned (P <= 0.8 r / s1)
_SYM_TOL = 1e-9
_PSD_TOL = 1e-10
# What check_case returns for each refusal, in the order the checks are made.
_ERRORS = {1: 'disc_probability: mean, cov and radius must be finite',
           2: 'disc_probability: radius must be >= 0',
           3: 'disc_probability: cov must be symmetric',
           4: 'disc_probability: cov is not positive semi-definite (negative variance)',
           5: 'disc_probability: cov is not positive semi-definite (negative eigenvalue)'}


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
    mean = np.ascontiguousarray(mean, dtype=float)
    radius = np.ascontiguousarray(np.broadcast_to(np.asarray(radius, dtype=float),
                                                  mean.shape[1:]))
    out, rows, pending, error = _probabilities(mean, np.ascontiguousarray(cov, dtype=float),
                                               radius)
    raise_for(error)
    if pending.size:
        out[pending] = panel_probabilities(rows, pending)
    return out


def raise_for(error: int) -> None:
    """Raise the ValueError of a code of ``check_case`` (0: none)."""
    if error:
        raise ValueError(_ERRORS[error])


def panel_probabilities(rows: np.ndarray, pending: np.ndarray) -> np.ndarray:
    """
    Return P_H of the cases ``pending`` (columns of the frames ``rows``) by the panels.

    The cases ``disc_case`` leaves to the panels: a kernel of its own, compiled only when a
    run needs it (the realistic encounters seldom do).
    """
    return _panel_probabilities(rows, pending)


@kernel
def _panel_probabilities(rows, pending):
    out = np.empty(pending.size)
    for k in range(pending.size):
        out[k] = finish_case(rows, pending[k], panel_case(rows, pending[k]))
    return out


@kernel
def _probabilities(mean, cov, radius):
    """
    Return P_H of every case, the frames, the cases left to the panels and the first refusal.

    The refusal is that of ``check_case`` (0 if none; then nothing else is computed).
    """
    m = radius.size
    out = np.zeros(m)
    rows = np.empty((8, m))
    pending = np.empty(m, np.intp)
    error = 0
    for i in range(m):
        code = check_case(mean[0, i], mean[1, i], cov[0, i], cov[1, i], cov[2, i],
                          cov[3, i], radius[i])
        if code and (not error or code < error):
            error = code
    count = 0
    if not error:
        for i in range(m):
            out[i] = disc_case(mean[0, i], mean[1, i], cov[0, i], cov[1, i], cov[2, i],
                               cov[3, i], radius[i], rows, i)
            if out[i] < 0.0:
                pending[count] = i
                count += 1
    return out, rows, pending[:count], error


@kernel
def _scaled_covariance(c00, c01, c10, c11):
    """
    Return the entries a, b, c divided by ``big`` = the larger variance (1 where both are 0).

    And ``big``, so that nothing overflows.
    """
    big = max(c00, c11)
    if not big > 0.0:
        big = 1.0
    return c00 / big, (c01 / big + c10 / big) * 0.5, c11 / big, big


@kernel
def check_case(mx, my, c00, c01, c10, c11, radius):
    """
    Return the first check a case fails, 0 if none (see ``raise_for``).

    Checks: finite; radius >= 0; the covariance symmetric, with no negative variance and
    det = lam1 lam2 >= -tol lam1**2 (lam1 <= 2 big; the rounding error of det is far below
    the tolerance).
    """
    for value in (mx, my, c00, c01, c10, c11, radius):
        if not math.isfinite(value):
            return 1
    if radius < 0.0:
        return 2
    if abs(c01 - c10) > max(abs(c00), abs(c11)) * _SYM_TOL:
        return 3
    if c00 < 0.0 or c11 < 0.0:
        return 4
    a, b, c, _ = _scaled_covariance(c00, c01, c10, c11)
    if a * c - b * b < -2.0 * _PSD_TOL:
        return 5
    return 0


@kernel
def _trivial(mx, my, radius, a, b, c, big):
    """
    Return 0 or 1 where P is that to 1e-17 (step 1), else -1.

    In the caller's units, from the scaled covariance entries of ``_scaled_covariance``.
    """
    dist = math.hypot(mx, my)
    sbig = math.sqrt(big)
    half_diff = (a - c) * 0.5                    # |a|, |b|, |c| <= 1: no overflow
    s1 = math.sqrt(math.sqrt(half_diff * half_diff + b * b) + 0.5 * (a + c)) * sbig
    ux, uy = (mx / dist, my / dist) if dist > 0.0 else (1.0, 0.0)
    su = ux * ux * a + 2.0 * ux * uy * b + uy * uy * c
    su = math.sqrt(max(su, 0.0)) * sbig * _PRUNE
    if dist - radius > su or radius <= 0.0 or radius < _HUGE_SIGMA * s1:
        return 0.0                               # (P <= 2 r / (sqrt(2 pi) s1) < 1e-17)
    if radius - dist > _PRUNE * s1:              # includes zero covariance inside
        return 1.0
    return 0.0 if s1 == 0.0 else -1.0            # zero covariance on the circle: 0


@kernel
def trivial_probability(mx, my, c00, c01, c10, c11, radius):
    """Return P_H where it is 0 or 1 to 1e-17 without a quadrature (step 1), else -1."""
    a, b, c, big = _scaled_covariance(c00, c01, c10, c11)
    return _trivial(mx, my, radius, a, b, c, big)


@kernel
def disc_case(mx, my, c00, c01, c10, c11, radius, rows, i):
    """
    Return P_H of one case that passes ``check_case``, or -1 where the panels are needed.

    Steps 1 to 4b of the module docstring; the case's frame goes into column ``i`` of
    ``rows`` (8, m) when it has one, for ``panel_probabilities`` where -1 is returned.
    """
    p = trivial_probability(mx, my, c00, c01, c10, c11, radius)
    if p >= 0.0:
        return p
    set_case(rows, i, frame(mx, my, c00, c01, c10, c11, radius))
    if is_line(rows[R, i], rows[S1, i], rows[S2, i]):
        return _line_probability(rows, i)
    rule = choose_rule(rows, i)
    if rule < 0:
        return _isotropic_case(mx, my, c00, c01, c10, c11, radius)
    return finish_case(rows, i, hermite_case(rows, i, rule))


@kernel
def _isotropic_case(mx, my, c00, c01, c10, c11, radius):
    """Return P_H of an exactly isotropic covariance in closed form (step 4b), else -1."""
    if c01 == 0.0 and c10 == 0.0 and c00 == c11:
        return isotropic_probability(mx, my, c00, radius)
    return -1.0


@kernel
def _line_probability(rows, i):
    """Rank-1 covariance: the 1-D Gaussian on the line y = m2 through the disc (step 3)."""
    d_top = rows[D_TOP, i]
    if not d_top > 0.0:
        return 0.0
    s1 = rows[S1, i]
    hpm = math.sqrt(d_top * (rows[R, i] + rows[M2, i])) + rows[M1, i]
    a = (rows[D0, i] / hpm if hpm > 0.0 else 0.0) / s1    # (h - m1)/s1, no cancellation
    b = -hpm / s1
    p = (1.0 - ndtr(-a)) - ndtr(b) if a > 0.0 else ndtr(a) - ndtr(b)
    return min(max(p, 0.0), 1.0)
