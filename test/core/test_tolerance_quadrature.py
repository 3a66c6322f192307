"""
The default course family: the mean over the tolerance L computed as an integral.

Checked against the paper's plain mean (Eq. 19) at large M, whose own error is known from
two M; the weights and the series they define; the regime pieces; the error control.
"""

import dataclasses

from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, Sighting
from drone_risk_ros.core.planning.tolerance_pieces import regime, tolerance_pieces
from drone_risk_ros.core.series.encounter import AircraftGrid, Encounter
from drone_risk_ros.core.series.families import course_planner
from drone_risk_ros.core.series.gauss_kronrod import G3, K7
import numpy as np
import pytest

BASE = load_scenario({'time_step': 1.0})
# Sightings whose families are of every kind: closest approach and envelope (the default),
# all collision courses, collision courses and envelope, envelope only, and one before
# liftoff with an intercept at liftoff.
SIGHTINGS = {
    'default': (0.0, [1800.0, 1500.0, 500.0]),
    'collision': (-20.19, [2606.6, 1902.2, 347.6]),
    'collision_and_envelope': (-8.62, [2334.7, 2665.5, 442.0]),
    'envelope': (-29.84, [1630.9, 2805.2, 571.1]),
    'closest_and_envelope': (-2.4, [1860.6, 2985.3, 664.3]),
    'at_liftoff': (-29.01, [1910.9, 809.4, 28.7]),
}


def scenario(name, method='quadrature', epsilon=1e-3, max_trajectories=256):
    t, x = SIGHTINGS[name]
    planning = dataclasses.replace(BASE.planning, method=method, epsilon=epsilon,
                                   max_trajectories=max_trajectories)
    drone = dataclasses.replace(BASE.drone, sightings=(
        Sighting(t, np.array(x), BASE.drone.sighting_covariance),))
    return dataclasses.replace(BASE, planning=planning, drone=drone)


def update(sc):
    return assess(sc).updates[0]


def test_the_nested_rules_are_exact_to_their_degree():
    for rule, degree in ((G3, 5), (K7, 11)):
        for k in range(degree + 2):
            exact = 2.0 / (k + 1) if k % 2 == 0 else 0.0
            err = abs(rule.weights @ rule.nodes ** k - exact)
            assert (err < 1e-14) == (k <= degree), (len(rule.nodes), k)
    # Patterson (1968): the 7-point Kronrod extension of the 3-point Gauss rule.
    np.testing.assert_allclose(K7.nodes[4:], [0.434243749346802558, 0.774596669241483377,
                                              0.960491268708020283], rtol=0, atol=1e-15)
    np.testing.assert_allclose(K7.weights[3:], [0.450916538658474142, 0.401397414775962222,
                                                0.268488089868333440, 0.104656226026467265],
                               rtol=0, atol=4e-15)
    assert np.isin(G3.nodes, K7.nodes).all()


@pytest.mark.parametrize('name', sorted(SIGHTINGS))
def test_weights_sum_to_one_and_make_the_series(name):
    sc = scenario(name)
    u = update(sc)
    assert u.weights.shape == (u.trajectories,)
    assert np.all(u.weights > 0)
    assert u.weights.sum() == pytest.approx(1.0, abs=1e-14)
    # The series is the weighted sum of the listed courses' own series.
    encounter = Encounter(sc, u.sighting, AircraftGrid(sc))
    each = encounter.straight_probability(u.courses.velocities)
    np.testing.assert_allclose(u.weights @ each, u.probability, rtol=0, atol=1e-15)
    d = u.to_dict()
    assert [c['weight'] for c in d['courses']] == u.weights.tolist()


@pytest.mark.parametrize('name', sorted(SIGHTINGS))
def test_every_course_inside_a_piece_shares_its_regime(name):
    sc = scenario(name)
    sighting = sc.drone.sightings[0]
    planner = course_planner(sc, sighting)
    pieces, ends = tolerance_pieces(planner, sc.min_collision_radius)
    np.testing.assert_array_equal(ends.tolerances, [0.0, sc.min_collision_radius])
    assert pieces[0].lo == 0.0 and pieces[-1].hi == sc.min_collision_radius
    assert all(a.hi == b.lo for a, b in zip(pieces, pieces[1:]))
    regimes = []
    for p in pieces:
        inside = np.linspace(p.lo, p.hi, 41)[1:-1]
        courses = planner.plan_courses(inside)
        assert len(set(regime(planner, courses))) == 1, (p.lo, p.hi)
        regimes.append(regime(planner, courses)[0])
        if p.constant:     # one course for the whole piece
            np.testing.assert_array_equal(courses.velocities,
                                          np.repeat(p.middle.velocities, len(inside), 0))
    # Neighbouring pieces differ in regime, or in the course (at a jump of the passage).
    assert len(regimes) == 1 or all(a != b for a, b in zip(regimes, regimes[1:]))


@pytest.mark.parametrize('name', sorted(SIGHTINGS))
def test_agrees_with_the_plain_mean_at_large_m(name):
    # The plain mean over M even tolerances converges to the integral as 1/M; its error at
    # M = 4097 is about its change from M = 2049 to 4097.  The quadrature (epsilon 1e-6)
    # agrees with it within that error.
    q = update(scenario(name, epsilon=1e-6)).probability
    p4097 = update(scenario(name, 'paper', 1e-300, 4097)).probability
    p2049 = update(scenario(name, 'paper', 1e-300, 2049)).probability
    own = np.max(np.abs(p4097 - p2049))
    assert np.max(np.abs(q - p4097)) <= 1.5 * own + 1e-6 * np.max(q) + 1e-14


@pytest.mark.parametrize('name', ['default', 'collision_and_envelope', 'envelope'])
def test_error_stays_within_epsilon_of_the_peak(name):
    coarse = update(scenario(name, epsilon=1e-2))
    fine = update(scenario(name, epsilon=1e-9, max_trajectories=4097))
    assert coarse.converged and fine.converged
    peak = np.max(fine.probability)
    assert np.max(np.abs(coarse.probability - fine.probability)) <= 1e-2 * peak
    assert coarse.trajectories <= fine.trajectories


def test_a_piece_whose_course_does_not_depend_on_l_costs_one_course():
    u = update(scenario('default'))
    closest = [m == 'closest_approach' for m in u.courses.modes]
    assert sum(closest) == 1
    # Its weight is the share of [0, r_min] below the least reachable distance.
    assert u.weights[closest.index(True)] == pytest.approx(
        u.courses.miss_distances[closest.index(True)] / BASE.min_collision_radius, rel=1e-9)


def test_the_cap_stops_the_refinement_and_says_so():
    u = update(scenario('closest_and_envelope', epsilon=1e-12, max_trajectories=12))
    assert not u.converged
    assert u.trajectories <= 12
    assert u.weights.sum() == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize('name', sorted(SIGHTINGS))
def test_the_angle_range_spans_the_whole_tolerance_range(name):
    # The paper's [gamma_rmin, gamma_0]: the courses at L = r_min and L = 0 bound it, as
    # planned on their own.
    sc = scenario(name)
    u = update(sc)
    planner = course_planner(sc, u.sighting)
    ends = planner.plan_courses(np.array([0.0, sc.min_collision_radius])).angles_deg
    lo, hi = u.collision_angle_deg
    assert lo <= np.min(ends) + 1e-12 and hi >= np.max(ends) - 1e-12
    inner = u.courses.angles_deg
    assert lo == min(np.min(ends), np.min(inner)) and hi == max(np.max(ends), np.max(inner))
