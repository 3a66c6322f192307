"""
The tower bag end to end: the node replaying test/data/tower_two_aircraft over DDS.

The node runs with the bag's own parameters (its origin, for rid_7's NavSatFix) on the bag's
/clock, fed by drone-risk-replay; a recorder in this process keeps every aircraft_status,
aircraft_risk and hold_advice it receives, and the monitor's parsers (tools/aircraft_view.py)
read those real messages:

- two aircraft, ARR1 airborne at its start and DEP1 a departure, each with the three tracks;
- every pair's series is exactly ``drone-risk assess`` of that track's fix (the one the
  status says it answers) against that aircraft's plan, to 1e-12, and each aircraft's combined
  risk is 1 - prod(1 - P) of its pairs;
- ARR1's alert goes on with drone_a and ends off; every aircraft answers every track's last
  fix; the monitor's view of the same messages shows both aircraft and the hold advice;
- DEP1's hold advice: none within max_delay while rid_7 is near, no delay needed before its
  liftoff once the drones are gone, and no advice once it is airborne.
"""

from functools import lru_cache
import math
import os
from pathlib import Path
import subprocess
import sys
import time
from typing import Any, Dict, List, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tools.aircraft_view import aircraft_risk
from drone_risk_ros.tools.aircraft_view import aircraft_statuses
from drone_risk_ros.tools.aircraft_view import FleetView
from drone_risk_ros.tools.aircraft_view import hold_statuses
from drone_risk_ros.tools.demo import last_fixes
from drone_risk_ros.tools.demo import stop_process
from drone_risk_ros.tracking.geodetic import LocalFrame
from drone_risk_ros.tracking.hold_advice import DEFAULT_MAX_DELAY
from drone_risk_ros.tracking.hold_advice import DEFAULT_STEP
from drone_risk_ros.tracking.hold_advice import hold_delays
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import wait_for
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory
import yaml

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / 'test' / 'data'
BAG = DATA / 'tower_two_aircraft'
DOMAIN = domain_id(31)
NS = 1_000_000_000
#: Deep enough that no message of the run is lost (about 200 computations).
KEEP = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
KEEP_LATCHED = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
_NODE = yaml.safe_load((ROOT / 'config' / 'drone_risk_node.yaml').read_text())
ALERT = _NODE['/**/drone_risk']['ros__parameters']['alert']


class Recorder:
    """Keeps every aircraft_status, aircraft_risk and hold_advice, in arrival order."""

    def __init__(self, domain: int) -> None:
        """Subscribe in a context of its own, spun in this thread by :meth:`spin`."""
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node('tower_recorder', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: List[Tuple[str, Any]] = []
        self.subs = {topic: self.node.create_subscription(
            kind, topic, lambda msg, topic=topic: self.received.append((topic, msg)), qos)
            for topic, kind, qos in (('aircraft_status', DiagnosticArray, KEEP),
                                     ('aircraft_risk', JointTrajectory, KEEP),
                                     ('hold_advice', DiagnosticArray, KEEP_LATCHED))}

    def spin_until(self, done, timeout: float) -> bool:
        """Spin until ``done()`` or ``timeout`` s; return whether it was done."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if done():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return done()

    def close(self) -> None:
        """Shut the recorder down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope='module')
def run(make_bags, tmp_path_factory):
    """Replay the bag into the node once; return what the recorder received, parsed."""
    params = yaml.safe_load((BAG / 'drone_risk_node.yaml').read_text())
    own = params['/**/drone_risk']['ros__parameters']
    node = NodeProcess(DOMAIN, dict({'use_sim_time': True}, **own),
                       tmp_path_factory.mktemp('tower') / 'node.log')
    recorder = Recorder(DOMAIN)
    view = FleetView()
    expected = last_fixes(BAG)
    aircraft = [a.aircraft_id for a in make_bags.TOWER_AIRCRAFT]
    replay = None
    try:
        wait_for(lambda: all(s.get_publisher_count() > 0 for name, s in recorder.subs.items()
                             if name != 'hold_advice'), timeout=120.0,
                 what='the node to be discovered')
        env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        replay = subprocess.Popen([sys.executable, '-m', 'drone_risk_ros.tools.replay',
                                   str(BAG), '--rate', '2', '--wait-subscribers', '20',
                                   '--quiet'], cwd=ROOT, env=env)

        def answered() -> bool:
            while view_fed[0] < len(recorder.received):
                topic, msg = recorder.received[view_fed[0]]
                view_fed[0] += 1
                if topic == 'aircraft_status':
                    view.on_status(aircraft_statuses(msg))
            return not view.pending(expected, aircraft)
        view_fed = [0]
        done = recorder.spin_until(answered, 240.0)
        assert replay.wait(60) == 0
        recorder.spin_until(lambda: False, 2.0)        # the last messages in flight
        assert done, f'unanswered: {view.pending(expected, aircraft)}\n{node.output()}'
        yield recorder.received, node
    finally:
        if replay is not None:
            stop_process(replay)
        recorder.close()
        assert node.stop() == 0, node.output()


