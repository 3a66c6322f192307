"""
P_H by Gauss-Legendre panels in theta, for the cases no Gauss-Hermite rule is proven for.

With y = r sin(theta) along the minor axis,

    integral = integral over theta in [-pi/2, pi/2] of
               F(r cos theta) phi((r sin theta - m2) / s2) / s2 r cos theta

(F, or 1 - F where the mean is inside: see disc_geometry).  The substitution removes the
square-root singularity of the chord at y = +-r: the integrand is entire in theta.

Breakpoints (``_breakpoints``).  The range is cut to the window |z| <= 8 of the outer density,
z = (y - m2)/s2, and broken at z = 0, at theta = 0 and where the inner argument a = (h -
m1)/s1 (or the reflected (h + m1)/s1) is -8, 0 or 8: on each panel z and a are monotone.
Theta is carried as an offset from an anchor (the mean's own y = m2, or the edge y = r when
m2 >= r, ``_Anchor``), so that y - m2 and the half chord have no cancellation even at s2/r =
1e-12.

Mesh (``_mesh``).  Outside the inner zone (|a| < 8, or b = -(h + m1)/s1 > -8) F is within
2 Phi(-8) of 0 or 1: such a panel is left out, or F is taken as 1 there (2.6e-15 in all, as
the density has mass 1).  A panel whose integral is bounded below 1e-18 is left out.  Each
other panel gets the cheapest of the 12-, 16- and 24-point Gauss-Legendre rules, repeated on
as many equal parts as it needs for z and a to span together at most 3, 5 or 9 units per
part (the hypotenuse of their spans at the largest slope on the panel) and the logs of the
two factors to vary by at most 16, 28 or 48 (for integrals that live in the tails of both).

Integration (``_integrate``).  Each panel part by its rule, the inner factor 1, or F without
or with the reflected term (its "kind"); the parts summed by rule, then by kind, then in
order along the chord.

One case at a time (``panel_case``), a numba kernel; ``panel_integral`` loops over cases.
"""

from __future__ import annotations

import math

import numpy as np

from .disc_geometry import (D0, D_TOP, DIST, Geometry, h_minus_m1, M1, M2, QUOTIENT_SIGMA, R, S1,
                            S2, twice_inner_factor)
from ..jit import kernel

__all__ = ['panel_case', 'panel_integral']

_SQRT_2PI = math.sqrt(2.0 * math.pi)
_WINDOW = 8.0         # half width of the outer window and of the inner transition zone
_BREAKS = np.array([-_WINDOW, 0.0, _WINDOW])     # breakpoints in z (outer density) and in a
# Gauss-Legendre rules: nodes, largest span of z and a together and largest variation of
# the logs per panel part (worst errors for a Gaussian over that span: 7e-16, 1e-15, 1e-15
# of its scale; the variation limits are a safety net for products of two tails).
_RULE_N = np.array([12, 16, 24])
_RULE_SPAN = np.array([3.0, 5.0, 9.0])
_RULE_LOGVAR = np.array([16.0, 28.0, 48.0])
_MAX_SPLIT = 64       # at most this many parts per panel (never reached in the tests)
_LOG_SKIP = math.log(1e-18)  # panels whose integral is bounded below 1e-18 are left out
_LOG_FLOOR = -45.0    # log variations are clipped here: below, the rest does not count
_ZONE_SLACK = 1e-6    # the zone ends are breakpoints: a panel outside touches it by rounding
_B_CUT = 8.5          # Phi(-8.5) = 1e-17: the reflected inner term is dropped beyond
_MAX_ENDS = 10        # the window's two ends and at most eight breakpoints inside
# Kinds of panel: the inner factor is 1, F (or 1 - F) without, or with the reflected term.
_ONE, _PLAIN, _REFLECTED = 0, 1, 2


def _gauss_legendre() -> tuple[np.ndarray, np.ndarray]:
    """Return the nodes and weights of the rules, one row each, padded with zeros."""
    nodes = np.zeros((len(_RULE_N), max(_RULE_N)))
    weights = np.zeros_like(nodes)
    for k, n in enumerate(_RULE_N):
        nodes[k, :n], weights[k, :n] = np.polynomial.legendre.leggauss(n)
    return nodes, weights


