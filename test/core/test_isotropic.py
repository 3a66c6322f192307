"""
P_H of an isotropic covariance in closed form (core/probability/isotropic.py).

Against two independent references: the project's 30-digit quadrature of P_H
(references/disc_mpmath.py, its values kept in test/data/disc_references.json), to 1e-15
absolute over a grid that spans the whole range the kernel takes (r / s from 1e-17 to 24,
the mean up to 9 sigmas either side of the circle, P down to 1e-52); and, for the relative
error where P is tiny (where the quadrature's own cancellation costs it digits at a small
r / s), the Poisson series of 1 - Q_1 summed in 50-digit arithmetic with a generous fixed
truncation.  Then the routing: disc_probability
takes the closed form only for exactly isotropic covariances its Gauss-Hermite rules do not
take, and every other case, nearly isotropic or beyond the kernel's range, keeps to the
reference through the panels.
"""

import math

import disc_references
from drone_risk_ros.core.probability.disc import disc_probability
from drone_risk_ros.core.probability.isotropic import (isotropic_probability, MAX_XY,
                                                       poisson_exceeds)
import numpy as np
from plain_python import run_without_jit
import pytest

ABS = 1e-15           # absolute error against the 30-digit reference
REL = 1e-14           # relative error where P < 1e-3, against the 50-digit series
# r / s and (|m| - r) / s of the grid: every regime of the series, P from 1e-52 to 1 - 1e-19.
B_GRID = (1e-17, 1e-8, 1e-3, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 13.0, 17.32, 20.0, 24.0)
OFFSETS = (-9.0, -5.0, -2.0, -0.5, 0.0, 0.5, 2.0, 5.0, 9.0)


def _mp():
    """Return mpmath, or skip the calling test."""
    return pytest.importorskip('mpmath')


def _grid():
    """
    Return the grid's cases (mx, my, var, radius), in units spread over 1e-150 ... 1e150.

    The mean's direction and the scale vary from case to case: the kernel scales by powers of
    two and must not depend on either.
    """
    cases = []
    rng = np.random.default_rng(19)
    for b in B_GRID:
        for offset in OFFSETS:
            a = b + offset
            if a < 0.0 or 0.5 * (a * a + b * b) > MAX_XY:
                continue
            scale = 10.0 ** rng.uniform(-150.0, 150.0)
            angle = rng.uniform(0.0, 2.0 * math.pi)
            s = scale * rng.uniform(0.5, 2.0)
            cases.append((a * s * math.cos(angle), a * s * math.sin(angle), s * s, b * s))
    return cases


def _series(x, y):
    """
    Return 1 - Q_1 = P(N_y > N_x) in 50-digit arithmetic (x, y: mpmath numbers).

    sum over j of Pois(j; y) P(N_x < j), summed to j = max(x, y) + 40 sqrt(max(x, y)) + 100:
    the terms left out are below 1e-300 of the sum.
    """
    mp = _mp()
    with mp.workdps(50):
        terms = int(max(x, y) + 40 * mp.sqrt(max(x, y)) + 100)
        px, py = mp.exp(-x), mp.exp(-y)
        below, total = mp.mpf(0), mp.mpf(0)
        for j in range(terms):
            total += py * below
            below += px
            px, py = px * x / (j + 1), py * y / (j + 1)
        return total


def _series_reference(mx, my, var, radius):
    """Return ``_series`` of x = |m|**2 / (2 var), y = r**2 / (2 var) (the inputs exactly)."""
    mp = _mp()
    with mp.workdps(50):
        var = mp.mpf(var)
        return _series((mp.mpf(mx) ** 2 + mp.mpf(my) ** 2) / (2 * var),
                       mp.mpf(radius) ** 2 / (2 * var))


def test_grid_within_1e_15_of_the_30_digit_reference():
    """Over the whole grid, tails included, to 1e-15 absolute."""
    _mp()
    worst = 0.0
    for mx, my, var, radius in _grid():
        p = isotropic_probability(mx, my, var, radius)
        ref = float(disc_references.reference((mx, my), ((var, 0.0), (0.0, var)), radius))
        assert 0.0 <= p <= 1.0
        worst = max(worst, abs(p - ref))
    assert worst <= ABS, worst


def test_tiny_probabilities_to_a_small_relative_error():
    """
    The series itself, where P < 1e-3 (down to 1e-52): relative error below 1e-14.

    For x and y as given (doubles), against the 50-digit sum at the same x and y.
    """
    mp = _mp()
    tiny = 0
    for b in B_GRID:
        for offset in OFFSETS:
            a = b + offset
            x, y = 0.5 * a * a, 0.5 * b * b
            if a < 0.0 or x + y > MAX_XY:
                continue
            ref = float(_series(mp.mpf(x), mp.mpf(y)))
            if ref < 1e-3:
                tiny += 1
                assert abs(poisson_exceeds(x, y) - ref) <= REL * ref, (a, b)
    assert tiny > 30


