"""
A flood of sightings (1 kHz for 2 s) builds no backlog: the node answers the latest one.

The node coalesces: it computes for the newest accepted sighting only, so it publishes far
fewer series than it receives sightings, each for a newer sighting than the one before, and
the last series answers the last sighting shortly after the flood stops. On the wall clock
(use_sim_time false), liftoff a few seconds before the test.
"""

import time

from node_harness import assert_series_equal
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import scenario_for
from node_harness import wait_for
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
    liftoff_s = float(int(time.time()) - 5)
    probe = Probe(DOMAIN)
    node = NodeProcess(DOMAIN, {'liftoff_time': liftoff_s, 'diagnostics_period': 0.2},
                       tmp_path / 'node.log')
    try:
        probe.wait_for_node()
        yield node, probe, int(liftoff_s) * NS
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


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
    t_last = (stamps[-1] - liftoff_ns) / NS

    # Soon after the flood, a series answers its last sighting (bounded wait, no timing).
    def answered():
        arrays = probe.series_arrays()
        return arrays if arrays and arrays[-1][0][0] == t_last else None
    arrays = wait_for(answered, what='the series of the last sighting')
    want = predicted(scenario_for([(t_last, flood_position(count - 1), None)]))
    assert_series_equal(arrays[-1], want)

    # Coalesced, not queued: few series, each for a newer sighting than the previous.
    starts = np.array([t[0] for t, _ in arrays])
    assert len(arrays) <= count / 4, f'{len(arrays)} series for {count} sightings'
    assert np.all(np.diff(starts) > 0)
    sent = {round((s - liftoff_ns) / NS, 9) for s in stamps}
    assert all(round(float(s), 9) in sent for s in starts)

    # Every sighting that arrived was checked and accepted, none refused.
    values = probe.wait_diagnostic('computed', lambda v: int(v) == len(arrays))
    assert values['refused'] == '0'
    assert count / 2 <= int(values['accepted']) <= count

    # And the node still answers a sighting after the flood.
    stamp = probe.node.get_clock().now().nanoseconds
    probe.point(stamp, (1700.0, 1400.0, 400.0))
    got = probe.wait_series(len(arrays) + 1, 'the answer after the flood')
    assert_series_equal(got, predicted(scenario_for([((stamp - liftoff_ns) / NS,
                                                      (1700.0, 1400.0, 400.0), None)])))
