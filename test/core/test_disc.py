"""
P_H, the 2-D Gaussian mass of a disc: accuracy against independent references.

The main reference integrates along the MAJOR principal axis (the module integrates along the
minor one, in another variable and with other panels) with mpmath at 30 digits and adaptive
tanh-sinh quadrature; circular covariances are also checked against the noncentral
chi-square CDF (Marcum Q) of scipy.  The parts of the method are checked on their own: the
double-double arithmetic against exact rationals, the principal frame against mpmath, and
the a-priori bound of the Gauss-Hermite path against functions with known expectation and
known bounds in the complex plane, and at each rule's admission threshold against mpmath.

The 30-digit references of the cases are computed once, by ``python test/disc_references.py``,
and kept in test/data/disc_references.json; a sample of them is computed afresh on every run.
mpmath is optional (a ROS workspace installed by rosdep may lack it): the tests that need
the reference are then skipped, the others still run.
"""

from fractions import Fraction
import functools
import math
import os

import disc_mpmath
import disc_references
from drone_risk_ros.core.probability import disc_geometry, double_double as dd
from drone_risk_ros.core.probability import hermite as disc_hermite
from drone_risk_ros.core.probability.disc import disc_probability
from drone_risk_ros.core.probability.panels import panel_integral
from hypothesis import given, settings, strategies as st
import numpy as np
from plain_python import run_without_jit
import pytest
from scipy.special import erfc, erfcx
from scipy.stats import ncx2

TOL = 1e-10          # the hard guarantee: absolute error against a high-precision reference
LEVEL = 1e-14        # what the module documents and the tests of its fast paths ask for


def _mp():
    """Return mpmath, or skip the calling test."""
    return pytest.importorskip('mpmath')


# ------------------------------------------------------------------ 30-digit reference
def reference(mean, cov, radius):
    """Return the 30-digit reference of references/disc_mpmath.py (skip without mpmath)."""
    _mp()
    return disc_references.reference(mean, cov, radius)


# ------------------------------------------------------------------------- test cases
def _cov(s1, s2, angle):
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    cov = rot @ np.diag([s1 * s1, s2 * s2]) @ rot.T
    return 0.5 * (cov + cov.T)


def _stress_cases(n=200, seed=20240611):
    """
    Return the random stress set.

    Log-uniform sigma/r in [1e-6, 1e6], aspect up to 1e6, rotations, means up to 50 sigma
    and around the edge (in units of the major, the minor and the along-mean sigma).
    """
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n):
        r = 10 ** rng.uniform(-3, 4)
        s1 = r * 10 ** rng.uniform(-6, 6)
        aspect = (1.0, 1.0 + 1e-9, 1e6, 10 ** rng.uniform(0, 6))[rng.integers(4)]
        angle = rng.uniform(0, np.pi) if rng.random() < 0.8 else rng.integers(4) * np.pi / 2
        cov = _cov(s1, s1 / aspect, angle)
        beta = angle + (0.0, np.pi / 2, rng.uniform(0, 2 * np.pi),
                        rng.normal(0, 1e-3))[rng.integers(4)]
        u = np.array([np.cos(beta), np.sin(beta)])
        su = np.sqrt(u @ cov @ u)
        kind = rng.integers(6)
        if kind == 0:
            d = r
        elif kind == 1:
            d = r + su * rng.uniform(-12, 12)
        elif kind == 2:
            d = r + s1 / aspect * rng.uniform(-12, 12)
        elif kind == 3:
            d = r + s1 * rng.uniform(-12, 12)
        elif kind == 4:
            d = s1 * rng.uniform(0, 50)
        else:
            d = r * rng.uniform(0, 3)
        cases.append((abs(d) * u, cov, r))
    return cases


