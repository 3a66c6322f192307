"""
P_H by Gauss-Hermite quadrature in the minor-axis coordinate, where an a-priori bound proves it.

In z = (y - m2)/s2 the disc integral is E[G(Z)], Z ~ N(0, 1), with G(z) = F(h(m2 + s2 z))
on the chord and 0 beyond it, h(y) = sqrt((r - y)(r + y)) (see disc_geometry for F): the
outer density is the weight, the Jacobian cancels and no sine or exponential is needed at
the nodes.  The n-point rule Q_n (nodes x_i, weights w_i summing to 1) is used on the whole
line when the bound below proves its error under ``TOL``; otherwise the panels are.

The bound.  G is analytic in the disc |z| < d = (r - m2)/s2 (m2 >= 0): the disc y = m2 +
s2 z keeps off the branch points y = +-r of h.  Take rho < d, the Taylor polynomial p of G
of degree 2n - 1 at 0 and R = G - p = sum over k >= 2n of c_k z**k, where |c_k| <= M /
rho**k (Cauchy) with M >= |G| on |z| <= rho.  The rule integrates p exactly, and with all
nodes in |x| <= t < rho,

    E[G] - Q_n[G] = sum_k c_k e_k(t) + E[(G - p) 1(|Z| > t)],
    e_k(t) = E[Z**k 1(|Z| <= t)] - Q_n[Z**k]      (0 for odd k: both are symmetric).

For k = 2j >= 2n, e_k(t) = e_k - E[Z**k 1(|Z| > t)], where e_k = E[Z**k] - Q_n[Z**k] >= 0
is the rule's own error (e_2n = n!, the classical constant; ``_rule_errors`` computes the
others exactly), so |e_k(t)| <= max(e_k, E[Z**k 1(|Z| > t)]) and also <= max(E[Z**k 1(|Z|
<= t)], Q_n[Z**k]).  On |Z| > t, |G| <= 1 and |p(z)| <= M sum_{k<2n} |z/rho|**k.  Hence

    |E[G] - Q_n[G]| <= M kappa_n(rho) + 2 Phi(-t),
    kappa_n(rho) = sum_{j>=n} |e_2j(t)| rho**(-2j) + sum_{k<2n} E[|Z|**k 1(|Z| > t)] rho**(-k)

(``error_bound``: the terms up to j = n + 40 summed, the rest bounded by geometric series;
more than the leading term n! / rho**(2n) counts only near rho = t).  When the mean is inside
the disc the rule integrates 1 - F instead; the error is the same up to the density mass
beyond the chord, P(|y| > r) <= 2 Phi(-d) <= 2 Phi(-t), so the constant term is taken as
4 Phi(-t) in both cases.  Each rule takes the best of t = 9, 10, 11, 12.5 (at least its
largest node X_n): a larger t costs a larger rho and helps a larger M.

M.  With y = Y + iV on the disc (|y - m2| <= delta = rho s2) and q = h**2 = r**2 - y**2:
Re q >= D = (r - m2 - delta)(r + m2 + delta) > 0, so h = sqrt(q) is the principal root,
Re h >= 0, and (Im h)**2 = (|q| - Re q)/2 <= min(|Y V|, (Y V)**2 / D).  |Y V| is largest on
the circle, at cos(angle) = 2 delta / (m2 + sqrt(m2**2 + 8 delta**2)); |h|**2 = |q| <= H**2 =
min(r**2 + 2 delta**2, (r + delta)**2 - m2**2).  For Re w <= 0, |Phi(w)| <= exp(((Im w)**2 -
(Re w)**2)/2)/2 (erfc(u) = exp(-u**2) w(iu) with the Faddeeva function w, |w| <= 1 in the
upper half plane).  So with X = max (Im h)**2 / (2 s1**2) and K = max(m1 - H, 0)**2 /
(2 s1**2), from F = Phi((h - m1)/s1) - Phi((-h - m1)/s1),

    |F| <= exp(X - K) + [m1 < H],   and   |F| <= sqrt(2/pi) (H / s1) exp(X - K)

(the second integrates the density along the segment from -h to h).  M is the smaller one;
for a mean far beyond the chord along the major axis (P small) it is small, and few nodes
do.

The choice.  One disc per case, rho = min(d, 25) (``disc_radius``): beyond 25, kappa hardly
decreases while M keeps growing.  kappa_n decreases in rho; ``admission_table`` holds, on a
geometric grid of rho, the largest log M each rule admits, rho is rounded down to the grid
and log M up to a step of 0.05, and one table look-up gives the fewest nodes whose bound
holds.  Against a 30-digit reference the cases near the threshold of each rule show errors
at the rounding level (2e-15), the rules just refused up to 3e-7 (see the tests).
"""

