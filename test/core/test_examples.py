"""
The scenarios of examples/ (paper Sec. 4) load, assess, and show what the paper states.

Every file in examples/ must load with ``load_scenario`` and assess without error.  The
qualitative statements of the paper's Sec. 4 that must hold on our numbers (our CA
geometry, our error model) are checked case by case below; docs/paper-reproduction.md
puts the numbers side by side with the paper's.  The default planning (the quadrature over
the collision tolerance) is checked against the paper's plain mean (Eq. 19) at large M.
"""

import copy
from functools import lru_cache
import json
from pathlib import Path

from drone_risk_ros import load_scenario, read_scenario_dict
from drone_risk_ros.core import assess, assess_sighting, Assessment, build_scenario, Scenario
from drone_risk_ros.core.vehicles.trajectory import piecewise_velocity
import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / 'examples'
FILES = sorted(EXAMPLES.glob('*.yaml'))
MODES = {'collision_course', 'envelope', 'closest_approach', 'given', 'mixed'}

EXPECTED = (
    ['fig07_drone_sigma_0', 'fig07_drone_sigma_1', 'fig07_drone_sigma_1.5',
     'fig07_drone_sigma_6', 'fig08_collision', 'fig08_noncollision', 'fig10_three_stage',
     'fig12_trajectory1', 'fig12_trajectory2', 'fig12_trajectory3', 'fig14a_update_far',
     'fig14b_update_approach', 'fig14c_two_updates']
    + [f'fig15_radius_{r}' for r in (200, 300, 450, 600)]
    + [f'fig15_height_{h}' for h in (150, 200, 280, 400)])


@lru_cache(maxsize=None)
def run(name: str) -> tuple[Scenario, Assessment]:
    scenario = load_scenario(EXAMPLES / f'{name}.yaml')
    return scenario, assess(scenario)


def value_at(assessment: Assessment, t: float) -> float:
    i = int(np.argmin(np.abs(assessment.t - t)))
    assert abs(assessment.t[i] - t) < 1e-6 + 0.5 * (assessment.t[1] - assessment.t[0])
    return float(assessment.probability[i])


def drone_position(scenario: Scenario, t: float) -> np.ndarray:
    """Nominal position of a known drone path (from its first sighting) at ``t``."""
    s = scenario.drone.sightings[0]
    traj = scenario.drone.trajectory
    return piecewise_velocity(s.t, s.position, traj.times, traj.velocities).position(t)


def test_all_paper_cases_are_there():
    assert sorted(p.stem for p in FILES) == sorted(EXPECTED)


@pytest.mark.parametrize('path', FILES, ids=[p.stem for p in FILES])
def test_example_loads_and_assesses(path):
    text = path.read_text(encoding='utf-8')
    assert text.startswith('# Paper Fig.'), 'each example starts with a header comment'
    scenario, assessment = run(path.stem)
    assert len(assessment.t) > 1
    assert np.all(np.isfinite(assessment.probability))
    assert np.all((assessment.probability >= 0.0) & (assessment.probability <= 1.0))
    assert assessment.peak.probability > 0.0
    assert len(assessment.updates) == len(scenario.drone.sightings)
    for update in assessment.updates:
        assert update.mode in MODES
        assert update.trajectories >= 1
    json.dumps(assessment.to_dict(), allow_nan=False)


# --- Fig. 8 / 9: collision and non-collision ------------------------------------------

def test_fig08_collision_course_meets_the_ca_at_35_s():
    scenario, _ = run('fig08_collision')
    ca = scenario.aircraft.flight_plan.position(35.0)
    assert np.linalg.norm(drone_position(scenario, 35.0) - ca) < 0.01


def test_fig08_collision_peaks_near_35_s_far_above_the_noncollision_case():
    # Paper: "the largest collision probability correspondingly appears at the same time"
    # (35 s); the non-collision case is "relatively lower".  Ours peaks within 1.5 s of
    # 35 s (the error still grows while the mean passes through the zone) and at least 10
    # times above the non-collision case, at the peak and at 35 s itself.
    _, hit = run('fig08_collision')
    _, miss = run('fig08_noncollision')
    assert abs(hit.peak.t - 35.0) <= 1.5
    assert hit.peak.probability > 0.5
    assert hit.peak.probability >= 10.0 * miss.peak.probability
    assert value_at(hit, 35.0) >= 10.0 * value_at(miss, 35.0)


