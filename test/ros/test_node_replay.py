"""
Replaying the recorded encounters gives the series and alerts that the core predicts.

The node runs on simulated time from the bag's /clock and takes its departure from the bag's
flight plan (no liftoff_time); the bag is played by the replay tool (drone-risk-replay) as a
separate process, like ``ros2 bag play`` would be. Every series is tied to the fix it answers
through track_status (``answers_stamp``), and compared with ``core.assess`` of a scenario
whose only sighting is that fix, on the bag's flight plan: the default scenario's phases
(checked against the bag's message) or the bag's waypoints.
"""

from dataclasses import dataclass
import itertools
import os
from pathlib import Path
import subprocess
import sys
import threading
from typing import Any, Dict, List, Optional, Sequence, Tuple

from alert_reference import alert_sequence
from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tools.monitor import MonitorView
from drone_risk_ros.tracking.fleet import DEFAULT_AIRCRAFT
from nav_msgs.msg import Path as PathMsg
from node_harness import assert_series_equal
from node_harness import Cycle
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import ROOT
from node_harness import scenario_for
from node_harness import wait_for
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader
from trajectory_msgs.msg import MultiDOFJointTrajectory

DATA = ROOT / 'test' / 'data'
DOMAIN = domain_id(1)
NS = 1_000_000_000
PHASE_BAGS = ['default_single', 'fig14a_far', 'fig14b_approach', 'fig14c_two_updates']
PATH_BAG = 'fig14c_path'
TRACKS_BAG = 'two_drones'
# The bags of one drone hold 1 to 3 sightings seconds apart in 3 to 35 s: replayed at 8x. The
# two drones' 42 fixes, 1 and 2 s apart, at 4x.
RATE = 8.0
TRACKS_RATE = 4.0


def windows(rate: float) -> Dict[str, float]:
    """
    Return the node's input windows for a replay at ``rate``: 7.5 s and 15 s of wall time.

    Replayed faster than real time, the node's /clock can lag a loaded machine by more than
    the default 1 s future / 5 s stale windows (checked in test_node_inputs); widened here, in
    the bag's time, so that these tests are about the series, not about the machine's load.
    """
    return {'input.max_future': 7.5 * rate, 'input.stale_after': 15.0 * rate}


@dataclass
class RecordedFix:
    """A fix as recorded: track id, stamp (ns), position, covariance (None: the default)."""

    track_id: str
    stamp_ns: int
    position: Tuple[float, float, float]
    covariance: Optional[np.ndarray]


@dataclass
class Recorded:
    """What a bag holds: liftoff, the plan as waypoints (None: phases), the fixes."""

    liftoff_ns: int
    waypoints: Optional[List[Dict[str, Any]]]
    fixes: List[RecordedFix]

    def scenario(self, fixes: Sequence[RecordedFix]) -> Dict[str, Any]:
        """Return the scenario file of these fixes on the bag's plan (fixes: sightings)."""
        return scenario_for([((f.stamp_ns - self.liftoff_ns) / NS, f.position, f.covariance)
                             for f in fixes], self.waypoints)

    def last(self) -> Dict[str, int]:
        """Return the stamp of the last fix of each track."""
        return {f.track_id: f.stamp_ns for f in self.fixes}


def _xyz(v: Any) -> Tuple[float, float, float]:
    return (v.x, v.y, v.z)


def _waypoints(path: PathMsg) -> Tuple[int, List[Dict[str, Any]]]:
    stamps = [ros_convert.stamp_to_ns(p.header.stamp) for p in path.poses]
    return stamps[0], [{'t': (s - stamps[0]) / NS, 'position': list(_xyz(p.pose.position))}
                       for s, p in zip(stamps, path.poses)]


