"""Error covariance growth and P_V against independent numerical integration."""

from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, Assessor, FlightPlan, Phase
from drone_risk_ros.core import ScenarioError
from drone_risk_ros.core.probability.cylinder import collision_probability, vertical_probability
from drone_risk_ros.core.scenario.checks import check_covariance, model_covariance
from drone_risk_ros.core.vehicles.diffusion import (
    BrownianDiffusion, noise_covariance, noise_covariance_planes, PaielliErzbergerDiffusion,
    rotations, straight_leg_covariance, straight_leg_planes,
)
from drone_risk_ros.core.vehicles.trajectory import constant_velocity
from drone_risk_ros.tracking.fix_assessment import assess_fixes
from drone_risk_ros.tracking.input_guard import check_covariance as check_fix_covariance
from drone_risk_ros.tracking.track_table import ASSESSED, Fix
from hypothesis import given as given_by, settings, strategies as st
import numpy as np
from optional_deps import OPTIONAL_MODULES
from plain_python import run_without_jit
import pytest
from scipy.integrate import quad

PLAN = FlightPlan.from_phases([0, 0, 0], [Phase(10.0, 60.0, 1.5, 20.0, 8.0),
                                          Phase(15.0, 75.0, 0.0, 80.0, 5.0),
                                          Phase(20.0, 75.0, 2.0, -30.0, 0.0)])
MODELS = [BrownianDiffusion((40.0, 9.0, 4.0)),
          PaielliErzbergerDiffusion(2.78, 0.05, 60.0, 2.99)]


def _integrate(trajectory, model, start, t_end, n=200001):
    """Trapezoid rule on R(theta(t)) dS/dt R^T with dS/dt by finite differences."""
    t = np.linspace(start, t_end, n)
    tau = t - start
    s = trajectory.distance_flown(t) - trajectory.distance_flown(start)
    rate = np.gradient(model.body_variance(tau, s), t, axis=0)
    theta = trajectory.headings()[np.maximum(trajectory.segment_index(t), 0)]
    r = rotations(theta)
    integrand = np.einsum('nij,nj,nlj->nil', r, rate, r)
    return np.trapezoid(integrand, t, axis=0) if hasattr(np, 'trapezoid') else \
        np.trapz(integrand, t, axis=0)


@pytest.mark.parametrize('model', MODELS, ids=lambda m: m.name)
@pytest.mark.parametrize('start, t_end', [(0.0, 7.0), (0.0, 40.0), (3.0, 44.0)])
def test_noise_covariance_is_the_integral_of_rotated_diffusion(model, start, t_end):
    exact = noise_covariance(PLAN.trajectory, model, start, np.array([t_end]))[0]
    ref = _integrate(PLAN.trajectory, model, start, t_end)
    np.testing.assert_allclose(exact, ref, rtol=2e-4, atol=1e-6 * np.abs(ref).max())
    assert np.allclose(exact, exact.T)
    assert np.min(np.linalg.eigvalsh(exact)) >= -1e-9


def test_paielli_erzberger_body_variances_on_a_straight_leg():
    model = MODELS[1]
    leg = constant_velocity(5.0, [0, 0, 0], [0.0, 50.0, 0.0])     # heading +y
    c = noise_covariance(leg, model, 5.0, np.array([5.0, 15.0, 100.0]))
    # Along track is y, cross track is -x: sigma_a = 2.78 tau, sigma_c = min(0.05 s, 60).
    np.testing.assert_allclose(c[:, 1, 1], (2.78 * np.array([0, 10, 95])) ** 2)
    np.testing.assert_allclose(c[:, 0, 0], np.minimum(0.05 * 50 * np.array([0, 10, 95]),
                                                      60.0) ** 2)
    np.testing.assert_allclose(c[:, 2, 2], (2.99 * np.array([0, 10, 95])) ** 2)