# --- Fig. 10 / 11: three stages ---------------------------------------------------------

def test_fig10_peak_during_the_turn_and_decay_once_leaving():
    scenario, a = run('fig10_three_stage')
    assert list(scenario.drone.trajectory.times) == [0.0, 34.0, 43.0]
    assert 34.0 <= a.peak.t <= 43.0
    assert value_at(a, 60.0) < 1e-6 * a.peak.probability
    assert value_at(a, 20.0) < 1e-6 * a.peak.probability


# --- Fig. 12 / 13: three given trajectories ---------------------------------------------

@pytest.mark.parametrize('name, t_drone, t_ca', [('fig12_trajectory1', 23.3, 35.0),
                                                 ('fig12_trajectory2', 27.4, 27.4),
                                                 ('fig12_trajectory3', 56.0, 20.0)])
def test_fig12_trajectories_reach_the_ca_path_when_the_paper_says(name, t_drone, t_ca):
    scenario, _ = run(name)
    point = scenario.aircraft.flight_plan.position(t_ca)
    assert np.linalg.norm(drone_position(scenario, t_drone) - point) < 0.01


def test_fig12_trajectory2_is_the_most_dangerous():
    # Paper: trajectories 1 and 3 are staggered in time with the CA ("more likely to avoid
    # the CA"), trajectory 2 meets it (t_CA = t_D = 27.4 s): a high probability.
    peaks = {k: run(f'fig12_trajectory{k}')[1].peak.probability for k in (1, 2, 3)}
    assert peaks[2] > peaks[1] and peaks[2] > peaks[3]
    assert peaks[2] > 0.9


def at_times(update, times):
    """Return the update's probabilities at grid times ``times`` (from its own series)."""
    dt = update.t[1] - update.t[0]
    k = np.round(times / dt).astype(int) - update.first_sample
    np.testing.assert_allclose(update.t[k], times, rtol=0, atol=1e-9)
    return update.probability[k]


# --- Fig. 14: position updates ---------------------------------------------------------

@pytest.mark.parametrize('name', ['fig14a_update_far', 'fig14b_update_approach',
                                  'fig14c_two_updates'])
def test_fig14_series_is_piecewise_and_changes_at_each_update(name):
    # Each stretch comes from the latest sighting before it: before an update the series
    # is the previous sighting's, from the update on it is the new sighting's, and that
    # differs from what the previous plan would have given (by more than 0.01 somewhere).
    scenario, a = run(name)
    sightings = scenario.drone.sightings
    assert [u.sighting.t for u in a.updates] == [s.t for s in sightings]
    assert a.t[0] == sightings[0].t
    for j, update in enumerate(a.updates):
        own = (a.t >= update.sighting.t - 1e-9)
        if j + 1 < len(a.updates):
            own &= a.t < a.updates[j + 1].sighting.t - 1e-9
        alone = at_times(assess_sighting(scenario, update.sighting), a.t[own])
        np.testing.assert_allclose(a.probability[own], alone, rtol=0, atol=1e-12)
        if j:
            before = at_times(assess_sighting(scenario, a.updates[j - 1].sighting), a.t[own])
            assert np.max(np.abs(alone - before)) > 0.01
            assert update.collision_angle_deg != a.updates[j - 1].collision_angle_deg


# --- Fig. 15: size of the collision zone -----------------------------------------------

@pytest.mark.parametrize('kind, sizes', [('radius', (200, 300, 450, 600)),
                                         ('height', (150, 200, 280, 400))])
def test_fig15_probability_grows_with_the_zone(kind, sizes):
    # Paper: "the collision probability increases as the collision zone goes bigger".
    # The courses do not depend on r or h, the zones are nested: P(t) cannot decrease
    # anywhere, and the peak grows strictly.
    runs = [run(f'fig15_{kind}_{size}')[1] for size in sizes]
    for small, big in zip(runs, runs[1:]):
        np.testing.assert_array_equal(small.t, big.t)
        assert np.all(big.probability >= small.probability - 1e-12)
        assert big.peak.probability > small.peak.probability