from __future__ import annotations

from dataclasses import dataclass
import functools
import math

import numpy as np
from scipy.special import gammainc, gammaincc, gammaln, ndtr

from .disc_geometry import (D0, D_TOP, DIST, Geometry, h_minus_m1, half_chord, M1, M2,
                            QUOTIENT_SIGMA, R, S1, S2, twice_inner_factor)
from ..jit import kernel

__all__ = ['admission_table', 'choose_rule', 'choose_rules', 'disc_radius', 'disc_radius_case',
           'error_bound', 'grid_index', 'grid_index_of', 'grid_rho', 'hermite_case',
           'hermite_integral', 'log_sup_case', 'log_sup_inner_factor', 'reflected_term_needed',
           'RULES', 'TOL']

TOL = 1e-15                 # a-priori bound of the absolute error where a rule is used
_RULE_N = (4, 6, 8, 10, 12, 16, 20, 24, 32)
_T_MIN = 9.0                # truncation radius t >= 9: 4 Phi(-9) = 4.5e-19
_T_CHOICES = (9.0, 10.0, 11.0, 12.5)   # truncations tried per rule (a larger M wants more)
_RHO_CAP = 25.0             # largest disc radius tried (units of s2)
_GRID_START = _T_MIN        # rho grid: _GRID_START exp(k _GRID_STEP), k = 0 .. _GRID_SIZE - 1
_GRID_STEP = 0.02
_GRID_SIZE = 52             # up to rho = 24.96: _RHO_CAP rounds down to the last point
_LOG_M_STEP = 0.05          # log M is rounded up to this step for the rule lookup
_EXTRA_TERMS = 40           # terms j = n .. n + 40 of kappa summed, the rest bounded
_B_CUT = 8.5                # Phi(-8.5) = 1e-17: the reflected inner term is left out below
_SQRT_2_OVER_PI = np.sqrt(2.0 / np.pi)


@dataclass(frozen=True)
class HermiteRule:
    """The n-point Gauss-Hermite rule for the weight phi (weights sum to 1)."""

    n: int
    x: np.ndarray
    w: np.ndarray
    t: float            # its smallest truncation: 9, or just above its largest node


def _make_rule(n: int) -> HermiteRule:
    x, w = np.polynomial.hermite_e.hermegauss(n)
    return HermiteRule(n, x, w / np.sum(w), max(_T_MIN, float(x[-1]) * (1.0 + 1e-12)))


RULES = tuple(_make_rule(n) for n in _RULE_N)
_J_MAX = max(_RULE_N) + _EXTRA_TERMS