def test_straight_leg_matches_general_covariance():
    model = BrownianDiffusion((9.0, 1.0, 2.0))
    v = np.array([[3.0, 4.0, 1.0], [-20.0, 0.0, -2.0]])
    tau = np.linspace(0, 30, 7)
    fast = straight_leg_covariance(np.arctan2(v[:, 1], v[:, 0]), np.linalg.norm(v, axis=1),
                                   model, tau)
    for m in range(2):
        ref = noise_covariance(constant_velocity(2.0, [0, 0, 0], v[m]), model, 2.0, 2.0 + tau)
        np.testing.assert_allclose(fast[m], ref, atol=1e-12)


def test_noise_before_start_is_zero():
    c = noise_covariance(PLAN.trajectory, MODELS[0], 0.0, np.array([-3.0, 0.0]))
    assert np.all(c == 0.0)


VERTICAL_CASES = [(0.0, 100.0, 300.0), (140.0, 2500.0, 300.0), (-400.0, 900.0, 300.0),
                  (10.0, 1e-8, 30.0), (2000.0, 4e4, 150.0)]


@pytest.mark.parametrize('mu, var, h', VERTICAL_CASES)
def test_vertical_probability_against_40_digits(mu, var, h):
    mpmath = pytest.importorskip('mpmath', reason=OPTIONAL_MODULES['mpmath'])
    with mpmath.workdps(40):
        ref = float(mpmath.ncdf((h / 2 - mu) / mpmath.sqrt(var))
                    - mpmath.ncdf((-h / 2 - mu) / mpmath.sqrt(var)))
    assert vertical_probability(mu, var, h) == pytest.approx(ref, abs=1e-13)


@pytest.mark.parametrize('mu, var, h', [c for c in VERTICAL_CASES if c[1] > 1e-6])
def test_vertical_probability_against_quadrature(mu, var, h):
    # Plain quadrature of the density, where it is not a spike.
    sd = np.sqrt(var)
    num, _ = quad(lambda z: np.exp(-0.5 * ((z - mu) / sd) ** 2) / (np.sqrt(2 * np.pi) * sd),
                  -h / 2, h / 2, epsabs=1e-14, limit=200)
    assert vertical_probability(mu, var, h) == pytest.approx(num, abs=1e-10)


def test_vertical_probability_with_zero_variance_is_an_indicator():
    np.testing.assert_array_equal(vertical_probability(np.array([0.0, 149.9, 150.1]), 0.0,
                                                       300.0), [1.0, 1.0, 0.0])


def test_collision_probability_factorises():
    mean = np.array([[120.0, -80.0, 60.0]])
    cov = np.array([[[900.0, 300.0, 0.0], [300.0, 400.0, 0.0], [0.0, 0.0, 2500.0]]])
    # A horizontally huge zone leaves only P_V; a vertically huge one only P_H.
    p_v = collision_probability(mean, cov, 1e6, 300.0)[0]
    assert p_v == pytest.approx(vertical_probability(60.0, 2500.0, 300.0), abs=1e-12)
    p = collision_probability(mean, cov, 150.0, 300.0)[0]
    p_h = collision_probability(mean, cov, 150.0, 1e7)[0]
    assert 0.01 < p_h < 0.99
    assert p == pytest.approx(p_v * p_h, abs=1e-12)


# --- covariances within rounding of PSD (issue 20, item 4) -------------------------------

# Each passes check_covariance (eigenvalues down to -1e-9 of the largest entry) but is not
# PSD as given; next to it the nearest PSD matrix, worked out by hand.
NEAR_PSD = {
    'negative-variance': ([[1e9, 0, 0], [0, -1, 0], [0, 0, 1]],
                          [[1e9, 0, 0], [0, 0, 0], [0, 0, 1]]),
    'negative-vertical': ([[4, 0, 0], [0, 9, 0], [0, 0, -1e-9]],
                          [[4, 0, 0], [0, 9, 0], [0, 0, 0]]),
    # eigenvalues 2 + 1e-10 along (1, 1) and -1e-10 along (1, -1)
    'negative-eigenvalue': ([[1, 1 + 1e-10, 0], [1 + 1e-10, 1, 0], [0, 0, 1]],
                            [[1 + 5e-11, 1 + 5e-11, 0], [1 + 5e-11, 1 + 5e-11, 0], [0, 0, 1]]),
    # asymmetric within 1e-9 m^2: its symmetric part has eigenvalues 1e-12 +- 2.5e-10
    'asymmetric-tiny': ([[1e-12, 5e-10, 0], [0, 1e-12, 0], [0, 0, 1]],
                        [[1.255e-10, 1.255e-10, 0], [1.255e-10, 1.255e-10, 0], [0, 0, 1]]),
}
SIGHTING_AT_LIFTOFF = {'t': 0.0, 'position': [100.0, 100.0, 20.0]}


