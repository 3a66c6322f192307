"""
Analytic P(t) against the independent Monte-Carlo estimator (paper Sec. 4.1, Table 3).

Every output time must agree within 4.5 binomial sigma (sigma from the analytic P, plus a
floor of 1/n for P near 0) at 1e5 samples; the MC must also *reject* a wrong model, and
its sampled relative-position moments must match the analytic mean and covariance.
"""

import dataclasses
import functools
import tracemalloc

from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess
from drone_risk_ros.core.series.monte_carlo import (monte_carlo, MonteCarloResult,
                                                    relative_positions)
from drone_risk_ros.core.vehicles.diffusion import (
    BrownianDiffusion, noise_covariance, straight_leg_covariance,
)
from drone_risk_ros.core.vehicles.trajectory import piecewise_velocity
import numpy as np
import pytest

SAMPLES = 100_000
Z_MAX = 4.5

# Paper Fig. 8(a): the drone at (1353.9, 1253.9, 497.2) meets the CA at t = 35 s.
KNOWN = {'time_step': 0.5, 'drone': {
    'sightings': [{'t': 0.0, 'position': [1353.9, 1253.9, 497.2]}],
    'trajectory': [{'t': 0.0, 'velocity': [11.92, 14.78, -6.04]}]}}
# Paper Fig. 14(b): an update at 22.5 s that approaches the CA's path.
UPDATE = {'time_step': 0.5, 'drone': {'sightings': [
    {'t': 0.0, 'position': [1800.0, 1500.0, 500.0]},
    {'t': 22.5, 'position': [1126.0, 1133.0, 101.6]}]}}
# A take-off with turns, Paielli-Erzberger CA noise (along >> cross), correlated initial
# covariances, strongly anisotropic drone noise, a three-leg drone path (paper Fig. 10)
# and a sighting before liftoff: rotation or summation errors change P here.
PHASES = [
    {'duration': 3.3, 'speed': 61.03, 'acceleration': 1.471, 'heading': 45.0, 'climb': 10.0},
    {'duration': 19.0, 'speed': 65.98, 'acceleration': 0.0, 'heading': 75.0, 'climb': 10.0},
    {'duration': 10.0, 'speed': 65.98, 'acceleration': 2.942, 'heading': 20.0, 'climb': 0.0},
    {'duration': 37.6, 'speed': 95.98, 'acceleration': 0.0, 'heading': 50.0, 'climb': 7.0},
]
TURNS = {
    'time_step': 0.5,
    'collision_zone': {'radius': 150.0, 'height': 100.0},
    'aircraft': {'phases': PHASES,
                 'initial_covariance': [[400, 150, 0], [150, 100, 0], [0, 0, 25]]},
    'drone': {'uncertainty': {'model': 'brownian', 'diffusion': [60.0, 1.0, 2.0]},
              'sightings': [{'t': -4.0, 'position': [1800.0, 1500.0, 500.0],
                             'covariance': [[100, -40, 0], [-40, 50, 0], [0, 0, 16]]}],
              'trajectory': [{'t': -4.0, 'velocity': [-22.8, 1.23, -7.23]},
                             {'t': 30.0, 'velocity': [-1.23, -22.8, 0.5]},
                             {'t': 43.0, 'velocity': [-22.8, -1.23, 1.0]}]},
}
# Planned courses with anisotropic Paielli-Erzberger drone noise: the courses differ in
# heading and speed, so each sample's course sets both its noise and its rotation;
# the sighting covariance is anisotropic (it must not be rotated with the course).
PLANNED_PE = {
    'time_step': 0.5,
    'collision_zone': {'radius': 200.0, 'height': 120.0},
    'drone': {'uncertainty': {'model': 'paielli_erzberger', 'along_rate': 1.5,
                              'cross_rate': 0.03, 'cross_max': 12.0, 'vertical_rate': 0.4},
              'sighting_covariance': [[900, 500, 0], [500, 400, 0], [0, 0, 9]]},
}