def _named_cases():
    """Each degenerate or extreme geometry, by name."""
    eye = np.eye(2)
    diag = np.diag
    cases = {
        'zero cov inside': ([0.3, -0.4], 0 * eye, 1.0),
        'zero cov outside': ([0.8, 0.7], 0 * eye, 1.0),
        'zero cov on the circle (open disc: 0)': ([0.6, 0.8], 0 * eye, 1.0),
        'radius 0': ([0.0, 0.0], eye, 0.0),
        'radius 0, zero cov at the centre': ([0.0, 0.0], 0 * eye, 0.0),
        'rank 1 along x': ([0.3, 0.5], diag([0.04, 0.0]), 1.0),
        'rank 1 at 45 deg': ([0.3, 0.5], np.full((2, 2), 0.02), 1.0),
        'rank 1, line misses the disc': ([0.3, 1.5], diag([4.0, 0.0]), 1.0),
        'rank 1, line through the centre, huge sigma': ([0.0, 0.0], diag([0.0, 1e12]), 1.0),
        'sigma/r 1e-6 at the centre': ([0.0, 0.0], 1e-12 * eye, 1.0),
        'sigma/r 1e-6 on the edge': ([0.0, 1.0], 1e-12 * eye, 1.0),
        'sigma/r 1e-6 3 sigma inside': ([0.6, 0.8 - 3e-6], 1e-12 * eye, 1.0),
        'sigma/r 1e6 at the centre': ([0.0, 0.0], 1e12 * eye, 1.0),
        'sigma/r 1e6, mean 50 sigma away': ([5e7, 0.0], 1e12 * eye, 1.0),
        'mean 50 sigma away': ([0.0, 1.0 + 50e-2], 1e-4 * eye, 1.0),
        'mean 50 sigma (ellipse) away': ([3.0, 4.0], _cov(0.1, 0.01, 0.3), 0.1),
        'aspect 1e6, tangent to the edge': ([0.0, 1.0], diag([1e-2, 1e-14]), 1.0),
        'aspect 1e6, normal to the edge': ([1.0, 0.0], diag([1e-2, 1e-14]), 1.0),
        'aspect 1e6 rotated, on the edge': ([0.6, 0.8], _cov(0.1, 1e-7, 0.7), 1.0),
        'aspect 1e6, huge': ([0.5, 0.5], _cov(1e4, 1e-2, 1.1), 1.0),
        'aspect 1e6, tiny, on the edge': ([0.0, 1.0 - 1e-12], diag([1e-12, 1e-24]), 1.0),
        'aspect 1e6, minor 1e-12 r, across the edge': ([1e-7, 1.0], _cov(1e-6, 1e-12, 0.2), 1.0),
        'circle, mean at the edge': ([1.0, 0.0], 0.01 * eye, 1.0),
        'near-circular, far': ([-0.0496, -0.078], _cov(0.0172, 0.0172 * (1 + 1e-15), 0.3),
                               0.0215),
        'large radius, m and sigma in km': ([2500.0, -1200.0], _cov(300.0, 5.0, 2.0), 600.0),
        # The mean exactly on the circle along the minor axis: the panel window once ended
        # at theta offset +pi instead of -pi (P = 0 for 8.3e-3, 2.0e-3 for 1.0e-7).
        'nearly round, sigma/r 7.7, mean on the circle': (
            [-568.7778958983281, -787.9786324104506],
            [[56287937.20975923, -0.05342419438094829],
             [-0.05342419438094829, 56287937.17430853]], 971.8120291486277),
        'aspect 32, sigma/r 1e4, mean on the circle': (
            [-0.1383991043526347, -0.5715224739320777],
            [[51464847.74598326, -12449715.452147752],
             [-12449715.452147752, 3068250.5596188796]], 0.5880410277311048),
    }
    return {k: (np.array(m, float), np.array(c, float), float(r))
            for k, (m, c, r) in cases.items()}


NAMED = _named_cases()


@functools.lru_cache(maxsize=None)
def _stress_inputs():
    cases = _stress_cases()
    return (np.array([c[0] for c in cases]), np.array([c[1] for c in cases]),
            np.array([c[2] for c in cases]))


@functools.lru_cache(maxsize=None)
def _stress_reference():
    return np.array([float(reference(*c)) for c in _stress_cases()])


# ------------------------------------------------------------------------------- accuracy
def test_stress_set_within_1e_10_of_the_30_digit_reference():
    mean, cov, radius = _stress_inputs()
    ref = _stress_reference()
    p = disc_probability(mean, cov, radius)       # one vectorised call
    err = np.abs(p - ref)
    worst = int(np.argmax(err))
    assert err[worst] <= TOL, (worst, mean[worst], cov[worst], radius[worst], p[worst])
    # The set does exercise the whole range: small and large P, and every regime.
    assert np.sum((ref > 1e-6) & (ref < 1 - 1e-6)) > 80
    assert np.sum(ref < 1e-12) > 10 and np.sum(ref > 1 - 1e-12) > 5