@pytest.mark.parametrize('given, nearest', NEAR_PSD.values(), ids=NEAR_PSD)
def test_a_covariance_within_rounding_of_psd_is_computed_as_its_nearest_psd(given, nearest):
    check_covariance(np.array(given, dtype=float), 'c')        # accepted ...
    got = model_covariance(np.array(given, dtype=float))       # ... and computed with this
    np.testing.assert_allclose(got, nearest, rtol=1e-9, atol=1e-24)
    assert np.array_equal(got, got.T) and np.min(np.linalg.eigvalsh(got[:2, :2])) > -1e-15
    assert got[2, 2] >= 0.0
    for method in ('quadrature', 'paper'):
        def scenario(cov):
            return load_scenario({'planning': {'method': method}, 'drone': {
                'sightings': [dict(SIGHTING_AT_LIFTOFF, covariance=cov)]}})
        p = assess(scenario(given)).probability
        np.testing.assert_array_equal(p, assess(scenario(got.tolist())).probability)
        assert np.all((p >= 0.0) & (p <= 1.0))


def test_a_psd_covariance_is_computed_as_given():
    c = np.array([[25.0, 3.0, 0.0], [3.0, 16.0, 0.0], [0.0, 0.0, 9.0]])
    assert model_covariance(c) is c
    singular = np.array([[4.0, 6.0, 0.0], [6.0, 9.0, 0.0], [0.0, 0.0, 0.0]])
    assert model_covariance(singular) is singular


@settings(max_examples=200, deadline=None, derandomize=True)
@given_by(st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2),
          st.floats(-1e-9, 1e-9), st.floats(-9.0, 9.0))
def test_the_model_covariance_is_the_nearest_psd_one(entries, shift, log_scale):
    """Nearer than any other PSD matrix (Frobenius norm), from a near-singular one."""
    u = np.array(entries).reshape(2, 1)
    scale = 10.0 ** log_scale
    c = np.zeros((3, 3))
    c[:2, :2] = scale * (u @ u.T + shift * np.eye(2))
    c[2, 2] = scale * shift
    try:
        check_covariance(c, 'c')
    except ScenarioError:
        return
    got = model_covariance(c)
    assert np.min(np.linalg.eigvalsh(got[:2, :2])) >= -1e-15 * max(scale, 1.0)
    assert got[2, 2] >= 0.0
    # Any other PSD matrix is farther: a few of them, near c.
    rng = np.random.default_rng(abs(hash((tuple(entries), shift))) % 2 ** 32)
    distance = np.linalg.norm(got - c)
    for _ in range(20):
        w = rng.normal(size=(2, 2))
        other = np.zeros((3, 3))
        other[:2, :2] = got[:2, :2] + 1e-10 * scale * (w @ w.T)
        assert np.linalg.norm(other - c) >= distance * (1.0 - 1e-9)


