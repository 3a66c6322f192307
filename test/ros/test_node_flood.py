"""
A burst within the backlog is answered fix by fix; a flood (1 kHz for 2 s) is coalesced.

A track queues at most BACKLOG fixes for its next computation, which assesses them together
and publishes a series for each. A burst of BACKLOG fixes, faster than the node computes,
thus gets one series per fix. In a flood the older fixes beyond the backlog are dropped: the
node publishes far fewer series than it receives sightings, each answering a newer sighting
than the one before (track_status says which), and the last series answers the last
sighting shortly after the flood stops. On the wall clock (use_sim_time false), liftoff a
few seconds before the test. The fixes are best effort: what counts is what the node
received (its diagnostics say), not what DDS delivered of the 2000 sent.
"""

import time

from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.diagnostics import WARN
from drone_risk_ros.tracking.track_table import ANONYMOUS_TRACK
from drone_risk_ros.tracking.track_table import BACKLOG
from node_harness import assert_series_equal
from node_harness import domain_id
from node_harness import predicted
from node_harness import Probe
from node_harness import scenario_for
from node_harness import wall_clock_node
import numpy as np
import pytest

DOMAIN = domain_id(4)
NS = 1_000_000_000
RATE_HZ = 1000
SECONDS = 2.0


def flood_position(i: int):
    """Sighting ``i`` of the flood: a drone moving at 20 m/s."""
    return (1800.0 - 0.02 * i, 1500.0 - 0.01 * i, 500.0)


@pytest.fixture
def node_and_probe(tmp_path):
    with wall_clock_node(DOMAIN, tmp_path / 'node.log', diagnostics_period=0.2) as running:
        yield running


def test_flood_is_coalesced(node_and_probe):
    node, probe, liftoff_ns = node_and_probe
    count = int(RATE_HZ * SECONDS)
    stamps = []
    start = time.monotonic()
    for i in range(count):
        delay = start + i / RATE_HZ - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        stamp = probe.node.get_clock().now().nanoseconds
        probe.point(stamp, flood_position(i))
        stamps.append(stamp)

    # Soon after the flood, a series answers its last sighting (bounded wait, no timing).
    last = probe.wait_answer(ANONYMOUS_TRACK, stamps[-1], what='the answer to the last one')
    t_last = (stamps[-1] - liftoff_ns) / NS
    want = predicted(scenario_for([(t_last, flood_position(count - 1), None)]))
    assert_series_equal(last.series, want)

    # Each series for a newer sighting than the previous.
    cycles = [probe.cycle(k) for k in range(len(probe.series))]
    answered = [c.answers(ANONYMOUS_TRACK) for c in cycles]
    assert np.all(np.diff(answered) > 0)
    assert set(answered) <= set(stamps)

    # Every sighting that arrived was checked and accepted, none refused; each accepted one
    # was either assessed or dropped from the backlog. The fixes are best effort (SIGHTING_QOS):
    # how many of them DDS delivers depends on the machine's load, so what the node received
    # is the base; it must still be a flood, many times the backlog.
    probe.wait_diagnostic('computed', lambda v: int(v) == len(cycles))
    values = probe.fresh_diagnostics()      # made after the last answer went out
    received = int(values['received'])
    assert values['refused'] == '0'
    assert 10 * BACKLOG <= int(values['accepted']) == received <= count
    assert int(values['computed']) + int(values['coalesced']) == int(values['accepted'])
    # Coalesced, not queued: few series for the sightings received.
    assert len(cycles) <= received / 4, f'{len(cycles)} series for {received} sightings'
    # ... and /diagnostics said so while it happened.
    assert any(level == WARN and 'fell behind' in message
               for level, message in node_levels(probe)), node_levels(probe)

    # And the node still answers a sighting after the flood.
    stamp = probe.node.get_clock().now().nanoseconds
    probe.point(stamp, (1700.0, 1400.0, 400.0))
    got = probe.wait_answer(ANONYMOUS_TRACK, stamp, len(cycles), 'the answer after the flood')
    assert_series_equal(got.series, predicted(scenario_for([((stamp - liftoff_ns) / NS,
                                                             (1700.0, 1400.0, 400.0), None)])))


def test_a_burst_within_the_backlog_is_answered_fix_by_fix(node_and_probe):
    node, probe, liftoff_ns = node_and_probe
    positions = [flood_position(200 * i) for i in range(BACKLOG)]
    stamps = []
    for position in positions:          # back to back: far faster than the node computes
        stamps.append(probe.node.get_clock().now().nanoseconds)
        probe.point(stamps[-1], position)
    probe.wait_answer(ANONYMOUS_TRACK, stamps[-1], what='the answer to the last fix')

    cycles = [probe.cycle(k) for k in range(len(probe.statuses))]
    assert [c.answers(ANONYMOUS_TRACK) for c in cycles] == stamps
    for cycle, stamp, position in zip(cycles, stamps, positions):
        want = predicted(scenario_for([((stamp - liftoff_ns) / NS, position, None)]))
        assert_series_equal(cycle.series, want)
    values = probe.wait_diagnostic('computed', lambda v: int(v) == BACKLOG)
    assert values['coalesced'] == '0' and values['accepted'] == str(BACKLOG)
    assert not any('fell behind' in message for _, message in node_levels(probe))


def node_levels(probe: Probe) -> list:
    """Return the level and message of every /diagnostics node status received so far."""
    return [(ros_convert.diagnostic_level(d.msg), d.msg.status[0].message)
            for d in probe.diagnostics]
