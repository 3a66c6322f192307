"""
New plans and settings while many tracks live: the alert never drops, nothing races.

A re-plan queues every track again; each keeps its previous result (superseded) until its
new one exists, so a combination never leaves a track out for a re-plan. An identical plan
or a setting the model does not read (a threshold) re-plans nothing. On the wall clock
(use_sim_time false), the scenario's take-off lifting off a few seconds before the test.
"""

import time
from typing import List, Tuple

from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.stamps import stamp_text
from node_harness import domain_id
from node_harness import Probe
from node_harness import wait_for
from node_harness import wall_clock_node
import pytest
from rclpy.parameter import Parameter

DOMAIN = domain_id(11)
NS = 1_000_000_000
RISKY = 'risky'
RISKY_POSITION = (1800.0, 1500.0, 500.0)    # the paper's Fig. 14 sighting: peak 0.76


def far_position(k: int) -> Tuple[float, float, float]:
    """Return a fix 30 km from the runway: no course of it reaches the aircraft."""
    return (-30000.0 - 500.0 * k, 30000.0, 300.0)


@pytest.fixture
def node_and_probe(tmp_path):
    with wall_clock_node(DOMAIN, tmp_path / 'node.log', diagnostics_period=0.2,
                         max_tracks=16) as running:
        yield running


def now_ns(probe: Probe) -> int:
    return probe.node.get_clock().now().nanoseconds


def send_all(probe: Probe, tracks: List[Tuple[str, Tuple[float, float, float]]]) -> None:
    stamp = now_ns(probe)
    for k, (track_id, position) in enumerate(tracks):
        probe.track(track_id, stamp + k, position)


def answer_last(probe: Probe, start: int, track_id: str = RISKY,
                position: Tuple[float, float, float] = RISKY_POSITION) -> None:
    """Send a fix of a track until one is answered (a best-effort fix may be lost)."""
    def answered() -> bool:
        stamp = now_ns(probe)
        probe.track(track_id, stamp, position)
        try:
            wait_for(lambda: any(ros_convert.statuses_by_id(r.msg).get(track_id, (0, '', {}))[2]
                                 .get('answers_stamp') == stamp_text(stamp)
                                 for r in probe.statuses[start:]), 2.0)
            return True
        except AssertionError:
            return False
    wait_for(answered, what='an answer to the risky track')


def test_the_alert_stays_on_through_plans_and_settings(node_and_probe):
    """12 tracks, the same plan at 10 Hz, a threshold and a model change: alert on throughout."""
    node, probe, liftoff_ns = node_and_probe
    tracks = [(f'far-{k:02d}', far_position(k)) for k in range(11)] + [(RISKY, RISKY_POSITION)]
    send_all(probe, tracks)
    wait_for(lambda: probe.alerts and probe.alerts[-1].msg.data, what='the alert on')
    wait_for(lambda: probe.statuses and len(ros_convert.statuses_by_id(
        probe.statuses[-1].msg)) == 13 and all(
            v[2]['answers_stamp'] for k, v in ros_convert.statuses_by_id(
                probe.statuses[-1].msg).items() if k), what='every track assessed')
    first_alert, first_status = len(probe.alerts), len(probe.statuses)
    before = probe.fresh_diagnostics()

    plan = ros_convert.phases_msg('map', liftoff_ns, load_scenario({}).aircraft.flight_plan)
    plans, changes = 0, [
        (1.0, [Parameter('alert.on_threshold', value=0.02)]),          # no re-plan
        (2.0, [Parameter('collision_zone.radius', value=490.0)]),      # re-plans all
        (3.0, [Parameter('alert.off_threshold', value=0.001)])]
    start = time.monotonic()
    while time.monotonic() - start < 4.0:
        probe.phases(plan)          # the same plan each time: only the first one re-plans
        plans += 1
        while changes and time.monotonic() - start >= changes[0][0]:
            result = probe.set_parameters(changes.pop(0)[1])[0]
            assert result.successful, result.reason
        if plans % 5 == 0:
            send_all(probe, tracks)
        time.sleep(0.1)
    values = probe.wait_diagnostic('plans_received', lambda v: int(v) == plans)
    answer_last(probe, first_status)
    alerts = [r.msg.data for r in probe.alerts[first_alert:]]
    assert alerts and all(alerts), f'alert off in {alerts.count(False)} of {len(alerts)}'
    for received in probe.statuses[first_status:]:
        combined = ros_convert.statuses_by_id(received.msg)['']
        assert RISKY in combined[2]['tracks'] and combined[2]['alert'] == 'True', (
            combined)
    assert all(r.msg.data >= 0.02 for r in probe.peaks[-len(alerts):])
    # Identical plans cost nothing: the fixes accepted, and two re-plans of the 12 tracks
    # (the first plan message replaces liftoff_time; the radius), were all that was computed.
    values = probe.fresh_diagnostics()
    computed = int(values['computed']) - int(before['computed'])
    fixes = int(values['accepted']) - int(before['accepted'])
    assert computed <= fixes + 2 * 12, (computed, fixes)
    assert values['plans_accepted'] == str(plans) and values['callback_failed'] == '0'


def test_settings_changed_under_load_race_nothing(node_and_probe):
    """8 tracks at 10 Hz, a model setting changed every 200 ms: no failure, no output lost."""
    node, probe, _ = node_and_probe
    tracks = [(f'near-{k}', (1800.0 + 300.0 * k, 1500.0 - 200.0 * k, 500.0)) for k in range(8)]
    start, sent = time.monotonic(), 0
    while time.monotonic() - start < 6.0:
        send_all(probe, tracks)
        sent += 1
        if sent % 2 == 0:
            radius = 500.0 - (sent // 2) % 2
            result = probe.set_parameters([Parameter('collision_zone.radius', value=radius)])
            assert result[0].successful, result[0].reason
        time.sleep(0.1)
    answer_last(probe, 0, *tracks[0])
    probe.fresh_diagnostics()          # whatever was still on its way has come
    values = probe.fresh_diagnostics()
    assert values['callback_failed'] == '0' and values['assess_failed'] == '0', values
    assert len(probe.statuses) == len(probe.series) == len(probe.peaks)
    assert 'failed' not in node.output()
