"""Collision-course planning: speed, tolerance, earliest intercept, limits, fallbacks."""

from drone_risk_ros import load_scenario
from drone_risk_ros.core import FlightPlan, Phase
from drone_risk_ros.core.planning import collision_roots
from drone_risk_ros.core.planning.planner import (
    CLOSEST_APPROACH, COLLISION_COURSE, CoursePlanner, Courses, DronePerformance, ENVELOPE,
)
from drone_risk_ros.core.planning.tolerance_pieces import switch_values
from drone_risk_ros.core.vehicles.trajectory import norm
import numpy as np
from plain_python import run_without_jit
import pytest

PLAN = load_scenario({}).aircraft.flight_plan
FREE = DronePerformance(20.0, 1e3, 1e3)        # no vertical limit in practice
MAVIC = DronePerformance(20.0, 5.0, 3.0)
L = np.linspace(0.0, 18.946, 9)


def plan_courses(plan: FlightPlan, t_s: float, x_d: np.ndarray, drone: DronePerformance,
                 tolerances: np.ndarray, horizon: float) -> Courses:
    """Plan one straight course per tolerance from the sighting ``(t_s, x_d)``."""
    return CoursePlanner(plan, t_s, x_d, drone, horizon).plan_courses(tolerances)


def _reach_distance(plan, t_s, x_d, perf, t):
    """Brute force: least distance from the CA to points the drone can reach at t."""
    tau = t - t_s
    rel = plan.position(t) - x_d                      # (N, 3)
    ang = np.linspace(0, 2 * np.pi, 721)
    rad = np.linspace(0, 1, 201)
    # Candidate horizontal offsets on a polar grid, vertical offsets clamped exactly.
    hx = perf.speed * tau[:, None, None] * rad[None, :, None] * np.cos(ang)[None, None, :]
    hy = perf.speed * tau[:, None, None] * rad[None, :, None] * np.sin(ang)[None, None, :]
    dz = np.clip(rel[:, 2], -perf.max_descent_rate * tau, perf.max_climb_rate * tau)
    d = np.sqrt((rel[:, 0, None, None] - hx) ** 2 + (rel[:, 1, None, None] - hy) ** 2
                + (rel[:, 2] - dz)[:, None, None] ** 2)
    return d.min(axis=(1, 2))


def _cylinder_distance(plan, t_s, x_d, perf, t):
    """Distance from the CA to the reachable cylinder: hypot of radial and vertical excess."""
    tau = t - t_s
    rel = plan.position(t) - x_d
    radial = np.maximum(np.hypot(rel[:, 0], rel[:, 1]) - perf.speed * tau, 0.0)
    above = rel[:, 2] - perf.max_climb_rate * tau
    below = -perf.max_descent_rate * tau - rel[:, 2]
    return np.hypot(radial, np.maximum(np.maximum(above, below), 0.0))


@pytest.mark.parametrize('x_d, t_s', [((1800.0, 1500.0, 500.0), 0.0),
                                      ((1000.0, 1500.0, 500.0), 0.0),
                                      ((2120.0, 2188.0, 105.7), 22.5),
                                      ((1126.0, 1133.0, 101.6), 10.0),
                                      ((1200.0, 900.0, 300.0), -20.0)])
def test_collision_course_solves_the_equation_at_the_earliest_time(x_d, t_s):
    c = plan_courses(PLAN, t_s, np.array(x_d), FREE, L, 69.9)
    assert set(c.modes) == {COLLISION_COURSE}
    np.testing.assert_allclose(np.linalg.norm(c.velocities, axis=1), 20.0, rtol=1e-12)
    gap = np.linalg.norm(PLAN.position(c.collision_times) - np.array(x_d), axis=1)
    np.testing.assert_allclose(gap, 20.0 * (c.collision_times - t_s) + L, atol=1e-6)
    # The drone ends exactly L short of the CA, heading straight at it.
    drone_at = np.array(x_d) + c.velocities * (c.collision_times - t_s)[:, None]
    np.testing.assert_allclose(np.linalg.norm(PLAN.position(c.collision_times) - drone_at,
                                              axis=1), L, atol=1e-6)
    # Earliest: on a dense grid before t_c the CA is out of reach (f > 0).
    for tc, tol in zip(c.collision_times, L):
        t = np.linspace(max(t_s, 0.0), tc, 20000)[:-1]
        f = np.linalg.norm(PLAN.position(t) - np.array(x_d), axis=1) - 20.0 * (t - t_s) - tol
        assert np.all(f > -1e-9)
    assert np.all(c.collision_times > max(t_s, 0.0))
    if t_s >= 0:   # a larger tolerance never lets a head-on collision happen later
        assert np.all(np.diff(c.collision_times) <= 1e-9)


