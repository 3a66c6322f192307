"""
P_H of an isotropic covariance (s**2 I) in closed form: a difference of two Poisson counts.

For X ~ N(m, s**2 I) in the plane, |X|**2 / s**2 is a noncentral chi-square with 2 degrees
of freedom and noncentrality a**2 = |m|**2 / s**2, so with b = r / s

    P(|X| < r) = 1 - Q_1(a, b) = sum over k >= 0 of Pois(k; x) P(Gamma(k + 1) < y)
               = P(N_y > N_x),      x = a**2 / 2, y = b**2 / 2,

N_x and N_y independent Poisson counts of means x and y (the chi-square CDF of 2 k + 2
degrees of freedom at b**2 is P(N_y > k)).  Written as ``sum over j of Pois(j; y) P(N_x <
j)``, one pass over j = 0, 1, 2, ... sums it with no special function: the Poisson weights
come from the recurrence w_{j+1} = w_j z / (j + 1) started at w_0 = 1 (unnormalised, so
that nothing underflows), and the sums of the weights, e**x and e**y up to rounding, are
themselves computed and divided out.  Dividing by the computed sums cancels the rounding
that the recurrences accumulate before the modes, and the exponent errors that an explicit
e**-x e**-y would bring (eps x relative): what is left is the rounding between a term and
the modes.  Every term is positive, so a tiny P has a small relative error too.

Truncation (proven).  The pass stops after term j once j + 1 > max(x, y) and the tails
left out are bounded: with rho = z / (j + 1) < 1 the weights decrease at least
geometrically, so the weights left out sum to at most w_j rho / (1 - rho) (z = x, y).  It
stops when that is below TAIL = 1e-17 of the sum of the x weights, and the y tail, times
that sum (P(N_x < j) <= 1), below TAIL of the sum of the products: the relative error of
truncation is below 3e-17.

Rounding.  The relative error of a weight against the weights at its mode is at most about
3 |j - mode| eps (three roundings per step), that of the sums as much again; over the terms
that carry the mass, |j - mode| is a few sqrt(x) or sqrt(y).  P is formed from the two sums
of pairs, acc (N_y > N_x) and its complement, as acc / (acc + complement), or as 1 minus
the complement's share where that is the smaller: the small one of P and 1 - P is computed
directly.  Measured against 50-digit sums at the same x and y (test/core/test_isotropic.py,
x + y <= MAX_XY, r / s from 1e-17 to 24, 9 sigmas either side of the circle): at most
2.2e-16 absolute, and 2.3e-15 relative where P < 1e-3 (down to P = 1e-52).  From the inputs,
x and y are each rounded once (from double-double); that moves P by up to eps (x |dP/dx| + y
|dP/dy|)/2, about 0.1 eps a near P = 1/2 and a relative |a - b| (a + b) eps / 4 in the
tails: against the 30-digit quadrature of references/disc_mpmath.py, 6.1e-16 absolute at
most on the tests' grid, 3.3e-16 on 33 cases of the paper's geometry with a Brownian CA.

Range.  The pass takes about max(x, y) + 10 sqrt(max(x, y)) steps, and its sums reach e**(x
+ y): it is used for x + y <= MAX_XY = 600, which holds every isotropic case that is not
trivial (|a - b| <= 9) up to r / s = 19.6, and up to r / s = 24.5 with the mean on the
circle.  Beyond, ``isotropic_probability`` returns -1 and the caller uses its quadrature.
"""

from __future__ import annotations

import math

from . import double_double as dd
from ..jit import kernel

__all__ = ['isotropic_probability', 'MAX_XY', 'poisson_exceeds', 'TAIL']

TAIL = 1e-17      # relative bound of each tail left out
MAX_XY = 600.0    # largest x + y: the sums reach e**(x + y) (e**709 overflows)
_CHECK = 8        # the stopping rule is tested every this many terms


@kernel
def poisson_exceeds(x, y):
    """
    Return P(N_y > N_x) for independent Poisson counts of means x, y >= 0 (x + y <= MAX_XY).

    One pass of the series of the module docstring, to a relative truncation error below
    3e-17.
    """
    wx = 1.0                 # x**j / j!, the unnormalised Poisson weights
    wy = 1.0
    sx = 0.0                 # sum of wx over the terms before j: P(N_x < j) e**x
    sy = 0.0
    acc = 0.0                # sum of wy P(N_x < j) e**x: pairs with N_y > N_x
    acc_not = 0.0            # sum of wx P(N_y <= j) e**y: the other pairs
    top = max(x, y)
    j = 0
    while True:
        acc += wy * sx
        sx += wx
        sy += wy
        acc_not += wx * sy
        j += 1
        step = 1.0 / j
        wx *= x * step
        wy *= y * step
        if j % _CHECK == 0 and j > top:
            # The weights from j on: at most w_j / (1 - rho), rho = z / (j + 1).
            left_x = wx / (1.0 - x / (j + 1.0))
            left_y = wy / (1.0 - y / (j + 1.0))
            if (left_x <= TAIL * sx and left_y <= TAIL * sy
                    and left_y * (sx + left_x) <= TAIL * acc):
                break
    total = acc + acc_not                        # (sx sy, summed as the pairs)
    return acc / total if acc <= acc_not else 1.0 - acc_not / total


@kernel
def isotropic_probability(mx, my, var, radius):
    """
    Return P(|X| < radius) for X ~ N((mx, my), var I), or -1 where x + y > MAX_XY.

    For var > 0 and radius > 0 (the caller's trivial cases aside); ``poisson_exceeds`` of x
    = |m|**2 / (2 var), y = radius**2 / (2 var), each rounded once from double-double (the
    input scaled exactly by a power of two first): a rounding of x or y by eps moves P by
    up to eps (x |dP/dx| + y |dP/dy|), about 0.2 eps a at P ~ 1/2.
    """
    e = math.frexp(radius)[1]                    # radius / 2**e in [0.5, 1)
    v = math.ldexp(var, -2 * e)
    if not v > 0.0:
        return -1.0                              # (var / radius**2 below the normal range)
    two_v = (2.0 * v, 0.0)
    x = dd.div(dd.add(dd.two_square(math.ldexp(mx, -e)), dd.two_square(math.ldexp(my, -e))),
               two_v)[0]
    y = dd.div(dd.two_square(math.ldexp(radius, -e)), two_v)[0]
    if not x + y <= MAX_XY:
        return -1.0
    return min(poisson_exceeds(x, y), 1.0)
