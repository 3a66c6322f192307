"""
Bad input is refused and counted, and the node still answers the next valid fix.

The node runs on simulated time (the probe publishes /clock from 1000 s, far from the wall
clock, so any wall-clock dependence would show); the scenario's flight plan lifts off at
LIFTOFF_S (``liftoff_time``). Each case sends one bad input, waits for its diagnostics count
to increase and checks that nothing was accepted, then sends a valid fix and checks the
answer against the core's prediction.
"""

import math
import time
from typing import Optional, Sequence

from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.input_guard import PLAN_REASONS
from drone_risk_ros.tracking.input_guard import SIGHTING_REASONS
from drone_risk_ros.tracking.track_table import ANONYMOUS_TRACK
from nav_msgs.msg import Path as PathMsg
from node_harness import assert_series_equal
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import scenario_for
from node_harness import wait_for
import numpy as np
import pytest
from rclpy.event_handler import SubscriptionEventCallbacks
from std_msgs.msg import Float64

DOMAIN = domain_id(2)
NS = 1_000_000_000
SIM_START_NS = 1000 * NS
LIFTOFF_S = 1010.0
LIFTOFF_NS = int(LIFTOFF_S) * NS


class Session:
    """The node, the probe and what the node should currently be using."""

    def __init__(self, probe: Probe, node: NodeProcess) -> None:
        self.probe = probe
        self.node = node
        self.k = 0
        self.liftoff_ns = LIFTOFF_NS
        self.waypoints: Optional[list] = None   # None: the default flight plan
        self.last_stamp = 0

    def valid(self, stamp: Optional[int] = None) -> None:
        """Send a valid sighting; check that the node's answer is the core's."""
        before = len(self.probe.series)
        self.k += 1
        position = (1800.0 - 10.0 * self.k, 1500.0 + 7.0 * self.k, 500.0 - 3.0 * self.k)
        stamp = self.probe.sim_now_ns() - NS // 20 if stamp is None else stamp
        self.probe.point(stamp, position)
        cycle = self.probe.wait_answer(ANONYMOUS_TRACK, stamp, before,
                                       f'the answer to valid sighting {self.k}')
        self.last_stamp = stamp
        t = (stamp - self.liftoff_ns) / NS
        assert cycle.liftoff_ns == self.liftoff_ns
        assert_series_equal(cycle.series, predicted(scenario_for([(t, position, None)],
                                                                 self.waypoints)))

    def refused(self, reason: str, send, plan: bool = False) -> None:
        """``send()`` a bad input; check it is counted under ``reason``, then a valid one."""
        accepted = 'plans_accepted' if plan else 'accepted'
        values = self.probe.fresh_diagnostics()
        count, before = int(values[f'refused.{reason}']), values[accepted]
        send()
        values = self.probe.wait_diagnostic(f'refused.{reason}', lambda v: int(v) == count + 1,
                                            f'refused.{reason} to reach {count + 1}')
        assert values[accepted] == before, f'a {reason} input was accepted'
        self.valid()


@pytest.fixture(scope='module')
def session(tmp_path_factory):
    probe = Probe(DOMAIN, sim_clock=True)
    node = NodeProcess(DOMAIN, {'use_sim_time': True, 'liftoff_time': LIFTOFF_S,
                                'diagnostics_period': 0.2},
                       tmp_path_factory.mktemp('inputs') / 'node.log')
    try:
        probe.wait_for_node()
        # Before the first /clock the node clock reads 0: refuse rather than guess. (Sent
        # until it arrives: the node may not have matched the publisher yet.)

        def refused_no_clock() -> bool:
            probe.point(SIM_START_NS, (1800.0, 1500.0, 500.0))
            return 'no_clock' in node.output()
        wait_for(refused_no_clock, what='the no_clock warning')
        probe.start_clock(SIM_START_NS)
        probe.wait_diagnostic('refused.no_clock', lambda v: int(v) >= 1)
        yield Session(probe, node)
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


def _point(session: Session, position: Sequence[float], frame: str = 'map',
           offset_s: float = 0.0) -> None:
    stamp = session.probe.sim_now_ns() + int(offset_s * NS)
    session.probe.point(stamp, position, frame)


def test_first_valid_sighting(session):
    session.valid()
    values = session.probe.latest_diagnostics()
    assert values['flight_plan'] == 'liftoff_time parameter'
    assert float(values['liftoff_time']) == LIFTOFF_S


@pytest.mark.parametrize('position', [(math.nan, 1500.0, 500.0), (1800.0, math.inf, 500.0),
                                      (1800.0, 1500.0, -math.inf)])
def test_non_finite(session, position):
    session.refused('non_finite', lambda: _point(session, position))


def test_absurd_coordinate(session):
    session.refused('absurd_coordinate', lambda: _point(session, (1800.0, 2.0e6, 500.0)))