def test_the_reference_file_is_what_disc_mpmath_computes():
    """
    A spread sample of test/data/disc_references.json, computed afresh, to 25 digits.

    And the file holds every case of the stress set and the named cases (disc_references.py
    writes it anew).
    """
    mp = _mp()
    if os.environ.get(disc_references.RECORD):
        pytest.skip('the file is being written anew')
    table = disc_references.table()
    names = sorted(table)
    assert len(names) > 300
    for name in names[::len(names) // 12]:
        fresh = disc_mpmath.reference(*disc_references.inputs(name))
        with mp.workdps(35):
            assert abs(mp.mpf(table[name]) - fresh) <= mp.mpf('1e-25') * abs(fresh), name
    cases = _stress_cases() + list(NAMED.values())
    missing = [disc_references.key(*c) for c in cases if disc_references.key(*c) not in table]
    assert not missing, f'{len(missing)} cases missing: python test/disc_references.py'


@pytest.mark.parametrize('name', sorted(NAMED))
def test_named_cases_within_1e_10_of_the_reference(name):
    mean, cov, radius = NAMED[name]
    p = disc_probability(mean, cov, radius)
    assert p.shape == ()
    assert abs(float(p) - float(reference(mean, cov, radius))) <= TOL


def test_huge_sigma_with_the_mean_on_the_circle():
    """
    A huge, nearly round Gaussian centred on the circle: P = r**2 / (2 sqrt(det C)).

    (The density varies by 2 r**2 / sigma**2 = 1e-10 of itself over the disc.)  The mean is
    exactly on the circle in floats and along the minor axis: the panels are anchored on
    the edge, where the window end at y = -r once came out at theta offset +pi, not -pi.
    """
    mean = np.array([-846.0961725690631, 1471.8948509394047])
    cov = np.array([[7.1135303124181416e16, 61470189.36627189],
                    [61470189.36627189, 7.113530305258118e16]])
    radius = 1697.749447197068
    assert np.hypot(*mean) == radius
    swap = np.array([[0.0, 1.0], [1.0, 0.0]])
    for t in (np.eye(2), -np.eye(2), swap, np.diag([1.0, -1.0])):   # exact in floats
        m, c = t @ mean, t @ cov @ t.T
        expected = radius ** 2 / (2.0 * np.sqrt(np.linalg.det(c)))
        assert abs(disc_probability(m, c, radius) - expected) <= 1e-20


def test_degenerate_cases_exact():
    for name, expected in [('zero cov inside', 1.0), ('zero cov outside', 0.0),
                           ('zero cov on the circle (open disc: 0)', 0.0), ('radius 0', 0.0),
                           ('radius 0, zero cov at the centre', 0.0),
                           ('rank 1, line misses the disc', 0.0)]:
        assert disc_probability(*NAMED[name]) == expected, name


def test_rank_one_is_the_chord_formula():
    """A 1-D Gaussian along a line: Phi((h - m1)/s) - Phi((-h - m1)/s), h the half chord."""
    s, m1, m2, r = 0.3, 0.2, 0.6, 1.0
    h = np.sqrt(r * r - m2 * m2)
    mp = _mp()
    with mp.workdps(30):
        exact = float(disc_mpmath.phi((h - m1) / s) - disc_mpmath.phi((-h - m1) / s))
    for angle in (0.0, 0.4, np.pi / 2, 2.0):
        c, sn = np.cos(angle), np.sin(angle)
        mean = np.array([m1 * c - m2 * sn, m1 * sn + m2 * c])
        cov = s * s * np.outer([c, sn], [c, sn])
        assert abs(disc_probability(mean, cov, r) - exact) <= 1e-12


@pytest.mark.parametrize('sigma', [1e-5, 1e-4, 1e-2, 0.3, 1.0, 3.0, 1e2, 1e4, 1e6])
def test_circular_against_noncentral_chi_square(sigma):
    """
    Circular covariance: P = F_ncx2(r^2/s^2; 2, |m|^2/s^2) = 1 - Q_1(|m|/s, r/s).

    (scipy's ncx2 returns NaN for a noncentrality near 1e12: sigma/r stops at 1e-5 here.
    scipy 1.15 and older, Ubuntu noble's 1.11 among them, raise OverflowError for a
    noncentrality above about 340 (18.5 sigmas) at a small r / sigma: the point far away
    is 12 sigmas out, beyond the 9 at which P_H is pruned to 0.)
    """
    r = 1.0
    dist = np.array([0.0, 0.5, 1 - 3 * sigma, 1.0, 1 + 3 * sigma, 2.0, 12 * sigma])
    dist = dist[dist >= 0]
    ang = np.linspace(0.1, 6.0, dist.size)
    mean = np.stack([dist * np.cos(ang), dist * np.sin(ang)], axis=-1)
    cov = np.broadcast_to(sigma * sigma * np.eye(2), (dist.size, 2, 2))
    p = disc_probability(mean, cov, r)
    expected = ncx2.cdf(r * r / sigma ** 2, 2, dist ** 2 / sigma ** 2)
    assert np.all(np.isfinite(expected))
    np.testing.assert_allclose(p, expected, rtol=0, atol=TOL)


# ----------------------------------------------------------------------------- properties
finite = {'allow_nan': False, 'allow_infinity': False}
geometry = st.tuples(
    st.floats(-3, 3, **finite), st.floats(-3, 3, **finite),        # log10 sigma1 / r
    st.floats(0, 3, **finite), st.floats(0, np.pi, **finite),      # log10 aspect, angle
    st.floats(-4, 4, **finite), st.floats(-4, 4, **finite),        # mean / r
    st.floats(-2, 2, **finite))                                    # log10 r


def _case(g):
    ls1, _, lasp, angle, mx, my, lr = g
    r = 10 ** lr
    s1 = r * 10 ** ls1
    return np.array([mx, my]) * r, _cov(s1, s1 / 10 ** lasp, angle), r


@settings(max_examples=200, deadline=None)
@given(geometry)
def test_probability_is_in_the_unit_interval(g):
    p = disc_probability(*_case(g))
    assert 0.0 <= p <= 1.0


@settings(max_examples=150, deadline=None)
@given(geometry, st.floats(0, 2 * np.pi, **finite))
def test_rotation_invariance(g, phi):
    mean, cov, r = _case(g)
    # Exact rotations by quarter turns and the reflection: same floats, permuted.
    quarter = np.array([[0.0, -1.0], [1.0, 0.0]])
    flip = np.array([[1.0, 0.0], [0.0, -1.0]])
    p = disc_probability(mean, cov, r)
    for t in (quarter, quarter @ quarter, flip, flip @ quarter):
        assert abs(disc_probability(t @ mean, t @ cov @ t.T, r) - p) <= 1e-13
    # Any rotation: the rotated floats are a slightly different problem (rounding of the
    # mean by eps |m| moves P by up to eps |m| / sigma_min).
    c, s = np.cos(phi), np.sin(phi)
    rot = np.array([[c, -s], [s, c]])
    sigma_min = np.sqrt(max(np.linalg.eigvalsh(cov)[0], 1e-300))
    slack = 1e-13 + 1e-15 * (np.linalg.norm(mean) + r) / sigma_min
    assert abs(disc_probability(rot @ mean, rot @ cov @ rot.T, r) - p) <= slack


@settings(max_examples=150, deadline=None)
@given(geometry, st.lists(st.floats(0, 5, **finite), min_size=2, max_size=8))
def test_monotone_in_radius(g, radii):
    mean, cov, r = _case(g)
    radii = np.sort(np.array(radii)) * r
    p = disc_probability(mean, cov, radii)       # radius broadcast over the cases
    assert np.all(np.diff(p) >= -1e-13)


# ------------------------------------------------------------------ vectorisation and API
def test_broadcasting_and_shapes():
    rng = np.random.default_rng(3)
    mean = rng.normal(size=(3, 4, 2))
    cov = _cov(0.7, 0.2, 0.5)                       # one covariance for all cases
    radius = np.array([0.5, 1.0, 2.0, 0.0])         # broadcast along the last axis
    p = disc_probability(mean, cov, radius)
    assert p.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            assert abs(p[i, j] - disc_probability(mean[i, j], cov, radius[j])) <= 1e-15
    assert disc_probability(np.zeros((0, 2)), np.zeros((0, 2, 2)), 1.0).shape == (0,)


def test_one_call_equals_case_by_case():
    mean, cov, radius = _stress_inputs()
    p = disc_probability(mean, cov, radius)
    for k in range(0, len(radius), 7):
        assert abs(disc_probability(mean[k], cov[k], radius[k]) - p[k]) <= 1e-15


@pytest.mark.parametrize('mean, cov, radius, match', [
    ([np.nan, 0.0], np.eye(2), 1.0, 'finite'),
    ([0.0, 0.0], [[np.inf, 0.0], [0.0, 1.0]], 1.0, 'finite'),
    ([0.0, 0.0], np.eye(2), np.nan, 'finite'),
    ([0.0, 0.0], np.eye(2), -1.0, 'radius'),
    ([0.0, 0.0], [[1.0, 0.5], [0.0, 1.0]], 1.0, 'symmetric'),
    ([0.0, 0.0], [[1.0, 2.0], [2.0, 1.0]], 1.0, 'semi-definite'),
    ([0.0, 0.0], [[-1.0, 0.0], [0.0, 1.0]], 1.0, 'semi-definite'),
    ([0.0, 0.0, 0.0], np.eye(2), 1.0, 'shape'),
    ([0.0, 0.0], np.eye(3), 1.0, 'shape'),
])
def test_invalid_input_raises_value_error(mean, cov, radius, match):
    with pytest.raises(ValueError, match=match):
        disc_probability(np.array(mean), np.array(cov), radius)


@pytest.mark.parametrize('k', [2.0 ** -400, 2.0 ** -100, 2.0 ** 100, 2.0 ** 450])
def test_exact_rescaling_and_extreme_magnitudes(k):
    """Scaling mean, sigma and r by a power of two changes nothing, even near the limits."""
    mean, cov, radius = _stress_inputs()
    with np.errstate(all='ignore'):
        mk, ck, rk = mean * k, cov * k * k, radius * k
        # The cases whose scaled inputs are exact (no overflow, no underflow).
        ok = (np.all(mk / k == mean, axis=1) & np.all(ck / k / k == cov, axis=(1, 2))
              & (rk / k == radius))
    assert ok.sum() > 20
    p = disc_probability(mean[ok], cov[ok], radius[ok])
    with np.errstate(over='raise', invalid='raise', divide='raise'):
        pk = disc_probability(mk[ok], ck[ok], rk[ok])
    np.testing.assert_array_equal(pk, p)


def test_rounding_level_negative_eigenvalue_is_accepted():
    """A rank-1 covariance built in floating point may have det slightly below 0."""
    v = np.array([np.cos(0.3), np.sin(0.3)])
    cov = 0.04 * np.outer(v, v)
    cov[0, 0] *= 1 - 1e-15
    p = disc_probability(np.array([0.1, 0.2]), cov, 1.0)
    assert 0.0 < p < 1.0


# ------------------------------------------------------------- double-double arithmetic
def _doubles(n, seed, exponents=200):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, n) * 2.0 ** rng.integers(-exponents, exponents, n)


