"""The node's aircraft: bounded, fixes queued for each, computations shared fairly."""

from drone_risk_ros import load_scenario
from drone_risk_ros.core import AIRBORNE
from drone_risk_ros.core import Assessor
from drone_risk_ros.core import DEPARTURE
from drone_risk_ros.ros.model import Model
from drone_risk_ros.tracking.fleet import check_aircraft_id
from drone_risk_ros.tracking.fleet import DEFAULT_AIRCRAFT
from drone_risk_ros.tracking.fleet import Fleet
from drone_risk_ros.tracking.input_guard import PLAN_REASONS
from drone_risk_ros.tracking.track_table import BATCH
from drone_risk_ros.tracking.track_table import Fix
import numpy as np
import pytest

NS = 1_000_000_000
SCENARIO = load_scenario({})
ARRIVAL = load_scenario({'aircraft': {'start': [-4000.0, -4000.0, 296.0], 'phases': [
    {'duration': 60.0, 'speed': 75.0, 'acceleration': -0.1, 'heading': 45.0, 'climb': -3.0}]}})
HELD = load_scenario({'aircraft': {'start': [0.0, 0.0, 0.0], 'phases': [
    {'duration': 30.0, 'speed': 0.0, 'acceleration': 2.5, 'heading': 45.0, 'climb': 0.0},
    {'duration': 30.0, 'speed': 75.0, 'acceleration': 0.0, 'heading': 45.0, 'climb': 8.0}]}})


def model(liftoff_ns, scenario=SCENARIO, key='a'):
    return Model(scenario, Assessor(scenario), liftoff_ns, 'test', (key, liftoff_ns))


def fleet(max_aircraft=3, default_liftoff=None):
    return Fleet(model(default_liftoff), 8, 30 * NS, 0.01, 0.005, max_aircraft)


def fix(stamp_ns):
    return Fix(stamp_ns, np.array([1000.0, 1000.0, 300.0]), None)


def test_new_aircraft_are_bounded_and_refused_with_a_plan_reason():
    f = fleet(max_aircraft=2)
    assert f.admit('A') is None
    f.add('A', model(10 * NS), None)
    assert f.admit('B') is None and f.admit('A') is None
    f.add('B', model(10 * NS, key='b'), None)
    refusal = f.admit('C')
    assert refusal.reason == 'too_many_aircraft' and refusal.reason in PLAN_REASONS
    assert f.admit('A') is None            # a live one may always replace its plan
    f.remove('A')
    assert f.admit('C') is None
    with pytest.raises(ValueError):
        f.remove(DEFAULT_AIRCRAFT)


def test_aircraft_ids_are_checked_as_track_ids():
    assert check_aircraft_id('BAW123') is None
    for bad in ('', 'x' * 129, 'bad\ufffd'):
        assert check_aircraft_id(bad).reason == 'plan_bad_aircraft_id'


def test_a_new_aircraft_gets_every_live_track_and_fixes_go_to_all():
    f = fleet()
    f.accept('t1', fix(5 * NS), 5 * NS)
    a = f.add('A', model(0), None)
    assert [t.track_id for t in a.table] == ['t1'] and a.table.has_dirty()
    f.accept('t2', fix(6 * NS), 6 * NS)
    assert [t.track_id for t in a.table] == ['t1', 't2']
    assert [t.track_id for t in f.default.table] == ['t1', 't2']
    # Only live aircraft (with a plan) are computed: the default has none.
    assert f.live() == [a]


def test_computations_take_turns_over_the_aircraft():
    f = fleet(default_liftoff=0)
    a = f.add('A', model(0, key='x'), None)
    for k in range(3 * BATCH):
        f.accept(f't{k}', fix((k + 1) * NS), (k + 1) * NS)
    served = []
    while True:
        taken = f.take(0.0)
        if taken is None:
            break
        aircraft, jobs = taken
        assert 0 < len(jobs) <= BATCH
        served.append(aircraft.aircraft_id)
    assert served == [DEFAULT_AIRCRAFT, 'A'] * 3
    assert not a.table.has_dirty() and not f.default.table.has_dirty()


def test_a_track_computes_against_two_aircraft_at_once_but_once_against_each():
    f = fleet(default_liftoff=0)
    a = f.add('A', model(0, key='x'), None)
    f.accept('t1', fix(NS), NS)
    first, second = f.take(0.0), f.take(0.0)     # two threads: one pair each
    assert {first[0].aircraft_id, second[0].aircraft_id} == {DEFAULT_AIRCRAFT, 'A'}
    f.accept('t1', fix(2 * NS), 2 * NS)
    assert f.take(0.0) is None                   # both pairs of t1 are being computed
    a.table.finish(second[1][0] if second[0] is a else first[1][0])
    aircraft, [job] = f.take(0.0)
    assert aircraft is a and job.fix.stamp_ns == 2 * NS


def test_a_fix_is_beyond_the_horizon_only_when_beyond_every_aircraft_s():
    f = fleet(default_liftoff=0)
    horizon_ns = int(SCENARIO.horizon * NS)
    assert f.beyond_horizon(horizon_ns).reason == 'beyond_horizon'
    f.add('late', model(60 * NS, key='late'), None)
    assert f.beyond_horizon(horizon_ns) is None
    assert f.beyond_horizon(60 * NS + horizon_ns) is not None


def test_kinds_and_ends():
    f = fleet()
    held = f.add('H', model(100 * NS, HELD, 'h'), None)
    climbing = f.add('C', model(0, key='c'), None)
    arriving = f.add('A', model(0, ARRIVAL, 'a'), None)
    assert (held.kind, climbing.kind, arriving.kind) == (DEPARTURE, DEPARTURE, AIRBORNE)
    assert ({a.aircraft_id for a in f.ended(int(SCENARIO.horizon * NS))}
            == {climbing.aircraft_id, arriving.aircraft_id})
    assert f.ended(0) == []