# A family of very unequal weights whose courses differ much in P (a small zone, small
# errors): closest approach (a third of the tolerances) and envelope intercepts.
WEIGHTED = {
    'time_step': 0.25,
    'collision_zone': {'radius': 15.0, 'height': 20.0},
    'aircraft': {'uncertainty': {'model': 'brownian', 'diffusion': [0.5, 0.5, 0.2]}},
    'drone': {'uncertainty': {'model': 'brownian', 'diffusion': [0.2, 0.2, 0.05]},
              'sighting_covariance': [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
              'sightings': [{'t': -2.4, 'position': [1860.6, 2985.3, 664.3]}]},
}


@functools.lru_cache(maxsize=None)
def _case(name):
    """Scenario and its analytic assessment, computed once per test session."""
    scenario = load_scenario({'known': KNOWN, 'planned': {'time_step': 0.5},
                              'update': UPDATE, 'turns': TURNS,
                              'planned_pe': PLANNED_PE, 'weighted': WEIGHTED}[name])
    return scenario, assess(scenario)


def _z_scores(analytic, mc):
    """(P_MC - P) / sigma with the binomial sigma of the analytic P and a 1/n floor."""
    n = mc.samples
    p = analytic.probability
    sigma = np.sqrt(p * (1.0 - p) / n) + 1.0 / n
    return (mc.probability - p) / sigma


@pytest.mark.parametrize('name, seed', [('known', 1), ('planned', 2), ('update', 3),
                                        ('turns', 4), ('planned_pe', 5), ('weighted', 9)])
def test_analytic_agrees_with_monte_carlo_at_every_time(name, seed):
    scenario, analytic = _case(name)
    mc = monte_carlo(scenario, SAMPLES, seed=seed, assessment=analytic)
    np.testing.assert_array_equal(mc.t, analytic.t)
    assert analytic.peak.probability > 0.1     # a case where a collision is likely
    z = _z_scores(analytic, mc)
    worst = int(np.argmax(np.abs(z)))
    assert np.abs(z[worst]) <= Z_MAX, (
        f'{name}: t = {mc.t[worst]:g} s, P = {analytic.probability[worst]:.6g}, '
        f'MC = {mc.probability[worst]:.6g} ({z[worst]:+.2f} sigma)')
    assert np.all(mc.probability[mc.t < 0] == 0.0)


def test_cases_cover_what_they_claim():
    """Modes, course counts, updates and pre-liftoff times of the comparison cases."""
    assert [u.mode for u in _case('known')[1].updates] == ['given']
    assert len(_case('update')[1].updates) == 2
    turns = _case('turns')[1]
    assert turns.t[0] < 0 and np.all(turns.probability[turns.t < 0] == 0.0)
    planned = _case('planned_pe')[1].updates[0]
    speeds = np.linalg.norm(planned.courses.velocities, axis=1)
    headings = np.arctan2(planned.courses.velocities[:, 1], planned.courses.velocities[:, 0])
    assert planned.trajectories > 2 and np.ptp(speeds) > 0.1 and np.ptp(headings) > 1e-3


def test_monte_carlo_draws_the_courses_by_weight():
    """Drawing the courses of a weighted family uniformly instead is rejected."""
    scenario, analytic = _case('weighted')
    update = analytic.updates[0]
    assert np.ptp(update.weights) > 0.3
    uniform = dataclasses.replace(update, weights=np.full(update.trajectories,
                                                          1.0 / update.trajectories))
    mc = monte_carlo(scenario, SAMPLES, seed=10,
                     assessment=dataclasses.replace(analytic, updates=[uniform]))
    assert np.max(np.abs(_z_scores(analytic, mc))) > 2 * Z_MAX


@pytest.mark.parametrize('change', ['drone noise doubled', 'drone axes swapped'])
def test_monte_carlo_detects_a_wrong_model(change):
    """The comparison can fail: MC of a slightly different model is rejected."""
    scenario, analytic = _case('turns')
    q = np.array(scenario.drone.uncertainty.diffusion)
    q = 2.0 * q if change == 'drone noise doubled' else q[[1, 0, 2]]
    drone = dataclasses.replace(scenario.drone, uncertainty=BrownianDiffusion(tuple(q)))
    wrong = dataclasses.replace(scenario, drone=drone)
    mc = monte_carlo(wrong, SAMPLES, seed=6, assessment=analytic)
    assert np.max(np.abs(_z_scores(analytic, mc))) > 2 * Z_MAX


def _assert_moments(samples, mean, cov, label):
    """Sample mean and covariance of (n, 3) samples within 5 standard errors."""
    n = len(samples)
    d = samples - samples.mean(axis=0)
    products = d[:, :, None] * d[:, None, :]
    se_cov = products.std(axis=0) / np.sqrt(n)
    np.testing.assert_array_less(np.abs(samples.mean(axis=0) - mean),
                                 5.0 * np.sqrt(np.diag(cov) / n) + 1e-9, err_msg=label)
    np.testing.assert_array_less(np.abs(products.mean(axis=0) - cov), 5.0 * se_cov + 1e-9,
                                 err_msg=label)


def test_sampled_relative_position_matches_analytic_covariance_on_a_turning_path():
    """Both vehicles' covariances add (paper Eq. 16), rotated per segment, on a coarse grid."""
    scenario = load_scenario(dict(TURNS, time_step=5.0))
    analytic = assess(scenario)
    t = analytic.t
    idx = np.flatnonzero(np.isin(t, [1.0, 21.0, 31.0, 41.0, 46.0, 66.0]))
    samples = relative_positions(scenario, 200_000, idx, seed=7, assessment=analytic)
    a, d = scenario.aircraft, scenario.drone
    sighting = d.sightings[0]
    path = piecewise_velocity(sighting.t, sighting.position, d.trajectory.times,
                              d.trajectory.velocities)
    times = t[idx]
    cov = (a.initial_covariance + noise_covariance(a.flight_plan.trajectory, a.uncertainty,
                                                   0.0, times)
           + sighting.covariance + noise_covariance(path, d.uncertainty, sighting.t, times))
    mean = a.flight_plan.position(times) - path.position(times)
    for i, ti in enumerate(times):
        _assert_moments(samples[:, i], mean[i], cov[i], f't = {ti:g}')
    # The check has teeth: the CA and drone terms are of similar size here.
    assert np.all(np.trace(cov - a.initial_covariance - sighting.covariance, axis1=1, axis2=2)
                  > 0)


def test_sampled_relative_position_matches_the_course_mixture():
    """Planned courses: the mixture over m of N(mu_m, Sigma_m), each sample's own rotation."""
    scenario = load_scenario(dict(PLANNED_PE, time_step=5.0))
    analytic = assess(scenario)
    t = analytic.t
    idx = np.flatnonzero(np.isin(t, [5.0, 25.0, 40.0, 65.0]))
    samples = relative_positions(scenario, 200_000, idx, seed=8, assessment=analytic)
    a, d = scenario.aircraft, scenario.drone
    sighting = d.sightings[0]
    v = analytic.updates[0].courses.velocities
    times = t[idx]
    tau = times - sighting.t
    ca_cov = a.initial_covariance + noise_covariance(a.flight_plan.trajectory, a.uncertainty,
                                                     0.0, times)
    course_cov = straight_leg_covariance(np.arctan2(v[:, 1], v[:, 0]),
                                         np.linalg.norm(v, axis=1), d.uncertainty, tau)
    course_mean = (a.flight_plan.position(times)[None] - sighting.position
                   - v[:, None, :] * tau[None, :, None])                      # (M, K, 3)
    mean = course_mean.mean(axis=0)
    spread = course_mean - mean
    cov = (ca_cov + sighting.covariance + course_cov.mean(axis=0)
           + np.einsum('mki,mkj->kij', spread, spread) / len(v))
    for i, ti in enumerate(times):
        _assert_moments(samples[:, i], mean[i], cov[i], f't = {ti:g}')


def test_result_fields_seed_and_chunks():
    scenario, analytic = _case('update')
    a = monte_carlo(scenario, 3000, seed=11, chunk=1000, assessment=analytic)
    b = monte_carlo(scenario, 3000, seed=11, chunk=1000, assessment=analytic)
    c = monte_carlo(scenario, 3000, seed=12, chunk=1000, assessment=analytic)
    odd = monte_carlo(scenario, 2500, seed=11, chunk=1000, assessment=analytic)
    assert isinstance(a, MonteCarloResult) and a.samples == 3000 and a.seconds > 0
    np.testing.assert_array_equal(a.probability, b.probability)
    assert not np.array_equal(a.probability, c.probability)
    np.testing.assert_allclose(a.standard_error,
                               np.sqrt(a.probability * (1 - a.probability) / 3000))
    hits = odd.probability * 2500      # 2 full chunks and a partial one, all counted
    np.testing.assert_allclose(hits, np.round(hits), rtol=0, atol=1e-9)
    assert np.max(hits) > 100
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.samples = 1
    with pytest.raises(ValueError):
        monte_carlo(scenario, 0, assessment=analytic)
    # Without an assessment the planning is done inside and gives the same samples.
    np.testing.assert_array_equal(monte_carlo(scenario, 3000, seed=11, chunk=1000).probability,
                                  a.probability)


def test_memory_does_not_grow_with_samples_or_output_times():
    scenario = load_scenario({})       # 0.1 s step: 700 output times
    analytic = assess(scenario)
    assert len(analytic.t) == 700
    tracemalloc.start()
    try:
        monte_carlo(scenario, 3 * 1024, chunk=1024, assessment=analytic)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # A few dozen vectors of 1024 samples, plus the per-row tables (~700 x 65 x 3).
    assert peak < 8e6