def _double_doubles(n, seed):
    """Return normalised double-doubles (hi, lo), |lo| <= ulp(hi) / 2."""
    hi = _doubles(n, seed)
    lo = np.random.default_rng(seed + 1).uniform(-0.5, 0.5, n) * np.spacing(hi)
    s = hi + lo
    return s, lo - (s - hi)


def test_error_free_transformations_are_exact():
    """two_sum, two_prod and two_square return the rounding error exactly (rationals)."""
    a = _doubles(400, 1)
    b = _doubles(400, 2)
    b[:100] = -a[:100] * (1.0 + 2.0 ** -40)             # cancellation
    b[100:150] = a[100:150] * 2.0 ** -60                # far apart
    s, e = dd.two_sum(a, b)
    p, f = dd.two_prod(a, b)
    q, g = dd.two_square(a)
    for i in range(a.size):
        x, y = Fraction(a[i]), Fraction(b[i])
        assert Fraction(s[i]) + Fraction(e[i]) == x + y
        assert Fraction(p[i]) + Fraction(f[i]) == x * y
        assert Fraction(q[i]) + Fraction(g[i]) == x * x


def test_double_double_operations_carry_twice_the_precision():
    """Relative errors of about 2**-104 against exact rationals (sums: of |x| + |y|)."""
    x = _double_doubles(300, 3)
    y = _double_doubles(300, 5)
    y[0][:80], y[1][:80] = -x[0][:80] * (1 + 2.0 ** -30), -x[1][:80]   # cancellation
    b = _doubles(300, 7)
    pos = (np.abs(x[0]), np.where(x[0] < 0, -x[1], x[1]))
    results = {'add': dd.add(x, y), 'mul': dd.mul(x, y), 'mul_double': dd.mul_double(x, b),
               'square': dd.square(x), 'div': dd.div(x, y), 'sqrt': dd.sqrt(pos)}
    bound = Fraction(2) ** -100
    for i in range(x[0].size):
        fx = Fraction(x[0][i]) + Fraction(x[1][i])
        fy = Fraction(y[0][i]) + Fraction(y[1][i])
        fb = Fraction(b[i])
        exact = {'add': (fx + fy, abs(fx) + abs(fy)), 'mul': (fx * fy, abs(fx * fy)),
                 'mul_double': (fx * fb, abs(fx * fb)), 'square': (fx * fx, fx * fx),
                 'div': (fx / fy, abs(fx / fy))}
        for name, (value, scale) in exact.items():
            got = Fraction(results[name][0][i]) + Fraction(results[name][1][i])
            assert abs(got - value) <= bound * scale, name
        root = Fraction(results['sqrt'][0][i]) + Fraction(results['sqrt'][1][i])
        assert abs(root * root - abs(fx)) <= 2 * bound * abs(fx)    # relative 2**-100


