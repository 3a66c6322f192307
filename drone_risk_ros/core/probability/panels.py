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

Integration (``_integrate``).  The panels of all cases are integrated in one flat batch per
rule, in blocks of one kind of inner factor (1, F without or with the reflected term).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .disc_geometry import Geometry, h_minus_m1, twice_inner_factor

__all__ = ['panel_integral']

_SQRT_2PI = np.sqrt(2.0 * np.pi)
_WINDOW = 8.0         # half width of the outer window and of the inner transition zone
_Z_BREAKS = np.array([-_WINDOW, 0.0, _WINDOW])   # breakpoints in z (outer density)
_A_BREAKS = np.array([-_WINDOW, 0.0, _WINDOW])   # and in a (inner normal argument)
# Gauss-Legendre rules: nodes, largest span of z and a together and largest variation of
# the logs per panel part (worst errors for a Gaussian over that span: 7e-16, 1e-15, 1e-15
# of its scale; the variation limits are a safety net for products of two tails).
_RULE_N = (12, 16, 24)
_RULE_SPAN = (3.0, 5.0, 9.0)
_RULE_LOGVAR = (16.0, 28.0, 48.0)
_RULES = tuple(np.polynomial.legendre.leggauss(n) for n in _RULE_N)
_MAX_SPLIT = 64       # at most this many parts per panel (never reached in the tests)
_LOG_SKIP = np.log(1e-18)  # panels whose integral is bounded below 1e-18 are left out
_LOG_FLOOR = -45.0    # log variations are clipped here: below, the rest does not count
_ZONE_SLACK = 1e-6    # the zone ends are breakpoints: a panel outside touches it by rounding
_B_CUT = 8.5          # Phi(-8.5) = 1e-17: the reflected inner term is dropped beyond
_BLOCK_NODES = 12288  # nodes per block of the node evaluation (temporaries stay in cache)
# Kinds of panel: the inner factor is 1, F (or 1 - F) without, or with the reflected term.
_ONE, _PLAIN, _REFLECTED = 0, 1, 2


class _Anchor(NamedTuple):
    """Where theta is measured from, per case (columns)."""

    ha: np.ndarray       # half chord at the anchor
    ya: np.ndarray       # y at the anchor
    ta: np.ndarray       # y(anchor) - m2
    up: np.ndarray       # r - y(anchor), accurate
    theta: np.ndarray    # theta of the anchor
    quotient: np.ndarray  # h - m1 also formed as a quotient (1.0) or not (0.0)


class _Mesh(NamedTuple):
    """Per panel (cases x panels): whether and how it is integrated."""

    valid: np.ndarray
    rule: np.ndarray     # index into _RULES
    parts: np.ndarray    # equal parts the rule is repeated on
    kind: np.ndarray     # _ONE, _PLAIN or _REFLECTED


def panel_integral(geo: Geometry) -> np.ndarray:
    """Return the integral of F (or of 1 - F where the mean is inside) over the chord."""
    anchor = _anchor(geo)
    br = _breakpoints(geo, anchor)
    mesh = _mesh(geo, anchor, br)
    return _integrate(geo, anchor, br, mesh)


def _anchor(geo: Geometry) -> _Anchor:
    centre = geo.d_top > 0
    ha = np.where(centre, np.sqrt(np.maximum(geo.d_top, 0.0) * (geo.r + geo.m2)), 0.0)
    return _Anchor(ha=ha, ya=np.where(centre, geo.m2, geo.r),
                   ta=np.where(centre, 0.0, geo.d_top), up=np.where(centre, geo.d_top, 0.0),
                   theta=np.where(centre, np.arctan2(geo.m2, ha), 0.5 * np.pi),
                   quotient=(centre & geo.quotient).astype(float))