_GL_X, _GL_W = _gauss_legendre()


def panel_integral(geo: Geometry) -> np.ndarray:
    """Return the integral of F (or of 1 - F where the mean is inside) over the chord."""
    return _panels_all(geo.rows)


@kernel
def _panels_all(rows):
    out = np.empty(rows.shape[1])
    for i in range(rows.shape[1]):
        out[i] = panel_case(rows, i)
    return out


@kernel
def panel_case(rows, i):
    """Return the integral of F (or of 1 - F where the mean is inside) for case ``i``."""
    r, m2, d_top = rows[R, i], rows[M2, i], rows[D_TOP, i]
    # The anchor theta is measured from: the mean's own y = m2, or the edge y = r.
    centre = d_top > 0.0
    ha = math.sqrt(d_top * (r + m2)) if centre else 0.0        # half chord at the anchor
    ya = m2 if centre else r                     # y at the anchor
    ta = 0.0 if centre else d_top                # y(anchor) - m2
    up = d_top if centre else 0.0                # r - y(anchor), accurate
    theta_a = math.atan2(m2, ha) if centre else 0.5 * math.pi
    br = _breakpoints(rows, i, ha, ya, ta, up, theta_a)
    ends = _at_ends(rows, i, theta_a, br)
    rule, parts, kind = _mesh(rows, i, br, ends)
    anchor = (ta, ha, ya, centre and rows[S1, i] < QUOTIENT_SIGMA * r)
    return _integrate(rows, i, anchor, br, rule, parts, kind) * (1.0 / (_SQRT_2PI * rows[S2, i]))


@kernel
def _delta_at(tau, ya, ha, up, r):
    """
    Return the offset from the anchor of the theta where y = ya + tau (clipped to the disc).

    sin(offset) r**2 = y ha - h ya = tau (ha + ya (y + ya) / (ha + h)) and cos(offset) r**2
    = h ha + y ya, with no cancellation: ``up`` = r - ya is accurate, and y + ya is formed as
    (r + y) - (r - ya), exact at the clipped end y = -r even when the anchor is on the edge
    (ha -> 0, where ha + ya (y + ya) / ha decides the sign of the offset).
    """
    tau = min(max(tau, -r - ya), up)
    top = up - tau                               # r - y
    bot = (r + ya) + tau                         # r + y
    ht = math.sqrt(max(top * bot, 0.0))
    den = ha + ht
    frac = ya * (bot - up) / den if den > 0.0 else 0.0
    return math.atan2(tau * (ha + frac), ht * ha + (ya + tau) * ya)


@kernel
def _breakpoints(rows, i, ha, ya, ta, up, theta_a):
    """
    Return the sorted panel ends as offsets from the anchor's theta.

    The window ends and z = 0, theta = 0 and the crossings of a (and of the reflected
    argument) with -8, 0, 8; the ones outside the window are left out.
    """
    r = rows[R, i]
    candidates = np.empty(_MAX_ENDS)
    for j in range(3):
        candidates[j] = _delta_at(_BREAKS[j] * rows[S2, i] - ta, ya, ha, up, r)
        hk = abs(rows[M1, i] + _BREAKS[j] * rows[S1, i])
        th = math.atan2(math.sqrt((r - hk) * (r + hk)), hk) if hk < r else math.nan
        candidates[3 + j] = th - theta_a
        candidates[6 + j] = -th - theta_a
    candidates[9] = -theta_a
    lo, hi = candidates[0], candidates[2]
    br = np.empty(_MAX_ENDS)
    br[0] = lo
    n = 1
    for c in candidates[1:]:                     # insertion sort of those inside
        if lo < c < hi:
            k = n
            while k > 1 and br[k - 1] > c:
                br[k] = br[k - 1]
                k -= 1
            br[k] = c
            n += 1
    br[n] = hi
    return br[:n + 1]