def test_the_node_refuses_and_accepts_covariances_as_a_scenario_file_does():
    """The fix check is the scenario file's; what it accepts, the node assesses."""
    refused = [[[1e9, 0, 0], [0, -2, 0], [0, 0, 1]], [[1, 0, 0], [0, 1, 0], [0, 0, -2e-9]],
               [[1, 1 + 3e-9, 0], [1 + 3e-9, 1, 0], [0, 0, 1]]]
    for cov in refused + [given for given, _ in NEAR_PSD.values()]:
        try:
            load_scenario({'drone': {'sightings': [dict(SIGHTING_AT_LIFTOFF, covariance=cov)]}})
            file_refuses = False
        except ScenarioError:
            file_refuses = True
        assert (check_fix_covariance(np.array(cov, dtype=float)) is not None) == file_refuses
        assert file_refuses == (cov in refused)
    for given, nearest in NEAR_PSD.values():
        scenario = load_scenario({})
        fix = Fix(10 ** 18, np.array(SIGHTING_AT_LIFTOFF['position']), np.array(given, float))
        (outcome,) = assess_fixes(Assessor(scenario), 10 ** 18, [fix], lambda k, t, e: None)
        assert outcome.state == ASSESSED, outcome.detail
        want = assess(load_scenario({'drone': {'sightings': [
            dict(SIGHTING_AT_LIFTOFF, covariance=nearest)]}})).probability
        np.testing.assert_allclose(outcome.result.probability, want, rtol=1e-8, atol=1e-15)


def test_a_default_sighting_covariance_within_rounding_is_assessed():
    """``drone.sighting_covariance``, the node's parameter too, follows the same rule."""
    given, nearest = NEAR_PSD['negative-variance']
    p = assess(load_scenario({'drone': {'sighting_covariance': given,
                                        'sightings': [SIGHTING_AT_LIFTOFF]}})).probability
    want = assess(load_scenario({'drone': {'sighting_covariance': nearest,
                                           'sightings': [SIGHTING_AT_LIFTOFF]}})).probability
    np.testing.assert_array_equal(p, want)


_PLAIN_CHILD = """
import sys
import numpy as np
from drone_risk_ros.core import FlightPlan, Phase
from drone_risk_ros.core.vehicles.diffusion import (
    BrownianDiffusion, noise_covariance_planes, PaielliErzbergerDiffusion, straight_leg_planes)
plan = FlightPlan.from_phases([0, 0, 0], [Phase(10.0, 60.0, 1.5, 20.0, 8.0),
                                          Phase(15.0, 75.0, 0.0, 80.0, 5.0),
                                          Phase(20.0, 75.0, 2.0, -30.0, 0.0)])
t = np.linspace(-5.0, 80.0, 171)
out = {'position': plan.position(t), 'velocity': plan.velocity(t),
       'flown': plan.trajectory.distance_flown(t)}
for i, model in enumerate([BrownianDiffusion((40.0, 9.0, 4.0)),
                           PaielliErzbergerDiffusion(2.78, 0.05, 60.0, 2.99)]):
    out[f'noise{i}'] = noise_covariance_planes(plan.trajectory, model, 3.0, t)
    out[f'legs{i}'] = straight_leg_planes(np.array([0.3, -2.0]), np.array([20.0, 0.0]), model,
                                          np.linspace(0.0, 60.0, 61))
np.savez(sys.argv[1], **out)
"""


def test_jit_and_plain_python_covariances_alike(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs the trajectory and covariance kernels to the same values."""
    run_without_jit(_PLAIN_CHILD, str(tmp_path / 'out.npz'))
    plain = np.load(tmp_path / 'out.npz')
    t = np.linspace(-5.0, 80.0, 171)
    jit = {'position': PLAN.position(t), 'velocity': PLAN.velocity(t),
           'flown': PLAN.trajectory.distance_flown(t)}
    for i, model in enumerate(MODELS):
        jit[f'noise{i}'] = noise_covariance_planes(PLAN.trajectory, model, 3.0, t)
        jit[f'legs{i}'] = straight_leg_planes(np.array([0.3, -2.0]), np.array([20.0, 0.0]),
                                              model, np.linspace(0.0, 60.0, 61))
    for name, value in jit.items():
        scale = max(float(np.abs(value).max()), 1.0)
        np.testing.assert_allclose(value, plain[name], rtol=1e-15, atol=1e-15 * scale,
                                   err_msg=name)
