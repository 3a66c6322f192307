"""assess(): the course family and its weights, re-planning per sighting, series layout."""

import dataclasses
import json
from pathlib import Path
import warnings

from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, assess_sighting, output_times
from drone_risk_ros.core.series import encounter
from drone_risk_ros.core.series.assessment import Assessor
from drone_risk_ros.core.series.families import tolerance_levels
from hypothesis import given, settings, strategies as st
import numpy as np
from plain_python import run_without_jit
import pytest

ROOT = Path(__file__).resolve().parents[2]
UPDATES = {'drone': {'sightings': [
    {'t': 0.0, 'position': [1800.0, 1500.0, 500.0]},
    {'t': 22.5, 'position': [2120.0, 2188.0, 105.7]},
    {'t': 32.0, 'position': [2908.2, 2953.2, 248.3]}]}}


def _with_max(scenario, m, epsilon=None, method='paper'):
    planning = dataclasses.replace(scenario.planning, max_trajectories=m,
                                   epsilon=epsilon or scenario.planning.epsilon, method=method)
    return dataclasses.replace(scenario, planning=planning)


@pytest.mark.parametrize('position', [[1800.0, 1500.0, 500.0], [1000.0, 1500.0, 500.0],
                                      [1126.0, 1133.0, 101.6]])
def test_paper_family_grows_until_the_mean_settles(position):
    sc = load_scenario({'drone': {'sightings': [{'t': 0.0, 'position': position}]}})
    sc = _with_max(sc, sc.planning.max_trajectories)
    result = assess(sc)
    m = result.updates[0].trajectories
    converged = result.updates[0].converged
    levels = [len(x) for x in tolerance_levels(sc.min_collision_radius, 256)]
    assert m in levels
    eps = sc.planning.epsilon
    # Evaluating the family of exactly M, and of each smaller level, independently:
    series = {k: assess(_with_max(sc, k, 1e-300)).probability
              for k in levels[:levels.index(m) + 1]}
    np.testing.assert_array_equal(series[m], result.probability)
    ks = sorted(series)
    for small, big in zip(ks, ks[1:]):
        change = np.max(np.abs(series[big] - series[small]))
        settled = change <= eps * np.max(series[big])
        assert settled == (big == m) or (big == m == levels[-1] and not converged)
    # Only a family cut at max_trajectories may be unsettled, and it says so.
    assert converged == (m < levels[-1] or settled)


def test_tolerances_span_zero_to_r_min():
    sc = load_scenario({})
    levels = tolerance_levels(sc.min_collision_radius, 256)
    assert [len(x) for x in levels] == [2, 3, 5, 9, 17, 33, 65, 129]
    for coarse, fine in zip(levels, levels[1:]):
        assert np.isin(coarse, fine).all()      # nested: no course planned twice
    assert levels[-1][0] == 0.0 and levels[-1][-1] == pytest.approx(18.946)


def test_each_stretch_comes_from_the_latest_sighting():
    sc = load_scenario(UPDATES)
    result = assess(sc)
    assert [u.t[0] for u in result.updates] == pytest.approx([0.0, 22.5, 32.0])
    np.testing.assert_allclose(result.t, output_times(0.0, 0.1, sc.horizon))
    for j, sighting in enumerate(sc.drone.sightings):
        alone = assess(dataclasses.replace(sc, drone=dataclasses.replace(
            sc.drone, sightings=(sighting,))))
        end = sc.drone.sightings[j + 1].t if j + 1 < len(sc.drone.sightings) else np.inf
        stretch = (result.t >= sighting.t - 1e-9) & (result.t < end - 1e-9)
        # The single-sighting series (what the node publishes) on its own grid ...
        np.testing.assert_allclose(alone.t, output_times(sighting.t, 0.1, sc.horizon))
        # ... agrees with the piecewise series where they share times.
        shared = np.isin(np.round(alone.t, 6), np.round(result.t[stretch], 6))
        np.testing.assert_allclose(alone.probability[shared], result.probability[stretch],
                                   rtol=1e-9, atol=1e-15)
    assert result.peak.probability == pytest.approx(result.probability.max())


@pytest.mark.parametrize('block', [300, 2000])
def test_sightings_assessed_together_equal_each_alone(monkeypatch, block):
    """Shared batches of P (split anywhere by the block size) change no case's value."""
    sc = load_scenario(UPDATES)
    together = Assessor(sc).updates(sc.drone.sightings)
    monkeypatch.setattr(encounter, 'BLOCK_CASES', block)
    small_blocks = Assessor(sc).updates(sc.drone.sightings)
    for sighting, u, v in zip(sc.drone.sightings, together, small_blocks):
        alone = assess_sighting(sc, sighting)
        assert u.trajectories == alone.trajectories
        np.testing.assert_array_equal(u.probability, alone.probability)
        np.testing.assert_array_equal(v.probability, alone.probability)
        np.testing.assert_array_equal(u.weights, alone.weights)


