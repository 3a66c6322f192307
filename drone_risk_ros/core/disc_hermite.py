"""
P_H by Gauss-Hermite quadrature in the minor-axis coordinate, where an a-priori bound proves it.

In z = (y - m2)/s2 the disc integral is E[G(Z)], Z ~ N(0, 1), with G(z) = F(h(m2 + s2 z)),
h(y) = sqrt((r - y)(r + y)) (see disc_geometry for F): the outer density is the weight, the
Jacobian cancels and no sine or exponential is needed at the nodes.

The bound (``choose_rules``).  G is analytic in |z| < rho while the disc y = m2 + s2 z,
|z| < rho, keeps off the branch points y = +-r, i.e. delta = rho s2 < r - m2 (m2 >= 0).
There (Cauchy, Taylor) with |G| <= M:

    G = p + R,  p of degree 2n - 1,  |R(z)| <= M (|z|/rho)**(2n) / (1 - |z|/rho).

The rule integrates p exactly; its nodes lie in |x| <= X_n <= q rho and
sum_i w_i x_i**(2n) <= E Z**(2n) = (2n - 1)!!, so with t = q rho the error is at most

    2 M (2n - 1)!! / ((1 - q) rho**(2n))               (R at the nodes and on |z| < t)
    + 2 Phi(-t)                                          (G on the chord, |G| <= 1)
    + 2n M 2 Phi(-t)                                     (p beyond t: |p| <= 2n M
    + 2n M sqrt((4n - 3)!! 2 Phi(-t)) / rho**(2n - 1)    max(1, |z|/rho)**(2n - 1),
                                                         and Cauchy-Schwarz).

M: on the y-disc |r -+ y| >= (r -+ m2) - delta, so |h'| = |y/h| <= S = (m2 + delta) / hmin,
hmin**2 = (r - m2 - delta)(r + m2 - delta), and the inner arguments a, b move by at most
e = delta S / s1 from their real values a0, b0 at z = 0.  Along the segment from 0 to w,
|phi| <= exp(Im(w)**2 / 2)/sqrt(2 pi), so |Phi(w)| <= 1/2 + |w| exp(Im(w)**2 / 2) / sqrt(2 pi)
and M <= 2 + (|a0| + |b0| + 2 e) exp(e**2/2)/sqrt(2 pi) (also for 1 - F).  The bound is
evaluated at a few rho < (r - m2)/s2 and the fewest nodes whose bound is below ``TOL`` are
taken (typically r - m2 >= 14 s2); otherwise the panels are used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .disc_geometry import Geometry, h_minus_m1, twice_inner_factor

__all__ = ['choose_rules', 'hermite_integral', 'RULES', 'TOL']

TOL = 1e-15                 # a-priori bound of the absolute error where a rule is used
_RULE_N = (16, 20, 24, 32)
_Q_MAX = 0.98               # largest t / rho (1/(1 - q) <= 50)
_RHO_FRACTIONS = (0.6, 0.75, 0.85, 0.92)   # fractions of (r - m2)/s2 tried as rho
_SQRT_2PI = np.sqrt(2.0 * np.pi)
_B_CUT = 8.5                # Phi(-8.5) = 1e-17: the reflected inner term is left out below


@dataclass(frozen=True)
class HermiteRule:
    """The n-point Gauss-Hermite rule for the weight phi (weights sum to 1) and its t."""

    n: int
    x: np.ndarray
    w: np.ndarray
    t: float            # the nodes lie in |x| <= t and 2 Phi(-t) < 1.6e-23 (t >= 10)
    c1: float           # constant parts of the terms of the bound (``_bound_constants``)
    c2: float
    c3: float


def _bound_constants(n: int, t: float) -> tuple[float, float, float]:
    """
    Return the constant parts of the terms of the bound, each kept below TOL / 4.

    With L = log(2 Phi(-t)) <= log(sqrt(2/pi) exp(-t**2/2) / t) (the second term is below
    TOL / 4 by the choice of t):
    log M - 2n log rho <= c1 = log(TOL/4) - log 2 - log((2n-1)!!) + log(1 - q_max),
    log M - (2n-1) log rho <= c2 = log(TOL/4) - log(2n) - (log((4n-3)!!) + L)/2, and
    log M <= c3 = log(TOL/4) - log(2n) - L.
    """
    log_tail = -0.5 * t * t + np.log(np.sqrt(2.0 / np.pi) / t)
    log_df = float(np.sum(np.log(np.arange(2 * n - 1, 0, -2.0))))
    log_df2 = float(np.sum(np.log(np.arange(4 * n - 3, 0, -2.0))))
    quarter = np.log(TOL / 4.0)
    return (quarter - np.log(2.0) - log_df + np.log1p(-_Q_MAX),
            quarter - np.log(2.0 * n) - 0.5 * (log_df2 + log_tail),
            quarter - np.log(2.0 * n) - log_tail)


def _make_rule(n: int) -> HermiteRule:
    x, w = np.polynomial.hermite_e.hermegauss(n)
    t = max(float(x[-1]), 10.0)
    return HermiteRule(n, x, w / np.sum(w), t, *_bound_constants(n, t))


RULES = tuple(_make_rule(n) for n in _RULE_N)


def choose_rules(geo: Geometry) -> np.ndarray:
    """Return per case the index into RULES of the fewest nodes proven, or -1 (panels)."""
    r, m1, m2, s1, s2, d_top = geo.r, geo.m1, geo.m2, geo.s1, geo.s2, geo.d_top
    ha = np.sqrt(np.maximum(d_top, 0.0) * (r + m2))
    ab0 = (np.abs(ha - m1) + ha + m1) / s1        # |a0| + |b0|
    best = np.full(r.shape, len(RULES))
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        for frac in _RHO_FRACTIONS:
            delta = frac * d_top
            rho = delta / s2
            log_rho = np.log(rho)
            hmin2 = (d_top - delta) * (r + m2 - delta)
            e = delta * (m2 + delta) / (np.sqrt(hmin2) * s1)
            log_m = np.log(2.0 + (ab0 + 2.0 * e) * (1.0 / _SQRT_2PI)
                           * np.exp(0.5 * np.minimum(e * e, 1400.0)))
            for i, rule in enumerate(RULES):
                ok = ((rho >= rule.t * (1.0 / _Q_MAX))
                      & (log_m <= rule.c3)
                      & (log_m - 2 * rule.n * log_rho <= rule.c1)
                      & (log_m - (2 * rule.n - 1) * log_rho <= rule.c2))
                best = np.where(ok & (i < best), i, best)
    return np.where(best < len(RULES), best, -1)


def hermite_integral(geo: Geometry, rule: HermiteRule) -> np.ndarray:
    """
    Return Q_n of F, or of 1 - F where the mean is inside: E[G(Z)] by the rule.

    y - m2 = s2 x at the nodes, h = sqrt((r - m2 - t)(r + m2 + t)) from the accurate
    r - m2.  The reflected term is left out on a case when b < -8.5 at every node (h is
    concave in y, so smallest at the outermost node on the side of the edge nearer to m2).
    Nodes along the rows, cases along the columns (long contiguous inner loops).
    """
    t = rule.x[:, None] * geo.s2
    h = np.sqrt((geo.d_top - t) * ((geo.r + geo.m2) + t))
    hmm = h_minus_m1(h, t, geo.m1, geo.m2, geo.d0, geo.quotient)
    reflected = (h[-1] + geo.m1) / geo.s1 < _B_CUT
    sign = np.where(geo.inside, -1.0, 1.0)
    val = twice_inner_factor(h, hmm, geo.m1, geo.s1, sign, reflected)
    # einsum, not @: the matrix product wakes OpenBLAS's threads, which then spin.
    return 0.5 * np.einsum('j,ji->i', rule.w, val)
