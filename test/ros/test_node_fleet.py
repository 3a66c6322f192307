"""
Several aircraft: a departure held at the gate and an arrival on final, three drone tracks.

The node runs on the wall clock; the plans come as plans of phases named by their first joint
name, published (TRANSIENT_LOCAL, a depth of one per aircraft) before the node starts, so
that the node must take both as a late joiner. Every pair's series is checked against
``drone-risk assess`` of that fix against that plan (core.load_scenario + core.assess of a
scenario file of its own), each aircraft's combination against 1 - prod(1 - P) of its pairs,
the hold advice against a sweep of assess over liftoffs shifted by each delay.
"""

import time
from typing import Any, Dict, List, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.ros.convert import LATCHED_QOS
from drone_risk_ros.tracking.stamps import stamp_text
from node_harness import assert_series_equal
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import PROBE_QOS
from node_harness import scenario_for
from node_harness import wait_for
from node_harness import wall_clock_node
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import MultiDOFJointTrajectory

DOMAIN = domain_id(21)
NS = 1_000_000_000
MAX_AIRCRAFT = 3
HOLD = {'hold.max_delay': 60.0, 'hold.step': 10.0, 'hold.period': 0.5}
#: A departure from rest (a ground roll, then the climb-out), held: liftoff in 60 s.
DEPARTURE = {'aircraft.start': [0.0, 0.0, 0.0], 'aircraft.phases': [
    {'duration': 30.0, 'speed': 0.0, 'acceleration': 2.5, 'heading': 45.0, 'climb': 0.0},
    {'duration': 60.0, 'speed': 75.0, 'acceleration': 0.0, 'heading': 45.0, 'climb': 8.0}]}
#: An arrival on final: descending at 3 degrees, decelerating; started 5 s ago.
ARRIVAL = {'aircraft.start': [-7000.0, 0.0, 340.0], 'aircraft.phases': [
    {'duration': 100.0, 'speed': 75.0, 'acceleration': -0.2, 'heading': 0.0, 'climb': -3.0}]}
#: Drones whose risks are neither 0 nor 1 throughout: to the departure, at each delay, they
#: are 0.44 to 0.52, 0 and 0 to 1; to the arrival 0, 0.81 and 0.35.
TRACKS = {'d_climb': (6000.0, 5000.0, 800.0), 'd_final': (-3500.0, 300.0, 200.0),
          'd_side': (-1000.0, -2000.0, 200.0)}
#: Plans of several aircraft: a publisher keeps one per aircraft for a late joiner.
FLEET_QOS = QoSProfile(depth=64, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)


def plan_msg(aircraft_id: str, overrides: Dict[str, Any], start_ns: int
             ) -> MultiDOFJointTrajectory:
    """Return the plan of the scenario overrides as phases, named ``aircraft_id``."""
    data = {'aircraft': {'start': overrides['aircraft.start'],
                         'phases': overrides['aircraft.phases']}}
    return ros_convert.phases_msg('map', start_ns, load_scenario(data).aircraft.flight_plan,
                                  aircraft_id)


class Fleet:
    """The probe with the fleet's own publisher and recorders."""

    def __init__(self, probe: Probe) -> None:
        self.probe = probe
        self.plans = probe.node.create_publisher(MultiDOFJointTrajectory, 'flight_plan_phases',
                                                 FLEET_QOS)
        self.risks: List[JointTrajectory] = []
        self.statuses: List[DiagnosticArray] = []
        self.holds: List[DiagnosticArray] = []
        node = probe.node
        self.risk_sub = node.create_subscription(JointTrajectory, 'aircraft_risk',
                                                 self.risks.append, PROBE_QOS)
        node.create_subscription(DiagnosticArray, 'aircraft_status', self.statuses.append,
                                 PROBE_QOS)
        node.create_subscription(DiagnosticArray, 'hold_advice', self.holds.append,
                                 LATCHED_QOS)

    def aircraft(self) -> Dict[str, Tuple[int, str, Dict[str, str]]]:
        """Return the latest aircraft_status by aircraft id ({} before the first)."""
        return ros_convert.statuses_by_id(self.statuses[-1]) if self.statuses else {}

    def risk_answering(self, aircraft_id: str, fixes: Dict[str, int]) -> Any:
        """Wait for the aircraft's risk whose status answers exactly these fixes."""
        answers = ','.join(f'{t}@{stamp_text(s)}' for t, s in sorted(fixes.items()))

        def find() -> Any:
            for msg in reversed(list(self.risks)):
                if msg.joint_names and msg.joint_names[0] == aircraft_id \
                        and sorted(msg.joint_names[1:]) == sorted(fixes):
                    status = self.aircraft().get(aircraft_id)
                    if status is not None and status[2]['answers'] == answers:
                        return ros_convert.track_risk_from_msg(msg)
            return None
        return wait_for(find, what=f'the risk of {aircraft_id} answering {answers}')