# ------------------------------------------------------------------- principal frame
def _frame_cases(n=40, seed=11):
    """Thin and round ellipses, rotated, with the mean a few minor sigmas from the edge."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        s1 = 10 ** rng.uniform(-3, 0)
        exponent = rng.choice([0.0, 1e-9, rng.uniform(0.5, 3), rng.uniform(3, 9),
                               rng.uniform(3, 9)])
        s2 = s1 * 10 ** -exponent
        angle = rng.uniform(0, np.pi)
        m1 = rng.uniform(-2, 2) * s1
        m2 = 1.0 - rng.uniform(-5, 5) * s2
        c, s = np.cos(angle), np.sin(angle)
        out.append((np.array([m1 * c - m2 * s, m1 * s + m2 * c]), _cov(s1, s2, angle)))
    return out


def test_principal_frame_against_a_30_digit_eigen_decomposition():
    """
    Check that r - m2 is right at the scale of the minor sigma, even for s2/r = 1e-12.

    Where s1 and s2 are close the axes themselves are ill-conditioned (and irrelevant: the
    density hardly depends on them); there only the sigmas are compared.
    """
    mp = _mp()
    cases = _frame_cases()
    mean = np.array([c[0] for c in cases])
    cov = np.array([c[1] for c in cases])
    geo = disc_geometry.principal_axes(mean, cov, np.ones(len(cases)))
    checked = 0
    with mp.workdps(40):
        for i, (m, c) in enumerate(cases):
            a, b, cc = (mp.mpf(float(v)) for v in (c[0, 0], c[0, 1], c[1, 1]))
            l1 = (a + cc) / 2 + mp.sqrt(((a - cc) / 2) ** 2 + b * b)
            l2 = (a * cc - b * b) / l1
            v = (b, l2 - a) if a >= cc else (l2 - cc, b)          # minor eigenvector
            nv = mp.sqrt(v[0] ** 2 + v[1] ** 2)
            m2 = abs(mp.mpf(float(m[0])) * v[0] + mp.mpf(float(m[1])) * v[1]) / nv
            s2 = mp.sqrt(l2)
            assert abs(geo.s2[i] - s2) <= 1e-15 * s2
            assert abs(geo.s1[i] - mp.sqrt(l1)) <= 1e-15 * mp.sqrt(l1)
            if l2 < l1 / 4:
                assert abs(geo.d_top[i] - (1 - m2)) <= 1e-15 * s2 + 3e-16 * abs(1 - m2)
                checked += 1
    assert checked >= 20


# ---------------------------------------------------------------- Gauss-Hermite bound
def test_hermite_rule_errors_are_the_exact_moments():
    """E[Z**2j] - Q_n[Z**2j]: (2j - 1)!! minus the truncated Jacobi matrix power, in integers."""
    errors = disc_hermite._rule_errors()
    for i, rule in enumerate(disc_hermite.RULES):
        n = rule.n
        v = [1] + [0] * (n - 1)           # e_0, multiplied by the monic Jacobi matrix of Q_n
        for step in range(1, 2 * n + 21):
            v = [(v[k - 1] if k else 0) + (k + 1) * (v[k + 1] if k + 1 < n else 0)
                 for k in range(n)]
            if step % 2 or step < 2 * n:
                continue
            j = step // 2
            exact = math.prod(range(2 * j - 1, 0, -2)) - v[0]
            assert errors[i, j] == pytest.approx(exact, rel=1e-14)
            assert rule.w @ rule.x ** step == pytest.approx(v[0], rel=1e-12)   # the rule
        assert errors[i, n] == pytest.approx(math.factorial(n), rel=1e-15)


def _best_bound(i, log_sup, rho_max=np.inf):
    """Return the bound of RULES[i] minimised over the grid rho < rho_max."""
    rho = disc_hermite.grid_rho()
    rho = rho[rho < rho_max]
    return float(np.min(disc_hermite.error_bound(i, log_sup(rho), rho)))


@pytest.mark.parametrize('i', range(len(disc_hermite.RULES)))
def test_error_bound_holds_for_functions_with_known_expectation(i):
    """
    The bound against the true error of the rule on two analytic functions, |G| <= 1 on R.

    cos(w z): entire, E = exp(-w**2/2), |G| <= cosh(w rho) on |z| <= rho; 1/(1 + z**2/a**2):
    poles at +-ia like the branch points of the disc integrand, E = a sqrt(pi/2)
    erfcx(a/sqrt 2), |G| <= 1/(1 - rho**2/a**2) for rho < a.  Errors below 1e-15 are not
    measurable in double: there the bound is only asked to stay above rounding.
    """
    rule = disc_hermite.RULES[i]
    checked = 0
    for w in (0.25, 0.5, 1.0, 1.5):
        err = abs(np.exp(-0.5 * w * w) - rule.w @ np.cos(w * rule.x))
        bound = _best_bound(i, lambda rho: w * rho + np.log1p(np.exp(-2 * w * rho)) - np.log(2))
        assert err <= bound + 1e-15
        if err > 1e-13:
            assert bound < 300 * err                  # and it is not vacuous
            checked += 1
    for a in (10.0, 12.0, 16.0, 24.0):
        exact = a * np.sqrt(0.5 * np.pi) * erfcx(a / np.sqrt(2.0))
        err = abs(exact - rule.w @ (1.0 / (1.0 + (rule.x / a) ** 2)))
        bound = _best_bound(i, lambda rho: -np.log1p(-(rho / a) ** 2), a * (1 - 1e-9))
        assert err <= bound + 1e-15
        if err > 1e-13:
            assert bound < 300 * err
            checked += 1
    assert checked >= (4 if rule.n <= 8 else 0)


def _geometry(n, seed, d_range=(9.0, 40.0)):
    """Random cases in their frame (r = 1) with the mean d minor sigmas from the edge."""
    rng = np.random.default_rng(seed)
    s1 = 10 ** rng.uniform(-3, 1, n)
    s2 = s1 / np.where(rng.random(n) < 0.2, 1.0, 10 ** rng.uniform(0, 3, n))
    m2 = 1.0 - rng.uniform(*d_range, n) * s2
    keep = m2 >= 0
    m1 = np.abs(rng.normal(0, 1, n)) * np.where(rng.random(n) < 0.5, 4 * s1, 1.0 + 6 * s1)
    angle = rng.uniform(0, np.pi, n)
    c, s = np.cos(angle), np.sin(angle)
    mean = np.stack([m1 * c - m2 * s, m1 * s + m2 * c], -1)
    cov = np.array([_cov(a, b, t) for a, b, t in zip(s1, s2, angle)])
    return mean[keep], cov[keep], np.ones(int(keep.sum()))


def test_sup_bound_holds_on_the_complex_disc():
    """log_sup_inner_factor bounds |F(h(y))| sampled on the circle (maximum modulus)."""
    geo = disc_geometry.principal_axes(*_geometry(400, 5, (9.5, 60.0)))
    geo = geo.take(geo.d_top > 0)      # (nearly round cases may have their frame anywhere)
    angles = np.exp(1j * np.linspace(0.0, np.pi, 2001))    # conjugate symmetry: half
    slack = []
    for fraction in (0.3, 0.7, 1.0):
        delta = np.minimum(fraction * geo.d_top * (1 - 1e-12), 25 * geo.s2)
        bound = disc_hermite.log_sup_inner_factor(geo, delta)
        y = geo.m2[:, None] + delta[:, None] * angles
        h = np.sqrt((geo.r[:, None] - y) * (geo.r[:, None] + y))
        a = (h - geo.m1[:, None]) / geo.s1[:, None]
        b = (-h - geo.m1[:, None]) / geo.s1[:, None]
        with np.errstate(all='ignore'):
            f = 0.5 * (erfc(-a / np.sqrt(2.0)) - erfc(-b / np.sqrt(2.0)))
            sampled = np.log(np.max(np.abs(f), axis=1))
        ok = np.isfinite(sampled) & np.isfinite(bound)
        assert ok.sum() > 200
        slack.append(bound[ok] - sampled[ok])
    slack = np.concatenate(slack)
    assert np.min(slack) >= 0.0
    assert np.median(slack) < 5.0                          # within a factor e**5 typically


def test_rule_choice_is_the_first_rule_whose_bound_holds():
    """The table look-up agrees with the bound evaluated directly, up to its rounding."""
    mean, cov, radius = _geometry(3000, 9, (5.0, 60.0))
    geo = disc_geometry.principal_axes(mean, cov, radius)
    chosen = disc_hermite.choose_rules(geo)
    delta = disc_hermite.disc_radius(geo)
    log_m = disc_hermite.log_sup_inner_factor(geo, delta)
    grid = disc_hermite.grid_index(delta / geo.s2)
    rho = disc_hermite.grid_rho()[np.maximum(grid, 0)]
    assert np.all(chosen[grid < 0] == -1)
    counts = np.bincount(chosen + 1, minlength=len(disc_hermite.RULES) + 1)
    assert counts[0] > 100 and np.sum(counts[1:] > 0) >= 6     # panels and most rules
    for i in range(len(disc_hermite.RULES)):
        mine = chosen == i
        bound = disc_hermite.error_bound(i, log_m[mine], rho[mine])
        assert np.all(bound <= disc_hermite.TOL * (1 + 1e-12))
        cheaper = (chosen > i) | (chosen < 0) & (grid >= 0)
        bound = disc_hermite.error_bound(i, log_m[cheaper] + 0.05, rho[cheaper])
        assert np.all(bound > disc_hermite.TOL * (1 - 1e-12))


def test_admission_grows_with_the_disc_radius():
    """kappa_n decreases in rho: the rounding of rho down to the grid is safe."""
    table = disc_hermite.admission_table()
    finite = np.isfinite(table)
    assert np.all(finite[1:] >= finite[:-1])
    assert np.all(np.diff(np.where(finite, table, -1e9), axis=0) >= 0)


@functools.lru_cache(maxsize=None)
def _threshold_cases(per_side=3):
    """Per rule (n <= 16), cases just admitted by it and just refused (log M within 0.5)."""
    mean, cov, radius = _geometry(40000, 21)
    geo = disc_geometry.principal_axes(mean, cov, radius)
    delta = disc_hermite.disc_radius(geo)
    grid = disc_hermite.grid_index(delta / geo.s2)
    log_m = disc_hermite.log_sup_inner_factor(geo, delta)
    table = disc_hermite.admission_table()
    picked = []
    for i in range(6):
        margin = table[np.maximum(grid, 0), i] - log_m
        for side, lo, hi in (('admitted', 0.0, 0.5), ('refused', -0.5, 0.0)):
            where = np.flatnonzero((grid >= 0) & (margin >= lo) & (margin < hi))
            picked += [(i, side, k) for k in where[:per_side]]
    return mean, cov, radius, picked


def test_gauss_hermite_at_each_rules_threshold_against_the_reference():
    """On both sides of each rule's threshold: the rule where admitted, and P, to 1e-14."""
    mean, cov, radius, picked = _threshold_cases()
    assert len(picked) == 6 * 2 * 3
    idx = np.array([k for _, _, k in picked])
    ref = np.array([float(reference(mean[k], cov[k], radius[k])) for k in idx])
    p = disc_probability(mean[idx], cov[idx], radius[idx])
    assert np.max(np.abs(p - ref)) <= LEVEL
    geo = disc_geometry.principal_axes(mean[idx], cov[idx], radius[idx])
    for j, (i, side, _) in enumerate(picked):
        if side == 'admitted':
            one, rule = geo.take([j]), disc_hermite.RULES[i]
            q = disc_geometry.finish(one, disc_hermite.hermite_integral(one, rule))
            assert abs(q[0] - ref[j]) <= LEVEL, (rule.n, ref[j])


