"""
Horizontal collision probability P_H: the mass of a 2-D Gaussian in a disc.

``disc_probability(mean, cov, r)`` is P(|X| < r) for X ~ N(mean, cov) in the plane (the
"2D Pc" of conjunction assessment, cf. NASA CARA's Pc2D_Foster).  It is exact to about
1e-14 absolute (bound below; the tests ask for 1e-10 against a 30-digit reference) over
the whole range of geometry: sigma/r from 1e-6 to 1e6, aspect ratios up to 1e6 and beyond,
singular covariances, means far away or on the edge of the disc.  Everything is
vectorised over the cases.

Method
------
1.  Principal axes.  The covariance is diagonalised in closed form: the small eigenvalue
    comes from the determinant (error-free products), and the mean's coordinate along the
    minor axis, ``m2``, ``r - m2`` and ``r**2 - |mean|**2`` are computed in double-double
    arithmetic, since for a thin ellipse near the edge the answer depends on ``r - m2`` at
    the scale of the minor sigma.  By symmetry ``m1, m2 >= 0``; ``s1 >= s2`` are the
    major and minor sigmas.  (An exactly round covariance takes the mean along x.)
2.  Trivial cases.  With u the direction of the mean and ``su**2 = u' C u``:
    ``P <= Phi((r - |m|) / su)``, ``1 - P <= exp(-(r - |m|)**2 / (2 s1**2))`` and
    ``P <= 0.8 r / s1``; beyond 9 sigma (or r < 1e-17 s1) these bounds are below 1e-17
    and 0 or 1 is returned.  A zero covariance gives the indicator of the open disc.  A
    rank-1 covariance is the 1-D Gaussian on the line ``y = m2``, in closed form through
    the chord: ``Phi((h - m1)/s1) - Phi((-h - m1)/s1)``, ``h = sqrt(r**2 - m2**2)``.
3.  Quadrature.  With y = r sin(theta) along the minor axis,

        P = integral over theta in [-pi/2, pi/2] of
            F(r cos theta) phi((r sin theta - m2) / s2) / s2 r cos theta,
        F(h) = Phi((h - m1) / s1) - Phi((-h - m1) / s1),

    the inner (major-axis) integral in closed form.  The substitution removes the
    square-root singularity of the chord at y = +-r: the integrand is entire in theta.
    The range is cut to the window |z| <= 8 of the outer density, z = (y - m2)/s2, and
    broken at z = 0, at theta = 0 and where the inner argument ``a = (h - m1)/s1`` (or
    the reflected ``(h + m1)/s1``) is -8, 0 or 8: on each panel z and a are then
    monotone. Outside the inner zone (|a| < 8 or b = -(h + m1)/s1 > -8) F is within
    1.3e-15 of 0 or 1: such a panel is left out, or F is taken as 1 there. Each other
    panel gets the cheapest of the 12-, 16- and 24-point Gauss-Legendre rules, repeated
    on as many equal parts as it needs for z and a to span together at most 3, 5 or 9
    units per part (the hypotenuse of their spans at the largest slope on the panel: the
    theta-maps bend near the edges and near theta = 0) and the logs of the two factors to
    vary by at most 16, 28 or 48 (for integrals that live in the tails of both, e.g. P ~
    1e-6 from a mean outside the disc); a panel whose integral is bounded below 1e-18 is
    left out. The panels of all cases are integrated in one flat batch per rule. Theta is
    carried as an offset from an anchor (the mean's own ``y = m2``, or the edge y = r
    when m2 >= r), so that ``y - m2`` and the half chord have no cancellation even at
    s2/r = 1e-12, and ``h - m1`` is formed as ``(h**2 - m1**2)/(h + m1)`` where that is
    more accurate.
3a. Gauss-Hermite.  In z = (y - m2)/s2 the integral is E[G(Z)], Z ~ N(0, 1), G(z) =
    F(h(m2 + s2 z)) with h = sqrt((r - y)(r + y)): the outer density is the weight, the
    Jacobian cancels and no sine or exponential is needed at the nodes.  G is analytic
    in |z| < rho while the disc y = m2 + s2 z keeps off the branch points y = +-r
    (rho s2 < r - m2).  From a Cauchy bound M of |G| on that disc (the complex inner
    arguments are bounded through |h'| = |y/h|) the Taylor remainder of degree 2n gives
    an a-priori bound of the error of the n-point rule (``_hermite_choice``).  Where
    the bound is below 1e-15 for n = 16, 20, 24 or 32 (typically r - m2 >= 14 s2: the
    outer window is far from the edge and the chord smooth across it) the fewest such
    nodes are used on the whole line; otherwise the panels above.
4.  Complement.  When the mean is inside the disc the integrand is
    ``1 - F = Phi((m1 - h)/s1) + Phi((-h - m1)/s1)`` and the result is
    ``1 - P(|y| > r) - integral``: the small quantity 1 - P is computed directly, as the
    small P is when the mean is outside.

Error bound
-----------
Pruning: below 1e-17 (the bounds in 2.). Rank 1: the line formula is also used when s2 <=
1e-24 s1 min(s1/r, 1), where F is Lipschitz in h (0.8/s1) and h Hoelder-1/2 in y (``|dh|
<= sqrt(2 r |dy|)``), so its error is below ``sqrt(r s2) / s1 <= 1e-12``. Window: the
density mass outside |z| <= 8, 2 Phi(-8) = 1.2e-15. Left-out panels: 1e-18 each; outside
the inner zone, 2.6e-15 in all (the density has mass 1). The reflected term, left out on
panels where b < -8.5 throughout: Phi(-8.5) = 1e-17. Gauss-Legendre: the rules integrate
a Gaussian over 3, 5, 9 units to 7e-16, 1e-15, 1e-15 of its scale, and the panel criteria
keep the products met here near that (measured against mpmath: 5e-14 worst over 2900
adversarial cases, 2e-15 over the set of the tests). Gauss-Hermite: the a-priori bound,
below 1e-15 (1.3e-15 measured against mpmath on cases near its threshold; 1.8e-15 from
the panels over 117000 random accepted cases). Rounding: about 1e-16 per panel,
plus the conditioning of the problem itself: the normal arguments carry errors of eps r /
s1 (at most 2e-14, with the quotient form of ``h - m1`` below s1 = 0.01 r). The tests
check 1e-10 absolute against an independent 30-digit mpmath reference.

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
from scipy.special import erfc, ndtr

from . import double_double as dd

__all__ = ['disc_probability']

_SQRT_2PI = np.sqrt(2.0 * np.pi)
_SQRT1_2 = np.sqrt(0.5)
_PRUNE = 9.0          # sigmas beyond which 0 or 1 is returned (error < 1e-17)
_HUGE_SIGMA = 1e-17   # r / s1 below which 0 is returned (P <= 0.8 r / s1)
_WINDOW = 8.0         # half width of the outer window and of the inner transition zone
# Gauss-Legendre rules: nodes, largest span of z and a together and largest variation of
# the logs per panel part (worst errors for a Gaussian over that span: 7e-16, 1e-15, 1e-15
# of its scale; the variation limits are a safety net for products of two tails).
_RULE_N = np.array([12, 16, 24])
_RULE_SPAN = np.array([3.0, 5.0, 9.0])
_RULE_LOGVAR = np.array([16.0, 28.0, 48.0])
_RULES = [np.polynomial.legendre.leggauss(n) for n in _RULE_N]
_Z_BREAKS = np.array([-_WINDOW, 0.0, _WINDOW])   # breakpoints in z (outer density)
_A_BREAKS = np.array([-_WINDOW, 0.0, _WINDOW])   # and in a (inner normal argument)
_MAX_SPLIT = 64       # at most this many parts per panel (never reached in the tests)
_LOG_SKIP = np.log(1e-18)  # panels whose integral is bounded below 1e-18 are left out
_QUOT_SIGMA = 1e-2    # below s1 = 0.01 r, h - m1 is also formed as a quotient
_B_CUT = 8.5          # Phi(-8.5) = 1e-17: the reflected inner term is dropped beyond
_BLOCK_NODES = 12288  # nodes per block of the node evaluation
# Gauss-Hermite (step 3a): rules for the weight phi (weights sum to 1), the tolerance
# of the a-priori bound, the fractions of the distance r - m2 (in units of s2) tried as
# the analyticity radius rho, and the radius t = q rho of the
# part of the line where the Taylor remainder is used.
_GH_N = [16, 20, 24, 32]
_GH_RULES = []
for _n in _GH_N:
    _x, _w = np.polynomial.hermite_e.hermegauss(_n)
    _GH_RULES.append((_x, _w / np.sum(_w)))
_GH_LOG_DF = [float(np.sum(np.log(np.arange(2 * _n - 1, 0, -2.0)))) for _n in _GH_N]
_GH_LOG_DF2 = [float(np.sum(np.log(np.arange(4 * _n - 3, 0, -2.0)))) for _n in _GH_N]
# t: the nodes lie in |x| <= t (t >= X_n) and 2 Phi(-t) < 1.6e-23 (t >= 10).
_GH_T = [max(float(_x[-1]), 10.0) for _x, _ in _GH_RULES]
_GH_TOL = 1e-15
_GH_QMAX = 0.98
# Constant parts of the terms of the bound (each below tol / 4; the second, 2 Phi(-t),
# is by the choice of t), with L = log(2 Phi(-t)) <= log(sqrt(2/pi) exp(-t**2/2) / t):
# log M - 2n log rho <= log(tol/4) - log 2 - log((2n-1)!!) + log(1 - q_max),
# log M <= log(tol/4) - log(2n) - L, and
# log M - (2n-1) log rho <= log(tol/4) - log(2n) - (log((4n-3)!!) + L)/2.
_GH_LTAIL = [-0.5 * _t * _t + np.log(np.sqrt(2.0 / np.pi) / _t) for _t in _GH_T]
_GH_C1 = [np.log(_GH_TOL / 4.0) - np.log(2.0) - _ldf + np.log1p(-_GH_QMAX)
          for _ldf in _GH_LOG_DF]
_GH_C3 = [np.log(_GH_TOL / 4.0) - np.log(2.0 * _n) - _lt for _n, _lt in zip(_GH_N, _GH_LTAIL)]
_GH_C2 = [np.log(_GH_TOL / 4.0) - np.log(2.0 * _n) - 0.5 * (_ldf2 + _lt)
          for _n, _lt, _ldf2 in zip(_GH_N, _GH_LTAIL, _GH_LOG_DF2)]
_GH_RHO_FRAC = (0.6, 0.75, 0.85, 0.92)
_SYM_TOL = 1e-9
_PSD_TOL = 1e-10


# --------------------------------------------------------------------------- public API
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
    cov = np.broadcast_to(cov, shape + (2, 2)).reshape(-1, 2, 2)
    radius = np.broadcast_to(radius, shape).reshape(-1)
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))
            and np.all(np.isfinite(radius))):
        raise ValueError('disc_probability: mean, cov and radius must be finite')
    if np.any(radius < 0):
        raise ValueError('disc_probability: radius must be >= 0')
    return _disc_probability_flat(mean, cov, radius).reshape(shape)


# ------------------------------------------------------------------------ implementation
def _pow2_scale(x):
    """Return a power of two within a factor 2 of ``x`` (1 where x == 0): exact rescaling."""
    _, e = np.frexp(x)
    return np.where(x > 0, np.ldexp(0.5, e), 1.0)


def _check_cov(cov):
    """
    Raise ValueError unless every covariance is symmetric PSD (to rounding).

    Return the entries divided by ``big`` = the larger variance (1 where both are 0), and
    ``big``, so that nothing overflows.
    """
    c00 = cov[:, 0, 0]
    c11 = cov[:, 1, 1]
    if np.any(np.abs(cov[:, 0, 1] - cov[:, 1, 0])
              > _SYM_TOL * np.maximum(np.abs(c00), np.abs(c11))):
        raise ValueError('disc_probability: cov must be symmetric')
    if np.any(c00 < 0) or np.any(c11 < 0):
        raise ValueError('disc_probability: cov is not positive semi-definite '
                         '(negative variance)')
    big = np.maximum(c00, c11)
    big = np.where(big > 0, big, 1.0)
    a = c00 / big
    c = c11 / big
    b = 0.5 * (cov[:, 0, 1] / big + cov[:, 1, 0] / big)
    # det = lam1 lam2 >= -tol lam1**2 (with lam1 <= 2 big); the rounding error of det is
    # far below the tolerance.
    if np.any(a * c - b * b < -2.0 * _PSD_TOL):
        raise ValueError('disc_probability: cov is not positive semi-definite '
                         '(negative eigenvalue)')
    return a, b, c, big


def _principal(mean, cov, radius):
    """Reduce each case to principal axes; see the module docstring, step 1."""
    rs = _pow2_scale(radius)                     # exact scaling to r in [0.5, 1)
    r = radius / rs
    mx = mean[:, 0] / rs
    my = mean[:, 1] / rs
    c00 = cov[:, 0, 0]
    c11 = cov[:, 1, 1]
    c01 = 0.5 * cov[:, 0, 1] + 0.5 * cov[:, 1, 0]
    cs = _pow2_scale(np.maximum(c00, c11))       # exact scaling of the covariance
    a, b, c = c00 / cs, c01 / cs, c11 / cs
    lam1 = 0.5 * (a + c) + np.hypot(0.5 * (a - c), b)
    p1, e1 = dd.two_prod(a, c)
    p2, e2 = dd.two_prod(b, b)
    det = (p1 - p2) + (e1 - e2)
    with np.errstate(divide='ignore', invalid='ignore'):
        lam2 = np.where(lam1 > 0, det / lam1, 0.0)
    lam2 = np.clip(lam2, 0.0, lam1)              # rounding-level negative values: 0
    scale = np.sqrt(cs) / rs
    s1 = np.sqrt(lam1) * scale
    s2 = np.sqrt(lam2) * scale

    # Minor-axis eigenvector v (unnormalised, exact in double-double):
    # (b, lam2 - a) if a >= c else (lam2 - c, b).
    first = a >= c
    dh, dl = dd.two_sum(lam2, -np.where(first, a, c))
    v0 = (np.where(first, b, dh), np.where(first, 0.0, dl))
    v1 = (np.where(first, dh, b), np.where(first, dl, 0.0))
    nh, nl = dd.add(dd.mul_double(v0, mx), dd.mul_double(v1, my))
    vh, vl = dd.sqrt(dd.add(dd.square(v0), dd.square(v1)))
    round_ = vh == 0.0                           # isotropic: any frame, mean along x
    safe_vh = np.where(round_, 1.0, vh)
    m2h, m2l = dd.div((np.abs(nh), np.where(nh < 0, -nl, nl)), (safe_vh, vl))
    m2h = np.where(round_, 0.0, m2h)
    m2l = np.where(round_, 0.0, m2l)
    dist = np.hypot(mx, my)
    m1 = np.where(round_, dist, np.abs(mx * v1[0] - my * v0[0]) / safe_vh)
    # r - m2 and r**2 - |m|**2 without cancellation.
    d_top = dd.add((r, 0.0), (-m2h, -m2l))[0]
    x2 = dd.two_square(mx)
    y2 = dd.two_square(my)
    d0 = dd.add(dd.add(dd.two_square(r), (-x2[0], -x2[1])), (-y2[0], -y2[1]))[0]
    return {'r': r, 'm1': m1, 'm2': m2h, 'd_top': d_top, 'd0': d0, 's1': s1, 's2': s2,
            'dist': dist}


def _disc_probability_flat(mean, cov, radius):
    a, b, c, big = _check_cov(cov)
    out = np.zeros(radius.shape[0])
    # Pruning (module docstring, step 2), in the caller's units.
    dist = np.hypot(mean[:, 0], mean[:, 1])
    sbig = np.sqrt(big)
    s1 = sbig * np.sqrt(0.5 * (a + c) + np.hypot(0.5 * (a - c), b))
    with np.errstate(divide='ignore', invalid='ignore'):
        ux = np.where(dist > 0, mean[:, 0] / dist, 1.0)
        uy = np.where(dist > 0, mean[:, 1] / dist, 0.0)
    su = sbig * np.sqrt(np.maximum(ux * ux * a + 2.0 * ux * uy * b + uy * uy * c, 0.0))
    far = ((dist - radius > _PRUNE * su)          # includes zero covariance outside
           | (radius <= 0)
           | (radius < _HUGE_SIGMA * s1))          # P <= 2 r / (sqrt(2 pi) s1) < 1e-17
    inside = ~far & (radius - dist > _PRUNE * s1)  # includes zero covariance inside
    out[inside] = 1.0
    idx = np.flatnonzero(~(far | inside) & (s1 > 0))   # zero covariance on the circle: 0
    if idx.size == 0:
        return out
    g = _principal(mean[idx], cov[idx], radius[idx])
    r, s1, s2 = g['r'], g['s1'], g['s2']
    # Rank 1 (or so thin that the line formula is exact to 1e-12).
    line = s2 <= 1e-24 * s1 * np.minimum(s1 / r, 1.0)
    if np.any(line):
        out[idx[line]] = _line_probability({k: v[line] for k, v in g.items()})
    quad = ~line
    if np.any(quad):
        out[idx[quad]] = _quadrature({k: v[quad] for k, v in g.items()})
    return out


def _line_probability(g):
    """Rank-1 covariance: the 1-D Gaussian on the line y = m2 through the disc."""
    r, m1, m2, d_top, d0, s1 = g['r'], g['m1'], g['m2'], g['d_top'], g['d0'], g['s1']
    chord = d_top > 0
    h = np.sqrt(np.maximum(d_top, 0.0) * (r + m2))
    with np.errstate(divide='ignore', invalid='ignore'):
        a = np.where(h + m1 > 0, d0 / (h + m1), 0.0) / s1   # (h - m1)/s1, no cancellation
    b = -(h + m1) / s1
    p = np.where(a > 0, 1.0 - ndtr(-a) - ndtr(b), ndtr(a) - ndtr(b))
    return np.where(chord, np.clip(p, 0.0, 1.0), 0.0)


def _delta_at(tau, ya, ha, up, r):
    """
    Offset from the anchor of the theta where y = ya + tau (stable; clipped to the disc).

    ``up`` is r - ya (accurate).
    """
    tau = np.clip(tau, -r - ya, up)
    top = up - tau                               # r - y
    bot = (r + ya) + tau                         # r + y
    ht = np.sqrt(np.maximum(top * bot, 0.0))
    yt = ya + tau
    den = ha + ht
    with np.errstate(divide='ignore', invalid='ignore'):
        frac = np.where(den > 0, ya * (yt + ya) / den, 0.0)
    sin_d = tau * (ha + frac)
    cos_d = ht * ha + yt * ya
    return np.arctan2(sin_d, cos_d)


def _quadrature(g):
    """Gauss-Hermite where it is provably accurate (step 3a), panels elsewhere (3, 4)."""
    use_gh, n_gh = _hermite_choice(g)
    out = np.empty(g['r'].shape[0])
    for n in np.unique(n_gh[use_gh]):
        sel = use_gh & (n_gh == n)
        out[sel] = _gauss_hermite({k: v[sel] for k, v in g.items()}, int(n))
    if not np.all(use_gh):
        out[~use_gh] = _panels({k: v[~use_gh] for k, v in g.items()})
    return out


def _hermite_choice(g):
    """
    Decide per case whether an n-point Gauss-Hermite rule in z is accurate (step 3a).

    In z = (y - m2)/s2 the integral is E[G(Z)], Z ~ N(0, 1), G(z) = F(h(m2 + s2 z)) (or
    1 - F), with h = sqrt((r - y)(r + y)).  G is analytic in the disc |z| < rho as long
    as the disc y = m2 + s2 z, |z| < rho, keeps off the branch points y = +-r, i.e.
    delta = rho s2 < r - m2 (m2 >= 0).  There (Cauchy, Taylor) with |G| <= M:

        G = p + R,  p of degree 2n - 1,  |R(z)| <= M (|z|/rho)**(2n) / (1 - |z|/rho).

    The rule integrates p exactly; its nodes lie in |x| <= X_n <= q rho and
    sum_i w_i x_i**(2n) <= E Z**(2n) = (2n - 1)!!, so with t = q rho the error is at most

        2 M (2n - 1)!! / ((1 - q) rho**(2n))               (R at the nodes and on |z| < t)
        + 2 Phi(-t)                                          (G on the chord, |G| <= 1)
        + 2n M 2 Phi(-t)                                     (p beyond t: |p| <= 2n M
        + 2n M sqrt((4n - 3)!! 2 Phi(-t)) / rho**(2n - 1)    max(1, |z|/rho)**(2n - 1),
                                                             and Cauchy-Schwarz).

    M: on the y-disc |r -+ y| >= (r -+ m2) - delta, so |h'| = |y/h| <= S = (m2 + delta)
    / hmin, hmin**2 = (r - m2 - delta)(r + m2 - delta), and the inner arguments a, b
    move by at most e = delta S / s1 from their real values a0, b0 at z = 0.  Along the
    segment from 0 to w, |phi| <= exp(Im(w)**2 / 2)/sqrt(2 pi), so |Phi(w)| <= 1/2 + |w|
    exp(Im(w)**2 / 2) / sqrt(2 pi) and M <= 2 + (|a0| + |b0| + 2 e) exp(e**2/2)/sqrt(2 pi)
    (also for 1 - F).  The bound is evaluated at a few rho < (r - m2)/s2 and the fewest
    nodes whose bound is below _GH_TOL are taken; otherwise the panels (step 3) are used.
    Return (use, n).
    """
    r, m1, m2, s1, s2, d_top = g['r'], g['m1'], g['m2'], g['s1'], g['s2'], g['d_top']
    ha = np.sqrt(np.maximum(d_top, 0.0) * (r + m2))
    ab0 = (np.abs(ha - m1) + ha + m1) / s1        # |a0| + |b0|
    n_best = np.full(r.shape, np.iinfo(np.intp).max)
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        for frac in _GH_RHO_FRAC:
            delta = frac * d_top
            rho = delta / s2
            log_rho = np.log(rho)
            hmin2 = (d_top - delta) * (r + m2 - delta)
            e = delta * (m2 + delta) / (np.sqrt(hmin2) * s1)
            log_m = np.log(2.0 + (ab0 + 2.0 * e) * (1.0 / _SQRT_2PI)
                           * np.exp(0.5 * np.minimum(e * e, 1400.0)))
            for n, t, c1, c2, c3 in zip(_GH_N, _GH_T, _GH_C1, _GH_C2, _GH_C3):
                # q = t / rho <= _GH_QMAX (1/(1 - q) <= 50); c1, c2, c3 hold the constant
                # parts of the terms of the bound (see _GH_C1).
                ok = ((rho >= t * (1.0 / _GH_QMAX))
                      & (log_m <= c3)
                      & (log_m - 2 * n * log_rho <= c1)
                      & (log_m - (2 * n - 1) * log_rho <= c2))
                n_best = np.where(ok & (n < n_best), n, n_best)
    use = n_best < np.iinfo(np.intp).max
    return use, np.where(use, n_best, 0)


def _gauss_hermite(g, n):
    """
    E[G(Z)] by the n-point Gauss-Hermite rule in z (step 3a; no sine and no exponential).

    y - m2 = s2 x at the nodes, h = sqrt((r - m2 - t)(r + m2 + t)) from the accurate
    r - m2; h - m1 as in _panel_sums.  The reflected term is dropped when b < -8.5 at
    every node (h is concave in y, so smallest at the outermost node on the side of the
    edge nearer to m2 >= 0): Phi(-8.5) = 1e-17.
    """
    x, w = _GH_RULES[_GH_N.index(n)]
    r, m1, m2, s1, s2 = g['r'], g['m1'], g['m2'], g['s1'], g['s2']
    d_top, d0, dist = g['d_top'], g['d0'], g['dist']
    c_ = np.s_[:, None]
    comp = dist < r
    t = s2[c_] * x[None, :]                      # y - m2
    h = np.sqrt((d_top[c_] - t) * ((r + m2)[c_] + t))
    hpm = h + m1[c_]
    hmm = _h_minus_m1(h, t, m1[c_], m2[c_], d0[c_], s1 < _QUOT_SIGMA * r)
    sign = np.where(comp, -1.0, 1.0)
    # F = Phi(a) - Phi(b) or 1 - F = Phi(-a) + Phi(b), a = (h - m1)/s1, b = -(h + m1)/s1.
    hmm *= (sign * -_SQRT1_2 / s1)[c_]
    val = erfc(hmm, out=hmm)
    refl = (h[:, -1] + m1) / s1 < _B_CUT
    if np.all(refl):
        hpm *= (_SQRT1_2 / s1)[c_]
        val -= sign[c_] * erfc(hpm, out=hpm)
    elif np.any(refl):
        hb = hpm[refl] * (_SQRT1_2 / s1[refl])[c_]
        val[refl] -= sign[refl][c_] * erfc(hb)
    total = 0.5 * (val @ w)
    strip = ndtr(-d_top / s2) + ndtr(-(r + m2) / s2)
    p = np.where(comp, 1.0 - strip - total, total)
    return np.clip(p, 0.0, 1.0)


def _panels(g):
    """Panel Gauss-Legendre in theta; see the module docstring, steps 3 and 4."""
    r, m1, m2, s1, s2 = g['r'], g['m1'], g['m2'], g['s1'], g['s2']
    d_top, d0, dist = g['d_top'], g['d0'], g['dist']
    m = r.shape[0]
    centre = d_top > 0
    comp = dist < r                              # integrate 1 - F, return 1 - Q
    sign = np.where(comp, -1.0, 1.0)
    ha = np.where(centre, np.sqrt(np.maximum(d_top, 0.0) * (r + m2)), 0.0)
    ya = np.where(centre, m2, r)
    ta = np.where(centre, 0.0, d_top)           # y(anchor) - m2
    up = np.where(centre, d_top, 0.0)           # r - y(anchor)
    theta_a = np.where(centre, np.arctan2(m2, ha), 0.5 * np.pi)

    # Breakpoints in delta = theta - theta_a: z and a on their grids, theta = 0.
    c_ = np.s_[:, None]
    zb = _Z_BREAKS[None, :] * s2[c_] - ta[c_]
    dz = _delta_at(zb, ya[c_], ha[c_], up[c_], r[c_])
    lo = dz[:, :1]
    hi = dz[:, -1:]
    hk = np.abs(m1[c_] + _A_BREAKS[None, :] * s1[c_])
    hk = np.where(hk < r[c_], hk, np.nan)       # no crossing: no breakpoint
    th = np.arctan2(np.sqrt((r[c_] - hk) * (r[c_] + hk)), hk)
    br = np.concatenate([dz, th - theta_a[c_], -th - theta_a[c_], -theta_a[c_]], axis=1)
    # Breakpoints outside the window become NaN (no breakpoint), sorted last and trimmed.
    br = np.sort(np.where((br > lo) & (br < hi), br, np.nan), axis=1)
    br = np.concatenate([lo, br[:, :np.max(np.sum(br == br, axis=1))], hi], axis=1)
    br = np.sort(br, axis=1)
    width = np.diff(br, axis=1)
    valid = width > 0

    # Mesh decisions from z and a at the breakpoints (plain double is enough here).  On a
    # panel z is monotone, and a too (theta = 0 is a breakpoint), so the extremes are at
    # the ends.  Upper bounds of the logs of the outer density and of the inner factor:
    # -z**2/2 (0 where z changes sign) and -min(+-a, 0)**2/2 (Phi(-x) <= exp(-x**2/2)/2;
    # 1 - F <= 2 Phi(-a) in complement mode).
    thb = theta_a[c_] + np.where(np.isnan(br), 0.0, br)
    cth = r[c_] * np.cos(thb)                    # h at the breakpoints
    sth = r[c_] * np.sin(thb)                    # y
    zz = (sth - m2[c_]) / s2[c_]
    aa = (cth - m1[c_]) * (sign / s1)[c_]
    bb = (cth + m1[c_]) / s1[c_]                 # -b = (h + m1)/s1
    l_out = -0.5 * zz * zz
    l_in = -0.5 * np.minimum(aa, 0.0) ** 2
    z0, z1 = zz[:, :-1], zz[:, 1:]
    a0, a1 = aa[:, :-1], aa[:, 1:]
    a_lo = np.minimum(a0, a1)
    a_hi = np.maximum(a0, a1)
    b_lo = np.minimum(bb[:, :-1], bb[:, 1:])
    top_out = np.where(z0 * z1 < 0, 0.0, np.maximum(l_out[:, :-1], l_out[:, 1:]))
    top_in = np.maximum(l_in[:, :-1], l_in[:, 1:])
    # A panel whose integral is certainly below _SKIP is left out:
    # integral <= width * r * exp(top) / (sqrt(2 pi) s2), times 2 in complement mode.
    with np.errstate(divide='ignore'):
        log_bound = (top_out + top_in + np.log(width * (r / (_SQRT_2PI * s2))[c_] + 1e-300)
                     + np.log(2.0) * comp[c_])
    valid &= log_bound > _LOG_SKIP
    # Outside the inner zone (|a| < 8 or b > -8; its ends are breakpoints, so a panel
    # outside touches it only by rounding) the inner factor (F, or 1 - F in complement
    # mode) is within 2 Phi(-8) of 0 or of 1 all over a panel: the panel is left out, or
    # its inner factor taken as 1.  As the outer density has mass 1, this costs less than
    # 2.6e-15 in all.
    tol = 1e-6
    in_zone = ((a_lo < _WINDOW - tol) & (a_hi > tol - _WINDOW)) | (b_lo < _WINDOW - tol)
    valid &= in_zone | (a_lo >= _WINDOW - tol)
    # What a panel asks of a rule: the variation of the logs of the two factors (clipped
    # at -45: below that the rest of the panel does not count), and the span of z and a
    # together (a only inside the inner transition zone) at their largest slope over the
    # panel (the theta-maps bend near the edges and near theta = 0).  |theta| <= pi/2:
    # the largest cos and |sin| over a panel are at its ends, or cos = 1 at theta = 0.
    lo_c = np.maximum(l_out, -45.0)
    li_c = np.maximum(l_in, -45.0)
    var = np.abs(lo_c[:, 1:] - lo_c[:, :-1]) + np.abs(li_c[:, 1:] - li_c[:, :-1])
    cos_max = np.where(thb[:, :-1] * thb[:, 1:] < 0, r[c_],
                       np.maximum(cth[:, :-1], cth[:, 1:]))
    sin_max = np.maximum(np.abs(sth[:, :-1]), np.abs(sth[:, 1:]))
    span_z = width * cos_max / s2[c_]
    span_a = np.where(in_zone, width * sin_max / s1[c_], 0.0)
    span = np.hypot(span_z, span_a)
    # Each panel gets the cheapest of the Gauss-Legendre rules (n nodes, span up to H, log
    # variation up to V per part) times the number of equal parts it then needs.
    span = np.nan_to_num(span, nan=0.0)
    var = np.nan_to_num(var, nan=0.0)
    nsub = choice = cost = None
    for k, (n_k, span_k, var_k) in enumerate(zip(_RULE_N, _RULE_SPAN, _RULE_LOGVAR)):
        parts_k = np.clip(np.ceil(np.maximum(span * (1.0 / span_k), var * (1.0 / var_k))),
                          1, _MAX_SPLIT)
        cost_k = parts_k * n_k
        if cost is None:
            nsub, choice, cost = parts_k, np.zeros(parts_k.shape, np.intp), cost_k
        else:
            better = cost_k < cost
            nsub = np.where(better, parts_k, nsub)
            choice[better] = k
            cost = np.minimum(cost, cost_k)
    nsub = nsub.astype(np.intp)

    par = np.stack([ta, ha, ya, m1, m2, d0, sign / s1, -0.5 / (s2 * s2),
                    (centre & (s1 < _QUOT_SIGMA * r)).astype(float)], axis=1)
    # The reflected term Phi(b) <= Phi(-(h + m1)/s1) is needed on a panel only if
    # b > -8.5 at its end nearer the edge (below, Phi(b) < 1e-17).
    # Kind of panel: 0 inner factor 1, 1 inner factor F (or 1 - F) without and 2 with the
    # reflected term.
    kind = np.where(in_zone, np.where(b_lo < _B_CUT, 2, 1), 0)
    total = np.zeros(m)
    for rule, (x, w) in enumerate(_RULES):
        # Panels (flattened over the cases) of this rule and their equal parts.
        pc, pk = np.nonzero(valid & (choice == rule))
        if pc.size == 0:
            continue
        ns = nsub[pc, pk]
        half = 0.5 * width[pc, pk] / ns
        start = br[pc, pk]
        kd = kind[pc, pk]
        if np.any(ns > 1):
            rep = np.repeat(np.arange(pc.size), ns)
            j = np.arange(rep.size) - np.repeat(np.cumsum(ns) - ns, ns)
            pc = pc[rep]
            half = half[rep]
            kd = kd[rep]
            start = start[rep] + 2 * j * half
        order = np.argsort(kd, kind='stable')
        pc, half, kd = pc[order], half[order], kd[order]
        mid = start[order] + half
        # The integrand at the nodes, in blocks of one kind (the temporaries stay in cache).
        per_panel = np.empty(pc.size)
        step = _BLOCK_NODES // x.size
        ends = np.searchsorted(kd, [0, 1, 2, 3])
        for k in range(3):
            for b0 in range(ends[k], ends[k + 1], step):
                blk = slice(b0, min(b0 + step, ends[k + 1]))
                per_panel[blk] = _panel_sums(mid[blk], half[blk], par[pc[blk]], k, x, w)
        total += np.bincount(pc, weights=per_panel, minlength=m)
    total *= 1.0 / (_SQRT_2PI * s2)
    strip = ndtr(-d_top / s2) + ndtr(-(r + m2) / s2)
    p = np.where(comp, 1.0 - strip - total, total)
    return np.clip(p, 0.0, 1.0)


def _h_minus_m1(h, t, m1, m2, d0, rows):
    """
    Return h - m1 at the nodes (rows: cases, columns: nodes), accurately where it cancels.

    h - m1 loses eps * (h + m1) to cancellation; on ``rows`` (s1 small against r) it is
    taken as (h**2 - m1**2) / (h + m1) with h**2 - m1**2 = (r**2 - |m|**2) - t (2 m2 + t)
    (error eps * (|d0| + |t| (2 m2 + |t|))) at the nodes where that is more accurate.
    ``t`` is y - m2 at the nodes; ``m1``, ``m2``, ``d0`` are columns, one row per case.
    """
    hmm = h - m1
    if np.any(rows):
        tr = t[rows]
        hpm = h[rows] + m1[rows]
        tq = tr * (2.0 * m2[rows] + tr)
        d0r = d0[rows]
        with np.errstate(divide='ignore', invalid='ignore'):
            hmm[rows] = np.where(np.abs(d0r) + np.abs(tq) < hpm * hpm, (d0r - tq) / hpm,
                                 hmm[rows])
    return hmm


def _panel_sums(mid, half, par, kind, gl_x, gl_w):
    """
    Gauss-Legendre sums (without the factor 1/(sqrt(2 pi) s2)) over a block of panels.

    ``par`` holds, per panel, the columns ta, ha, ya, m1, m2, d0, +-1/s1, -1/(2 s2**2) and
    the flag "quotient form of h - m1" of its case.  ``kind``: 0 the inner factor is 1,
    1 it is F (or 1 - F) without, 2 with the reflected term.
    """
    ta, ha, ya, m1, m2, d0, inv_s1, k_out, quot = (par[:, i:i + 1] for i in range(9))
    sh = (0.5 * half)[:, None] * gl_x[None, :]
    sh += (0.5 * mid)[:, None]
    np.sin(sh, out=sh)                           # sin(delta / 2)
    c2 = sh * sh
    cos_h = 1.0 - sh
    cos_h *= 1.0 + sh
    np.sqrt(cos_h, out=cos_h)                    # cos(delta / 2)
    sin_d = sh
    sin_d *= cos_h
    sin_d *= 2.0                                 # sin(delta)
    c2 *= 2.0                                    # 1 - cos(delta)
    t = ha * sin_d
    t -= ya * c2
    t += ta                                      # y - m2
    h = ha - ha * c2
    h -= ya * sin_d
    np.maximum(h, 0.0, out=h)                    # half chord
    dens = t * t
    dens *= k_out
    np.exp(dens, out=dens)                       # exp(-z**2 / 2)
    dens *= h                                    # times the Jacobian dy/dtheta = h
    if kind == 0:
        return (dens @ gl_w) * half
    hmm = _h_minus_m1(h, t, m1, m2, d0, quot[:, 0] > 0)
    # F = Phi(a) - Phi(b), or 1 - F = Phi(-a) + Phi(b) in complement mode, with
    # a = (h - m1)/s1, b = -(h + m1)/s1 (kind 2 only).  Phi(x) = erfc(-x / sqrt 2) / 2,
    # evaluated in place with the 1/2 taken out of the sum: erfc is what ndtr calls
    # (same accuracy), but the direct in-place call is ~11 % faster on the whole P_H.
    hmm *= inv_s1 * -_SQRT1_2
    val = erfc(hmm, out=hmm)
    if kind == 2:
        hb = h + m1
        hb *= np.abs(inv_s1) * _SQRT1_2
        val -= np.sign(inv_s1) * erfc(hb, out=hb)
    dens *= val
    return (dens @ gl_w) * (0.5 * half)
