"""The plans waiting for the plan thread: the newest of each topic and aircraft, counted."""

import threading

from drone_risk_ros.tracking.input_guard import PLAN_REASONS
from drone_risk_ros.tracking.plan_intake import Letter
from drone_risk_ros.tracking.plan_intake import PlanMailbox


def test_only_the_newest_plan_of_a_topic_and_aircraft_waits():
    box = PlanMailbox(8)
    assert box.put('flight_plan', 'aircraft', b'1') is None
    assert box.put('flight_plan_phases', 'aircraft', b'p') is None
    assert box.put('flight_plan_phases', 'BAW1', b'q') is None
    refusal = box.put('flight_plan', 'aircraft', b'2')
    assert refusal.reason == 'plan_superseded' and refusal.reason in PLAN_REASONS
    assert 'flight_plan' in refusal.detail
    # The one waiting longest first; the replaced plan is gone; other aircraft's stay.
    assert box.take() == Letter('flight_plan_phases', 'aircraft', b'p')
    assert box.take() == Letter('flight_plan_phases', 'BAW1', b'q')
    assert box.take() == Letter('flight_plan', 'aircraft', b'2')


def test_a_flood_of_aircraft_ids_is_bounded_and_refused():
    box = PlanMailbox(3)
    assert all(box.put('flight_plan_phases', f'a{k}', b'x') is None for k in range(3))
    refusal = box.put('flight_plan_phases', 'a3', b'x')
    assert refusal.reason == 'too_many_aircraft' and refusal.reason in PLAN_REASONS
    # A waiting aircraft's newer plan still replaces its older one.
    assert box.put('flight_plan_phases', 'a1', b'y').reason == 'plan_superseded'
    taken = [box.take() for _ in range(3)]
    assert [t.aircraft_id for t in taken] == ['a0', 'a2', 'a1'] and taken[2].data == b'y'


def test_a_reread_is_uncounted_and_never_replaces_a_new_plan():
    box = PlanMailbox(4)
    box.reread('flight_plan_phases', 'a', b'old')
    assert box.put('flight_plan_phases', 'a', b'new') is None      # replaced uncounted
    box.reread('flight_plan_phases', 'a', b'old')                 # the new one stays
    assert box.take() == Letter('flight_plan_phases', 'a', b'new', True)


def test_close_wakes_the_reader():
    box = PlanMailbox(1)
    got = []
    reader = threading.Thread(target=lambda: got.append(box.take()))
    reader.start()
    box.close()
    reader.join(5.0)
    assert not reader.is_alive() and got == [None]