def _check_default_phases(msg: MultiDOFJointTrajectory) -> int:
    """Assert that a plan of phases is the default scenario's take-off; return its liftoff."""
    traj = load_scenario({}).aircraft.flight_plan.trajectory
    times = [ros_convert.duration_to_ns(p.time_from_start) / NS for p in msg.points]
    np.testing.assert_array_equal(times, traj.start_times)
    for name, field in (('positions', lambda p: p.transforms[0].translation),
                        ('velocities', lambda p: p.velocities[0].linear),
                        ('accelerations', lambda p: p.accelerations[0].linear)):
        got = np.array([_xyz(field(p)) for p in msg.points])
        np.testing.assert_array_equal(got, getattr(traj, name), err_msg=name)
    return ros_convert.stamp_to_ns(msg.header.stamp)


def _fix(msg: Any) -> RecordedFix:
    track_id = getattr(msg, 'child_frame_id', 'sightings')
    stamp = ros_convert.stamp_to_ns(msg.header.stamp)
    if hasattr(msg, 'point'):
        return RecordedFix(track_id, stamp, _xyz(msg.point), None)
    cov = np.asarray(msg.pose.covariance).reshape(6, 6)
    return RecordedFix(track_id, stamp, _xyz(msg.pose.pose.position),
                       None if cov[0, 0] < 0 else cov[:3, :3].copy())


def read_bag(bag: Path) -> Recorded:
    """Read the plan and the fixes of a bag, as recorded."""
    from drone_risk_ros.tools.replay import message_class
    liftoff_ns, waypoints, fixes = None, None, []
    with Reader(bag) as reader:
        for connection, _, data in reader.messages():
            msg = deserialize_message(bytes(data), message_class(connection.msgtype))
            if connection.topic == '/flight_plan':
                liftoff_ns, waypoints = _waypoints(msg)
            elif connection.topic == '/flight_plan_phases':
                liftoff_ns = _check_default_phases(msg)
            elif connection.topic != '/clock':
                fixes.append(_fix(msg))
    assert liftoff_ns is not None and fixes
    return Recorded(liftoff_ns, waypoints, fixes)


def choose_thresholds(peaks: Sequence[float]) -> Tuple[float, float]:
    """Alert thresholds that make the most transitions for these peaks (hysteresis used)."""
    levels = sorted(set(peaks))
    cuts = [a + (b - a) / 2 for a, b in zip(levels, levels[1:])] or [levels[0] / 2]
    best, best_score = (cuts[-1], cuts[0]), -1
    for on, off in itertools.product(cuts, cuts):
        if off > on:
            continue
        states = alert_sequence(peaks, on, off)
        changes = sum(a != b for a, b in zip([False] + states, states))
        in_band = sum(off <= p < on for p in peaks)
        score = 10 * changes + in_band
        if score > best_score:
            best, best_score = (on, off), score
    return best


def replay(bag: Path, rate: float) -> None:
    """Play the bag with the replay tool (a process of its own); check that it succeeded."""
    proc = subprocess.run(
        [sys.executable, '-m', 'drone_risk_ros.tools.replay', str(bag), '--rate', str(rate),
         '--wait-subscribers', '30', '--quiet'],
        cwd=ROOT, env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN)), timeout=180,
        capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def cycles_until(probe: Probe, last: Dict[str, int]) -> List[Cycle]:
    """Wait for a computation that answers all these fixes; return every computation so far."""
    def answered() -> Optional[int]:
        for k in range(min(len(probe.series), len(probe.risks), len(probe.statuses))):
            if all(probe.cycle(k).answers(n) == s for n, s in last.items()):
                return k + 1
        return None
    count = wait_for(answered, what=f'the answers to the last fixes of {sorted(last)}')
    return [probe.cycle(k) for k in range(count)]


@pytest.fixture
def probe():
    """Give each replay a probe of its own: its outputs are those of that replay's node."""
    p = Probe(DOMAIN)
    yield p
    p.close()


