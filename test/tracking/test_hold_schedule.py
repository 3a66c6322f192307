"""When the hold advice is due: after a change, at most once per period; what it says."""

import math

from drone_risk_ros.tracking.hold_advice import HoldAdvice
from drone_risk_ros.tracking.hold_schedule import HOLD_DUTY
from drone_risk_ros.tracking.hold_schedule import hold_status
from drone_risk_ros.tracking.hold_schedule import HoldSchedule
import numpy as np


def test_due_after_a_change_at_most_once_per_period():
    schedule = HoldSchedule(2.0)
    assert schedule.wait_time(['a'], now=10.0) == 0.0        # nothing computed yet
    assert schedule.start(['a'], now=10.0)
    assert schedule.wait_time(['a'], now=10.5) == math.inf   # nothing changed
    schedule.touch()
    assert schedule.wait_time(['a'], now=10.5) == 1.5        # changed: the period first
    assert schedule.wait_time(['a'], now=13.0) == 0.0
    assert schedule.start(['a'], now=13.0)
    # A departure lifting off (leaving the set) is a change of itself.
    assert schedule.wait_time([], now=13.5) == 1.5


def test_an_advice_that_takes_long_spaces_the_next_beyond_the_period():
    schedule = HoldSchedule(1.0)
    assert schedule.start(['a'], now=0.0)
    schedule.finish(now=0.1)                    # cheap: the period rules
    schedule.touch()
    assert schedule.wait_time(['a'], now=0.1) == 0.9
    assert schedule.start(['a'], now=1.0)
    schedule.finish(now=3.0)                    # 2 s of work: computing at most HOLD_DUTY
    schedule.touch()
    assert math.isclose(schedule.wait_time(['a'], now=3.0), 1.0 + 2.0 / HOLD_DUTY - 3.0)
    assert schedule.wait_time(['a'], now=1.0 + 2.0 / HOLD_DUTY) == 0.0


def test_nothing_to_say_without_departures_twice():
    schedule = HoldSchedule(1.0)
    assert schedule.start([], now=0.0)          # the first (empty) advice goes out
    schedule.touch()
    assert schedule.wait_time([], now=5.0) == 0.0
    assert not schedule.start([], now=5.0)      # still none: not again
    assert schedule.wait_time([], now=5.0) == math.inf


def test_hold_status_levels_and_values():
    delays = np.array([0.0, 10.0, 20.0])
    fixes = (('d1', 1_500_000_000),)
    ok = HoldAdvice(delays, np.array([1e-4, 0.2, 0.3]), 0.0, fixes, ('', '', ''))
    level, _, values = hold_status(ok, 20.0, 10.0, 0.005, 2_000_000_000)
    assert level == 0 and values['advised_delay'] == '0.0'
    assert values['delays'] == '0.0,10.0,20.0' and values['peaks'] == '0.0001,0.2,0.3'
    assert values['fixes'] == 'd1@1.500000000' and values['computed_at'] == '2.000000000'
    held = HoldAdvice(delays, np.array([0.2, 1e-4, 0.3]), 10.0, fixes, ('', '', ''))
    assert hold_status(held, 20.0, 10.0, 0.005, 0)[0] == 1
    none = HoldAdvice(delays, np.array([0.2, np.nan, 0.3]), None, fixes,
                      ('', 'delay 10 s: why', ''))
    level, message, values = hold_status(none, 20.0, 10.0, 0.005, 0)
    assert level == 2 and values['advised_delay'] == 'none within max_delay'
    assert 'nan' in values['peaks'] and 'why' in message
