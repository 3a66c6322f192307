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

import numpy as np
from scipy.special import gammainc, gammaincc, gammaln, ndtr

from .disc_geometry import by_rows, Geometry, h_minus_m1, twice_inner_factor

__all__ = ['admission_table', 'choose_rules', 'disc_radius', 'error_bound', 'grid_index',
           'grid_rho', 'hermite_integral', 'log_sup_inner_factor', 'reflected_term_needed',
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


def grid_index(rho: np.ndarray) -> np.ndarray:
    """Return the grid point below each rho (-1 below the grid, clipped at its top)."""
    with np.errstate(divide='ignore', invalid='ignore'):        # lowered against rounding
        k = rho * ((1.0 - 1e-12) / _GRID_START)
        np.log(k, out=k)
        k *= 1.0 / _GRID_STEP
        np.floor(k, out=k)
    np.minimum(k, _GRID_SIZE - 1, out=k)
    np.fmax(k, -1.0, out=k)                      # below the grid, or no log (NaN): -1
    return k.astype(np.intp)


def log_sup_inner_factor(geo: Geometry, delta: np.ndarray) -> np.ndarray:
    """
    Return an upper bound of log |F(h(y))| on the discs |y - m2| <= delta (module doc).

    For 0 < delta < r - m2; NaN or inf elsewhere.
    """
    r, m1, m2, s1 = geo.r, geo.m1, geo.m2, geo.s1
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        m2_sq = m2 * m2
        cos = 8.0 * delta
        cos *= delta
        cos += m2_sq
        np.sqrt(cos, out=cos)
        cos += m2
        np.divide(2.0 * delta, cos, out=cos)     # <= 1/sqrt(2)
        yv = delta * cos
        yv += m2
        yv *= delta
        sin = cos * cos
        np.subtract(1.0, sin, out=sin)
        yv *= np.sqrt(sin, out=sin)              # (m2 + delta cos) delta sin
        im2 = geo.d_top - delta
        im2 *= (r + m2) + delta
        np.divide(yv * yv, im2, out=im2)
        np.minimum(yv, im2, out=im2)
        h_max = 2.0 * delta
        h_max *= delta
        h_max += r * r
        reach = r + delta
        reach *= reach
        reach -= m2_sq
        np.minimum(h_max, reach, out=h_max)
        np.sqrt(h_max, out=h_max)
        inv_var = s1 * s1
        np.divide(0.5, inv_var, out=inv_var)
        x = im2                                  # X and K of the module docstring
        x *= inv_var
        k = m1 - h_max
        np.maximum(k, 0.0, out=k)
        k *= k
        k *= inv_var
        near = x - k
        close = np.flatnonzero(m1 < h_max)       # there log(e**x + 1), only where needed
        if close.size:
            x_close = x.take(close)
            near[close] = x_close + np.log1p(np.exp(-x_close))
        bound = _SQRT_2_OVER_PI * h_max
        bound /= s1
        np.log(bound, out=bound)
        bound += x
        bound -= k
        return np.minimum(near, bound, out=near)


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


def choose_rules(geo: Geometry) -> np.ndarray:
    """Return per case the index into RULES of the fewest nodes proven, or -1 (panels)."""
    delta = disc_radius(geo)
    row = grid_index(delta / geo.s2)
    width = _CHOICE.shape[1]
    with np.errstate(invalid='ignore'):
        step = log_sup_inner_factor(geo, delta)
        step -= _CHOICE_LOW
        step /= _LOG_M_STEP
        np.ceil(step, out=step)
    # No finite bound (NaN): the last column, no rule; below the grid (row -1): no rule.
    np.fmin(step, width - 1, out=step)
    np.maximum(step, 0, out=step)
    row += 1
    row *= width
    row += step.astype(np.intp)
    return _LOOKUP.ravel().take(row)


def disc_radius(geo: Geometry) -> np.ndarray:
    """
    Return delta = rho s2, the radius in y of the disc the bound is taken on.

    rho = min(d, 25) with d = (r - m2)/s2, lowered by a relative 1e-12 against rounding:
    beyond 25 kappa hardly decreases while M grows.
    """
    return np.minimum(geo.d_top * (1.0 - 1e-12), _RHO_CAP * geo.s2)


def hermite_integral(geo: Geometry, rule: HermiteRule,
                     reflected: np.ndarray | None = None) -> np.ndarray:
    """
    Return Q_n of F, or of 1 - F where the mean is inside: E[G(Z)] by the rule.

    y - m2 = s2 x at the nodes, h = sqrt((r - m2 - t)(r + m2 + t)) from the accurate
    r - m2.  The reflected term is left out where ``reflected_term_needed`` says so (or
    ``reflected``, its value when the caller has it); the callers put the cases that keep
    it last, so that they are a view.  Nodes along the rows, cases along the columns (long
    contiguous inner loops).
    """
    t = by_rows(np.multiply, rule.x[:, None], geo.s2, np.empty((rule.n, len(geo))))
    h = _half_chord(geo, t)
    hmm = h_minus_m1(h, t, geo.m1, geo.m2, geo.d0, geo.quotient)
    if reflected is None:
        reflected = reflected_term_needed(geo, rule.x[-1])
    reflected = _as_last_columns(reflected)
    val = twice_inner_factor(h, hmm, geo.m1, geo.s1, geo.sign, reflected)
    # einsum, not @: the matrix product wakes OpenBLAS's threads, which then spin.
    return 0.5 * np.einsum('j,ji->i', rule.w, val)


def reflected_term_needed(geo: Geometry, last_node: float | np.ndarray) -> np.ndarray:
    """
    Return per case whether a rule with largest node ``last_node`` keeps the reflected term.

    It is left out when b = -(h + m1)/s1 < -8.5 at every node, Phi(-8.5) = 1e-17: h is
    concave in y, so smallest at the outermost node on the side of the edge nearer to m2.
    The same arithmetic as the nodes of ``hermite_integral``.
    """
    h = _half_chord(geo, last_node * geo.s2)
    h += geo.m1
    h /= geo.s1
    return h < _B_CUT


def _half_chord(geo: Geometry, t: np.ndarray) -> np.ndarray:
    """Return h = sqrt((r - m2 - t)(r + m2 + t)) at y - m2 = t, from the accurate r - m2."""
    if t.ndim == 1:
        h = geo.d_top - t
        top = geo.r + geo.m2
        top += t
    else:                                        # nodes x cases
        h = by_rows(np.subtract, geo.d_top, t, np.empty_like(t))
        top = by_rows(np.add, geo.r + geo.m2, t, np.empty_like(t))
    h *= top
    return np.sqrt(h, out=h)


def _as_last_columns(mask: np.ndarray) -> bool | slice | np.ndarray:
    """Return ``mask`` as False, True or a slice where it selects none, all or a suffix."""
    start = mask.size - np.count_nonzero(mask)
    if start == mask.size:
        return False
    return slice(start, None) if mask[start:].all() else mask


_RULE_ERRORS = _rule_errors()
_CHOICE, _CHOICE_LOW = _choice_table(admission_table())
_LOOKUP = _lookup_table(_CHOICE)