# --- Fig. 6 / 7: the drone's error ----------------------------------------------------

def test_fig07_probability_falls_as_the_drone_error_grows():
    # Paper: with zero drone error P is highest; it falls as the drone's standard deviation
    # grows (basic, 1.5x, 6x).  Asserted here: the planned course is the same in all four
    # cases (planning ignores the error), and at the time where the nominal paths come
    # closest (the planned target time; with the climb/descent limits the paths approach
    # within the zone but do not meet) P falls strictly as the drone's sigma grows
    # 0 -> 1 -> 1.5 -> 6; so does the peak of P(t).
    names = ['fig07_drone_sigma_0', 'fig07_drone_sigma_1', 'fig07_drone_sigma_1.5',
             'fig07_drone_sigma_6']
    runs = [run(n)[1] for n in names]
    first = runs[0].updates[0].courses
    for a in runs[1:]:
        np.testing.assert_allclose(a.updates[0].courses.velocities, first.velocities,
                                   rtol=0, atol=1e-9)
    t_meet = float(first.target_times[0])
    at_meet = [value_at(a, t_meet) for a in runs]
    assert all(x > y for x, y in zip(at_meet, at_meet[1:])), at_meet
    peaks = [a.peak.probability for a in runs]
    assert all(x > y for x, y in zip(peaks, peaks[1:])), peaks


# --- the default planning against the paper's plain mean ------------------------------

COARSE_STEP = 0.5       # s: the output grid of this check (the plain means cost M courses)
# With the limits lifted (the paper's planning): one case per kind of family, since the
# Fig. 7 and Fig. 15 files share theirs (only the drone's error or the zone differ): a
# collision-course family planned from one sighting, the same from three, and the case
# whose plain mean stopped farthest from its limit (docs/paper-reproduction.md).
LIFTED = ['fig07_drone_sigma_1', 'fig14c_two_updates', 'fig15_radius_600']


@lru_cache(maxsize=None)
def coarse(name: str, lifted: bool, **planning) -> Assessment:
    """Assess an example on the coarse grid, optionally with the climb/descent limits lifted."""
    data = copy.deepcopy(read_scenario_dict(EXAMPLES / f'{name}.yaml'))
    data['time_step'] = COARSE_STEP
    data['planning'].update(planning)
    if lifted:          # the paper's planning: any straight course at full speed
        drone = data['drone']
        drone['max_climb_rate'] = drone['max_descent_rate'] = drone['speed']
    return assess(build_scenario(data))


@pytest.mark.parametrize('name, lifted', [(p.stem, False) for p in FILES]
                         + [(name, True) for name in LIFTED],
                         ids=[p.stem for p in FILES] + [f'{n}-lifted' for n in LIFTED])
def test_default_series_is_the_limit_of_the_plain_mean(name, lifted):
    # The default planning integrates P(t; L) over the tolerance L (the M -> infinity limit
    # of Eq. 19) to within epsilon of each update's peak.  The plain mean of Eq. 19 tends
    # to the same limit as 1/M: at M = 4097 it is off by about |P(4097) - P(2049)| (its
    # error halves from one level to the next).  Each update's whole series, from its
    # sighting to the horizon, must agree with it within that plus epsilon times its peak.
    quadrature = coarse(name, lifted)
    fine = coarse(name, lifted, method='paper', epsilon=1e-300, max_trajectories=4097)
    half = coarse(name, lifted, method='paper', epsilon=1e-300, max_trajectories=2049)
    epsilon = load_scenario(EXAMPLES / f'{name}.yaml').planning.epsilon
    for q, f, h in zip(quadrature.updates, fine.updates, half.updates, strict=True):
        assert q.converged
        np.testing.assert_allclose(q.weights.sum(), 1.0, rtol=0, atol=1e-12)
        assert f.trajectories == (1 if q.mode == 'given' else 4097)
        np.testing.assert_array_equal(q.t, f.t)
        own = float(np.max(np.abs(f.probability - h.probability)))
        allowed = own + epsilon * float(np.max(q.probability))
        change = float(np.max(np.abs(q.probability - f.probability)))
        assert change <= allowed, (q.sighting.t, change, own, allowed)
