"""
Input an attacker would send: the node stays up, within its memory, and answers the next fix.

Each case once killed the node, blocked it for seconds or ran it out of memory. One node on
the wall clock, the scenario's take-off lifting off just before the module; after every
hostile input the node must still run, its resident memory must not have grown by more than
MEMORY_GROWTH_MB, the input must be counted under its reason, and the next valid fix must be
answered with the core's numbers.
"""

import struct
import time

from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.stamps import stamp_from_text
from drone_risk_ros.tracking.stamps import stamp_text
from drone_risk_ros.tracking.track_table import ANONYMOUS_TRACK
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import scenario_for
from node_harness import wait_for
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message

DOMAIN = domain_id(7)
NS = 1_000_000_000
MEMORY_GROWTH_MB = 150.0
POSITION = (1800.0, 1500.0, 500.0)


class Session:
    """The node, the probe, and the node's memory at the start."""

    def __init__(self, probe: Probe, node: NodeProcess, liftoff_ns: int) -> None:
        self.probe, self.node, self.liftoff_ns = probe, node, liftoff_ns
        self.k = 0
        self.rss = None

    def now(self) -> int:
        return self.probe.node.get_clock().now().nanoseconds

    def answered(self, overrides=None) -> None:
        """Send a valid fix; check the node's answer is the core's."""
        self.k += 1
        position = (POSITION[0] - 5.0 * self.k, POSITION[1], POSITION[2])
        stamp = self.now()
        start = len(self.probe.series)
        self.probe.track('probe', stamp, position)
        cycle = self.probe.wait_answer('probe', stamp, start, f'valid fix {self.k}')
        want = predicted(scenario_for([((stamp - self.liftoff_ns) / NS, position, None)],
                                      overrides=overrides))
        np.testing.assert_allclose(cycle.track('probe'), want.probability[-cycle.t.size:],
                                   rtol=0, atol=1e-12)

    def survives(self, reason: str, send, plan: bool = False) -> None:
        """``send()`` the hostile input: counted under ``reason``, then business as usual."""
        values = self.probe.fresh_diagnostics()
        count = int(values[f'refused.{reason}'])
        send()
        self.probe.wait_diagnostic(f'refused.{reason}', lambda v: int(v) > count,
                                   f'refused.{reason}')
        assert self.node.alive(), self.node.output()
        assert self.node.rss_mb() < self.rss + MEMORY_GROWTH_MB, (self.rss, self.node.rss_mb())
        self.answered()
        values = self.probe.fresh_diagnostics()
        assert values['callback_failed'] == '0', self.node.output()
        received = 'plans_received' if plan else 'received'
        accepted = 'plans_accepted' if plan else 'accepted'
        refused = 'plans_refused' if plan else 'refused'
        assert int(values[received]) == int(values[accepted]) + int(values[refused])


@pytest.fixture(scope='module')
def session(tmp_path_factory):
    liftoff_s = float(int(time.time()) - 5)
    probe = Probe(DOMAIN)
    node = NodeProcess(DOMAIN, {'liftoff_time': liftoff_s, 'diagnostics_period': 0.2},
                       tmp_path_factory.mktemp('hostile') / 'node.log')
    try:
        probe.wait_for_node()
        s = Session(probe, node, int(liftoff_s) * NS)
        s.answered()
        s.rss = node.rss_mb()
        yield s
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


@pytest.mark.parametrize('value', [9e307, 1.7e308, 1e300])
def test_huge_covariance_on_sightings(session, value):
    # 9e307 and up overflowed the eigenvalue check (LinAlgError, the node exited); 1e300
    # was accepted although the command line refuses it.
    cov = np.diag([value, value, 9.0])
    session.survives('bad_covariance', lambda: session.probe.pose(session.now(), POSITION, cov))


def test_huge_covariance_on_tracks(session):
    cov = np.diag([9e307, 9e307, 9e307])
    session.survives('bad_covariance', lambda: session.probe.track('x', session.now(), POSITION,
                                                                   cov))


def test_overlong_track_id(session):
    session.survives('bad_track_id', lambda: session.probe.track('x' * 100_000, session.now(),
                                                                 POSITION))


def test_huge_path(session):
    """100,000 poses: refused by size before it is read (it took 5.8 s and then all memory)."""
    n = 100_000
    plan = load_scenario({}).aircraft.flight_plan
    t = np.arange(n) * 0.05
    msg = ros_convert.path_msg('map', [session.liftoff_ns + int(x * NS) for x in t],
                               plan.position(t))
    session.survives('plan_too_large', lambda: session.probe.plan(msg), plan=True)
    # The plan in force is still the scenario's from liftoff_time.
    assert session.probe.latest_diagnostics()['flight_plan'] == 'liftoff_time parameter'