@kernel
def _at_ends(rows, i, theta_a, br):
    """
    Return the geometry at the panel ends (plain double is enough here), one row each.

    theta; the half chord h = r cos(theta); y = r sin(theta); the outer argument z = (y -
    m2)/s2; the inner argument a = (h - m1)/s1, negated in complement mode; the reflected
    argument (h + m1)/s1 = -b.
    """
    r, m1, s1 = rows[R, i], rows[M1, i], rows[S1, i]
    sign = -1.0 if rows[DIST, i] < r else 1.0
    ends = np.empty((6, br.size))
    for e in range(br.size):
        theta = theta_a + br[e]
        h = r * math.cos(theta)
        y = r * math.sin(theta)
        ends[0, e] = theta
        ends[1, e] = h
        ends[2, e] = y
        ends[3, e] = (y - rows[M2, i]) / rows[S2, i]
        ends[4, e] = (h - m1) * (sign / s1)
        ends[5, e] = (h + m1) / s1
    return ends


@kernel
def _log_factors(z, a):
    """
    Return the logs of the outer density and of the inner factor's bound at an end.

    -z**2/2 and -min(a, 0)**2/2 (Phi(-x) <= exp(-x**2/2)/2; 1 - F <= 2 Phi(-a) in
    complement mode).
    """
    low = min(a, 0.0)
    return -0.5 * z * z, -0.5 * (low * low)


@kernel
def _mesh(rows, i, br, ends):
    """
    Decide per panel from its ends whether and how it is integrated.

    Return per panel its rule (index, -1: left out), its number of equal parts and its kind.
    On a panel z is monotone, and a too (theta = 0 is a breakpoint), so the extremes of the
    logs are at the ends (0 for the outer density where z changes sign).  A panel whose
    integral is certainly below 1e-18 is left out: integral <= width r exp(top) / (sqrt(2
    pi) s2), times 2 in complement mode.  Outside the inner zone the inner factor is within
    2 Phi(-8) of 0 (left out) or of 1.  The reflected term Phi(b) <= Phi(-(h + m1)/s1) is
    needed on a panel only if b > -8.5 at its end nearer the edge (below, Phi(b) < 1e-17).
    """
    r, s1, s2 = rows[R, i], rows[S1, i], rows[S2, i]
    log_two = math.log(2.0) * (1.0 if rows[DIST, i] < r else 0.0)
    panels = br.size - 1
    rule = np.empty(panels, np.intp)       # (np.full, np.ones, np.zeros: more kernels to compile)
    parts = np.empty(panels, np.intp)
    kind = np.empty(panels, np.intp)
    for p in range(panels):
        rule[p], parts[p], kind[p] = -1, 1, 0
        width = br[p + 1] - br[p]
        lo_out, lo_in = _log_factors(ends[3, p], ends[4, p])
        hi_out, hi_in = _log_factors(ends[3, p + 1], ends[4, p + 1])
        top_out = 0.0 if ends[3, p] * ends[3, p + 1] < 0.0 else max(lo_out, hi_out)
        log_bound = ((top_out + max(lo_in, hi_in))
                     + math.log(width * (r / (_SQRT_2PI * s2)) + 1e-300) + log_two)
        a_lo = min(ends[4, p], ends[4, p + 1])
        a_hi = max(ends[4, p], ends[4, p + 1])
        b_lo = min(ends[5, p], ends[5, p + 1])
        in_zone = ((a_lo < _WINDOW - _ZONE_SLACK and a_hi > _ZONE_SLACK - _WINDOW)
                   or b_lo < _WINDOW - _ZONE_SLACK)
        if not (width > 0.0 and log_bound > _LOG_SKIP
                and (in_zone or a_lo >= _WINDOW - _ZONE_SLACK)):
            continue
        var = (abs(max(hi_out, _LOG_FLOOR) - max(lo_out, _LOG_FLOOR))
               + abs(max(hi_in, _LOG_FLOOR) - max(lo_in, _LOG_FLOOR)))
        span = _span(ends, p, width, s1, s2, r, in_zone)
        rule[p], parts[p] = _rule_choice(span, 0.0 if np.isnan(var) else var)
        kind[p] = (_REFLECTED if b_lo < _B_CUT else _PLAIN) if in_zone else _ONE
    return rule, parts, kind


