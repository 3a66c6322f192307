"""Acceptance rules for fixes and flight plans (pure Python)."""

import dataclasses
import math

from drone_risk_ros import load_scenario
from drone_risk_ros.core.scenario.limits import MAX_LIST_ITEMS
from drone_risk_ros.tracking.diagnostics import Counts
from drone_risk_ros.tracking.input_guard import check_covariance
from drone_risk_ros.tracking.input_guard import check_flight_plan
from drone_risk_ros.tracking.input_guard import check_horizon
from drone_risk_ros.tracking.input_guard import check_phases
from drone_risk_ros.tracking.input_guard import check_plan_size
from drone_risk_ros.tracking.input_guard import check_sighting
from drone_risk_ros.tracking.input_guard import check_work
from drone_risk_ros.tracking.input_guard import GuardLimits
from drone_risk_ros.tracking.input_guard import InputGuard
from drone_risk_ros.tracking.input_guard import PHASE_POSITION_TOLERANCE
from drone_risk_ros.tracking.input_guard import PLAN_REASONS
from drone_risk_ros.tracking.input_guard import REASONS
from drone_risk_ros.tracking.input_guard import Refusal
from drone_risk_ros.tracking.input_guard import SIGHTING_REASONS
import numpy as np
import pytest

NS = 1_000_000_000
NOW = 1000 * NS
LIFTOFF = 990 * NS
LIMITS = GuardLimits(frame_id='map', max_future=1.0, stale_after=5.0, max_abs_coordinate=1e5)
GOOD = (1800.0, 1500.0, 500.0)


def check(frame='map', stamp=NOW, now=NOW, position=GOOD, covariance=None, last=None,
          liftoff=LIFTOFF, horizon=69.9):
    return check_sighting(LIMITS, frame, stamp, now, position, covariance, last, liftoff,
                          horizon)