@pytest.mark.parametrize('bag_name', PHASE_BAGS + [PATH_BAG])
def test_replay_matches_core(bag_name, probe, tmp_path):
    """One drone (the anonymous track): each sighting answered as the core predicts."""
    recorded = read_bag(DATA / bag_name)
    fixes = recorded.fixes
    expected = [predicted(recorded.scenario([f])) for f in fixes]
    peaks = [float(a.peak.probability) for a in expected]
    on, off = choose_thresholds(peaks)
    want_alerts = alert_sequence(peaks, on, off)

    node = NodeProcess(DOMAIN, {'use_sim_time': True, 'alert.on_threshold': on,
                                'alert.off_threshold': off, **windows(RATE)},
                       tmp_path / 'node.log')
    try:
        probe.wait_for_node()
        replay(DATA / bag_name, RATE)
        cycles = cycles_until(probe, recorded.last())
        # Each sighting answered once, in order, by a series equal to assess of it alone.
        assert [c.answers('sightings') for c in cycles] == [f.stamp_ns for f in fixes]
        for cycle, want in zip(cycles, expected):
            assert cycle.ids == ['sightings']
            assert cycle.liftoff_ns == recorded.liftoff_ns
            assert_series_equal(cycle.series, want)
            np.testing.assert_array_equal(cycle.track('sightings'), cycle.series[1])
        # ... and is the stretch of the piecewise multi-sighting assessment from its
        # sighting on (paper Fig. 14): the same numbers where the two overlap.
        whole = predicted(recorded.scenario(fixes))
        starts = [(f.stamp_ns - recorded.liftoff_ns) / NS for f in fixes] + [np.inf]
        for k, cycle in enumerate(cycles):
            t, p = cycle.series
            lo, hi = np.searchsorted(whole.t, np.array(starts[k:k + 2]) - 1e-9)
            assert hi - lo <= t.size
            np.testing.assert_allclose(t[:hi - lo], whole.t[lo:hi], rtol=0, atol=1e-9)
            np.testing.assert_allclose(p[:hi - lo], whole.probability[lo:hi], rtol=0,
                                       atol=1e-12)

        # Alerts: the hysteresis of the predicted peaks, on track_status and on alert (the
        # initial False, transient local, then one per computation).
        assert [c.combined['alert'] == 'True' for c in cycles] == want_alerts
        wait_for(lambda: len(probe.alerts) >= len(fixes) + 1, what='alerts')
        alerts = [r.msg.data for r in probe.alerts]
        assert alerts == [False] + want_alerts
        assert any(a != b for a, b in zip(alerts, alerts[1:])), 'no alert transition'
        values = probe.wait_diagnostic('computed', lambda v: int(v) == len(fixes))
        assert values['refused'] == '0'
        topic = 'flight_plan' if recorded.waypoints else 'flight_plan_phases'
        assert values['flight_plan'] == f'{topic} topic'
        assert float(values['peak_probability']) == pytest.approx(peaks[-1], abs=1e-15)
        assert float(values['liftoff_time']) == recorded.liftoff_ns / NS
    finally:
        assert node.stop() == 0, node.output()


class Predictions:
    """The core's assessment of each recorded fix alone, by (track id, stamp)."""

    def __init__(self, recorded: Recorded) -> None:
        self.recorded = recorded
        self._fixes = {(f.track_id, f.stamp_ns): f for f in recorded.fixes}
        self._done: Dict[Tuple[str, int], Any] = {}

    def __call__(self, track_id: str, stamp_ns: int) -> Any:
        key = (track_id, stamp_ns)
        if key not in self._done:
            self._done[key] = predicted(self.recorded.scenario([self._fixes[key]]))
        return self._done[key]

    def check(self, cycle: Cycle) -> None:
        """Each track's series is its fix's; the combination is 1 - prod(1 - P_k)."""
        n = cycle.t.size
        for track_id in cycle.ids:
            want = self(track_id, cycle.answers(track_id))
            np.testing.assert_allclose(cycle.t, want.t[want.t.size - n:], rtol=0, atol=1e-9)
            np.testing.assert_allclose(cycle.track(track_id), want.probability[-n:], rtol=0,
                                       atol=1e-12)
            values = cycle.tracks[track_id][2]
            assert float(values['peak_probability']) == want.peak.probability
            assert values['planning_mode'] == want.updates[0].mode
        np.testing.assert_allclose(cycle.series[1], 1.0 - np.prod(1.0 - cycle.each, axis=0),
                                   rtol=0, atol=1e-12)


