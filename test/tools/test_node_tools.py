"""
The recorded bags, the replay tool, the monitor and the demo.

The bags' contents against what test/data/make_bags.py says they hold and against the
default scenario file itself; the replay tool's checks and messages (rosbags missing, no
such bag or topic); the monitor's lines, pairing and alert state from messages built as the
node builds them; and ``make demo`` itself, end to end, on a ROS domain of its own.
"""

import math
import os
from pathlib import Path
import subprocess
import sys
from typing import Any, Dict, List, Tuple

from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tools.monitor import MonitorView
from drone_risk_ros.tools.monitor import Pairing
from drone_risk_ros.tools.monitor import sparkline
from drone_risk_ros.tools.replay import BagError
from drone_risk_ros.tools.replay import message_class
from drone_risk_ros.tools.replay import open_bag
from drone_risk_ros.tools.replay import qos_from_bag
from drone_risk_ros.tools.replay import ROSBAGS_MISSING
from drone_risk_ros.tools.replay import select_connections
from drone_risk_ros.tracking import diagnostics
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path as PathMsg
from node_harness import domain_id
from node_harness import predicted
from node_harness import scenario_for
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy
from rclpy.qos import ReliabilityPolicy
from recorded_bags import bag_messages
import yaml

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / 'test' / 'data'
NS = 1_000_000_000
DEMO_DOMAIN = domain_id(7)


def _connections(bag: Path) -> Dict[str, Any]:
    reader = open_bag(bag)
    try:
        return {c.topic: c for c in reader.connections}
    finally:
        reader.close()


# --- the bags ----------------------------------------------------------------------------------

NAMES = ['default_single', 'fig14a_far', 'fig14b_approach', 'fig14c_two_updates', 'fig14c_path',
         'two_drones']


def test_the_bags_are_those_make_bags_writes(make_bags):
    assert sorted(make_bags.ENCOUNTERS) == sorted(NAMES)
    assert sorted(p.name for p in DATA.iterdir() if p.is_dir()) == sorted(
        NAMES + [make_bags.TOWER])
    plans = {e.plan for e in make_bags.ENCOUNTERS.values()}
    assert plans == {'/flight_plan_phases', '/flight_plan'}
    assert [n for n, e in make_bags.ENCOUNTERS.items() if e.plan == '/flight_plan'] == [
        'fig14c_path']


@pytest.mark.parametrize('name', NAMES)
def test_bag_topics_types_and_qos(name, make_bags):
    """rosbag2 format 9, MCAP; /clock, the plan, the fixes; plans latched, the rest volatile."""
    encounter = make_bags.ENCOUNTERS[name]
    bag = DATA / name
    assert (bag / f'{name}.mcap').is_file()
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    connections = _connections(bag)
    assert set(connections) == {'/clock', encounter.plan, encounter.topic}
    for topic, connection in connections.items():
        assert connection.msgtype == make_bags.TOPIC_TYPES[topic]
        qos = connection.ext.offered_qos_profiles
        assert len(qos) == 1 and qos[0].reliability.name == 'RELIABLE'
        latched = topic in ('/flight_plan', '/flight_plan_phases')
        assert qos[0].durability.name == ('TRANSIENT_LOCAL' if latched else 'VOLATILE'), topic
        assert qos[0].depth == (1 if latched else 10)