def _parsed(received: List[Tuple[str, Any]], topic: str, parse) -> List[Any]:
    return [parse(msg) for t, msg in received if t == topic]


@lru_cache(maxsize=None)
def _fixes(make_bags) -> Dict[Tuple[str, int], Any]:
    """(track id, stamp ns) -> the fix as the node sees it (rid_7 through its NavSatFix)."""
    frame = LocalFrame(*make_bags.TOWER_ORIGIN)
    out = {}
    for fix in make_bags.tower_drones():
        topic, msg = make_bags.tower_fix_message(fix, frame)
        if topic == '/tracks_wgs84':
            geo = ros_convert.navsatfix_fields(msg)
            position = frame.to_local(geo.latitude, geo.longitude, geo.altitude)
            fix = type(fix)(fix.t_ns, tuple(float(v) for v in position), fix.track_id,
                            fix.covariance, fix.velocity)
        out[fix.track_id, make_bags.LIFTOFF_NS + fix.t_ns] = fix
    return out


@lru_cache(maxsize=None)
def _assessed(make_bags, aircraft_id: str, track: str, stamp_ns: int) -> Any:
    """drone-risk assess of the fix against the aircraft's plan."""
    aircraft = {a.aircraft_id: a for a in make_bags.TOWER_AIRCRAFT}[aircraft_id]
    fix = _fixes(make_bags)[track, stamp_ns]
    return assess(load_scenario(make_bags.tower_scenario(aircraft, fix)))


def _matches(make_bags, status: Any, risk: Any) -> bool:
    """Whether the risk message is exactly assess of the fixes the status answers."""
    for track, series in zip(risk.tracks, risk.each):
        want = _assessed(make_bags, status.aircraft_id, track, status.answers[track])
        keep = want.t >= risk.t[0] - 1e-9
        if not (np.sum(keep) == risk.t.size
                and np.allclose(risk.t, want.t[keep], rtol=0, atol=1e-9)
                and np.allclose(series, want.probability[keep], rtol=0, atol=1e-12)):
            return False
    return True


def _same_numbers(status: Any, risk: Any) -> bool:
    """Whether a status and a risk message could be of one computation (tracks, peak, start)."""
    peak, at = risk.peak()
    return (risk.aircraft_id == status.aircraft_id and risk.tracks == status.tracks
            and risk.t.size > 0 and peak == status.peak
            and math.isclose(at, status.peak_t, rel_tol=0, abs_tol=1e-9)
            and abs(risk.t[0] - (status.newest_fix - status.start)) < 0.1 + 1e-9)


def test_two_aircraft_and_their_tracks(run, make_bags):
    received, _ = run
    statuses = _parsed(received, 'aircraft_status', aircraft_statuses)
    seen = {a: s for array in statuses for a, s in array.items()}
    assert sorted(seen) == ['ARR1', 'DEP1']
    assert (seen['ARR1'].kind, seen['DEP1'].kind) == ('airborne', 'departure')
    assert seen['DEP1'].start == (make_bags.LIFTOFF_NS + 40 * NS) / NS
    tracks = {a: set(s.tracks) for array in statuses for a, s in array.items()}
    assert tracks == {'ARR1': {'drone_a', 'drone_c', 'rid_7'},
                      'DEP1': {'drone_a', 'drone_c', 'rid_7'}}
    # DEP1 is not airborne at first (the node clock before its liftoff), and is at the end.
    dep = [array['DEP1'] for array in statuses if 'DEP1' in array]
    assert not dep[0].airborne and dep[-1].airborne
    assert all(s.airborne for s in dep if s.newest_fix >= s.start)