def _delta_at(tau, ya, ha, up, r):
    """
    Return the offset from the anchor of the theta where y = ya + tau (clipped to the disc).

    sin(offset) r**2 = y ha - h ya = tau (ha + ya (y + ya) / (ha + h)) and cos(offset) r**2
    = h ha + y ya, with no cancellation: ``up`` = r - ya is accurate, and y + ya is formed as
    (r + y) - (r - ya), exact at the clipped end y = -r even when the anchor is on the edge
    (ha -> 0, where ha + ya (y + ya) / ha decides the sign of the offset).
    """
    tau = np.clip(tau, -r - ya, up)
    top = up - tau                               # r - y
    bot = (r + ya) + tau                         # r + y
    ht = np.sqrt(np.maximum(top * bot, 0.0))
    yt = ya + tau
    den = ha + ht
    with np.errstate(divide='ignore', invalid='ignore'):
        frac = np.where(den > 0, ya * (bot - up) / den, 0.0)
    sin_d = tau * (ha + frac)
    cos_d = ht * ha + yt * ya
    return np.arctan2(sin_d, cos_d)


def _breakpoints(geo: Geometry, anchor: _Anchor) -> np.ndarray:
    """
    Return the sorted panel ends (cases x ends) as offsets from the anchor's theta.

    The window ends and z = 0, theta = 0 and the crossings of a (and of the reflected
    argument) with -8, 0, 8; the ones outside the window are left out (rows with fewer
    ends than others are padded with NaN: no panel).
    """
    col = np.s_[:, None]
    r = geo.r[col]
    zb = _Z_BREAKS * geo.s2[col] - anchor.ta[col]
    dz = _delta_at(zb, anchor.ya[col], anchor.ha[col], anchor.up[col], r)
    lo = dz[:, :1]
    hi = dz[:, -1:]
    hk = np.abs(geo.m1[col] + _A_BREAKS * geo.s1[col])
    hk = np.where(hk < r, hk, np.nan)           # no crossing: no breakpoint
    th = np.arctan2(np.sqrt((r - hk) * (r + hk)), hk)
    theta_a = anchor.theta[col]
    br = np.concatenate([dz, th - theta_a, -th - theta_a, -theta_a], axis=1)
    # Breakpoints outside the window become NaN, sorted last and trimmed.
    br = np.sort(np.where((br > lo) & (br < hi), br, np.nan), axis=1)
    br = np.concatenate([lo, br[:, :np.max(np.sum(br == br, axis=1))], hi], axis=1)
    return np.sort(br, axis=1)


class _Ends(NamedTuple):
    """The geometry at the panel ends (cases x ends); plain double is enough here."""

    theta: np.ndarray
    h: np.ndarray        # half chord r cos(theta)
    y: np.ndarray        # r sin(theta)
    z: np.ndarray        # outer argument (y - m2)/s2
    a: np.ndarray        # inner argument (h - m1)/s1, negated in complement mode
    b: np.ndarray        # reflected argument (h + m1)/s1 = -b


def _mesh(geo: Geometry, anchor: _Anchor, br: np.ndarray) -> _Mesh:
    """Decide per panel from its ends whether and how it is integrated."""
    ends = _at_ends(geo, anchor, br)
    logs = _logs(ends)
    width = np.diff(br, axis=1)
    valid, in_zone = _selection(geo, ends, logs, width)
    rule, parts = _rule_choice(*_demand(geo, ends, logs, width, in_zone))
    # The reflected term Phi(b) <= Phi(-(h + m1)/s1) is needed on a panel only if b > -8.5
    # at its end nearer the edge (below, Phi(b) < 1e-17).
    b_lo = np.minimum(ends.b[:, :-1], ends.b[:, 1:])
    kind = np.where(in_zone, np.where(b_lo < _B_CUT, _REFLECTED, _PLAIN), _ONE)
    return _Mesh(valid, rule, parts, kind)