def test_collision_course_on_a_waypoint_plan():
    plan = FlightPlan.from_waypoints([0, 20, 60], [[0, 0, 0], [1200, 0, 150], [1200, 2400, 450]])
    x_d = np.array([1500.0, 800.0, 300.0])
    c = plan_courses(plan, 0.0, x_d, FREE, L, 60.0)
    gap = np.linalg.norm(plan.position(c.collision_times) - x_d, axis=1)
    np.testing.assert_allclose(gap, 20.0 * c.collision_times + L, atol=1e-6)


def test_collision_angle_sign_and_range():
    # Drone ahead of the CA, beside its track: it meets the oncoming CA, leaning against
    # the CA's direction of travel (negative), as in the paper's Fig. 14 cases.
    c = plan_courses(PLAN, 0.0, np.array([2120.0, 2188.0, 105.7]), FREE, L, 69.9)
    assert np.all(c.angles_deg < 0) and np.all(c.angles_deg > -90)
    # Drone behind the CA's position at the collision: it leans forward (positive).
    plan = FlightPlan.from_phases([0, 0, 0], [Phase(60.0, 10.0, 0.0, 0.0, 0.0)])
    c = plan_courses(plan, 0.0, np.array([0.0, 300.0, 0.0]), FREE, L[:1], 60.0)
    # Meets at x = 10 t with |(10 t, -300)| = 20 t: t = 300/sqrt(300), course leans +30 deg.
    assert c.collision_times[0] == pytest.approx(300.0 / np.sqrt(300.0))
    assert c.angles_deg[0] == pytest.approx(30.0)


def test_vertical_limits_force_the_envelope_and_are_respected():
    x_d = np.array([1800.0, 1500.0, 500.0])
    free = plan_courses(PLAN, 0.0, x_d, FREE, L, 69.9)
    assert np.all(free.velocities[:, 2] < -3.0)     # the free course descends too fast
    c = plan_courses(PLAN, 0.0, x_d, MAVIC, L, 69.9)
    assert not set(c.modes) & {COLLISION_COURSE}
    v = c.velocities
    assert np.all(np.hypot(v[:, 0], v[:, 1]) <= 20.0 + 1e-9)
    assert np.all(v[:, 2] >= -3.0 - 1e-9) and np.all(v[:, 2] <= 5.0 + 1e-9)


def test_envelope_intercept_is_the_earliest_reachable():
    x_d = np.array([1800.0, 1500.0, 500.0])
    c = plan_courses(PLAN, 0.0, x_d, MAVIC, L, 69.9)
    env = np.array([m == ENVELOPE for m in c.modes])
    assert env.any()
    for tc, tol, v in zip(c.collision_times[env], L[env], c.velocities[env]):
        # Ends within L of the CA ...
        miss = np.linalg.norm(PLAN.position(tc) - (x_d + v * tc))
        assert miss == pytest.approx(tol, abs=1e-6)
        # ... and nothing the drone can reach is within L of the CA earlier (brute force,
        # resolution of the polar grid ~ 0.1 m at these ranges).
        t = np.linspace(0.0, tc - 0.05, 300)
        assert np.all(_reach_distance(PLAN, 0.0, x_d, MAVIC, t) > tol - 0.2)