def test_good_sighting_is_accepted():
    assert check() is None
    assert check(stamp=NOW - 4 * NS) is None          # 4 s old: not stale yet
    assert check(stamp=NOW + NS // 2) is None          # 0.5 s ahead: within max_future
    assert check(stamp=LIFTOFF - 30 * NS, now=LIFTOFF - 29 * NS) is None   # before liftoff


@pytest.mark.parametrize('kwargs, reason', [
    ({'frame': 'odom'}, 'wrong_frame'),
    ({'frame': ''}, 'wrong_frame'),
    ({'position': (math.nan, 0.0, 0.0)}, 'non_finite'),
    ({'position': (0.0, math.inf, 0.0)}, 'non_finite'),
    ({'position': (0.0, 0.0, -math.inf)}, 'non_finite'),
    ({'position': (0.0, 1e5 + 1, 0.0)}, 'absurd_coordinate'),
    ({'position': (-2e5, 0.0, 0.0)}, 'absurd_coordinate'),
    ({'covariance': np.diag([1.0, -1.0, 1.0])}, 'bad_covariance'),
    ({'covariance': np.array([[1.0, 0.5, 0], [0, 1.0, 0], [0, 0, 1.0]])}, 'bad_covariance'),
    ({'covariance': np.full((3, 3), math.nan)}, 'bad_covariance'),
    ({'now': 0}, 'no_clock'),
    ({'last': NOW}, 'out_of_order'),
    ({'last': NOW + 1}, 'out_of_order'),
    ({'stamp': NOW + NS + 1}, 'future'),
    ({'stamp': NOW - 5 * NS - 1}, 'stale'),
    ({'covariance': np.diag([1e300, 1.0, 1.0])}, 'bad_covariance'),   # as a scenario file
    ({'covariance': np.diag([9e307, 9e307, 1.0])}, 'bad_covariance'),  # eigvalsh would raise
    ({'horizon': 10.0}, 'beyond_horizon'),
    ({'stamp': LIFTOFF + 69_900_000_000, 'now': LIFTOFF + 69_900_000_000}, 'beyond_horizon'),
])
def test_refusals(kwargs, reason):
    refusal = check(**kwargs)
    assert refusal is not None and refusal.reason == reason
    assert refusal.detail


def test_no_departure_keeps_the_fix():
    # Without a departure there is no horizon to check: the fix is accepted and kept.
    assert check(liftoff=None) is None
    assert check(liftoff=None, horizon=None) is None


def test_limits_are_inclusive():
    assert check(stamp=NOW + NS) is None               # exactly max_future ahead
    assert check(stamp=NOW - 5 * NS) is None           # exactly stale_after old
    assert check(position=(1e5, -1e5, 0.0)) is None    # exactly max_abs_coordinate


def test_horizon_check():
    # The node repeats it before computing, when the plan or horizon changed since arrival.
    assert check_horizon(69.8, 69.9) is None
    assert check_horizon(69.9, 69.9).reason == 'beyond_horizon'
    assert check_horizon(-5.0, 69.9) is None            # before liftoff


def test_order_of_checks_frame_before_values():
    refusal = check(frame='odom', position=(math.nan, 0.0, 0.0), now=0)
    assert refusal.reason == 'wrong_frame'


def test_covariance_check():
    assert check_covariance(np.diag([25.0, 25.0, 9.0])) is None
    assert check_covariance(np.zeros((3, 3))) is None
    assert 'symmetric' in check_covariance(np.triu(np.ones((3, 3))))
    assert '3x3' in check_covariance(np.eye(2))
    # The core's rule: horizontal and vertical errors are independent.
    coupled = np.array([[25.0, 0.0, 2.0], [0.0, 25.0, 0.0], [2.0, 0.0, 9.0]])
    assert 'horizontal-vertical' in check_covariance(coupled)


def _plan(stamps, positions=None, frame='map', pose_frames=None):
    positions = (np.zeros((len(stamps), 3)) if positions is None
                 else np.asarray(positions, dtype=float))
    return check_flight_plan(LIMITS, frame, pose_frames or [''] * len(stamps), stamps,
                             positions)


def test_flight_plan_checks():
    stamps = [LIFTOFF + k * NS for k in range(5)]
    assert _plan(stamps) is None
    assert _plan(stamps, pose_frames=['map'] * 5) is None
    assert _plan([]).reason == 'plan_empty'
    assert _plan(stamps[:1]).reason == 'plan_empty'
    assert _plan(stamps, frame='odom').reason == 'plan_wrong_frame'
    assert _plan(stamps, pose_frames=['map', 'odom', '', '', '']).reason == 'plan_wrong_frame'
    bad = np.zeros((5, 3))
    bad[2, 1] = math.nan
    assert _plan(stamps, bad).reason == 'plan_non_finite'
    bad[2, 1] = 1e7
    assert _plan(stamps, bad).reason == 'plan_absurd_coordinate'
    swapped = stamps[:]
    swapped[2], swapped[3] = swapped[3], swapped[2]
    refusal = _plan(swapped)
    assert refusal.reason == 'plan_non_monotonic' and 'pose 3' in refusal.detail
    assert _plan([LIFTOFF, LIFTOFF]).reason == 'plan_non_monotonic'


def test_guard_counts_add_up():
    guard = InputGuard(LIMITS)
    assert set(guard.counts) == set(REASONS) and not any(guard.counts.values())
    guard.fix(None)
    guard.fix(Refusal('out_of_order', ''))
    guard.fix(Refusal('too_many_tracks', ''))
    guard.plan(Refusal('plan_empty', ''))
    guard.plan(None)
    counts = Counts(guard.received, guard.accepted, guard.plans_received,
                    guard.plans_accepted, by_reason=guard.counts)
    assert (counts.received, counts.accepted, counts.refused) == (3, 1, 2)
    assert (counts.plans_received, counts.plans_accepted, counts.plans_refused) == (2, 1, 1)
    assert guard.counts['out_of_order'] == guard.counts['too_many_tracks'] == 1
    assert set(SIGHTING_REASONS).isdisjoint(PLAN_REASONS)


def _phases(plan=None):
    """Points of the default take-off: times (ns), positions, velocities, accelerations."""
    traj = (plan or load_scenario({}).aircraft.flight_plan).trajectory
    times = [int(round(t * NS)) for t in traj.start_times]
    return (times, traj.positions.copy(), traj.velocities.copy(),
            traj.accelerations.copy())


def check_plan(times, p, v, a, frame='map', missing=()):
    return check_phases(LIMITS, frame, times, p, v, a, missing)


def test_phases_of_the_default_take_off_are_accepted():
    # Its speed steps at two phase boundaries (Table 2): allowed, positions are continuous.
    times, p, v, a = _phases()
    speeds = np.linalg.norm(v, axis=1)
    ends = speeds[:-1] + np.linalg.norm(a[:-1], axis=1) * np.diff(times) / NS
    assert np.max(np.abs(ends[:-1] - speeds[1:-1])) > 0.5
    assert check_plan(times, p, v, a) is None


def test_phases_refusals():
    times, p, v, a = _phases()
    assert check_plan(times, p, v, a, frame='odom').reason == 'plan_wrong_frame'
    assert check_plan(times, p, v, a, missing=['point 2 needs ...']).reason == \
        'plan_inconsistent'
    assert check_plan(times[:1], p[:1], v[:1], a[:1]).reason == 'plan_empty'
    bad = v.copy()
    bad[1, 0] = math.nan
    assert check_plan(times, p, bad, a).reason == 'plan_non_finite'
    far = p.copy()
    far[2, 0] = 1e6
    assert check_plan(times, far, v, a).reason == 'plan_absurd_coordinate'
    assert check_plan([times[0], times[2], times[1]] + times[3:], p, v, a).reason == \
        'plan_non_monotonic'
    late = [t + NS for t in times]
    assert 'time_from_start must be 0' in check_plan(late, p, v, a).detail
    sideways = a.copy()
    sideways[0] = [0.0, 0.0, 1.0]
    refusal = check_plan(times, p, v, sideways)
    assert refusal.reason == 'plan_inconsistent' and 'phase 0' in refusal.detail


def test_phases_must_be_continuous():
    times, p, v, a = _phases()
    jump = p.copy()
    jump[2] += [0.0, 0.0, 2 * PHASE_POSITION_TOLERANCE]
    refusal = check_plan(times, jump, v, a)
    assert refusal.reason == 'plan_discontinuous' and 'phase 1' in refusal.detail
    within = p.copy()
    within[2] += [0.0, 0.0, 0.5 * PHASE_POSITION_TOLERANCE]
    assert check_plan(times, within, v, a) is None


def test_plan_size_is_what_a_scenario_file_may_list():
    assert check_plan_size(MAX_LIST_ITEMS) is None
    refusal = check_plan_size(MAX_LIST_ITEMS + 1)
    assert refusal.reason == 'plan_too_large' and str(MAX_LIST_ITEMS) in refusal.detail
    # Phases: one point more than phases, the end of the plan.
    assert check_plan_size(MAX_LIST_ITEMS + 1, end_points=1) is None
    assert check_plan_size(MAX_LIST_ITEMS + 2, end_points=1).reason == 'plan_too_large'


def test_work_limits():
    scenario = load_scenario({})
    assert check_work(scenario, 0.0) is None
    assert check_work(scenario, -5000.0) is None
    # The core's limits: a series of more than a million samples, or too many course-samples.
    fine = dataclasses.replace(scenario, time_step=0.001, horizon=86400.0)
    assert 'output samples' in check_work(fine, 0.0)
    assert 'output samples' in check_work(scenario, -1e6)
    many = dataclasses.replace(scenario, time_step=0.01, planning=dataclasses.replace(
        scenario.planning, max_trajectories=4097))
    assert 'course-samples' in check_work(many, 0.0)


def test_details_stay_short_whatever_the_input():
    # Details go to the log: a huge frame id or plan must not make a huge log line.
    refusal = check(frame='x' * 1_000_000)
    assert refusal.reason == 'wrong_frame' and len(refusal.detail) < 200
    stamps = [LIFTOFF + k * NS for k in range(1000)]
    positions = np.zeros((1000, 3))
    positions[700, 2] = math.nan
    refusal = _plan(stamps, positions)
    assert refusal.reason == 'plan_non_finite' and 'point 700 of 1000' in refusal.detail
    assert len(refusal.detail) < 200
