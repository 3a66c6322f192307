"""
Replaying the recorded encounters gives the series and alerts that the core predicts.

The node runs on simulated time from the bag's /clock; the bag is played by the replay tool
(drone-risk-replay) as a separate process, like ``ros2 bag play`` would be.
"""

import itertools
import os
from pathlib import Path
import subprocess
import sys
from typing import Any, Dict, List, Sequence, Tuple

from drone_risk_ros.alerting import alert_sequence
from node_harness import assert_series_equal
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

DATA = ROOT / 'test' / 'data'
DOMAIN = domain_id(1)
NS = 1_000_000_000


def read_bag(bag: Path) -> Tuple[List[Dict[str, Any]], int, List[Tuple[int, Any]]]:
    """(waypoints, liftoff_ns, [(stamp_ns, sighting message)]) as recorded."""
    from geometry_msgs.msg import PointStamped
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import Path as PathMsg
    types = {'/sightings': PointStamped, '/sightings_with_covariance': PoseWithCovarianceStamped}
    waypoints, liftoff_ns, sightings = None, None, []
    with Reader(bag) as reader:
        for connection, _, data in reader.messages():
            if connection.topic == '/flight_plan':
                path = deserialize_message(bytes(data), PathMsg)
                stamps = [p.header.stamp.sec * NS + p.header.stamp.nanosec for p in path.poses]
                liftoff_ns = stamps[0]
                waypoints = [{'t': (s - liftoff_ns) / NS,
                              'position': [p.pose.position.x, p.pose.position.y,
                                           p.pose.position.z]}
                             for s, p in zip(stamps, path.poses)]
            elif connection.topic in types:
                msg = deserialize_message(bytes(data), types[connection.topic])
                sightings.append((msg.header.stamp.sec * NS + msg.header.stamp.nanosec, msg))
    return waypoints, liftoff_ns, sightings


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


@pytest.fixture(scope='module')
def probe():
    p = Probe(DOMAIN)
    yield p
    p.close()


@pytest.mark.parametrize('bag_name', ['fig14c_two_updates', 'fig14a_far'])
def test_replay_matches_core(bag_name, probe, tmp_path):
    bag = DATA / bag_name
    waypoints, liftoff_ns, sightings = read_bag(bag)
    assert waypoints is not None and len(sightings) >= 2
    recorded = []
    for stamp, msg in sightings:
        t = (stamp - liftoff_ns) / NS
        if hasattr(msg, 'point'):
            recorded.append((t, [msg.point.x, msg.point.y, msg.point.z], None))
        else:
            p = msg.pose.pose.position
            cov = np.asarray(msg.pose.covariance).reshape(6, 6)[:3, :3]
            recorded.append((t, [p.x, p.y, p.z], cov))
    expected = [predicted(scenario_for([s], waypoints)) for s in recorded]
    peaks = [float(a.peak['probability']) for a in expected]
    on, off = choose_thresholds(peaks)
    want_alerts = alert_sequence(peaks, on, off)

    probe.series.clear()
    probe.alerts.clear()
    probe.diagnostics.clear()
    # Replayed at 4x, the node's /clock can lag a loaded machine by more than the default
    # 1 s future / 5 s stale windows (checked in test_node_inputs); widen them here so that
    # this test is about the series, not about the machine's load.
    node = NodeProcess(DOMAIN, {'use_sim_time': True, 'alert.on_threshold': on,
                                'alert.off_threshold': off, 'input.max_future': 30.0,
                                'input.stale_after': 60.0}, tmp_path / 'node.log')
    try:
        probe.wait_for_node()
        replay = subprocess.run(
            [sys.executable, '-m', 'drone_risk_ros.replay', str(bag), '--rate', '4',
             '--wait-subscribers', '30', '--quiet'],
            cwd=ROOT, env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN)), timeout=120,
            capture_output=True, text=True)
        assert replay.returncode == 0, replay.stderr
        probe.wait_series(len(sightings), 'a series per sighting')
        got = probe.series_arrays()
        assert len(got) == len(sightings)
        for series, want in zip(got, expected):
            assert_series_equal(series, want)
        # Each series is the stretch of the piecewise multi-sighting assessment from its
        # sighting on (paper Fig. 14): the same numbers, on a grid started at sighting 1.
        whole = predicted(scenario_for(recorded, waypoints))
        starts = [s[0] for s in recorded] + [np.inf]
        for k, (t, p) in enumerate(got):
            lo, hi = np.searchsorted(whole.t, np.array(starts[k:k + 2]) - 1e-9)
            assert hi - lo <= t.size
            np.testing.assert_allclose(t[:hi - lo], whole.t[lo:hi], rtol=0, atol=1e-9)
            np.testing.assert_allclose(p[:hi - lo], whole.probability[lo:hi], rtol=0,
                                       atol=1e-12)

        # Alerts: the initial False (transient local), then one per re-plan.
        wait_for(lambda: len(probe.alerts) >= len(sightings) + 1, what='alerts')
        alerts = [r.msg.data for r in probe.alerts]
        assert alerts[0] is False
        assert alerts[1:] == want_alerts
        assert any(a != b for a, b in zip(alerts, alerts[1:])), 'no alert transition'
        values = probe.wait_diagnostic('computed', lambda v: int(v) == len(sightings))
        assert values['refused'] == '0'
        assert values['flight_plan'] == 'flight_plan topic'
        assert float(values['peak_probability']) == pytest.approx(peaks[-1], abs=1e-15)
        assert float(values['liftoff_time']) == liftoff_ns / NS
    finally:
        assert node.stop() == 0, node.output()