def test_closest_approach_when_nothing_is_reachable():
    x_d = np.array([1800.0, 1500.0, 500.0])
    c = plan_courses(PLAN, 0.0, x_d, MAVIC, np.array([0.0, 1.0]), 69.9)
    assert set(c.modes) == {CLOSEST_APPROACH}
    assert np.all(np.isnan(c.collision_times))
    # Against 20000 random constant-velocity courses inside the envelope (horizontal
    # speed V, any vertical rate within the limits): none gets closer to the CA, the best
    # of them comes close to the planned one, and the planned course achieves its miss.
    rng = np.random.default_rng(3)
    n = 20000
    # Half spread over the whole envelope, half near the planned course.
    heading = np.arctan2(c.velocities[0, 1], c.velocities[0, 0])
    ang = np.concatenate((rng.uniform(0, 2 * np.pi, n // 2),
                          heading + rng.normal(0.0, 0.01, n // 2)))
    vz = np.concatenate((rng.uniform(-3.0, 5.0, n // 2),
                         np.minimum(-3.0 + np.abs(rng.normal(0.0, 0.2, n // 2)), 5.0)))
    v = np.column_stack((20 * np.cos(ang), 20 * np.sin(ang), vz))
    t = np.linspace(0.0, 69.9, 1400)
    ca = PLAN.position(t)
    d = np.linalg.norm(ca[None] - (x_d + v[:, None, :] * t[None, :, None]), axis=2).min(axis=1)
    assert d.min() >= c.miss_distances[0] - 1e-6
    assert d.min() <= c.miss_distances[0] + 1.0
    tt = np.linspace(c.target_times[0] - 1.0, c.target_times[0] + 1.0, 20001)
    own = np.linalg.norm(PLAN.position(tt) - (x_d + c.velocities[0] * tt[:, None]),
                         axis=1).min()
    assert own == pytest.approx(c.miss_distances[0], abs=0.05)
    assert np.all(c.miss_distances > 1.0)
    # The course flies there inside the envelope.
    assert c.velocities[0, 2] >= -3.0 - 1e-9


def test_far_drone_has_no_intercept():
    c = plan_courses(PLAN, 0.0, np.array([-4000.0, 4000.0, 100.0]), MAVIC, L, 69.9)
    assert set(c.modes) == {CLOSEST_APPROACH}
    assert c.mode == CLOSEST_APPROACH


def test_sighted_before_liftoff_within_reach_intercepts_at_liftoff():
    # A few hundred metres from the runway 40 s before the roll: the CA's first position
    # is within reach at liftoff, so the earliest intercept is liftoff itself (the drone
    # can wait on the departure path), not the last moment of reach later in the climb.
    x_d = np.array([300.0, 200.0, 50.0])
    c = plan_courses(PLAN, -40.0, x_d, FREE, L, 69.9)
    assert set(c.modes) == {COLLISION_COURSE}
    np.testing.assert_array_equal(c.collision_times, 0.0)
    # It flies straight at the CA's liftoff point and arrives there at liftoff: slower
    # than V, since it has time to spare.
    np.testing.assert_allclose(x_d + c.velocities * 40.0, PLAN.position(np.zeros(9)), atol=1e-9)
    assert np.all(np.linalg.norm(c.velocities, axis=1) < 20.0)
    # The same with the Mavic's vertical limits (a descent of 50 m in 40 s is within them).
    m = plan_courses(PLAN, -40.0, x_d, MAVIC, L, 69.9)
    np.testing.assert_array_equal(m.collision_times, 0.0)
    # Brute force: at liftoff the distance is within V (0 - t_s) + L.
    gap = np.linalg.norm(PLAN.position(0.0) - x_d)
    assert gap <= 20.0 * 40.0


@pytest.mark.parametrize('seed', range(4))
def test_earliest_intercepts_against_a_dense_brute_force(seed):
    # Random sightings (some before liftoff) and tolerances: the planned intercept time is
    # the first time on a dense grid (1 ms) at which the CA is within reach, for the
    # collision course (sphere of radius V tau + L) and for the envelope (distance to the
    # reachable cylinder from its radial and vertical excess, at L = 0 too).
    rng = np.random.default_rng(seed)
    for _ in range(6):
        x_d = rng.uniform([-500.0, -500.0, 0.0], [3000.0, 3000.0, 800.0])
        t_s = float(rng.uniform(-40.0, 30.0))
        tol = np.array([0.0, float(rng.uniform(0.0, 18.9))])
        c = plan_courses(PLAN, t_s, x_d, MAVIC, tol, 69.9)
        for j in range(2):
            if c.modes[j] == CLOSEST_APPROACH:
                continue
            t0 = max(t_s, 0.0)
            tc = c.collision_times[j]
            if c.modes[j] == COLLISION_COURSE:
                t = np.arange(t0, tc + 0.002, 0.001)
                f = (np.linalg.norm(PLAN.position(t) - x_d, axis=1) - 20.0 * (t - t_s)
                     - tol[j])
            else:
                t = np.arange(t0, tc + 0.002, 0.001)
                f = _cylinder_distance(PLAN, t_s, x_d, MAVIC, t) - tol[j]
            reached = np.flatnonzero(f <= 1e-6)
            first = t[reached[0]] if reached.size else np.inf
            assert tc == pytest.approx(first, abs=0.0015), (x_d, t_s, tol[j], c.modes[j])


def test_norm_of_many_rows_equals_the_row_sums_exactly():
    """Component by component (long arrays) or by row sums (short): the same bits."""
    rows = np.random.default_rng(3).normal(size=(500, 3)) * 1e3
    for n in (1, 7, 63, 64, 500):
        np.testing.assert_array_equal(norm(rows[:n]), np.sqrt((rows[:n] ** 2).sum(axis=-1)))


def test_switch_and_passage_rows_asked_for_equal_all_rows():
    """Only the rows asked for are computed, each exactly as among all of them."""
    planner = CoursePlanner(PLAN, 0.0, np.array([1800.0, 1500.0, 500.0]), MAVIC, 69.9)
    t = np.linspace(0.0, 69.9, 50)
    rel, tau = PLAN.position(t, planner.x_d), t - planner.t_s
    every = switch_values(MAVIC, rel, tau)
    for rows in ((3, 4), (0, 1, 2), (2,), (4, 0)):
        np.testing.assert_array_equal(switch_values(MAVIC, rel, tau, rows), every[list(rows)])
    both = planner.passage_values(rel, tau)
    for k in (0, 1):
        np.testing.assert_array_equal(planner.passage_values(rel, tau, (k,))[0], both[k])


def test_collision_roots_do_not_depend_on_the_batch_size(monkeypatch):
    """Segments solved in several batches give the earliest roots of one batch."""
    planner = CoursePlanner(PLAN, -20.0, np.array([2600.0, 1900.0, 350.0]), FREE, 69.9)
    one = planner.collision_times(L)
    monkeypatch.setattr(collision_roots, 'QUARTIC_BLOCK', 1)         # one segment per batch
    several = CoursePlanner(PLAN, -20.0, np.array([2600.0, 1900.0, 350.0]), FREE, 69.9)
    np.testing.assert_allclose(several.collision_times(L), one, rtol=0, atol=1e-9)
    assert np.all(np.isfinite(one))


_PLAIN_CHILD = """
import sys
import numpy as np
from drone_risk_ros import load_scenario
from drone_risk_ros.core.planning.planner import CoursePlanner, DronePerformance
from drone_risk_ros.core.planning.tolerance_pieces import tolerance_pieces
PLAN = load_scenario({}).aircraft.flight_plan
out = {}
for i, (x, t_s, climb) in enumerate(eval(sys.argv[1])):
    drone = DronePerformance(20.0, climb, 3.0)
    planner = CoursePlanner(PLAN, t_s, np.array(x), drone, 69.9, 18.946)
    split = tolerance_pieces(planner, 18.946)
    out[f'levels{i}'] = np.array([p.lo for p in split.pieces] + [split.pieces[-1].hi])
    c = planner.plan_courses(np.linspace(0.0, 18.946, 9))
    for name in ('velocities', 'collision_times', 'target_times', 'miss_distances',
                 'angles_deg'):
        out[f'{name}{i}'] = getattr(c, name)
np.savez(sys.argv[2], **out)
"""

#: Sightings whose planning takes every path: envelope and closest approach, collision
#: courses with and without vertical limits, before liftoff.
_PLAIN_SIGHTINGS = [((1800.0, 1500.0, 500.0), 0.0, 5.0), ((2120.0, 2188.0, 105.7), 22.5, 1e3),
                    ((1200.0, 900.0, 300.0), -20.0, 5.0), ((300.0, 200.0, 50.0), -40.0, 5.0)]


def test_jit_and_plain_python_plan_alike(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs the planner's kernels as plain Python, to the same courses."""
    from drone_risk_ros.core.planning.tolerance_pieces import tolerance_pieces
    run_without_jit(_PLAIN_CHILD, repr(_PLAIN_SIGHTINGS), str(tmp_path / 'out.npz'))
    plain = np.load(tmp_path / 'out.npz')
    for i, (x, t_s, climb) in enumerate(_PLAIN_SIGHTINGS):
        planner = CoursePlanner(PLAN, t_s, np.array(x), DronePerformance(20.0, climb, 3.0),
                                69.9, 18.946)
        split = tolerance_pieces(planner, 18.946)
        levels = [p.lo for p in split.pieces] + [split.pieces[-1].hi]
        np.testing.assert_allclose(levels, plain[f'levels{i}'], rtol=1e-15, atol=1e-15)
        c = planner.plan_courses(L)
        for name in ('velocities', 'collision_times', 'target_times', 'miss_distances',
                     'angles_deg'):
            np.testing.assert_allclose(getattr(c, name), plain[f'{name}{i}'], rtol=1e-15,
                                       atol=1e-15, err_msg=f'{name} {i}')


def _reference_real_roots(coeffs: np.ndarray) -> np.ndarray:
    """Real roots (30 digits, mpmath) of a polynomial, leading coefficients below 1e-14 cut."""
    import warnings
    import mpmath
    c = coeffs / np.abs(coeffs).max()
    c = c[np.flatnonzero(np.abs(c) > 1e-14)[0]:]
    with mpmath.workdps(30), warnings.catch_warnings():
        warnings.simplefilter('ignore', DeprecationWarning)     # (the order of mpmath < 1.4)
        roots = mpmath.polyroots([mpmath.mpf(float(x)) for x in c], maxsteps=200, extraprec=200)
        return np.sort([float(mpmath.re(r)) for r in roots
                        if abs(mpmath.im(r)) <= 1e-6 * (1 + abs(mpmath.re(r)))])


@pytest.mark.parametrize('kind', ['four real', 'two real', 'none real', 'double', 'quadratic',
                                  'linear'])
def test_quartic_real_roots_against_a_30_digit_reference(kind):
    """The collision quartics' real roots, every kind of root set, as mpmath finds them."""
    rng = np.random.default_rng(5)
    for _ in range(40):
        r = rng.uniform(-80.0, 80.0, 4)
        pair = complex(rng.uniform(-80.0, 80.0), rng.uniform(0.5, 30.0))
        roots = {'four real': r, 'two real': [r[0], r[1], pair, pair.conjugate()],
                 'none real': [pair, pair.conjugate(), 2 * pair, 2 * pair.conjugate()],
                 'double': [r[0], r[0], r[1], r[2]], 'quadratic': r[:2],
                 'linear': r[:1]}[kind]
        coeffs = np.real(np.poly(roots)) * rng.uniform(0.1, 1e4)
        coeffs = np.concatenate((np.zeros(5 - len(coeffs)), coeffs))   # leading zeros
        found = np.empty(4)
        n = collision_roots.real_roots(coeffs, np.empty(5), found)
        expected = _reference_real_roots(coeffs)
        # A double root is only defined to sqrt(eps) by its rounded coefficients: it may
        # come as one root or two, on either side.
        atol = 1e-5 if kind == 'double' else 1e-11
        gaps = np.abs(found[:n, None] - expected[None, :])
        assert np.all(gaps.min(axis=1, initial=np.inf) <= atol), (kind, coeffs)
        assert np.all(gaps.min(axis=0, initial=np.inf) <= atol), (kind, coeffs)
        assert n == len(expected) or kind == 'double'
        assert np.all(np.diff(found[:n]) >= 0)
