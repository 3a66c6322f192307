"""
The tower bag (test/data/tower_two_aircraft): two aircraft, three drones, a departure held.

Its contents against test/data/make_bags.py, its scenario files against the fixes they stand
for, and its story checked by the core, independently of the node: ARR1's alert goes on with
drone_a and off again; DEP1 may not go while rid_7 is near (no delay within the hold's
max_delay clears it), and may before its liftoff once rid_7 and drone_c are gone.
"""

from pathlib import Path
from typing import Any, Dict, List, Tuple

from drone_risk_ros import load_scenario
from drone_risk_ros.core import AIRBORNE, assess, DEPARTURE
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tools import cli
from drone_risk_ros.tools.replay import open_bag
from drone_risk_ros.tracking.geodetic import LocalFrame
from drone_risk_ros.tracking.hold_advice import DEFAULT_MAX_DELAY
from drone_risk_ros.tracking.hold_advice import DEFAULT_STEP
from drone_risk_ros.tracking.hold_advice import hold_delays
import numpy as np
from recorded_bags import bag_messages
from sensor_msgs.msg import NavSatFix
import yaml

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / 'test' / 'data'
BAG = DATA / 'tower_two_aircraft'
NS = 1_000_000_000
# The node's packaged alert thresholds (read from the file, not copied) and the hold's
# default sweep.
_NODE = yaml.safe_load((ROOT / 'config' / 'drone_risk_node.yaml').read_text())
ALERT = _NODE['/**/drone_risk']['ros__parameters']['alert']
HOLD_DELAYS = hold_delays(DEFAULT_MAX_DELAY, DEFAULT_STEP)


def test_topics_types_and_qos(make_bags):
    """Plans latched with one message per aircraft kept; fixes on /tracks and /tracks_wgs84."""
    reader = open_bag(BAG)
    try:
        connections = {c.topic: c for c in reader.connections}
    finally:
        reader.close()
    assert {t: c.msgtype for t, c in connections.items()} == {
        '/clock': 'rosgraph_msgs/msg/Clock',
        '/flight_plan_phases': 'trajectory_msgs/msg/MultiDOFJointTrajectory',
        '/tracks': 'nav_msgs/msg/Odometry', '/tracks_wgs84': 'sensor_msgs/msg/NavSatFix'}
    for topic, connection in connections.items():
        (qos,) = connection.ext.offered_qos_profiles
        latched = topic == '/flight_plan_phases'
        assert qos.reliability.name == 'RELIABLE'
        assert qos.durability.name == ('TRANSIENT_LOCAL' if latched else 'VOLATILE')
        assert qos.depth == (len(make_bags.TOWER_AIRCRAFT) if latched else 10)


def test_two_plans_an_arrival_and_a_held_departure(make_bags):
    messages = bag_messages(BAG)
    first_fix = min(t for topic, t, _ in messages if topic.startswith('/tracks'))
    plans = [(t, m) for topic, t, m in messages if topic == '/flight_plan_phases']
    assert [m.joint_names for _, m in plans] == [['ARR1'], ['DEP1']]
    assert {t for t, _ in plans} == {first_fix - NS}
    kinds, starts = {}, {}
    for _, msg in plans:
        _, start, times, p, v, a, missing = ros_convert.phases_fields(msg)
        assert not missing
        plan = ros_convert.PhasePlan(times, p, v, a).flight_plan
        kinds[msg.joint_names[0]] = plan.kind
        starts[msg.joint_names[0]] = (start - first_fix) / NS
        want = {a.aircraft_id: a for a in make_bags.TOWER_AIRCRAFT}[msg.joint_names[0]]
        t = np.linspace(0.0, plan.end_time, 50)
        np.testing.assert_allclose(plan.position(t), want.flight_plan().position(t),
                                   rtol=0, atol=1e-9)
    assert kinds == {'ARR1': AIRBORNE, 'DEP1': DEPARTURE}
    assert starts == {'ARR1': 0.0, 'DEP1': 40.0}       # DEP1 held 40 s after the first fix
    arrival = {a.aircraft_id: a for a in make_bags.TOWER_AIRCRAFT}['ARR1'].flight_plan()
    v = arrival.velocity(np.array([0.0, 50.0, 99.0]))
    assert np.all(v[:, 2] < 0)                                       # descending ...
    assert np.all(np.diff(np.linalg.norm(v, axis=1)) < 0)            # ... and slowing
    np.testing.assert_allclose(arrival.position(100.0), [-1000.0, 1000.0, 0.0], atol=1e-5)