@pytest.fixture(scope='module')
def running(tmp_path_factory):
    probe = Probe(DOMAIN)
    fleet = Fleet(probe)
    now = probe.node.get_clock().now().nanoseconds
    starts = {'DEP1': now + 60 * NS, 'ARR1': now - 5 * NS}
    # Published before the node exists: it must take both as a late joiner.
    fleet.plans.publish(plan_msg('DEP1', DEPARTURE, starts['DEP1']))
    fleet.plans.publish(plan_msg('ARR1', ARRIVAL, starts['ARR1']))
    node = NodeProcess(DOMAIN, {'max_aircraft': MAX_AIRCRAFT, 'track_timeout': 120.0,
                                'diagnostics_period': 0.5, **HOLD},
                       tmp_path_factory.mktemp('fleet') / 'node.log')
    try:
        probe.wait_for_node()
        wait_for(lambda: fleet.risk_sub.get_publisher_count() > 0, what='aircraft_risk')
        yield probe, fleet, node, starts
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


def send_tracks(probe: Probe) -> Dict[str, int]:
    """Send one fix of each track, all stamped now; return their stamps."""
    stamp = probe.node.get_clock().now().nanoseconds
    for track_id, position in TRACKS.items():
        probe.track(track_id, stamp, position)
    return {t: stamp for t in TRACKS}


def reference(overrides: Dict[str, Any], start_ns: int, stamp_ns: int, position) -> Any:
    """``drone-risk assess`` of one fix against one plan starting at ``start_ns``."""
    return predicted(scenario_for([((stamp_ns - start_ns) / NS, position, None)],
                                  overrides=overrides))


def test_late_joiner_takes_both_plans(running):
    probe, fleet, node, starts = running
    send_tracks(probe)
    statuses = wait_for(lambda: (lambda s: s if {'DEP1', 'ARR1'} <= set(s) else None)(
        fleet.aircraft()), what='both aircraft in aircraft_status')
    dep, arr = statuses['DEP1'][2], statuses['ARR1'][2]
    assert dep['kind'] == 'departure' and dep['airborne'] == 'false'
    assert dep['start'] == stamp_text(starts['DEP1'])
    assert arr['kind'] == 'airborne' and arr['airborne'] == 'true'
    assert arr['start'] == stamp_text(starts['ARR1'])
    assert probe.fresh_diagnostics()['aircraft'] == '[ARR1, DEP1]'
    health = probe.diagnostics[-1].msg.status[0]
    assert 'no departure' not in health.message, health.message      # they are departures


def test_every_pair_is_assess_and_each_aircraft_combines_its_pairs(running):
    probe, fleet, node, starts = running
    fixes = send_tracks(probe)
    for aircraft_id, overrides in (('DEP1', DEPARTURE), ('ARR1', ARRIVAL)):
        start_ns, ids, t, each = fleet.risk_answering(aircraft_id, fixes)
        assert start_ns == starts[aircraft_id] and ids[0] == aircraft_id
        peaks = []
        for k, track_id in enumerate(ids[1:], start=1):
            want = reference(overrides, start_ns, fixes[track_id], TRACKS[track_id])
            np.testing.assert_allclose(t, want.t, rtol=0, atol=1e-9)
            np.testing.assert_allclose(each[k], want.probability, rtol=0, atol=1e-12)
            peaks.append(want.probability.max())
        np.testing.assert_allclose(each[0], 1.0 - np.prod(1.0 - each[1:], axis=0),
                                   rtol=0, atol=1e-12)
        assert max(peaks) > 1e-6, f'{aircraft_id}: a test whose risks are all 0 shows little'


def sweep_peak(stamp_ns: int, liftoff_ns: int) -> float:
    """Return the combined peak of separate assessments of the tracks for this liftoff."""
    series = []
    for position in TRACKS.values():
        a = reference(DEPARTURE, liftoff_ns, stamp_ns, position)
        step = load_scenario({}).time_step
        series.append(dict(zip(np.round(a.t / step).astype(int), a.probability)))
    common = sorted(set.intersection(*(set(s) for s in series)))
    return max(1.0 - np.prod([1.0 - s[k] for s in series]) for k in common)