def _at_ends(geo: Geometry, anchor: _Anchor, br: np.ndarray) -> _Ends:
    col = np.s_[:, None]
    sign = geo.sign
    theta = anchor.theta[col] + np.where(np.isnan(br), 0.0, br)
    h = geo.r[col] * np.cos(theta)
    y = geo.r[col] * np.sin(theta)
    return _Ends(theta, h, y, z=(y - geo.m2[col]) / geo.s2[col],
                 a=(h - geo.m1[col]) * (sign / geo.s1)[col], b=(h + geo.m1[col]) / geo.s1[col])


def _logs(ends: _Ends) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the logs of the two factors at the ends and their upper bounds on each panel.

    On a panel z is monotone, and a too (theta = 0 is a breakpoint), so the extremes are at
    the ends: -z**2/2 (0 where z changes sign) for the outer density and -min(a, 0)**2/2
    for the inner factor (Phi(-x) <= exp(-x**2/2)/2; 1 - F <= 2 Phi(-a) in complement
    mode).
    """
    l_out = -0.5 * ends.z * ends.z
    l_in = -0.5 * np.minimum(ends.a, 0.0) ** 2
    top_out = np.where(ends.z[:, :-1] * ends.z[:, 1:] < 0, 0.0,
                       np.maximum(l_out[:, :-1], l_out[:, 1:]))
    return l_out, l_in, top_out, np.maximum(l_in[:, :-1], l_in[:, 1:])


def _selection(geo: Geometry, ends: _Ends, logs: tuple, width: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return which panels are integrated, and which lie in the inner zone.

    A panel whose integral is certainly below 1e-18 is left out: integral <= width r
    exp(top) / (sqrt(2 pi) s2), times 2 in complement mode.  Outside the inner zone the
    inner factor is within 2 Phi(-8) of 0 (left out) or of 1.
    """
    col = np.s_[:, None]
    _, _, top_out, top_in = logs
    with np.errstate(divide='ignore'):
        log_bound = (top_out + top_in
                     + np.log(width * (geo.r / (_SQRT_2PI * geo.s2))[col] + 1e-300)
                     + np.log(2.0) * geo.inside[col])
    a_lo = np.minimum(ends.a[:, :-1], ends.a[:, 1:])
    a_hi = np.maximum(ends.a[:, :-1], ends.a[:, 1:])
    b_lo = np.minimum(ends.b[:, :-1], ends.b[:, 1:])
    in_zone = (((a_lo < _WINDOW - _ZONE_SLACK) & (a_hi > _ZONE_SLACK - _WINDOW))
               | (b_lo < _WINDOW - _ZONE_SLACK))
    valid = ((width > 0) & (log_bound > _LOG_SKIP)
             & (in_zone | (a_lo >= _WINDOW - _ZONE_SLACK)))
    return valid, in_zone


