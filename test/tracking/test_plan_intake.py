"""The plans waiting for the plan thread: the newest of each topic, the others counted."""

import threading

from drone_risk_ros.tracking.input_guard import PLAN_REASONS
from drone_risk_ros.tracking.plan_intake import PlanMailbox


def test_only_the_newest_plan_of_a_topic_waits():
    box = PlanMailbox()
    assert box.put('flight_plan', b'1') is None
    assert box.put('flight_plan_phases', b'p') is None
    refusal = box.put('flight_plan', b'2')
    assert refusal.reason == 'plan_superseded' and refusal.reason in PLAN_REASONS
    assert 'flight_plan' in refusal.detail
    # The topic waiting longest first; the replaced plan is gone.
    assert box.take() == ('flight_plan_phases', b'p')
    assert box.take() == ('flight_plan', b'2')


def test_close_wakes_the_reader():
    box = PlanMailbox()
    got = []
    reader = threading.Thread(target=lambda: got.append(box.take()))
    reader.start()
    box.close()
    reader.join(5.0)
    assert not reader.is_alive() and got == [None]
