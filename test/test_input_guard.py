"""Acceptance rules for sightings and flight plans (pure Python)."""

import math

from drone_risk_ros.input_guard import check_covariance
from drone_risk_ros.input_guard import check_flight_plan
from drone_risk_ros.input_guard import check_horizon
from drone_risk_ros.input_guard import check_sighting
from drone_risk_ros.input_guard import GuardLimits
from drone_risk_ros.input_guard import InputGuard
from drone_risk_ros.input_guard import REASONS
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
    ({'liftoff': None}, 'no_flight_plan'),
    ({'horizon': 10.0}, 'beyond_horizon'),
    ({'stamp': LIFTOFF + 69_900_000_000, 'now': LIFTOFF + 69_900_000_000}, 'beyond_horizon'),
])
def test_refusals(kwargs, reason):
    refusal = check(**kwargs)
    assert refusal is not None and refusal.reason == reason
    assert refusal.detail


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


def test_guard_counts_and_remembers_last_accepted():
    guard = InputGuard(LIMITS)
    assert set(guard.counts) == set(REASONS) and guard.refused == 0
    assert guard.staleness(NOW) != guard.staleness(NOW)   # NaN before any sighting
    assert guard.sighting('map', NOW, NOW, GOOD, None, LIFTOFF, 69.9) is None
    assert guard.last_accepted_ns == NOW and guard.accepted == 1
    assert guard.sighting('map', NOW, NOW, GOOD, None, LIFTOFF, 69.9).reason == 'out_of_order'
    assert guard.sighting('odom', NOW + 1, NOW, GOOD, None, LIFTOFF, 69.9).reason == \
        'wrong_frame'
    # A refusal keeps the state: the last accepted stamp is unchanged.
    assert guard.last_accepted_ns == NOW
    assert guard.counts['out_of_order'] == 1 and guard.counts['wrong_frame'] == 1
    assert guard.refused == 2
    assert guard.flight_plan('map', [], [], np.empty((0, 3))).reason == 'plan_empty'
    guard.count('plan_rejected')
    assert guard.refused == 4
    assert guard.staleness(NOW + 3 * NS) == 3.0