@pytest.mark.parametrize('name', NAMES)
def test_bag_clock_plan_and_fixes(name, make_bags):
    """The clock covers the fixes, the plan comes first, the fixes are the encounter's."""
    encounter = make_bags.ENCOUNTERS[name]
    liftoff = make_bags.LIFTOFF_NS
    messages = bag_messages(DATA / name)
    clocks = [ros_convert.stamp_to_ns(m.clock) for topic, _, m in messages if topic == '/clock']
    assert clocks == [t for topic, t, _ in messages if topic == '/clock']
    assert clocks == list(range(liftoff - NS, liftoff + encounter.end_ns + 2 * NS + 1, NS // 50))
    plans = [(t, m) for topic, t, m in messages if topic == encounter.plan]
    assert len(plans) == 1 and plans[0][0] == liftoff - NS
    fixes = [(t, m) for topic, t, m in messages if topic == encounter.topic]
    assert len(fixes) == len(encounter.fixes)
    default_cov = load_scenario({}).drone.sighting_covariance
    for (t, msg), fix in zip(fixes, encounter.fixes):
        assert msg.header.frame_id == 'map'
        assert ros_convert.stamp_to_ns(msg.header.stamp) == t == liftoff + fix.t_ns
        if isinstance(msg, PointStamped):
            np.testing.assert_array_equal(ros_convert.point_stamped_fields(msg)[2], fix.position)
            continue
        if encounter.topic == '/tracks':
            _, _, track_id, position, cov = ros_convert.odometry_fields(msg)
            assert track_id == fix.track_id
            twist = msg.twist.twist.linear
            assert (twist.x, twist.y, twist.z) == fix.velocity
            want_cov = None if fix.covariance is None else np.array(fix.covariance)
        else:
            _, _, position, cov = ros_convert.pose_with_covariance_fields(msg)
            want_cov = default_cov
        np.testing.assert_array_equal(position, fix.position)
        if want_cov is None:
            assert cov is None
        else:
            np.testing.assert_array_equal(cov, want_cov)


def _default_phases() -> Tuple[List[float], List[Dict[str, float]]]:
    """Phase start times and phases as config/default_scenario.yaml writes them."""
    data = yaml.safe_load((ROOT / 'config' / 'default_scenario.yaml').read_text())
    phases = data['aircraft']['phases']
    return list(np.cumsum([0.0] + [p['duration'] for p in phases])), phases


def _direction(heading: float, climb: float) -> np.ndarray:
    h, c = math.radians(heading), math.radians(climb)
    return np.array([math.cos(c) * math.cos(h), math.cos(c) * math.sin(h), math.sin(c)])


@pytest.mark.parametrize('name', [n for n in NAMES if n != 'fig14c_path'])
def test_phases_bags_carry_the_default_take_off(name, make_bags):
    """One point per phase start of the scenario file and one at its end (docs/node.md)."""
    (_, msg), = [(t, m) for topic, t, m in bag_messages(DATA / name)
                 if topic == '/flight_plan_phases']
    assert ros_convert.stamp_to_ns(msg.header.stamp) == make_bags.LIFTOFF_NS
    assert msg.header.frame_id == 'map'
    starts, phases = _default_phases()
    times = [ros_convert.duration_to_ns(p.time_from_start) / NS for p in msg.points]
    np.testing.assert_allclose(times, starts, rtol=0, atol=1e-9)
    plan = load_scenario({}).aircraft.flight_plan
    for k, point in enumerate(msg.points):
        p = point.transforms[0].translation
        np.testing.assert_allclose((p.x, p.y, p.z), plan.position(starts[k]), atol=1e-9)
        if k == len(phases):
            continue                          # the end of the plan
        v, a = point.velocities[0].linear, point.accelerations[0].linear
        direction = _direction(phases[k]['heading'], phases[k]['climb'])
        np.testing.assert_allclose((v.x, v.y, v.z), phases[k]['speed'] * direction,
                                   rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose((a.x, a.y, a.z), phases[k]['acceleration'] * direction,
                                   rtol=1e-12, atol=1e-12)


def test_path_bag_carries_the_default_take_off_as_waypoints(make_bags):
    (_, msg), = [(t, m) for topic, t, m in bag_messages(DATA / 'fig14c_path')
                 if topic == '/flight_plan']
    assert isinstance(msg, PathMsg)
    _, frames, stamps, positions = ros_convert.path_fields(msg)
    assert set(frames) == {'map'} and stamps[0] == make_bags.LIFTOFF_NS
    t = (np.array(stamps) - make_bags.LIFTOFF_NS) / NS
    plan = load_scenario({}).aircraft.flight_plan
    np.testing.assert_array_equal(t[:-1], np.arange(len(t) - 1))     # every second ...
    assert t[-1] == plan.end_time                                     # ... and the end
    np.testing.assert_array_equal(positions, plan.position(t))


def test_two_drones_bag_has_two_tracks_at_different_rates(make_bags):
    fixes = make_bags.ENCOUNTERS['two_drones'].fixes
    by_track: Dict[str, List[Any]] = {}
    for fix in fixes:
        by_track.setdefault(fix.track_id, []).append(fix)
    assert sorted(by_track) == ['drone_1', 'drone_2']
    periods = {k: set(np.diff([f.t_ns for f in v])) for k, v in by_track.items()}
    assert periods == {'drone_1': {NS}, 'drone_2': {2 * NS}}
    # One tracker gives a covariance, the other none (the default applies).
    assert {f.covariance is None for f in by_track['drone_1']} == {False}
    assert {f.covariance is None for f in by_track['drone_2']} == {True}
    # Interleaved: the slow track reports between fixes of the fast one.
    assert by_track['drone_2'][0].t_ns % NS != 0


def test_two_drones_bag_makes_the_alert_go_on_and_off(make_bags):
    """The story of make demo, by the core: drone_2 raises the alert, and it ends off."""
    peaks: Dict[str, List[float]] = {}
    for fix in make_bags.ENCOUNTERS['two_drones'].fixes:
        sighting = (fix.t_ns / NS, fix.position,
                    None if fix.covariance is None else np.array(fix.covariance))
        peak = predicted(scenario_for([sighting])).peak.probability
        peaks.setdefault(fix.track_id, []).append(peak)
    assert peaks['drone_2'][0] >= 0.01 and peaks['drone_2'][-1] < 0.005
    assert max(peaks['drone_1']) < 0.005


def test_make_bags_reproduces_the_committed_bags(make_bags, tmp_path):
    assert make_bags.main(['--out', str(tmp_path)]) == 0
    for name in make_bags.ENCOUNTERS:
        new, old = open_bag(tmp_path / name), open_bag(DATA / name)
        try:
            a = [(c.topic, t, bytes(d)) for c, t, d in new.messages()]
            b = [(c.topic, t, bytes(d)) for c, t, d in old.messages()]
            assert a == b, f'{name}: regenerate with test/data/make_bags.py --force'
            qos = [[(c.topic, c.msgtype, c.ext.offered_qos_profiles) for c in r.connections]
                   for r in (new, old)]
            assert qos[0] == qos[1], name
        finally:
            new.close()
            old.close()
    assert make_bags.main(['--out', str(tmp_path)]) == 1   # refuses to overwrite


# --- the replay tool ---------------------------------------------------------------------------

def test_message_class():
    assert message_class('geometry_msgs/msg/PointStamped') is PointStamped
    assert message_class('nav_msgs/Path') is PathMsg
    with pytest.raises(ValueError, match='not installed'):
        message_class('no_such_pkg/msg/Nothing')
    with pytest.raises(ValueError, match='not a message type'):
        message_class('bad')


def test_qos_from_bag(make_bags):
    qos = {topic: qos_from_bag(c.ext.offered_qos_profiles)
           for topic, c in _connections(DATA / 'two_drones').items()}
    assert qos['/flight_plan_phases'].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos['/flight_plan_phases'].reliability == ReliabilityPolicy.RELIABLE
    assert qos['/tracks'].durability == DurabilityPolicy.VOLATILE
    assert qos['/tracks'].depth >= 10
    assert qos_from_bag([]).reliability == ReliabilityPolicy.RELIABLE


def test_open_bag_says_what_is_wrong(make_bags, tmp_path):
    with pytest.raises(BagError, match='no bag at'):
        open_bag(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagError, match='cannot read the bag'):
        open_bag(tmp_path / 'empty')
    reader = open_bag(DATA / 'two_drones' / 'two_drones.mcap')    # its file is fine too
    try:
        with pytest.raises(BagError, match=r'no topic /nope in the bag \(it has /clock, '
                                           r'/flight_plan_phases, /tracks\)'):
            select_connections(reader, ['/tracks', '/nope'])
        assert {c.topic for c in select_connections(reader, None, own_clock=True)} == {
            '/flight_plan_phases', '/tracks'}
    finally:
        reader.close()


# Run a tool's main with rosbags hidden from the import system (its absence).
WITHOUT_ROSBAGS = ('import sys\n'
                   "sys.modules['rosbags'] = None\n"
                   'import importlib\n'
                   'tool = importlib.import_module(sys.argv[1])\n'
                   'sys.exit(tool.main(sys.argv[2:]))\n')


@pytest.mark.parametrize('module, args', [('drone_risk_ros.tools.replay', []),
                                          ('drone_risk_ros.tools.demo', ['--bag'])])
def test_tools_say_that_rosbags_is_missing(module, args):
    proc = subprocess.run([sys.executable, '-c', WITHOUT_ROSBAGS, module, *args,
                           str(DATA / 'two_drones')], cwd=ROOT, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert ROSBAGS_MISSING in proc.stderr and 'pip install rosbags' in proc.stderr
    assert 'Traceback' not in proc.stderr


@pytest.mark.parametrize(('option', 'value', 'message'), [
    ('--rate', '0', "--rate: must be a positive number (got '0')"),
    ('--rate', 'inf', "--rate: must be a positive number (got 'inf')"),
    ('--delay', '-1', "--delay: must be a non-negative number (got '-1')"),
    ('--linger', 'soon', "--linger: must be a non-negative number (got 'soon')"),
])
def test_replay_refuses_bad_options(option: str, value: str, message: str):
    proc = subprocess.run([sys.executable, '-m', 'drone_risk_ros.tools.replay', str(DATA / 'x'),
                           option, value], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr


# --- the monitor -------------------------------------------------------------------------------

def test_sparkline():
    assert sparkline([]) == ''
    assert sparkline([0.0, 0.5, 1.0], 3) == ' ▅█'
    assert sparkline([0.0, 0.0]) == '  '
    assert sparkline([0.0, 0.5, 1e-9], 3, top=1.0) == ' ▅▁'     # tiny is not nothing
    assert len(sparkline(np.random.default_rng(1).random(700), 60)) == 60
    # On a time span, a series that starts late leaves the early bins blank.
    t = np.arange(35.0, 70.0, 0.1)
    line = sparkline(np.ones_like(t), 10, times=t, span=(0.0, 70.0))
    assert line == '     █████'


LIFTOFF = 1_767_225_600 * NS


def _track(track_id: str, fix_s: float, peak: float, alert: bool,
           state: str = 'assessed') -> diagnostics.TrackReport:
    stamp = LIFTOFF + int(round(fix_s * NS))
    answered = state in ('assessed', 'pending')
    return diagnostics.TrackReport(
        track_id, state, '' if answered else 'why not', stamp, 0.5,
        stamp if answered else None, fix_time=fix_s, series_start=fix_s, peak=peak,
        peak_time=40.0, mode='closest_approach', trajectories=3, alert=alert)


def _computation(tracks: List[diagnostics.TrackReport], alert: bool, t0: float = 10.0
                 ) -> Tuple[Dict[str, Any], Tuple[np.ndarray, np.ndarray]]:
    """Build the track_status (as statuses_by_id reads it) and series of a computation."""
    ids = [r.track_id for r in tracks if r.answers_stamp_ns is not None]
    t = np.round(np.arange(t0, 70.05, 0.1), 10) if ids else np.empty(0)
    top = max((r.peak for r in tracks if r.track_id in ids), default=0.0)
    p = 0.9 * top * np.exp(-(t - 40.0) ** 2 / 20.0)
    report = diagnostics.NodeReport(
        departure='flight_plan_phases topic', liftoff_ns=LIFTOFF, horizon=69.9, alert=alert,
        alert_tracks=tuple(r.track_id for r in tracks if r.alert),
        peak=float(np.max(p)) if p.size else math.nan,
        peak_time=float(t[np.argmax(p)]) if p.size else math.nan, tracks=tuple(tracks),
        max_tracks=32, tracks_dropped=0, counts=diagnostics.Counts(), stale_after=5.0,
        max_trajectories=256)
    combined = diagnostics.combined_status(report, ids, float(t[0]) if t.size else math.nan,
                                           None)
    statuses = [ros_convert.diagnostic_status('drone_risk: combined risk', '', *combined)]
    statuses += [ros_convert.diagnostic_status(f'drone_risk: track {r.track_id}', r.track_id,
                                               *diagnostics.track_status(r, 5.0))
                 for r in tracks]
    array = ros_convert.diagnostic_array(0, statuses)
    return (ros_convert.statuses_by_id(array),
            ros_convert.series_from_msg(ros_convert.series_msg(t, p)))


def test_monitor_lines_of_a_computation():
    statuses, series = _computation([_track('a', 10.0, 0.5, True), _track('b', 9.5, 1e-6,
                                                                          False)], True)
    lines = MonitorView(width=20).lines(statuses, series)
    assert lines[0] == '*** alert ON (a)'
    assert lines[1].startswith('  a  fix 1767225610.000000000 (t= 10.00 s)  peak 5.000e-01 '
                               'at  40.00 s  ALERT  closest_approach')
    assert lines[2].startswith('  b  fix 1767225609.500000000 (t=  9.50 s)  peak 1.000e-06')
    assert ' ok ' in lines[2]
    assert lines[3].startswith('risk, 2 track(s) from  10.00 s  peak 4.500e-01 at  40.00 s  '
                               'ALERT  |')
    assert lines[3].endswith('|  0..70 s') and len(lines) == 4


def test_monitor_prints_what_changed_and_the_alert_of_the_same_computation():
    view = MonitorView(width=20)
    first, _ = _computation([_track('a', 10.0, 0.5, True)], True)
    view.lines(first, None)
    # b's first answer; a unchanged: only b's line, and the alert stays on (no alert line).
    second, series = _computation([_track('a', 10.0, 0.5, True),
                                   _track('b', 11.0, 0.2, True)], True, 11.0)
    lines = view.lines(second, series)
    assert [x.split()[0] for x in lines] == ['b', 'risk,']
    # a leaves (timed out), b's new fix takes the alert off: the lines say so together.
    third, series = _computation([_track('b', 12.0, 1e-4, False)], False, 12.0)
    lines = view.lines(third, series)
    assert lines[0] == '*** alert off'
    assert lines[1] == '  a  gone (timed out, or the clock went back)'
    assert lines[2].startswith('  b  fix 1767225612.000000000') and 'ok' in lines[2]
    assert 'ok' in lines[3] and 'ALERT' not in lines[3]
    assert view.answered == {'a': LIFTOFF + 10 * NS, 'b': LIFTOFF + 12 * NS}
    assert view.computations == 3
    # A track that cannot be assessed says why; no tracks at all is said too.
    fourth, _ = _computation([_track('c', 13.0, math.nan, False, 'beyond_horizon')], False)
    assert view.lines(fourth, None)[-2].startswith('  c  beyond_horizon (why not); latest fix')
    empty, series = _computation([], False)
    assert view.lines(empty, series)[-1] == 'risk, no track assessed  ok   '


def test_pairing_matches_status_and_series_of_one_computation():
    computations = [_computation([_track('a', 10.0 + k, 0.1 * (k + 1), False)], False,
                                 10.0 + k) for k in range(4)]
    pairing = Pairing()
    # A late monitor: the series of computation 0 came without its status, the status of
    # computation 1 without its series; then the series of 2 before its status, 3 in order.
    assert pairing.add_series(computations[0][1]) == []
    assert pairing.add_status(computations[1][0]) == []
    assert pairing.add_series(computations[2][1]) == []
    done = pairing.add_status(computations[2][0])
    assert pairing.add_status(computations[3][0]) == []
    done += pairing.add_series(computations[3][1])
    assert [s for s, _ in done] == [computations[k][0] for k in (1, 2, 3)]
    assert done[0][1] is None                   # its series never came
    for (_, got), k in zip(done[1:], (2, 3)):
        assert got is computations[k][1]


# --- the demo ----------------------------------------------------------------------------------

def test_demo_shows_two_drones_and_the_alert(make_bags):
    """Run make demo end to end: every track line as the core predicts; the alert on, then off."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(DEMO_DOMAIN),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.run([sys.executable, '-m', 'drone_risk_ros.tools.demo', '--rate', '4'],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[-1] == 'demo: the last fix of every track answered (2 track(s))'
    fixes = {(f.track_id, make_bags.LIFTOFF_NS + f.t_ns): f
             for f in make_bags.ENCOUNTERS['two_drones'].fixes}
    shown = []
    for line in lines:
        words = line.split()
        if line.startswith('  drone_') and words[1] == 'fix':
            fix = fixes[words[0], int(words[2].replace('.', ''))]
            sighting = (fix.t_ns / NS, fix.position,
                        None if fix.covariance is None else np.array(fix.covariance))
            want = predicted(scenario_for([sighting])).peak.probability
            assert f'peak {want:9.3e} ' in line, line
            shown.append(words[0])
    assert set(shown) == {'drone_1', 'drone_2'}
    alerts = [x for x in lines if x.startswith('*** alert')]
    assert alerts == ['*** alert ON (drone_2)', '*** alert off']
    risk = [x for x in lines if x.startswith('risk, ')]
    assert 'ALERT' not in risk[-1]