def _demand(geo: Geometry, ends: _Ends, logs: tuple, width: np.ndarray,
            in_zone: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return what each panel asks of a rule: the span of z and a, and the log variation.

    The span of z and a together (a only inside the inner zone) at their largest slope
    over the panel: |theta| <= pi/2, so the largest cos and |sin| over a panel are at its
    ends, or cos = 1 at theta = 0.  The variation of the logs of the two factors is clipped
    at -45 (below, the rest of the panel does not count).
    """
    col = np.s_[:, None]
    l_out, l_in, _, _ = logs
    var = (np.abs(np.diff(np.maximum(l_out, _LOG_FLOOR), axis=1))
           + np.abs(np.diff(np.maximum(l_in, _LOG_FLOOR), axis=1)))
    cos_max = np.where(ends.theta[:, :-1] * ends.theta[:, 1:] < 0, geo.r[col],
                       np.maximum(ends.h[:, :-1], ends.h[:, 1:]))
    sin_max = np.maximum(np.abs(ends.y[:, :-1]), np.abs(ends.y[:, 1:]))
    span_z = width * cos_max / geo.s2[col]
    span_a = np.where(in_zone, width * sin_max / geo.s1[col], 0.0)
    return np.nan_to_num(np.hypot(span_z, span_a), nan=0.0), np.nan_to_num(var, nan=0.0)


def _rule_choice(span: np.ndarray, var: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return per panel the cheapest rule (index) and its number of equal parts."""
    best_rule = best_parts = best_cost = None
    for k, (n_k, span_k, var_k) in enumerate(zip(_RULE_N, _RULE_SPAN, _RULE_LOGVAR)):
        parts = np.clip(np.ceil(np.maximum(span * (1.0 / span_k), var * (1.0 / var_k))),
                        1, _MAX_SPLIT)
        cost = parts * n_k
        if best_cost is None:
            best_rule, best_parts, best_cost = np.zeros(parts.shape, np.intp), parts, cost
        else:
            better = cost < best_cost
            best_parts = np.where(better, parts, best_parts)
            best_rule[better] = k
            best_cost = np.minimum(best_cost, cost)
    return best_rule, best_parts.astype(np.intp)


def _integrate(geo: Geometry, anchor: _Anchor, br: np.ndarray, mesh: _Mesh) -> np.ndarray:
    """Return per case the sum of its panels, each integrated by its rule and parts."""
    m = len(geo)
    sign = geo.sign
    par = np.stack([anchor.ta, anchor.ha, anchor.ya, geo.m1, geo.m2, geo.d0, geo.s1, sign,
                    -0.5 / (geo.s2 * geo.s2), anchor.quotient])
    width = np.diff(br, axis=1)
    total = np.zeros(m)
    for rule, (x, w) in enumerate(_RULES):
        case, panel = np.nonzero(mesh.valid & (mesh.rule == rule))
        if case.size == 0:
            continue
        parts = mesh.parts[case, panel]
        half = 0.5 * width[case, panel] / parts
        start = br[case, panel]
        kind = mesh.kind[case, panel]
        if np.any(parts > 1):                    # each part a panel of its own
            rep = np.repeat(np.arange(case.size), parts)
            j = np.arange(rep.size) - np.repeat(np.cumsum(parts) - parts, parts)
            case, half, kind = case[rep], half[rep], kind[rep]
            start = start[rep] + 2 * j * half
        order = np.argsort(kind, kind='stable')
        case, half, kind = case[order], half[order], kind[order]
        mid = start[order] + half
        sums = np.empty(case.size)
        step = _BLOCK_NODES // x.size
        ends = np.searchsorted(kind, [_ONE, _PLAIN, _REFLECTED, _REFLECTED + 1])
        for k in (_ONE, _PLAIN, _REFLECTED):
            for b0 in range(ends[k], ends[k + 1], step):
                blk = slice(b0, min(b0 + step, ends[k + 1]))
                sums[blk] = _panel_sums(mid[blk], half[blk], par[:, case[blk]], k, x, w)
        total += np.bincount(case, weights=sums, minlength=m)
    return total * (1.0 / (_SQRT_2PI * geo.s2))


def _panel_sums(mid, half, par, kind, gl_x, gl_w):
    """
    Gauss-Legendre sums (without the factor 1/(sqrt(2 pi) s2)) over a block of panels.

    ``par`` holds, per panel (columns), the rows ta, ha, ya, m1, m2, d0, s1, sign,
    -1/(2 s2**2) and the flag "quotient form of h - m1" of its case; ``kind`` is the kind of
    all of them.  Nodes along the rows, panels along the columns.
    """
    ta, ha, ya, m1, m2, d0, s1, sign, k_out, quot = par
    sh = gl_x[:, None] * (0.5 * half)
    sh += 0.5 * mid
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
    if kind == _ONE:
        return np.einsum('j,ji->i', gl_w, dens) * half
    hmm = h_minus_m1(h, t, m1, m2, d0, quot > 0)
    dens *= twice_inner_factor(h, hmm, m1, s1, sign, kind == _REFLECTED)
    # einsum, not @: the matrix product wakes OpenBLAS's threads, which then spin.
    return np.einsum('j,ji->i', gl_w, dens) * (0.5 * half)
