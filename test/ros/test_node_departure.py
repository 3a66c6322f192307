"""
The departure: none with the packaged defaults (said, not silent), or a plan of phases.

Also a plan that no longer covers a fix. One node with the packaged parameters file on the
wall clock, as a user would start it beside a live detection stack. Without a flight plan
/diagnostics warns and fixes are kept; a plan of phases made from
config/default_scenario.yaml then gives exactly the scenario's result, for the fix kept
before it too.
"""

from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.stamps import stamp_text
from drone_risk_ros.tracking.track_table import ANONYMOUS_TRACK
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
from rclpy.parameter import Parameter

DOMAIN = domain_id(6)
NS = 1_000_000_000
POSITION = (1800.0, 1500.0, 500.0)


@pytest.fixture(scope='module')
def live(tmp_path_factory):
    probe = Probe(DOMAIN)
    params = ROOT / 'config' / 'drone_risk_node.yaml'
    node = NodeProcess(DOMAIN, {}, tmp_path_factory.mktemp('departure') / 'node.log',
                       extra=['--params-file', str(params), '-p', 'diagnostics_period:=0.2'])
    try:
        probe.wait_for_node()
        yield probe, node
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


def now_ns(probe: Probe) -> int:
    return probe.node.get_clock().now().nanoseconds


def level(probe: Probe) -> int:
    return ros_convert.diagnostic_level(probe.diagnostics[-1].msg)


def message(probe: Probe) -> str:
    return probe.diagnostics[-1].msg.status[0].message


def counts_add_up(values) -> bool:
    return int(values['received']) == int(values['accepted']) + int(values['refused'])


def test_defaults_without_a_plan_warn_and_keep_fixes(live):
    probe, node = live
    probe.fresh_diagnostics()
    assert level(probe) == 1 and 'no departure' in message(probe), message(probe)
    assert 'flight_plan_phases' in message(probe) and 'liftoff_time' in message(probe)
    assert probe.latest_diagnostics()['flight_plan'] == 'none'
    assert 'no departure' in node.output()              # and a log line says so
    # A fix now is kept, not refused ...
    stamp = now_ns(probe)
    probe.point(stamp, POSITION)
    values = probe.wait_diagnostic('accepted', lambda v: v == '1')
    assert values['refused'] == '0' and values['tracks'] == '1'
    assert '1 track(s) kept' in message(probe)
    # ... and assessed as soon as a departure comes: a plan of phases made from the
    # scenario file gives exactly the scenario's result.
    plan = load_scenario({}).aircraft.flight_plan
    liftoff = stamp - 5 * NS
    probe.phases(ros_convert.phases_msg('map', liftoff, plan))
    cycle = probe.wait_answer(ANONYMOUS_TRACK, stamp, what='the kept fix')
    assert cycle.liftoff_ns == liftoff
    want = predicted(scenario_for([((stamp - liftoff) / NS, POSITION, None)]))
    assert_series_equal(cycle.series, want)
    values = probe.wait_diagnostic('flight_plan', lambda v: v == 'flight_plan_phases topic')
    assert values['plans_accepted'] == '1' and counts_add_up(values)


def test_phases_plan_gives_the_scenario_result(live):
    probe, _ = live
    start = len(probe.series)
    liftoff = probe.cycle(start - 1).liftoff_ns
    cov = np.diag([100.0, 64.0, 16.0])
    for position in ((1200.0, 1800.0, 300.0), (2400.0, 900.0, 150.0)):
        stamp = now_ns(probe)
        probe.pose(stamp, position, cov)
        cycle = probe.wait_answer(ANONYMOUS_TRACK, stamp, start)
        want = predicted(scenario_for([((stamp - liftoff) / NS, position, cov)]))
        assert_series_equal(cycle.series, want)
        np.testing.assert_allclose(cycle.track(ANONYMOUS_TRACK), want.probability, rtol=0,
                                   atol=1e-12)
        assert cycle.tracks[ANONYMOUS_TRACK][2]['planning_mode'] == want.updates[0].mode
    probe.fresh_diagnostics()
    assert level(probe) == 0, message(probe)            # healthy, whatever the alert says


def test_a_plan_that_ends_before_a_fix_shows_in_its_track(live):
    """A fix accepted once is not refused later: the plan leaves it beyond its horizon."""
    probe, _ = live
    before = probe.fresh_diagnostics()
    start = len(probe.series)
    stamp = probe.cycle(start - 1).answers(ANONYMOUS_TRACK)      # its latest fix
    # A departure that ended a minute ago.
    plan = load_scenario({}).aircraft.flight_plan
    probe.phases(ros_convert.phases_msg('map', now_ns(probe) - 200 * NS, plan))

    def beyond():
        for k in range(start, len(probe.statuses)):
            cycle = probe.cycle(k)
            values = cycle.tracks.get(ANONYMOUS_TRACK, (0, '', {}))[2]
            if values.get('state') == 'beyond_horizon':
                return cycle
        return None
    cycle = wait_for(beyond, what='the track beyond the horizon')
    assert cycle.ids == [] and cycle.series[0].size == 0     # its risk left the combination
    level_of_track, text, values = cycle.tracks[ANONYMOUS_TRACK]
    assert level_of_track == 1 and 'horizon' in text
    assert values['fix_stamp'] == stamp_text(stamp) and values['answers_stamp'] == ''
    after = probe.fresh_diagnostics()
    assert (after['accepted'], after['refused']) == (before['accepted'], before['refused'])
    assert level(probe) == 1 and 'beyond_horizon' in message(probe), message(probe)
    # Back to a plan that covers it: assessed again, still counted once.
    liftoff = now_ns(probe) - 5 * NS
    probe.phases(ros_convert.phases_msg('map', liftoff, plan))
    cycle = probe.wait_answer(ANONYMOUS_TRACK, stamp, start + 1)
    assert cycle.liftoff_ns == liftoff
    values = probe.fresh_diagnostics()
    assert values['accepted'] == before['accepted'] and counts_add_up(values)


def test_the_latest_departure_is_in_force(live):
    """Setting liftoff_time replaces a plan message, a plan message replaces it."""
    probe, _ = live
    stamp = probe.cycle(len(probe.series) - 1).answers(ANONYMOUS_TRACK)
    plan = load_scenario({}).aircraft.flight_plan

    def departure(change, liftoff, source):
        start = len(probe.series)
        change()
        cycle = probe.wait_answer(ANONYMOUS_TRACK, stamp, start, source)
        assert cycle.liftoff_ns == liftoff
        probe.wait_diagnostic('flight_plan', lambda v: v == source)
    liftoff = now_ns(probe) // NS * NS - 4 * NS
    departure(lambda: probe.set_parameters([Parameter('liftoff_time', value=liftoff / NS)]),
              liftoff, 'liftoff_time parameter')
    departure(lambda: probe.phases(ros_convert.phases_msg('map', liftoff - NS, plan)),
              liftoff - NS, 'flight_plan_phases topic')
    # Other changes, and liftoff_time set to none, keep the plan message in force.
    departure(lambda: probe.set_parameters([Parameter('collision_zone.radius', value=400.0)]),
              liftoff - NS, 'flight_plan_phases topic')
    departure(lambda: probe.set_parameters([Parameter('liftoff_time', value=-1.0)]),
              liftoff - NS, 'flight_plan_phases topic')