def test_hold_advice_is_a_sweep_of_assess_over_shifted_liftoffs(running):
    probe, fleet, node, starts = running
    fixes = send_tracks(probe)
    rests_on = ','.join(f'{t}@{stamp_text(s)}' for t, s in fixes.items())

    def advice() -> Any:
        for msg in reversed(list(fleet.holds)):
            statuses = ros_convert.statuses_by_id(msg)
            if 'DEP1' in statuses and statuses['DEP1'][2]['fixes'] == rests_on:
                return statuses
        return None
    statuses = wait_for(advice, what='the hold advice on the latest fixes')
    assert 'ARR1' not in statuses             # an arrival is never held
    level, _, values = statuses['DEP1']
    delays = [float(x) for x in values['delays'].split(',')]
    assert delays == [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
    peaks = np.array([float(x) for x in values['peaks'].split(',')])
    stamp = next(iter(fixes.values()))
    want = np.array([sweep_peak(stamp, starts['DEP1'] + int(d * NS)) for d in delays])
    np.testing.assert_allclose(peaks, want, rtol=0, atol=1e-12)
    assert np.ptp(want) > 0.1, 'the risk varies with the delay here'
    off = float(values['off_threshold'])
    below = [d for d, p in zip(delays, want) if p < off]
    if below:
        assert float(values['advised_delay']) == below[0]
        assert level == (1 if below[0] > 0 else 0)
    else:
        assert values['advised_delay'] == 'none within max_delay' and level == 2


def test_a_flood_of_aircraft_ids_stays_bounded_and_counted(running):
    probe, fleet, node, starts = running
    before = probe.refused('too_many_aircraft')
    received = int(probe.fresh_diagnostics()['plans_received'])
    start = probe.node.get_clock().now().nanoseconds
    for k in range(20):
        fleet.plans.publish(plan_msg(f'SPOOF{k}', ARRIVAL, start))
    values = probe.wait_diagnostic('plans_received', lambda v: int(v) == received + 20)
    # Two live aircraft and max_aircraft 3: one more is taken, the 19 others refused.
    assert int(values['refused.too_many_aircraft']) == before + 19
    wait_for(lambda: len(fleet.aircraft()) == MAX_AIRCRAFT, what='a third aircraft')
    live = set(fleet.aircraft())
    assert {'DEP1', 'ARR1'} <= live and len(live) == MAX_AIRCRAFT
    spoof = (live - {'DEP1', 'ARR1'}).pop()
    # Its empty plan removes it; a new aircraft is taken again.
    empty = MultiDOFJointTrajectory(joint_names=[spoof])
    empty.header.frame_id = 'map'
    fleet.plans.publish(empty)
    wait_for(lambda: spoof not in fleet.aircraft(), what=f'{spoof} to leave')


def test_an_empty_plan_removes_an_aircraft_and_its_risk(running):
    probe, fleet, node, starts = running
    fixes = send_tracks(probe)
    fleet.risk_answering('ARR1', fixes)
    count = len(fleet.risks)
    empty = MultiDOFJointTrajectory(joint_names=['ARR1'])
    empty.header.frame_id = 'map'
    fleet.plans.publish(empty)
    wait_for(lambda: 'ARR1' not in fleet.aircraft() and 'DEP1' in fleet.aircraft(),
             what='ARR1 to leave aircraft_status')
    # Its risk goes out once more, without points: it has none any longer.
    gone = wait_for(lambda: [m for m in fleet.risks[count:]
                             if list(m.joint_names) == ['ARR1'] and not m.points],
                    what='the empty risk of ARR1')
    assert gone
    # Fixes are still answered against the departure alone.
    fixes = send_tracks(probe)
    fleet.risk_answering('DEP1', fixes)
    time.sleep(0.5)
    assert not [m for m in fleet.risks[count:] if m.joint_names[:1] == ['ARR1'] and m.points]


def test_a_model_parameter_replans_every_aircraft(running):
    probe, fleet, node, starts = running
    fleet.plans.publish(plan_msg('ARR1', ARRIVAL, starts['ARR1']))      # back again
    wait_for(lambda: 'ARR1' in fleet.aircraft(), what='ARR1 back')
    assert probe.set_parameters([Parameter('collision_zone.radius', value=400.0)])[0].successful
    fixes = send_tracks(probe)
    for aircraft_id, overrides in (('DEP1', DEPARTURE), ('ARR1', ARRIVAL)):
        want = {t: reference({**overrides, 'collision_zone.radius': 400.0}, starts[aircraft_id],
                             fixes[t], TRACKS[t]) for t in TRACKS}

        def matches(msg: JointTrajectory) -> bool:
            if list(msg.joint_names) != [aircraft_id] + sorted(TRACKS):
                return False
            _, ids, t, each = ros_convert.track_risk_from_msg(msg)
            return all(t.shape == want[i].t.shape and np.allclose(
                each[k], want[i].probability, rtol=0, atol=1e-12)
                for k, i in enumerate(ids[1:], start=1))
        wait_for(lambda: any(matches(m) for m in list(fleet.risks)),
                 what=f'the series of {aircraft_id} with the new radius')


def test_the_advice_goes_when_its_departure_lifts_off(running):
    probe, fleet, node, starts = running
    liftoff = probe.node.get_clock().now().nanoseconds + 4 * NS
    fleet.plans.publish(plan_msg('DEP2', DEPARTURE, liftoff))

    def held() -> set:
        return set(ros_convert.statuses_by_id(fleet.holds[-1])) if fleet.holds else set()
    wait_for(lambda: held() == {'DEP1', 'DEP2'}, what='the advice of both departures')
    wait_for(lambda: held() == {'DEP1'}, what='the advice of DEP2 to go at its liftoff')
    assert probe.node.get_clock().now().nanoseconds >= liftoff     # not before it


def test_the_alert_is_on_while_any_aircraft_s_is_and_names_them(running):
    probe, fleet, node, starts = running
    send_tracks(probe)

    def raising() -> set:
        return {a for a, (level, _, v) in fleet.aircraft().items() if v['alert'] == 'true'}
    wait_for(lambda: raising() and probe.alerts[-1].msg.data, what='an aircraft alert')
    assert 'alert ON: aircraft ' in node.output()
    assert all(fleet.aircraft()[a][0] == 1 for a in raising())          # WARN while on
    live = set(fleet.aircraft())
    for aircraft_id in live:
        empty = MultiDOFJointTrajectory(joint_names=[aircraft_id])
        empty.header.frame_id = 'map'
        fleet.plans.publish(empty)
    # With every aircraft gone no risk is left: the alert goes off.
    wait_for(lambda: not fleet.aircraft() and not probe.alerts[-1].msg.data,
             what='the alert off with no aircraft left')


def test_a_plan_past_its_end_leaves_by_itself(running):
    probe, fleet, node, starts = running
    short = {'aircraft.start': ARRIVAL['aircraft.start'], 'aircraft.phases': [
        dict(ARRIVAL['aircraft.phases'][0], duration=6.0)]}
    now = probe.node.get_clock().now().nanoseconds
    fleet.plans.publish(plan_msg('SHORT', short, now - 2 * NS))      # ends in 4 s
    wait_for(lambda: 'SHORT' in fleet.aircraft(), what='SHORT to come')
    wait_for(lambda: 'SHORT' not in fleet.aircraft(), what='SHORT to leave at its end')
    assert probe.node.get_clock().now().nanoseconds >= now + 4 * NS
    assert "aircraft 'SHORT': its plan ended" in node.output()


def test_a_named_aircraft_beside_the_default_one(tmp_path):
    """The one-aircraft topics stay the default aircraft's; aircraft_risk has both."""
    with wall_clock_node(domain_id(22), tmp_path / 'node.log', max_aircraft=2) as running:
        node, probe, liftoff_ns = running
        fleet = Fleet(probe)
        wait_for(lambda: fleet.risk_sub.get_publisher_count() > 0, what='aircraft_risk')
        arrival_start = probe.node.get_clock().now().nanoseconds - 5 * NS
        fleet.plans.publish(plan_msg('ARR1', ARRIVAL, arrival_start))
        wait_for(lambda: 'ARR1' in fleet.aircraft(), what='ARR1 to come')
        stamp = probe.node.get_clock().now().nanoseconds
        position = TRACKS['d_final']
        probe.track('d_final', stamp, position)
        cycle = probe.wait_answer('d_final', stamp)
        want = predicted(scenario_for([((stamp - liftoff_ns) / NS, position, None)]))
        assert_series_equal(cycle.series, want)          # the default aircraft's alone
        assert cycle.ids == ['d_final']
        for aircraft_id, start_ns, expected in (
                ('aircraft', liftoff_ns, want),
                ('ARR1', arrival_start, reference(ARRIVAL, arrival_start, stamp, position))):
            got_start, ids, t, each = fleet.risk_answering(aircraft_id, {'d_final': stamp})
            assert got_start == start_ns and ids == [aircraft_id, 'd_final']
            np.testing.assert_allclose(t, expected.t, rtol=0, atol=1e-9)
            np.testing.assert_allclose(each[1], expected.probability, rtol=0, atol=1e-12)
            np.testing.assert_array_equal(each[0], each[1])     # one track: its series
        assert reference(ARRIVAL, arrival_start, stamp, position).probability.max() > 0.1
