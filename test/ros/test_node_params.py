"""
Parameters: invalid run-time changes are refused with a reason, valid ones re-plan.

Also: a parameters file and a scenario file configure the node (the file's values override
the scenario's), and a bad configuration at start-up ends the node with status 2.
"""

import math
import os
import subprocess
import sys
import time

from node_harness import assert_series_equal
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import ROOT
from node_harness import scenario_for
from node_harness import wait_for
import pytest
from rclpy.parameter import Parameter
import yaml

DOMAIN = domain_id(3)
NS = 1_000_000_000
SIM_START_NS = 5000 * NS
LIFTOFF_S = 5005.0
POSITION = (1800.0, 1500.0, 500.0)


@pytest.fixture(scope='module')
def live(tmp_path_factory):
    """Run the node with one answered sighting: (probe, node, sighting t)."""
    probe = Probe(DOMAIN, sim_clock=True)
    node = NodeProcess(DOMAIN, {'use_sim_time': True, 'liftoff_time': LIFTOFF_S},
                       tmp_path_factory.mktemp('params') / 'node.log')
    try:
        probe.wait_for_node()
        probe.start_clock(SIM_START_NS)
        wait_for(lambda: probe.sim_now_ns() > SIM_START_NS + NS // 5, what='the clock')
        stamp = probe.sim_now_ns()
        probe.point(stamp, POSITION)
        t = (stamp - int(LIFTOFF_S) * NS) / NS
        assert_series_equal(probe.wait_series(1), predicted(scenario_for([(t, POSITION, None)])))
        yield probe, node, t
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


INVALID = [
    # name, value, what the reason must say
    ('collision_zone.radius', -5.0, 'collision_zone.radius'),
    ('time_step', 0.0, 'time_step'),
    ('horizon', 0.05, 'time_step: must not exceed the horizon'),
    ('alert.off_threshold', 0.5, 'alert.off_threshold: must not exceed alert.on_threshold'),
    ('aircraft.initial_covariance', [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0],
     'aircraft.initial_covariance: must be positive semi-definite'),
    ('aircraft.initial_covariance', [1.0, 0.0, 0.0, 1.0], 'aircraft.initial_covariance'),
    ('drone.uncertainty.model', 'gaussian', "unknown model 'gaussian'"),
    ('drone.speed', 'fast', 'Wrong parameter type'),
    ('planning.max_trajectories', 0, 'planning.max_trajectories'),
    ('input.max_future', math.nan, 'input.max_future'),
    ('aircraft.start', [math.nan, 0.0, 0.0], 'aircraft.start[0]: must be finite'),
    ('frame_id', '', 'frame_id: must not be empty'),
    ('scenario', '/tmp/other.yaml', 'read-only'),
]


@pytest.mark.parametrize('name, value, reason', INVALID,
                         ids=[f'{n}={v!r}' for n, v, _ in INVALID])
def test_invalid_change_is_refused_with_reason(live, name, value, reason):
    probe, _, _ = live
    before = probe.get_parameters([name])[0]
    series = len(probe.series)
    result = probe.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful
    assert reason in result.reason, result.reason
    after = probe.get_parameters([name])[0]
    assert after == before
    assert len(probe.series) == series


def test_valid_change_replans_latest_sighting(live):
    probe, _, t = live
    series = len(probe.series)
    result = probe.set_parameters_atomically([Parameter('collision_zone.radius', value=250.0),
                                              Parameter('drone.speed', value=15.0)])
    assert result.successful, result.reason
    want = predicted(scenario_for([(t, POSITION, None)], overrides={
        'collision_zone.radius': 250.0, 'drone.speed': 15.0}))
    assert_series_equal(probe.wait_series(series + 1, 'the re-plan'), want)
    assert probe.get_parameters(['collision_zone.radius'])[0].double_value == 250.0


def test_threshold_change_replans_with_hysteresis(live):
    probe, _, _ = live
    wait_for(lambda: probe.alerts and probe.alerts[-1].msg.data is True, what='alert on')
    peak = probe.peaks[-1].msg.data
    assert 0.0 < peak < 1.0
    # Above the peak, the on threshold alone does not clear the alert (hysteresis) ...
    alerts = len(probe.alerts)
    result = probe.set_parameters([Parameter('alert.on_threshold', value=1.0)])[0]
    assert result.successful, result.reason
    wait_for(lambda: len(probe.alerts) > alerts, what='the alert of the re-plan')
    assert probe.alerts[-1].msg.data is True
    # ... the off threshold above the peak does.
    alerts = len(probe.alerts)
    result = probe.set_parameters([Parameter('alert.off_threshold', value=(1.0 + peak) / 2)])[0]
    assert result.successful, result.reason
    wait_for(lambda: len(probe.alerts) > alerts, what='the alert of the re-plan')
    assert probe.alerts[-1].msg.data is False


def test_frame_change_drops_the_tracks_and_retracts_their_risk(live):
    """Fixes of the old frame mean nothing in the new one: dropped, the outputs emptied."""
    probe, _, _ = live
    series, alerts = len(probe.series), len(probe.alerts)
    result = probe.set_parameters([Parameter('frame_id', value='airport')])[0]
    assert result.successful, result.reason
    wait_for(lambda: len(probe.series) > series and len(probe.alerts) > alerts,
             what='the retraction')
    assert probe.series_arrays()[-1][0].size == 0 and probe.alerts[-1].msg.data is False
    assert probe.wait_diagnostic('tracks', lambda v: v == '0')['flight_plan'] == \
        'liftoff_time parameter'
    # A fix in the new frame is answered; (the frame goes back for the other tests).
    stamp = probe.sim_now_ns()
    probe.track('t1', stamp, POSITION, frame_id='airport')
    cycle = probe.wait_answer('t1', stamp, series + 1)
    t = (stamp - int(LIFTOFF_S) * NS) / NS
    assert_series_equal(cycle.series, predicted(scenario_for(
        [(t, POSITION, None)], overrides={'collision_zone.radius': 250.0, 'drone.speed': 15.0})))
    assert probe.set_parameters([Parameter('frame_id', value='map')])[0].successful


def _run_node(*args, timeout=60):
    return subprocess.run([sys.executable, '-m', 'drone_risk_ros.ros.node', '--ros-args', *args],
                          cwd=ROOT, timeout=timeout, capture_output=True, text=True,
                          env=dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN),
                                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST'))


@pytest.mark.parametrize('args, message', [
    (['-p', 'collision_zone.radius:=-1.0'], 'collision_zone.radius'),
    (['-p', 'drone.speed:=20'], 'drone.speed'),
    (['-p', 'alert.off_threshold:=0.5'], 'alert.off_threshold'),
    (['-p', 'scenario:=/nonexistent/scenario.yaml'], '/nonexistent/scenario.yaml'),
])
def test_bad_configuration_exits_with_status_2(args, message):
    run = _run_node(*args, '-r', '__ns:=/bad')
    assert run.returncode == 2, run.stdout + run.stderr
    assert 'configuration error' in run.stderr and message in run.stderr, run.stderr


def test_params_file_overrides_scenario_file(tmp_path):
    """On the wall clock: the module's probe already publishes a simulated /clock."""
    scenario = tmp_path / 'scenario.yaml'
    scenario.write_text(yaml.safe_dump({
        'collision_zone': {'radius': 400.0, 'height': 250.0},
        'drone': {'speed': 18.0, 'sightings': [{'t': 3.0, 'position': [0.0, 0.0, 0.0]}]}}))
    liftoff_s = float(int(time.time()) - 5)
    params = tmp_path / 'params.yaml'
    params.write_text(yaml.safe_dump({'/**/drone_risk': {'ros__parameters': {
        'scenario': str(scenario), 'liftoff_time': liftoff_s,
        'collision_zone': {'radius': 300.0}}}}))
    probe = Probe(DOMAIN, namespace='/fromfile')
    node = NodeProcess(DOMAIN, {}, tmp_path / 'node.log',
                       extra=['--params-file', str(params), '-r', '__ns:=/fromfile'])
    try:
        probe.wait_for_node()
        values = probe.get_parameters(['collision_zone.radius', 'collision_zone.height',
                                       'drone.speed', 'drone.max_climb_rate'])
        assert [v.double_value for v in values] == [300.0, 250.0, 18.0, 5.0]
        stamp = probe.node.get_clock().now().nanoseconds
        probe.point(stamp, POSITION)
        t = (stamp - int(liftoff_s) * NS) / NS
        # The scenario file's sightings are not replayed: one series, for this sighting.
        want = predicted(scenario_for([(t, POSITION, None)], overrides={
            'collision_zone.radius': 300.0, 'collision_zone.height': 250.0,
            'drone.speed': 18.0}))
        assert_series_equal(probe.wait_series(1), want)
        assert len(probe.series) == 1
    finally:
        probe.close()
        assert node.stop() == 0, node.output()