def _rule_errors(jmax: int = _J_MAX) -> np.ndarray:
    """
    Return e_2j = E[Z**2j] - Q_n[Z**2j] for every rule (rows) and j = 0 .. jmax (columns).

    With the monic Hermite recurrence z He_k = He_(k+1) + k He_(k-1), E[Z**m] is the sum
    over lattice paths of m steps from level 0 back to 0 (up: weight 1, down from level k:
    weight k), and Q_n[Z**m] the same sum over the paths that stay below level n (Golub and
    Welsch: Q_n[f] = f(J_n)_00 for the truncated Jacobi matrix).  So e_m is the sum over the
    paths that reach level n: all terms are positive, nothing cancels.
    """
    size = jmax + 2
    levels = np.array([rule.n for rule in RULES])
    rows = np.arange(len(RULES))
    down = np.arange(1.0, size)                  # weight of the step k -> k - 1, k >= 1
    below = np.zeros((len(RULES), size))         # paths that have not reached level n
    above = np.zeros((len(RULES), size))         # paths that have
    below[:, 0] = 1.0
    out = np.zeros((len(RULES), jmax + 1))
    for step in range(1, 2 * jmax + 1):
        new_below = np.zeros_like(below)
        new_above = np.zeros_like(above)
        new_below[:, 1:] = below[:, :-1]
        new_above[:, 1:] = above[:, :-1]
        new_below[:, :-1] += below[:, 1:] * down
        new_above[:, :-1] += above[:, 1:] * down
        new_above[rows, levels] += new_below[rows, levels]
        new_below[rows, levels] = 0.0
        below, above = new_below, new_above
        if step % 2 == 0:
            out[:, step // 2] = above[:, 0]
    return out


@functools.lru_cache(maxsize=None)
def _abs_moments(t: float) -> tuple[np.ndarray, np.ndarray]:
    """Return E[|Z|**k 1(|Z| <= t)] and E[|Z|**k 1(|Z| > t)] for k = 0 .. 2 _J_MAX."""
    k = np.arange(2 * _J_MAX + 1.0)
    full = np.exp(0.5 * k * np.log(2.0) + gammaln(0.5 * (k + 1.0)) - 0.5 * np.log(np.pi))
    return (full * gammainc(0.5 * (k + 1.0), 0.5 * t * t),
            full * gammaincc(0.5 * (k + 1.0), 0.5 * t * t))


def _log_kappa(i: int, t: float, log_rho: np.ndarray) -> np.ndarray:
    """Return log kappa_n(rho) of the module docstring for RULES[i], truncation t, rho > t."""
    rule = RULES[i]
    n = rule.n
    j = np.arange(n, n + _EXTRA_TERMS + 1)
    k = 2.0 * j
    inner, outer = _abs_moments(t)
    inner, tail = inner[2 * j], outer[2 * j]
    quad = np.sum(rule.w[:, None] * rule.x[:, None] ** k, axis=0)
    coef = np.minimum(np.maximum(_RULE_ERRORS[i, j], tail), np.maximum(inner, quad))
    lr = np.asarray(log_rho, dtype=float)[:, None]
    terms = [np.log(coef) - k * lr]
    # Beyond the last j: E[Z**2j 1(|Z| <= t)] <= t**(2j - 2 jlast) E[Z**(2 jlast) 1(...)],
    # and the same with the largest node for Q_n: two geometric series.
    for last, base in ((inner[-1], t), (quad[-1], rule.x[-1])):
        ratio = 2.0 * (np.log(base) - lr)
        terms.append(np.log(last) - k[-1] * lr + ratio - np.log1p(-np.exp(ratio)))
    kp = np.arange(2.0 * n)
    terms.append(np.log(outer[:2 * n]) - kp * lr)              # |p| beyond t
    terms = np.concatenate(terms, axis=1)
    top = np.max(terms, axis=1)
    return top + np.log(np.sum(np.exp(terms - top[:, None]), axis=1))


def _truncations(i: int) -> list[float]:
    """Return the truncations t tried for RULES[i]: _T_CHOICES, at least its largest node."""
    return sorted({max(t, RULES[i].t) for t in _T_CHOICES})


def error_bound(i: int, log_m: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """
    Return the a-priori bound of the error of RULES[i] on E[G(Z)] (module docstring).

    ``log_m``: log of a bound of |G| on the disc |z| <= rho, where G is analytic; |G| <= 1
    on the real line.  The bound is min over the truncations t < rho of M kappa_n(rho) +
    4 Phi(-t) (inf where none is below rho).
    """
    log_m, rho = np.broadcast_arrays(np.asarray(log_m, float), np.asarray(rho, float))
    best = np.full(rho.shape, np.inf)
    for t in _truncations(i):
        ok = rho > t * (1.0 + 1e-9)
        if np.any(ok):
            with np.errstate(over='ignore'):
                value = np.exp(log_m[ok] + _log_kappa(i, t, np.log(rho[ok])))
            value += 4.0 * ndtr(-t)
            best[ok] = np.minimum(best[ok], value)
    return best


def admission_table() -> np.ndarray:
    """
    Return A (grid points x rules): the largest log M each rule admits at each grid rho.

    Rule i is admitted at rho with sup |G| <= M if its ``error_bound`` is at most TOL, i.e.
    log M <= log(TOL - 4 Phi(-t)) - log kappa_n(rho) for one of its truncations t < rho
    (-inf where none is below rho).  The grid is ``grid_rho()``; as kappa_n decreases in
    rho, the columns increase.
    """
    log_rho = np.log(grid_rho())
    table = np.full((_GRID_SIZE, len(RULES)), -np.inf)
    for i in range(len(RULES)):
        for t in _truncations(i):
            ok = log_rho > np.log(t) + 1e-9
            admitted = np.log(TOL - 4.0 * ndtr(-t)) - _log_kappa(i, t, log_rho[ok])
            table[ok, i] = np.maximum(table[ok, i], admitted)
    return table


def grid_rho() -> np.ndarray:
    """Return the disc radii (units of s2) at which ``admission_table`` is tabulated."""
    return _GRID_START * np.exp(_GRID_STEP * np.arange(_GRID_SIZE))


@kernel
def grid_index_of(rho):
    """Return the grid point below rho (-1 below the grid or for NaN, clipped at its top)."""
    k = rho * ((1.0 - 1e-12) / _GRID_START)     # lowered against rounding
    if not k > 0.0:
        return -1
    k = np.floor(math.log(k) * (1.0 / _GRID_STEP))
    return int(max(min(k, _GRID_SIZE - 1.0), -1.0))


@kernel
def _grid_indices(rho):
    out = np.empty(rho.size, np.intp)
    for i in range(rho.size):
        out[i] = grid_index_of(rho[i])
    return out


def grid_index(rho: np.ndarray) -> np.ndarray:
    """Return the grid point below each rho (-1 below the grid, clipped at its top)."""
    rho = np.asarray(rho, dtype=float)
    return _grid_indices(rho.ravel()).reshape(rho.shape)


@kernel
def log_sup_case(r, m1, m2, s1, d_top, delta):
    """
    Return an upper bound of log |F(h(y))| on the disc |y - m2| <= delta (module doc).

    For 0 < delta < r - m2; NaN elsewhere.
    """
    if not 0.0 < delta < d_top:
        return math.nan
    m2_sq = m2 * m2
    cos = 2.0 * delta / (math.sqrt(8.0 * delta * delta + m2_sq) + m2)     # <= 1/sqrt(2)
    yv = (delta * cos + m2) * delta * math.sqrt(1.0 - cos * cos)   # (m2 + delta cos) delta sin
    im2 = (d_top - delta) * ((r + m2) + delta)
    im2 = min(yv, yv * yv / im2)
    h_max = math.sqrt(min(2.0 * delta * delta + r * r, (r + delta) * (r + delta) - m2_sq))
    inv_var = 0.5 / (s1 * s1)
    x = im2 * inv_var                            # X and K of the module docstring
    k = max(m1 - h_max, 0.0)
    k = k * k * inv_var
    near = x + math.log1p(math.exp(-x)) if m1 < h_max else x - k     # there log(e**x + 1)
    bound = _SQRT_2_OVER_PI * h_max / s1        # (0 when the disc reaches the edge: log -inf)
    bound = (math.log(bound) if bound > 0.0 else -math.inf) + x - k
    return min(near, bound)


@kernel
def _log_sups(rows, delta):
    out = np.empty(delta.size)
    for i in range(delta.size):
        out[i] = log_sup_case(rows[R, i], rows[M1, i], rows[M2, i], rows[S1, i],
                              rows[D_TOP, i], delta[i])
    return out


def log_sup_inner_factor(geo: Geometry, delta: np.ndarray) -> np.ndarray:
    """Return ``log_sup_case`` of every case of ``geo`` and its disc radius ``delta``."""
    return _log_sups(geo.rows, np.ascontiguousarray(delta, dtype=float))


def _choice_table(admission: np.ndarray) -> tuple[np.ndarray, float]:
    """
    Tabulate the first admitted rule per grid rho and log M (rounded up to _LOG_M_STEP).

    Return the table (grid points x log M steps, int8) and its lowest log M.  Over the
    running maximum of the rows of ``admission`` (fewest nodes first), the number of entries
    below a log M is the index of the first rule whose own bound admits it.  A log M below
    the lowest is looked up as the lowest, any other as the next step up: the rule found is
    then admitted too (every bound holds for a smaller M).  The last column lies above every
    admitted log M: no rule (len(RULES)).
    """
    admission = np.maximum.accumulate(admission, axis=1)
    finite = admission[np.isfinite(admission)]
    low = np.floor(finite.min()) - 1.0
    steps = int(np.ceil((finite.max() + 1.0 - low) / _LOG_M_STEP)) + 1
    log_m = low + _LOG_M_STEP * np.arange(steps)
    table = np.array([np.searchsorted(row, log_m, side='left') for row in admission],
                     dtype=np.int8)
    return table, low


def _lookup_table(choice: np.ndarray) -> np.ndarray:
    """
    Return ``choice`` as the answers of ``choose_rules``, with a first row for grid index -1.

    Entries len(RULES) (no rule) become -1 (the panels), and so does the row added for the
    disc radii below the grid; the row of grid index k is then k + 1.
    """
    table = np.where(choice < len(RULES), choice, -1).astype(np.int8)
    return np.concatenate([np.full((1, choice.shape[1]), -1, np.int8), table])


@kernel
def disc_radius_case(d_top, s2):
    """
    Return delta = rho s2, the radius in y of the disc the bound is taken on.

    rho = min(d, 25) with d = (r - m2)/s2, lowered by a relative 1e-12 against rounding:
    beyond 25 kappa hardly decreases while M grows.
    """
    return min(d_top * (1.0 - 1e-12), _RHO_CAP * s2)


@kernel
def _disc_radii(rows):
    out = np.empty(rows.shape[1])
    for i in range(rows.shape[1]):
        out[i] = disc_radius_case(rows[D_TOP, i], rows[S2, i])
    return out


def disc_radius(geo: Geometry) -> np.ndarray:
    """Return ``disc_radius_case`` of every case."""
    return _disc_radii(geo.rows)


@kernel
def choose_rule(rows, i):
    """Return for case ``i`` the index into RULES of the fewest nodes proven, or -1 (panels)."""
    s2 = rows[S2, i]
    delta = disc_radius_case(rows[D_TOP, i], s2)
    row = grid_index_of(delta / s2)
    step = np.ceil((log_sup_case(rows[R, i], rows[M1, i], rows[M2, i], rows[S1, i],
                                 rows[D_TOP, i], delta) - _CHOICE_LOW) / _LOG_M_STEP)
    last = _LOOKUP.shape[1] - 1
    # No finite bound (NaN): the last column, no rule; below the grid (row -1): no rule.
    step = last if np.isnan(step) else max(min(step, last), 0.0)
    return _LOOKUP[row + 1, int(step)]


@kernel
def _rules_of(rows):
    out = np.empty(rows.shape[1], np.intp)
    for i in range(rows.shape[1]):
        out[i] = choose_rule(rows, i)
    return out


def choose_rules(geo: Geometry) -> np.ndarray:
    """Return per case the index into RULES of the fewest nodes proven, or -1 (panels)."""
    return _rules_of(geo.rows)


@kernel
def reflected_term_needed(rows, i, k):
    """
    Return whether RULES[k] keeps the reflected term for case ``i``.

    It is left out when b = -(h + m1)/s1 < -8.5 at every node, Phi(-8.5) = 1e-17: h is
    concave in y, so smallest at the outermost node on the side of the edge nearer to m2.
    The same arithmetic as the nodes of ``hermite_case``.
    """
    last = _NODES[k, _COUNTS[k] - 1]
    h = half_chord(rows[D_TOP, i], rows[R, i] + rows[M2, i], last * rows[S2, i])
    return (h + rows[M1, i]) / rows[S1, i] < _B_CUT


@kernel
def hermite_case(rows, i, k):
    """
    Return Q_n of F, or of 1 - F where the mean is inside: E[G(Z)] by RULES[k], case ``i``.

    y - m2 = s2 x at the nodes, h = sqrt((r - m2 - t)(r + m2 + t)) from the accurate
    r - m2.  The reflected term is left out where ``reflected_term_needed`` says so.
    """
    r, m1, m2, s1, s2, d_top, d0 = (rows[R, i], rows[M1, i], rows[M2, i], rows[S1, i],
                                    rows[S2, i], rows[D_TOP, i], rows[D0, i])
    quotient = s1 < QUOTIENT_SIGMA * r
    sign = -1.0 if rows[DIST, i] < r else 1.0
    reflected = reflected_term_needed(rows, i, k)
    total = 0.0
    for j in range(_COUNTS[k]):
        t = _NODES[k, j] * s2
        h = half_chord(d_top, r + m2, t)
        hmm = h_minus_m1(h, t, m1, m2, d0, quotient)
        total += _WEIGHTS[k, j] * twice_inner_factor(h, hmm, m1, s1, sign, reflected)
    return 0.5 * total


@kernel
def _hermite_all(rows, k):
    out = np.empty(rows.shape[1])
    for i in range(rows.shape[1]):
        out[i] = hermite_case(rows, i, k)
    return out


def hermite_integral(geo: Geometry, rule: HermiteRule) -> np.ndarray:
    """Return ``hermite_case`` of every case of ``geo`` with ``rule`` (one of RULES)."""
    return _hermite_all(geo.rows, _RULE_N.index(rule.n))


_RULE_ERRORS = _rule_errors()
_CHOICE, _CHOICE_LOW = _choice_table(admission_table())
_LOOKUP = _lookup_table(_CHOICE)
# The rules for the kernels: nodes and weights padded with zeros, and their counts.
_NODES = np.zeros((len(RULES), max(_RULE_N)))
_WEIGHTS = np.zeros((len(RULES), max(_RULE_N)))
for _k, _rule in enumerate(RULES):
    _NODES[_k, :_rule.n] = _rule.x
    _WEIGHTS[_k, :_rule.n] = _rule.w
_COUNTS = np.array(_RULE_N)