def test_huge_phases(session):
    plan = load_scenario({}).aircraft.flight_plan
    msg = ros_convert.phases_msg('map', session.liftoff_ns, plan)
    msg.points = [msg.points[0]] * 100_000
    session.survives('plan_too_large', lambda: session.probe.phases(msg), plan=True)


def test_plan_bytes_that_lie_about_their_size(session):
    msg = ros_convert.path_msg('map', [session.liftoff_ns + k * NS for k in range(10)],
                               np.zeros((10, 3)))
    data = bytearray(serialize_message(msg))
    truncated = bytes(data[:len(data) // 2])          # says 10 poses, holds 5
    session.survives('plan_malformed', lambda: session.probe.plan_pub.publish(truncated),
                     plan=True)
    offset = 4 + 8 + 4 + len(b'map\0')                # the pose count, after the header
    struct.pack_into('<I', data, offset, 2_000_000_000)
    session.survives('plan_too_large', lambda: session.probe.plan_pub.publish(bytes(data)),
                     plan=True)


@pytest.mark.parametrize('params, reason', [
    ([('time_step', 0.001), ('horizon', 86400.0)], 'output samples'),   # 86 million samples
    ([('planning.epsilon', 1e-12), ('planning.max_trajectories', 4097),
      ('planning.method', 'paper'), ('time_step', 0.01)], 'course-samples'),
], ids=['samples', 'course_samples'])
def test_settings_beyond_the_work_limits(session, params, reason):
    result = session.probe.set_parameters_atomically(
        [Parameter(name, value=value) for name, value in params])
    assert not result.successful and reason in result.reason, result.reason
    assert session.node.alive()
    session.answered()


def test_extreme_settings_within_the_limits(session):
    """4097 courses to 1e-12 (14 s per re-plan once): within the core's limits, answered."""
    settings = {'planning.epsilon': 1e-12, 'planning.max_trajectories': 4097,
                'planning.method': 'paper'}
    result = session.probe.set_parameters_atomically(
        [Parameter(name, value=value) for name, value in settings.items()])
    assert result.successful, result.reason
    try:
        session.answered(overrides=settings)
    finally:
        result = session.probe.set_parameters_atomically([
            Parameter('planning.epsilon', value=1e-3),
            Parameter('planning.max_trajectories', value=256),
            Parameter('planning.method', value='quadrature')])
        assert result.successful, result.reason


def test_fixes_long_before_liftoff_are_bounded(session):
    """A fix long before liftoff makes a long series: it is held to the core's limits."""
    # The scenario's plan lifting off in 1000 h: the series of a fix now would have 36
    # million samples. The fix is accepted and shows as too much work; nothing is computed.
    future = float(int(time.time()) + 3_600_000)
    result = session.probe.set_parameters([Parameter('liftoff_time', value=future)])[0]
    assert result.successful, result.reason
    start = len(session.probe.series)
    sent = []       # (stamp, when): a fix is sent again, newer, if the first one was lost

    def too_much():
        if not sent or time.monotonic() - sent[-1][1] > 3.0:
            sent.append((session.now(), time.monotonic()))
            session.probe.point(sent[-1][0], POSITION)
        stamps = {stamp_text(stamp) for stamp, _ in sent}
        for k in range(start, len(session.probe.statuses)):
            values = session.probe.cycle(k).tracks.get(ANONYMOUS_TRACK, (0, '', {}))[2]
            if values.get('fix_stamp') in stamps and values.get('state') == 'too_much_work':
                return values
        return None
    values = wait_for(too_much, what='the state of the fix long before liftoff')
    assert 'samples' in values['detail']
    assert session.node.rss_mb() < session.rss + MEMORY_GROWTH_MB
    # Back to the departure of the module: the same fix is assessed, as the core says.
    time.sleep(0.5)     # a fix sent again and still on its way has arrived by now
    latest = session.probe.cycle(len(session.probe.statuses) - 1)
    stamp = stamp_from_text(latest.tracks[ANONYMOUS_TRACK][2]['fix_stamp'])
    assert stamp in [s for s, _ in sent]
    start = len(session.probe.series)
    result = session.probe.set_parameters([Parameter('liftoff_time',
                                                     value=session.liftoff_ns / NS)])[0]
    assert result.successful, result.reason
    cycle = session.probe.wait_answer(ANONYMOUS_TRACK, stamp, start)
    want = predicted(scenario_for([((stamp - session.liftoff_ns) / NS, POSITION, None)]))
    np.testing.assert_allclose(cycle.track(ANONYMOUS_TRACK), want.probability[-cycle.t.size:],
                               rtol=0, atol=1e-12)
    session.answered()
