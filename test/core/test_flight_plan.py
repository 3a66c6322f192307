"""The CA flight plan: closed-form positions against numerical integration."""

from drone_risk_ros import load_scenario
from drone_risk_ros.core import FlightPlan, Phase
import numpy as np
import pytest
from scipy.integrate import solve_ivp

PHASES = [Phase(3.3, 61.03, 1.471, 45.0, 10.0), Phase(19.0, 65.98, 0.0, 45.0, 10.0),
          Phase(10.0, 65.98, 2.942, 30.0, 0.0), Phase(37.6, 95.98, 0.0, 60.0, 7.0)]


def _integrated(plan_phases, start, t_end):
    """Integrate dx/dt = v(t) phase by phase with an ODE solver (independent of the plan)."""
    pos = np.array(start, dtype=float)
    out_t, out_x = [0.0], [pos.copy()]
    t0 = 0.0
    for p in plan_phases:
        u = p.direction()

        def rhs(t, x, p=p, u=u, t0=t0):
            return u * (p.speed + p.acceleration * (t - t0))
        sol = solve_ivp(rhs, (t0, t0 + p.duration), pos, rtol=1e-12, atol=1e-9,
                        dense_output=True)
        ts = np.linspace(t0, t0 + p.duration, 50)[1:]
        out_t.extend(ts)
        out_x.extend(sol.sol(ts).T)
        pos = sol.y[:, -1]
        t0 += p.duration
    return np.array(out_t), np.array(out_x)


def test_phases_match_integration():
    plan = FlightPlan.from_phases([10.0, -5.0, 0.0], PHASES)
    t, x = _integrated(PHASES, [10.0, -5.0, 0.0], plan.end_time)
    np.testing.assert_allclose(plan.position(t), x, atol=1e-6)
    assert plan.end_time == pytest.approx(69.9)


def test_speed_and_direction_per_phase():
    plan = FlightPlan.from_phases([0, 0, 0], PHASES)
    v = plan.velocity(np.array([0.0, 3.2999, 3.3, 20.0, 25.0, 40.0]))
    speeds = np.linalg.norm(v, axis=1)
    np.testing.assert_allclose(speeds, [61.03, 61.03 + 1.471 * 3.2999, 65.98, 65.98,
                                        65.98 + 2.942 * 2.7, 95.98], rtol=1e-12)
    heading = np.degrees(np.arctan2(v[:, 1], v[:, 0]))
    np.testing.assert_allclose(heading, [45, 45, 45, 45, 30, 60], atol=1e-9)
    assert v[4, 2] == pytest.approx(0.0, abs=1e-12)   # level acceleration phase


def test_position_continuous_at_phase_boundaries():
    plan = FlightPlan.from_phases([0, 0, 0], PHASES)
    for b in np.cumsum([p.duration for p in PHASES])[:-1]:
        np.testing.assert_allclose(plan.position(b - 1e-9), plan.position(b + 1e-9), atol=1e-6)


def test_before_liftoff_and_after_end():
    plan = FlightPlan.from_phases([1, 2, 3], PHASES)
    np.testing.assert_array_equal(plan.position(-5.0), [1, 2, 3])
    np.testing.assert_array_equal(plan.velocity(-5.0), [0, 0, 0])
    end = plan.position(plan.end_time)
    v_end = plan.velocity(plan.end_time)
    np.testing.assert_allclose(plan.position(plan.end_time + 10.0), end + 10.0 * v_end)


def test_waypoints_constant_velocity():
    plan = FlightPlan.from_waypoints([0.0, 10.0, 30.0],
                                     [[0, 0, 0], [600, 0, 50], [600, 1000, 150]])
    np.testing.assert_allclose(plan.position(5.0), [300, 0, 25])
    np.testing.assert_allclose(plan.position(20.0), [600, 500, 100])
    np.testing.assert_allclose(plan.velocity(15.0), [0, 50, 5])
    with pytest.raises(ValueError):
        FlightPlan.from_waypoints([0.0, 0.0], [[0, 0, 0], [1, 1, 1]])


def test_distance_flown_matches_path_length():
    plan = FlightPlan.from_phases([0, 0, 0], PHASES)
    t = np.linspace(0, 69.9, 20001)
    # The polyline cuts the two heading corners by ~1 cm: hence rtol 1e-5, not 1e-8.
    steps = np.linalg.norm(np.diff(plan.position(t), axis=0), axis=1)
    np.testing.assert_allclose(plan.trajectory.distance_flown(69.9), steps.sum(), rtol=1e-5)


def test_default_scenario_is_paper_table_2():
    sc = load_scenario({})
    plan = sc.aircraft.flight_plan
    assert plan.end_time == pytest.approx(3.3 + 19.0 + 10.0 + 37.6)
    speeds = np.linalg.norm(plan.velocity(np.array([0.0, 3.3, 22.3, 32.3])), axis=1)
    np.testing.assert_allclose(speeds, [61.03, 65.98, 65.98, 95.98])
    assert sc.horizon == pytest.approx(plan.end_time)
    np.testing.assert_array_equal(sc.drone.sightings[0].position, [1800, 1500, 500])


def test_origin_layout_and_state_agree_with_the_plain_evaluation():
    """An origin is subtracted exactly; every shape comes back C-contiguous, times first."""
    plan = FlightPlan.from_waypoints([2.0, 10.0, 30.0], [[0, 0, 0], [80, 0, 8], [80, 300, 8]])
    origin = np.array([12.5, -3.0, 7.25])
    for t in (5.0, np.linspace(-4.0, 40.0, 7), np.linspace(-4.0, 40.0, 300).reshape(3, 100)):
        position = plan.position(t)
        assert position.shape == np.shape(t) + (3,) and position.flags.c_contiguous
        np.testing.assert_array_equal(plan.position(t, origin), position - origin)
        pos, vel = plan.state(t)
        np.testing.assert_array_equal(pos, position)
        np.testing.assert_array_equal(vel, plan.velocity(t))
        assert vel.flags.c_contiguous
        # Standing still before the first waypoint, then flying its segment's velocity.
        before = np.asarray(t) < 2.0
        np.testing.assert_array_equal(vel[before], 0.0)
        assert np.all(np.linalg.norm(vel[~before], axis=-1) > 0)