def test_refused_rules_would_be_wrong():
    """Far on the refused side a rule does err: the bound refuses where errors appear."""
    mean, cov, radius = _geometry(3000, 23)
    geo = disc_geometry.principal_axes(mean, cov, radius)
    chosen = disc_hermite.choose_rules(geo)
    geo = geo.take(chosen >= 2)                      # 8 nodes or more were needed
    exact = disc_geometry.finish(geo, panel_integral(geo))   # independent quadrature
    with np.errstate(all='ignore'):
        for i in (0, 1):                             # 4 and 6 nodes
            rule = disc_hermite.RULES[i]
            p = disc_geometry.finish(geo, disc_hermite.hermite_integral(geo, rule))
            assert np.nanmax(np.abs(p - exact)) > 1e3 * disc_hermite.TOL


def test_gauss_hermite_region_boundary_against_the_reference():
    """Chord ends 8.5 to 11 minor sigmas from the mean: either path, to 1e-14."""
    mean, cov, radius = _geometry(400, 31, (8.5, 11.0))
    geo = disc_geometry.principal_axes(mean, cov, radius)
    chosen = disc_hermite.choose_rules(geo)
    idx = np.concatenate([np.flatnonzero(chosen >= 0)[:12], np.flatnonzero(chosen < 0)[:12]])
    assert idx.size == 24
    ref = np.array([float(reference(mean[k], cov[k], radius[k])) for k in idx])
    assert np.max(np.abs(disc_probability(mean[idx], cov[idx], radius[idx]) - ref)) <= LEVEL