def test_wrong_frame(session):
    session.refused('wrong_frame', lambda: _point(session, (1800.0, 1500.0, 500.0), 'odom'))


@pytest.mark.parametrize('offset_ns', [-NS // 10, 0])
def test_out_of_order(session, offset_ns):
    # Older than the last accepted sighting, or the same stamp again.
    session.refused('out_of_order', lambda: session.probe.point(
        session.last_stamp + offset_ns, (1800.0, 1500.0, 500.0)))


def test_far_future(session):
    session.refused('future', lambda: _point(session, (1800.0, 1500.0, 500.0), offset_s=30.0))


def test_stale(session):
    # Newer than the last accepted one, but 6.5 s old on the node clock (limit 5 s).
    probe = session.probe
    probe.start_clock(probe.sim_now_ns() + 7 * NS)
    probe.wait_diagnostic('staleness', lambda v: float(v) > 6.9, 'the clock jump')
    session.refused('stale', lambda: probe.point(session.last_stamp + NS // 2,
                                                 (1800.0, 1500.0, 500.0)))


@pytest.mark.parametrize('bad', [np.diag([25.0, -25.0, 9.0]), np.diag([1e300, 25.0, 9.0])],
                         ids=['negative', 'absurd'])
def test_bad_covariance(session, bad):
    # 1e300: refused as a scenario file's covariance is (the same rule).
    session.refused('bad_covariance', lambda: session.probe.pose(
        session.probe.sim_now_ns(), (1800.0, 1500.0, 500.0), bad))


def test_covariance_sighting_is_answered(session):
    probe = session.probe
    before = len(probe.series)
    cov = np.diag([100.0, 64.0, 16.0])
    stamp = probe.sim_now_ns()
    probe.pose(stamp, (1700.0, 1600.0, 450.0), cov)
    got = probe.wait_answer(ANONYMOUS_TRACK, stamp, before).series
    session.last_stamp = stamp
    t = (stamp - LIFTOFF_NS) / NS
    assert_series_equal(got, predicted(scenario_for([(t, (1700.0, 1600.0, 450.0), cov)])))


def _path(stamps_ns, positions, frame: str = 'map'):
    return ros_convert.path_msg(frame, list(stamps_ns), np.asarray(positions, dtype=float))


def _waypoint_plan():
    """Sample the default take-off every 2 s, lifting off at LIFTOFF_NS + 3 s."""
    plan = load_scenario({}).aircraft.flight_plan
    t = np.arange(0.0, 70.0, 2.0)
    stamps = [LIFTOFF_NS + 3 * NS + int(x) * NS for x in t]
    positions = plan.position(t)
    waypoints = [{'t': float(x), 'position': p.tolist()} for x, p in zip(t, positions)]
    return stamps, positions, waypoints


def test_empty_flight_plan(session):
    session.refused('plan_empty', lambda: session.probe.plan(_path([], np.empty((0, 3)))),
                    plan=True)


def test_single_pose_flight_plan(session):
    stamps, positions, _ = _waypoint_plan()
    session.refused('plan_empty', lambda: session.probe.plan(_path(stamps[:1], positions[:1])),
                    plan=True)


def test_non_monotonic_flight_plan(session):
    stamps, positions, _ = _waypoint_plan()
    stamps[5], stamps[6] = stamps[6], stamps[5]
    session.refused('plan_non_monotonic', lambda: session.probe.plan(_path(stamps, positions)),
                    plan=True)


def test_flight_plan_wrong_frame(session):
    stamps, positions, _ = _waypoint_plan()
    session.refused('plan_wrong_frame',
                    lambda: session.probe.plan(_path(stamps, positions, 'odom')), plan=True)


def test_flight_plan_nan(session):
    stamps, positions, _ = _waypoint_plan()
    positions = positions.copy()
    positions[3, 2] = math.nan
    session.refused('plan_non_finite', lambda: session.probe.plan(_path(stamps, positions)),
                    plan=True)


def _phases(liftoff_ns: int = LIFTOFF_NS + NS):
    """Return the default take-off as a plan of phases, lifting off at ``liftoff_ns``."""
    return ros_convert.phases_msg('map', liftoff_ns, load_scenario({}).aircraft.flight_plan)


def test_phases_discontinuous(session):
    msg = _phases()
    msg.points[2].transforms[0].translation.z += 1.0       # a 1 m jump at a phase start
    session.refused('plan_discontinuous', lambda: session.probe.phases(msg), plan=True)


def test_phases_acceleration_off_track(session):
    msg = _phases()
    msg.points[0].accelerations[0].linear.z += 0.5          # not along the velocity
    session.refused('plan_inconsistent', lambda: session.probe.phases(msg), plan=True)


def test_phases_not_from_liftoff(session):
    msg = _phases()
    for point in msg.points:
        point.time_from_start.sec += 1
    session.refused('plan_inconsistent', lambda: session.probe.phases(msg), plan=True)


def test_phases_in_another_frame(session):
    msg = _phases()
    msg.header.frame_id = 'odom'
    session.refused('plan_wrong_frame', lambda: session.probe.phases(msg), plan=True)


def test_valid_phases_replan_latest_sighting(session):
    probe = session.probe
    before = len(probe.series)
    probe.phases(_phases(LIFTOFF_NS + NS))
    cycle = probe.wait_answer(ANONYMOUS_TRACK, session.last_stamp, before, 'the re-plan')
    session.liftoff_ns, session.waypoints = LIFTOFF_NS + NS, None
    assert cycle.liftoff_ns == session.liftoff_ns
    t = (session.last_stamp - session.liftoff_ns) / NS
    want = predicted(scenario_for([(t, probe_position(session), None)]))
    assert_series_equal(cycle.series, want)
    probe.wait_diagnostic('flight_plan', lambda v: v == 'flight_plan_phases topic')
    session.valid()


def test_valid_flight_plan_replans_latest_sighting(session):
    probe = session.probe
    before = len(probe.series)
    stamps, positions, waypoints = _waypoint_plan()
    probe.plan(_path(stamps, positions))
    cycle = probe.wait_answer(ANONYMOUS_TRACK, session.last_stamp, before,
                              're-plan on the new flight plan')
    # The latest sighting again, timed against the new liftoff (3 s later).
    session.liftoff_ns, session.waypoints = stamps[0], waypoints
    assert cycle.liftoff_ns == session.liftoff_ns
    t = (session.last_stamp - session.liftoff_ns) / NS
    want = predicted(scenario_for([(t, probe_position(session), None)], waypoints))
    assert_series_equal(cycle.series, want)
    probe.wait_diagnostic('flight_plan', lambda v: v == 'flight_plan topic')
    session.valid()


def probe_position(session: Session):
    """Position of the latest valid sighting of :meth:`Session.valid`."""
    k = session.k
    return (1800.0 - 10.0 * k, 1500.0 + 7.0 * k, 500.0 - 3.0 * k)


def test_beyond_horizon(session):
    probe = session.probe
    horizon_ns = session.liftoff_ns + int(session.waypoints[-1]['t']) * NS
    probe.start_clock(horizon_ns + NS // 10)
    probe.wait_node_time(horizon_ns + NS // 10)
    count = probe.refused('beyond_horizon')
    probe.point(horizon_ns + NS // 20, (1800.0, 1500.0, 500.0))
    probe.wait_diagnostic('refused.beyond_horizon', lambda v: int(v) == count + 1)
    # Just before the horizon: a valid sighting with a one-sample series.
    session.valid(horizon_ns - NS // 20)
    assert probe.cycle(len(probe.series) - 1).t.size == 1


def test_warnings_are_logged(session):
    log = session.node.output()
    for reason in ('non_finite', 'absurd_coordinate', 'wrong_frame', 'out_of_order', 'future',
                   'stale', 'bad_covariance', 'plan_empty', 'plan_non_monotonic'):
        assert f'({reason})' in log, reason
    values = session.probe.latest_diagnostics()
    fixes = sum(int(values[f'refused.{r}']) for r in SIGHTING_REASONS)
    plans = sum(int(values[f'refused.{r}']) for r in PLAN_REASONS)
    assert (int(values['refused']), int(values['plans_refused'])) == (fixes, plans)
    # The counts add up: every fix received was accepted or refused, once.
    assert int(values['received']) == int(values['accepted']) + fixes
    assert int(values['plans_received']) == int(values['plans_accepted']) + plans


def test_qos_mismatches_are_reported_where_they_can_be_fixed(session):
    """
    A flight plan published volatile is logged by the node; a subscriber it cannot serve is not.

    The node's subscriptions keep rclpy's QoS-event handlers; its publishers have none, so an
    incompatible subscriber learns of it in its own process only.
    """
    probe, node = session.probe, session.node
    offered = []
    # Transient local asked of the volatile `peak`; volatile offered to the latched plan.
    sub = probe.node.create_subscription(
        Float64, 'peak', lambda _: None, ros_convert.LATCHED_QOS,
        event_callbacks=SubscriptionEventCallbacks(incompatible_qos=offered.append))
    pub = probe.node.create_publisher(PathMsg, 'flight_plan', ros_convert.RESULT_QOS)
    try:
        def reported() -> bool:
            return bool(offered) and any(
                'flight_plan' in line and 'offering incompatible QoS' in line
                for line in node.output().splitlines())
        wait_for(reported, what='both ends of the mismatches reported')
        time.sleep(0.5)      # the node's own event for `peak`, had it one, comes as soon
        assert 'requesting incompatible QoS' not in node.output()
        assert node.alive()
    finally:
        probe.node.destroy_publisher(pub)
        probe.node.destroy_subscription(sub)
