"""
Health is reported whatever the inputs do: no clock at all, or a flood of the largest plans.

/diagnostics runs on a steady timer, so a node on simulated time without /clock still says
that it has no clock (and refuses fixes as ``no_clock``); flight plans are read on a thread
of their own, so that the largest ones, back to back, neither stop /diagnostics nor keep
fixes from being answered, and each plan is counted, accepted or refused.
"""

import time

from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.diagnostics import WARN
from drone_risk_ros.tracking.stamps import stamp_text
from drone_risk_ros.tracking.track_table import ANONYMOUS_TRACK
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import Probe
from node_harness import wait_for
from node_harness import wall_clock_node
import numpy as np

DOMAIN = domain_id(12)
NS = 1_000_000_000
POSES = 10_000         # the most a plan may have


def test_no_clock_is_reported(tmp_path):
    probe = Probe(DOMAIN)
    node = NodeProcess(DOMAIN, {'use_sim_time': True, 'liftoff_time': 1000.0,
                                'diagnostics_period': 0.2}, tmp_path / 'node.log')
    try:
        probe.wait_for_node()
        wait_for(lambda: probe.diagnostics, 20.0, 'diagnostics without a clock')
        probe.point(1000 * NS, (1800.0, 1500.0, 500.0))
        values = probe.wait_diagnostic('refused.no_clock', lambda v: v == '1')
        level = ros_convert.diagnostic_level(probe.diagnostics[-1].msg)
        message = probe.diagnostics[-1].msg.status[0].message
        assert level == WARN and 'no clock' in message and 'no_clock: 1' in message, message
        assert values['received'] == '1' and values['accepted'] == '0'
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


def big_plan(liftoff_ns: int, k: int):
    """Return plan ``k`` of the flood: POSES waypoints 0.1 s apart, each plan a little higher."""
    t = np.arange(POSES)
    positions = np.stack([70.0 * 0.1 * t, 0.0 * t, 0.3 * t + k], axis=1)
    positions[0] = (0.0, 0.0, 0.0)
    return ros_convert.path_msg('map', [liftoff_ns + int(s) * NS // 10 for s in t], positions)


def test_a_flood_of_the_largest_plans_stops_nothing(tmp_path):
    with wall_clock_node(DOMAIN, tmp_path / 'node.log', diagnostics_period=0.2) as running:
        _, probe, liftoff_ns = running
        plans = [big_plan(liftoff_ns, k) for k in range(4)]
        before = len(probe.diagnostics)
        sent = []
        for k in range(12):             # a plan every 0.25 s, each taking long to read
            probe.plan(plans[k % len(plans)])
            for _ in range(2):
                sent.append(probe.node.get_clock().now().nanoseconds)
                probe.point(sent[-1], (1800.0 - len(sent), 1500.0, 500.0))
                time.sleep(0.125)
        during = len(probe.diagnostics) - before
        # Every fix was taken and answered (or, if the node fell behind, counted as such) ...
        values = probe.wait_diagnostic('received', lambda v: int(v) == len(sent))
        values = probe.wait_diagnostic('plans_received', lambda v: int(v) == 12)
        assert int(values['accepted']) == len(sent), values

        def answered():
            return {ros_convert.statuses_by_id(r.msg)[ANONYMOUS_TRACK][2]['answers_stamp']
                    for r in list(probe.statuses)} & {stamp_text(s) for s in sent}
        wait_for(lambda: stamp_text(sent[-1]) in answered(), what='the last fix answered')
        values = probe.fresh_diagnostics()
        assert len(answered()) + int(values['coalesced']) == len(sent), values
        assert values['unanswered'] == '0', values
        assert int(values['plans_accepted']) + int(values['plans_refused']) == 12
        assert values['callback_failed'] == '0', values
        # ... and /diagnostics kept coming while the plans were read (at 5 Hz for 3 s).
        assert during >= 5, f'{during} diagnostics during the flood'