def _hermite_path_cases(n=60, seed=7):
    """Cases with the mean 14 to 40 minor sigmas from the edge (r - m2 = 14..40 s2)."""
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(n):
        s1 = 10 ** rng.uniform(-2.5, 0.5)
        s2 = s1 / 10 ** rng.uniform(0, 2)
        th = rng.uniform(0, np.pi)
        c, s = np.cos(th), np.sin(th)
        m2 = 1.0 - s2 * rng.uniform(14, 40)
        m1 = rng.normal() * s1 * rng.uniform(0, 10)
        cases.append((np.array([m1 * c - m2 * s, m1 * s + m2 * c]), _cov(s1, s2, th), 1.0))
    return cases


def test_gauss_hermite_path_within_1e_14_of_the_reference():
    cases = _hermite_path_cases()
    mean = np.array([c[0] for c in cases])
    cov = np.array([c[1] for c in cases])
    radius = np.array([c[2] for c in cases])
    chosen = disc_hermite.choose_rules(disc_geometry.principal_axes(mean, cov, radius))
    assert np.sum(chosen >= 0) >= 20                 # the path is exercised (25 of 60)
    ref = np.array([float(reference(*c)) for c in cases])
    err = np.abs(disc_probability(mean, cov, radius) - ref)
    assert err.max() <= LEVEL, (int(np.argmax(err)), err.max())