@pytest.mark.parametrize('t_s', [-5e-324, -1e-310])
def test_a_sighting_a_subnormal_time_before_liftoff_plans_as_at_liftoff(t_s):
    """No overflow from the tiny time to liftoff: the courses are those of t_s = 0."""
    sc = load_scenario({})
    at_liftoff = assess_sighting(sc, dataclasses.replace(sc.drone.sightings[0], t=0.0))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        u = assess_sighting(sc, dataclasses.replace(sc.drone.sightings[0], t=t_s))
    np.testing.assert_allclose(u.courses.velocities, at_liftoff.courses.velocities,
                               rtol=1e-12)
    np.testing.assert_allclose(u.probability, at_liftoff.probability, rtol=1e-9, atol=1e-15)


def test_sighting_before_liftoff_gives_zero_before_liftoff():
    sc = load_scenario({'drone': {'sightings': [{'t': -15.0, 'position': [1500.0, 1300.0,
                                                                          300.0]}]}})
    result = assess(sc)
    assert result.t[0] == pytest.approx(-15.0)
    assert np.all(result.probability[result.t < 0] == 0.0)
    assert result.probability.max() > 0.01
    c = result.updates[0].courses
    assert np.all(c.target_times >= 0.0)


def test_known_trajectory_replaces_planning():
    sc = load_scenario({'drone': {'sightings': [{'t': 0.0, 'position': [1800, 1500, 500]}],
                                  'trajectory': [{'t': 0.0, 'velocity': [-10.0, -5.0, -2.0]}]}})
    u = assess(sc).updates[0]
    assert u.mode == 'given' and u.trajectories == 1
    d = u.to_dict()
    assert d['courses'][0]['velocity'] == [-10.0, -5.0, -2.0]
    assert d['collision_angle_deg'] is None
    # Its closest approach to the CA, checked on a dense grid.
    t = np.linspace(0.0, sc.horizon, 200001)
    drone = np.array([1800, 1500, 500]) + np.outer(t, [-10.0, -5.0, -2.0])
    gap = np.linalg.norm(sc.aircraft.flight_plan.position(t) - drone, axis=1)
    assert d['courses'][0]['target_time'] == pytest.approx(t[np.argmin(gap)], abs=1e-3)
    assert d['courses'][0]['miss_distance'] == pytest.approx(gap.min(), abs=1e-6)


@pytest.mark.parametrize('method', ['quadrature', 'paper'])
def test_a_single_trajectory_family(method):
    # max_trajectories 1: the L = 0 course alone, nothing to converge.
    sc = _with_max(load_scenario({}), 1, method=method)
    u = assess(sc).updates[0]
    assert u.trajectories == 1 and u.converged
    assert u.courses.tolerances.tolist() == [0.0]
    # ... and its series is that course's own: the same as the L = 0 course planned and
    # evaluated as a known path.
    v = u.courses.velocities[0]
    known = load_scenario({'planning': {'max_trajectories': 1},
                           'drone': {'trajectory': [{'t': 0.0, 'velocity': v.tolist()}]}})
    np.testing.assert_allclose(u.probability, assess(known).probability, rtol=1e-12,
                               atol=1e-15)


def test_to_dict_has_the_design_fields():
    d = assess(load_scenario(UPDATES)).to_dict()
    assert {'t', 'probability', 'peak', 'updates'} <= set(d)
    assert len(d['t']) == len(d['probability'])
    for u in d['updates']:
        assert {'t', 'mode', 'trajectories', 'collision_angle_deg', 'courses',
                'converged'} <= set(u)
        assert len(u['courses']) == u['trajectories']
        for c in u['courses']:
            assert {'tolerance', 'velocity', 'collision_time', 'collision_angle_deg'} <= set(c)


def test_empty_sightings_give_an_empty_series():
    result = assess(load_scenario({'drone': {'sightings': []}}))
    assert len(result.t) == 0 and result.peak.to_dict() == {'t': None, 'probability': None}


# A fixed family (M = 5): with convergence on, M itself could change with the zone.
BASE = _with_max(load_scenario({'time_step': 1.0}), 5, 1e-300)


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-3000, 5000), y=st.floats(-3000, 5000), z=st.floats(0, 1500),
       t_s=st.floats(-20, 60), r=st.floats(20, 1500), h=st.floats(20, 800),
       grow=st.floats(1.01, 3.0))
def test_probability_is_a_probability_and_grows_with_the_zone(x, y, z, t_s, r, h, grow):
    sighting = dataclasses.replace(BASE.drone.sightings[0], t=t_s, position=np.array([x, y, z]))

    def series(radius, height):
        zone = dataclasses.replace(BASE.collision_zone, radius=radius, height=height)
        return assess_sighting(dataclasses.replace(BASE, collision_zone=zone), sighting
                               ).probability

    p = series(r, h)
    assert np.all((p >= 0.0) & (p <= 1.0))
    # The courses do not depend on the zone, so P grows pointwise with r and with h.
    assert np.all(series(r * grow, h) >= p - 1e-10)
    assert np.all(series(r, h * grow) >= p - 1e-10)