def test_every_pair_is_assess_of_its_fix_and_the_combination_of_them(run, make_bags):
    """
    Each status's numbers come with a risk message that is assess of the fixes it answers.

    The two topics are separate streams, and two computations may share tracks and peak (a
    new fix of a track far below the peak), so a status is paired with every risk message
    of the same numbers, and one of them must be exactly the assessment of its fixes; every
    risk message with samples is one of some status.
    """
    received, _ = run
    risks = _parsed(received, 'aircraft_risk', aircraft_risk)
    statuses = [s for a in _parsed(received, 'aircraft_status', aircraft_statuses)
                for s in a.values() if s.tracks]
    assert {s.aircraft_id for s in statuses} == {'ARR1', 'DEP1'} and len(statuses) >= 20
    paired = set()
    for status in statuses:
        candidates = [k for k, r in enumerate(risks) if _same_numbers(status, r)]
        good = [k for k in candidates if _matches(make_bags, status, risks[k])]
        assert good, (f'{status.aircraft_id}: no aircraft_risk is assess of '
                      f'{status.answers} ({len(candidates)} of its numbers)')
        paired.update(good)
    assert paired == {k for k, r in enumerate(risks) if r.t.size}
    for risk in risks:
        np.testing.assert_allclose(risk.combined, 1.0 - np.prod(1.0 - risk.each, axis=0),
                                   rtol=0, atol=1e-12)
    assert {(r.aircraft_id, t) for r in risks for t in r.tracks} == {
        (a, t) for a in ('ARR1', 'DEP1') for t in ('drone_a', 'drone_c', 'rid_7')}


def test_arrival_alert_and_the_monitor_view(run):
    received, _ = run
    arr = [a['ARR1'] for a in _parsed(received, 'aircraft_status', aircraft_statuses)
           if 'ARR1' in a]
    assert any(s.alert and 'drone_a' in s.alert_tracks for s in arr)
    assert not arr[-1].alert and arr[-1].peak < ALERT['off_threshold']
    view, lines = FleetView(), []
    for topic, msg in received:
        if topic == 'aircraft_status':
            lines += view.on_status(aircraft_statuses(msg))
        elif topic == 'aircraft_risk':
            lines += view.on_risk(aircraft_risk(msg))
        else:
            lines += view.on_hold(hold_statuses(msg))
    assert view.active
    assert any(x.startswith('ARR1  airborne  3 track(s)') and '|' in x for x in lines)
    assert any(x.startswith('DEP1  departure, liftoff') for x in lines)
    assert any(x.startswith('*** ARR1 alert ON') for x in lines)
    assert any(x.startswith('DEP1  HOLD') for x in lines)


def test_departure_hold_advice(run, make_bags):
    """
    None within max_delay while rid_7 is near, none needed before liftoff, gone after it.

    At no delay the advice's combined peak is DEP1's own (its aircraft_status of the same
    fixes): the advice and the risk say the same thing of the liftoff as planned.
    """
    received, _ = run
    holds = [h['DEP1'] for h in _parsed(received, 'hold_advice', hold_statuses) if 'DEP1' in h]
    resting = [h for h in holds if h.fixes]           # the first may come before any fix
    assert resting, 'no hold advice on fixes for DEP1'
    liftoff = make_bags.LIFTOFF_NS + 40 * NS
    first, last = resting[0], resting[-1]
    assert 'rid_7' in first.fixes
    assert first.advised is None and first.level == 2           # rid_7 near: no delay helps
    assert last.advised == 0.0 and last.level == 0              # the drones gone ...
    assert max(last.fixes.values()) < liftoff                   # ... before liftoff
    assert (first.max_delay, first.step) == (DEFAULT_MAX_DELAY, DEFAULT_STEP)
    np.testing.assert_array_equal(first.delays, hold_delays(first.max_delay, first.step))
    statuses = [a['DEP1'] for a in _parsed(received, 'aircraft_status', aircraft_statuses)
                if 'DEP1' in a]
    compared = 0
    for hold in resting:
        same = [s for s in statuses if s.answers == hold.fixes]
        if same:
            assert hold.peaks[0] == pytest.approx(same[0].peak, rel=0, abs=1e-12)
            compared += 1
    assert compared >= len(resting) // 2, f'{compared} of {len(resting)} advices compared'
    # Airborne: no advice is left for it.
    final = _parsed(received, 'hold_advice', hold_statuses)[-1]
    assert 'DEP1' not in final