# ------------------------------------------------------------------- JIT and plain Python
_PLAIN_CHILD = """
import sys
import numpy as np
from drone_risk_ros.core.probability.disc import disc_probability
from drone_risk_ros.core.probability.cylinder import collision_probability
data = np.load(sys.argv[1])
np.savez(sys.argv[2], p=disc_probability(data['mean'], data['cov'], data['radius']),
         full=collision_probability(data['mean3'], data['cov3'], 150.0, 60.0))
"""


def test_jit_and_plain_python_agree(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs the same kernels as plain Python (in a process of its own)."""
    mean, cov, radius = _stress_inputs()
    hm, hc, hr = _geometry(300, 9, (5.0, 60.0))            # both quadratures, every rule
    mean, cov, radius = (np.concatenate(pair) for pair in ((mean, hm), (cov, hc), (radius, hr)))
    rng = np.random.default_rng(2)
    mean3 = rng.normal(0.0, 150.0, (200, 3))
    cov3 = np.zeros((200, 3, 3))
    cov3[:, :2, :2] = np.array([_cov(a, b, t) for a, b, t in
                                rng.uniform((10, 1, 0), (200, 50, np.pi), (200, 3))])
    cov3[:, 2, 2] = rng.uniform(0.0, 900.0, 200)
    np.savez(tmp_path / 'in.npz', mean=mean, cov=cov, radius=radius, mean3=mean3, cov3=cov3)
    run_without_jit(_PLAIN_CHILD, str(tmp_path / 'in.npz'), str(tmp_path / 'out.npz'))
    plain = np.load(tmp_path / 'out.npz')
    from drone_risk_ros.core.probability.cylinder import collision_probability
    np.testing.assert_allclose(disc_probability(mean, cov, radius), plain['p'], rtol=0, atol=1e-15)
    full = collision_probability(mean3, cov3, 150.0, 60.0)
    assert np.sum(full > 1e-3) > 20
    np.testing.assert_allclose(full, plain['full'], rtol=0, atol=1e-15)