@kernel
def _span(ends, p, width, s1, s2, r, in_zone):
    """
    Return the span of z and a together over panel p (a only inside the inner zone).

    At their largest slope over the panel: |theta| <= pi/2, so the largest cos and |sin|
    over a panel are at its ends, or cos = 1 at theta = 0.  NaN is taken as 0.
    """
    if ends[0, p] * ends[0, p + 1] < 0.0:
        cos_max = r
    else:
        cos_max = max(ends[1, p], ends[1, p + 1])
    sin_max = max(abs(ends[2, p]), abs(ends[2, p + 1]))
    span_z = width * cos_max / s2
    span_a = width * sin_max / s1 if in_zone else 0.0
    span = math.hypot(span_z, span_a)
    return 0.0 if np.isnan(span) else span


@kernel
def _rule_choice(span, var):
    """Return the cheapest rule (index) and its number of equal parts for a panel."""
    best_rule, best_parts, best_cost = 0, 1, math.inf
    for k in range(_RULE_N.size):
        parts = min(max(np.ceil(max(span * (1.0 / _RULE_SPAN[k]), var * (1.0 / _RULE_LOGVAR[k]))),
                        1.0), _MAX_SPLIT)
        cost = parts * _RULE_N[k]
        if cost < best_cost:
            best_rule, best_parts, best_cost = k, int(parts), cost
    return best_rule, best_parts


@kernel
def _integrate(rows, i, anchor, br, rule, parts, kind):
    """Return the sum of the panels of case ``i``, by rule, then by kind, then in order."""
    total = 0.0
    for k in range(_RULE_N.size):
        by_rule = 0.0
        for sort in (_ONE, _PLAIN, _REFLECTED):
            for p in range(rule.size):
                if rule[p] != k or kind[p] != sort:
                    continue
                half = 0.5 * (br[p + 1] - br[p]) / parts[p]
                for j in range(parts[p]):
                    mid = (br[p] + 2 * j * half) + half
                    by_rule += _panel_sum(rows, i, anchor, mid, half, sort, k)
        total += by_rule
    return total


@kernel
def _panel_sum(rows, i, anchor, mid, half, sort, k):
    """
    Return the Gauss-Legendre sum of rule k on one panel part (without 1/(sqrt(2 pi) s2)).

    ``anchor`` holds y(anchor) - m2, the half chord and y at the anchor and whether h - m1
    is also formed as a quotient; ``sort`` is the kind of the panel.
    """
    ta, ha, ya, quotient = anchor
    m1, m2, s1, s2, d0 = rows[M1, i], rows[M2, i], rows[S1, i], rows[S2, i], rows[D0, i]
    sign = -1.0 if rows[DIST, i] < rows[R, i] else 1.0
    k_out = -0.5 / (s2 * s2)
    total = 0.0
    for g in range(_RULE_N[k]):
        sh = math.sin(_GL_X[k, g] * (0.5 * half) + 0.5 * mid)   # sin(delta / 2)
        cos_h = math.sqrt((1.0 - sh) * (1.0 + sh))               # cos(delta / 2)
        sin_d = sh * cos_h * 2.0                                 # sin(delta)
        c2 = sh * sh * 2.0                                       # 1 - cos(delta)
        t = (ha * sin_d - ya * c2) + ta                          # y - m2
        h = max((ha - ha * c2) - ya * sin_d, 0.0)                # half chord
        dens = math.exp(t * t * k_out) * h       # exp(-z**2 / 2) dy/dtheta
        if sort != _ONE:
            hmm = h_minus_m1(h, t, m1, m2, d0, quotient)
            dens *= twice_inner_factor(h, hmm, m1, s1, sign, sort == _REFLECTED)
        total += _GL_W[k, g] * dens
    return total * half if sort == _ONE else total * (0.5 * half)