def test_to_dict_is_finite_when_the_drone_starts_on_the_ca():
    # A course of zero velocity (drone already on the CA at tolerance 0) has no collision
    # angle: the core gives None, not NaN, so that strict JSON can be written.
    scenario = load_scenario({'time_step': 0.5, 'drone': {'sightings': [
        {'t': 0.0, 'position': [0.0, 0.0, 0.0]}]}})
    json.dumps(assess(scenario).to_dict(), allow_nan=False)


@pytest.mark.parametrize('method', ['quadrature', 'paper'])
@pytest.mark.parametrize('known', [False, True])
def test_a_sighting_after_the_last_sample_has_an_empty_series(method, known):
    """Step 0.2 s, horizon 69.9 s: nothing is left to sample after a sighting at 69.85 s."""
    drone = {'sightings': [{'t': 60.0, 'position': [2500.0, 2500.0, 300.0]},
                           {'t': 69.85, 'position': [2600.0, 2600.0, 300.0]}]}
    if known:
        drone['trajectory'] = [{'t': 0.0, 'velocity': [5.0, 0.0, 0.0]}]
    sc = load_scenario({'time_step': 0.2, 'planning': {'method': method}, 'drone': drone})
    assert sc.horizon == 69.9
    result = assess(sc)
    late = result.updates[1]
    assert late.t.size == 0 and late.probability.size == 0 and late.peak.t is None
    assert late.first_sample == 350      # the next multiple of the step, where none is left
    # The earlier sighting owns the whole series, as it would alone.
    alone = assess_sighting(sc, sc.drone.sightings[0])
    np.testing.assert_allclose(result.t, output_times(60.0, 0.2, 69.9))
    np.testing.assert_array_equal(result.probability, alone.probability)
    assert result.probability.max() > 0.0
    # ... and only the late one alone gives an empty assessment.
    assert assess(dataclasses.replace(sc, drone=dataclasses.replace(
        sc.drone, sightings=sc.drone.sightings[1:]))).t.size == 0


@pytest.mark.parametrize('method', ['quadrature', 'paper'])
def test_an_update_whose_courses_mix_modes_is_mixed(method):
    # Fig. 14's first sighting: below the closest approach's miss distance no tolerance L
    # intercepts (closest approach); from it on the envelope does. The update says so.
    scenario = load_scenario(ROOT / 'examples' / 'fig14a_update_far.yaml')
    scenario = dataclasses.replace(scenario, planning=dataclasses.replace(
        scenario.planning, method=method))
    first, second = assess(scenario).updates
    assert first.mode == 'mixed' and len(first.mode_changes) == 1
    change, below, above = first.mode_changes[0]
    assert (below, above) == ('closest_approach', 'envelope')
    closest = [k for k, m in enumerate(first.courses.modes) if m == 'closest_approach']
    assert first.courses.miss_distances[closest[0]] == pytest.approx(change, rel=1e-9)
    for tolerance, mode in zip(first.courses.tolerances, first.courses.modes):
        assert mode == (below if tolerance < change else above)
    assert first.to_dict()['mode_changes'] == [
        {'tolerance': change, 'below': below, 'above': above}]
    assert second.mode == 'closest_approach' and second.mode_changes == ()
    assert 'mode_changes' not in second.to_dict()


_PLAIN_CASES = [{}, {'aircraft': {'uncertainty': {'model': 'brownian',
                                                  'diffusion': [40.0, 40.0, 10.0]}}},
                str(Path(__file__).resolve().parents[2] / 'examples' / 'fig08_collision.yaml'),
                str(Path(__file__).resolve().parents[2] / 'examples' / 'fig14c_two_updates.yaml')]

_PLAIN_CHILD = """
import ast, json, sys
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess
out = [assess(load_scenario(case)).to_dict() for case in ast.literal_eval(sys.argv[1])]
print(json.dumps(out))
"""


def _numbers(data) -> list:
    """Return the numbers of a nested dict and list structure, in order (None as nan)."""
    if isinstance(data, dict):
        return [x for key in sorted(data) for x in _numbers(data[key])]
    if isinstance(data, (list, tuple)):
        return [x for item in data for x in _numbers(item)]
    if isinstance(data, (int, float)) and not isinstance(data, bool):
        return [float(data)]
    return [np.nan] if data is None else []


def test_jit_and_plain_python_assess_alike():
    """
    NUMBA_DISABLE_JIT=1 assesses as the kernels do, to 1e-15.

    Every kernel an assessment runs: planning, covariances, the cases' planes, P_H by
    Gauss-Hermite and by the panels (the Brownian CA), a given drone path.
    """
    plain = json.loads(run_without_jit(_PLAIN_CHILD, repr(_PLAIN_CASES)))
    for case, got in zip(_PLAIN_CASES, plain):
        want = json.loads(json.dumps(assess(load_scenario(case)).to_dict()))
        np.testing.assert_allclose(_numbers(got), _numbers(want), rtol=1e-15, atol=1e-15,
                                   equal_nan=True, err_msg=str(case))