def test_three_drones_one_of_them_in_wgs84(make_bags):
    frame = LocalFrame(*make_bags.TOWER_ORIGIN)
    fixes = {(f.track_id, make_bags.LIFTOFF_NS + f.t_ns): f for f in make_bags.tower_drones()}
    seen = set()
    for topic, t, msg in bag_messages(BAG):
        if topic == '/tracks':
            _, stamp, track, position, cov = ros_convert.odometry_fields(msg)
        elif topic == '/tracks_wgs84':
            geo = ros_convert.navsatfix_fields(msg)
            assert msg.position_covariance_type == NavSatFix.COVARIANCE_TYPE_KNOWN
            stamp, track, cov = geo.stamp_ns, geo.track_id, geo.covariance
            position = frame.to_local(geo.latitude, geo.longitude, geo.altitude)
        else:
            continue
        fix = fixes[track, stamp]
        assert stamp == t and (topic == '/tracks_wgs84') == (track in make_bags.TOWER_WGS84)
        # The conversion's stated accuracy (tracking/geodetic.py): 1e-6 m.
        np.testing.assert_allclose(position, fix.position, rtol=0,
                                   atol=1e-6 if topic == '/tracks_wgs84' else 0)
        if fix.covariance is None:
            assert cov is None
        else:
            np.testing.assert_array_equal(cov, fix.covariance)
        seen.add((track, stamp))
    assert seen == set(fixes)
    assert sorted({track for track, _ in seen}) == ['drone_a', 'drone_c', 'rid_7']


def test_node_parameters_and_scenario_files(make_bags, capsys):
    params = yaml.safe_load((BAG / 'drone_risk_node.yaml').read_text())
    assert params == {'/**/drone_risk': {'ros__parameters': {
        'origin': list(make_bags.TOWER_ORIGIN)}}}
    want = make_bags.tower_scenarios()
    files = {p.stem: yaml.safe_load(p.read_text()) for p in (BAG / 'scenarios').glob('*.yaml')}
    assert files == want and len(files) == 2 * 3 * 2
    # drone-risk assess of a file says what the core says of that fix against that plan.
    path = BAG / 'scenarios' / 'DEP1_rid_7_first.yaml'
    assert cli.main(['assess', str(path)]) == 0
    out = capsys.readouterr().out
    result = assess(load_scenario(path))
    assert f'peak P = {result.peak.probability:.4g} at t = {result.peak.t:.2f} s' in out
    assert 's since liftoff' in out and result.t[0] == -39.0


def test_make_bags_reproduces_the_tower_bag(make_bags, tmp_path):
    make_bags.write_tower(tmp_path / 'tower')
    new, old = open_bag(tmp_path / 'tower'), open_bag(BAG)
    try:
        assert ([(c.topic, t, bytes(d)) for c, t, d in new.messages()]
                == [(c.topic, t, bytes(d)) for c, t, d in old.messages()]), (
            'regenerate with test/data/make_bags.py --force')
    finally:
        new.close()
        old.close()
    for name in ['drone_risk_node.yaml', *(f'scenarios/{p.name}'
                                           for p in (BAG / 'scenarios').iterdir())]:
        assert (tmp_path / 'tower' / name).read_text() == (BAG / name).read_text(), name


# --- the story, by the core -------------------------------------------------------------------

def _peaks(make_bags, aircraft_id: str) -> Dict[str, List[Tuple[float, Any]]]:
    """Per track, (bag s of the fix, its assessment) against one aircraft."""
    aircraft = {a.aircraft_id: a for a in make_bags.TOWER_AIRCRAFT}[aircraft_id]
    out: Dict[str, List[Tuple[float, Any]]] = {}
    for fix in make_bags.tower_drones():
        scenario = make_bags.tower_scenario(aircraft, fix)
        out.setdefault(fix.track_id, []).append((fix.t_ns / NS, assess(load_scenario(scenario))))
    return out


def _newest(series: Dict[str, List[Tuple[float, Any]]], now: float) -> Dict[str, Any]:
    return {track: [a for t, a in fixes if t <= now][-1]
            for track, fixes in series.items() if fixes[0][0] <= now}


def test_arrival_alert_goes_on_with_drone_a_and_off_again(make_bags):
    arr = _peaks(make_bags, 'ARR1')
    drone_a = [a.peak for _, a in arr['drone_a']]
    assert drone_a[0].probability >= ALERT['on_threshold']
    assert drone_a[-1].probability < ALERT['off_threshold']
    # At its last fixes no drone keeps ARR1's risk up: the sum bounds the combination.
    end = _newest(arr, 50.0)
    assert sum(a.peak.probability for a in end.values()) < ALERT['off_threshold']


def test_departure_is_held_while_rid_7_is_near_and_may_go_before_its_liftoff(make_bags):
    """The advice the node should give: none within max_delay at first, 0 before liftoff."""
    dep = _peaks(make_bags, 'DEP1')
    # rid_7's first fix alone keeps DEP1's peak at or above the off threshold at every
    # delay of the hold's sweep (the combination over the tracks is at least each track's).
    dep1 = {a.aircraft_id: a for a in make_bags.TOWER_AIRCRAFT}['DEP1']
    rid_7 = next(f for f in make_bags.tower_drones() if f.track_id == 'rid_7')
    for delay in HOLD_DELAYS:
        scenario = make_bags.tower_scenario(dep1, rid_7)
        scenario['drone']['sightings'][0]['t'] -= delay
        assert assess(load_scenario(scenario)).peak.probability >= ALERT['off_threshold'], delay
    # At 30 s, ten seconds before liftoff, the newest fixes leave DEP1 below it (their sum
    # bounds the combination): it may go without a delay.
    at_30 = _newest(dep, 30.0)
    assert sorted(at_30) == ['drone_a', 'drone_c', 'rid_7']
    assert sum(a.peak.probability for a in at_30.values()) < ALERT['off_threshold']
    assert max(a.peak.probability for _, a in dep['rid_7'][:5]) >= ALERT['on_threshold']