class MonitorProcess:
    """drone-risk-monitor as a process of its own, its output collected by a thread."""

    def __init__(self, idle: float) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'drone_risk_ros.tools.monitor', '--idle', str(idle)], cwd=ROOT,
            env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), PYTHONUNBUFFERED='1'),
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: List[str] = []
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip('\n'))

    def finish(self) -> List[str]:
        """Wait for the monitor to exit (it does when idle); return what it printed."""
        self.proc.wait(120)
        self._thread.join(10)
        return self.lines


def _alerts_by_track(cycles: Sequence[Cycle]) -> Dict[str, List[Tuple[float, bool]]]:
    """Return, per track, its distinct answers in order as (peak, the alert shown with it)."""
    seen: Dict[str, List[Tuple[int, float, bool]]] = {}
    for cycle in cycles:
        for track_id in cycle.ids:
            values = cycle.tracks[track_id][2]
            stamp = cycle.answers(track_id)
            if not seen.get(track_id) or seen[track_id][-1][0] != stamp:
                seen.setdefault(track_id, []).append(
                    (stamp, float(values['peak_probability']), values['alert'] == 'True'))
    return {k: [(p, a) for _, p, a in v] for k, v in seen.items()}


def test_two_drones_replay(probe, tmp_path):
    """Two tracks at 1 Hz and 0.5 Hz on /tracks: every computation as the core predicts."""
    recorded = read_bag(DATA / TRACKS_BAG)
    assert len(recorded.last()) == 2
    want = Predictions(recorded)
    node = NodeProcess(DOMAIN, {'use_sim_time': True, **windows(TRACKS_RATE)},
                       tmp_path / 'node.log')
    monitor = MonitorProcess(idle=6.0)
    try:
        probe.wait_for_node()
        wait_for(lambda: any(x.startswith('monitor: connected') for x in monitor.lines),
                 what='the monitor to see the node')
        replay(DATA / TRACKS_BAG, TRACKS_RATE)
        cycles = cycles_until(probe, recorded.last())
        for cycle in cycles:
            assert cycle.liftoff_ns == recorded.liftoff_ns
            want.check(cycle)
        # The combined alert: hysteresis (the packaged 0.01 / 0.005) of the combined peaks,
        # one per computation; each track's own: of its own peaks. The bag is made for the
        # alert to go on (drone_2 near the climb-out path) and off again (it drifts away).
        peaks = [float(np.max(c.series[1])) for c in cycles]
        alerts = [c.combined['alert'] == 'True' for c in cycles]
        assert alerts == alert_sequence(peaks, 0.01, 0.005)
        assert True in alerts and alerts[-1] is False
        for track_id, answers in _alerts_by_track(cycles).items():
            assert [a for _, a in answers] == alert_sequence([p for p, _ in answers], 0.01,
                                                             0.005), track_id
        # The monitor printed every computation: its lines are those of the computations
        # the probe received, in order (the alert state included).
        # (Lines of the departure's hold advice, while the sim clock is before liftoff, are
        # printed among them: see test_node_fleet for the advice itself.)
        printed = [x for x in monitor.finish() if not x.startswith('monitor: ')
                   and not x.startswith(DEFAULT_AIRCRAFT + '  ')]
        view = MonitorView()
        shown = [line for k in range(len(probe.statuses)) for c in [probe.cycle(k)]
                 for line in view.lines({'': (0, '', c.combined), **c.tracks}, c.series)]
        assert printed == shown
        assert any(x.startswith('*** alert ON (drone_2)') for x in printed)
        assert printed.count('*** alert off') == 1
    finally:
        if monitor.proc.poll() is None:
            monitor.proc.kill()
        assert node.stop() == 0, node.output()