def test_tiny_probabilities_within_the_rounding_of_x_and_y():
    """
    From the inputs: the relative error adds that of rounding x and y to doubles.

    Each is rounded once (relative error eps/2), which moves ln P by about |a - b| (a + b)
    eps / 4 in the tails (ln P ~ -(a - b)**2 / 2): a condition of the problem in x and y.
    """
    eps = np.finfo(float).eps
    tiny = 0
    for mx, my, var, radius in _grid():
        ref = float(_series_reference(mx, my, var, radius))
        if ref >= 1e-3:
            continue
        tiny += 1
        a, b = math.hypot(mx, my) / math.sqrt(var), radius / math.sqrt(var)
        bound = REL + abs(a - b) * (a + b) * eps / 4
        p = isotropic_probability(mx, my, var, radius)
        assert abs(p - ref) <= bound * ref, (a, b, p, ref)
    assert tiny > 30


def test_the_series_reference_is_the_disc_probability():
    """The 50-digit series and the 30-digit quadrature agree where r / s is not tiny."""
    for mx, my, var, radius in _grid()[::5]:
        if radius * radius < 1e-6 * var:
            continue       # (there the quadrature loses digits to cancellation, not P)
        series = _series_reference(mx, my, var, radius)
        quadrature = disc_references.reference((mx, my), ((var, 0.0), (0.0, var)), radius)
        assert abs(series - quadrature) <= 1e-25 + 1e-12 * series


def test_at_the_edge_of_its_range_and_beyond():
    """Up to x + y = MAX_XY the series is taken (its longest); beyond it -1, for the panels."""
    _mp()
    b = math.sqrt(MAX_XY)                        # x + y = MAX_XY at a = b
    for a in (b - 3.0, b - 1e-3):
        p = isotropic_probability(a, 0.0, 1.0, b)
        ref = float(disc_references.reference((a, 0.0), ((1.0, 0.0), (0.0, 1.0)), b))
        assert abs(p - ref) <= ABS, (a, p, ref)
    assert isotropic_probability(b + 1e-3, 0.0, 1.0, b) == -1.0
    assert isotropic_probability(0.0, 0.0, 1.0, math.inf) == -1.0


def _routed_cases():
    """
    Return cases (mean, cov, radius) the Gauss-Hermite rules leave to another method.

    Unit variance, r / s and (|m| - r) / s as listed; the last two beyond the kernel's range.
    """
    geometry = ((12.0, -0.5), (12.0, 0.0), (12.0, 3.0), (3.0, -2.0), (3.0, 1.0), (0.5, 0.2),
                (30.0, 0.0), (30.0, -4.0))
    radius = np.array([b for b, _ in geometry])
    dist = np.array([b + offset for b, offset in geometry])
    mean = np.stack((0.6 * dist, -0.8 * dist), axis=-1)
    cov = np.broadcast_to(np.eye(2), (radius.size, 2, 2)).copy()
    return mean, cov, radius


def test_disc_probability_takes_the_closed_form_only_for_isotropic_covariances():
    """
    Exactly isotropic: the closed form, bit for bit; nearly isotropic or out of range: panels.

    All of them within 1e-15 of the reference (the panels' own error here is below that).
    """
    _mp()
    mean, cov, radius = _routed_cases()
    p = disc_probability(mean, cov, radius)
    closed = np.array([isotropic_probability(m[0], m[1], 1.0, r) for m, r in zip(mean, radius)])
    inside = closed >= 0.0
    assert inside.sum() == 6 and not inside[-2:].any()
    np.testing.assert_array_equal(p[inside], closed[inside])
    near = cov.copy()
    near[:, 1, 1] *= 1.0 + 2.0 ** -52             # one ulp off isotropic: the panels
    near_p = disc_probability(mean, near, radius)
    assert not np.array_equal(near_p[inside], closed[inside])
    for k in range(radius.size):
        for value, c in ((p[k], cov[k]), (near_p[k], near[k])):
            ref = float(disc_references.reference(mean[k], c, radius[k]))
            assert abs(value - ref) <= ABS, (k, value, ref)


_PLAIN_CHILD = """
import sys
import numpy as np
from drone_risk_ros.core.probability.isotropic import isotropic_probability
cases = np.load(sys.argv[1])
np.save(sys.argv[2], np.array([isotropic_probability(*c) for c in cases]))
"""


def test_jit_and_plain_python_agree(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs the same kernel as plain Python, to 1e-15 (in its own process)."""
    cases = np.array(_grid())
    np.save(tmp_path / 'in.npy', cases)
    run_without_jit(_PLAIN_CHILD, str(tmp_path / 'in.npy'), str(tmp_path / 'out.npy'))
    plain = np.load(tmp_path / 'out.npy')
    jit = np.array([isotropic_probability(*c) for c in cases])
    np.testing.assert_allclose(jit, plain, rtol=1e-15, atol=1e-15)
