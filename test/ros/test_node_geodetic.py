"""
WGS84 fixes (sensor_msgs/NavSatFix on ``tracks_wgs84``) over DDS, with and without an origin.

The node runs on simulated time with ``origin`` at Heathrow. A NavSatFix of a drone gives the
same series as the equivalent ENU fix on ``tracks`` (the ENU position converted to WGS84 by
the test), to the conversion's stated accuracy (1e-6 m in position, and what that moves P);
track_status and the markers give both tracks' positions in WGS84; bad NavSatFix input is
refused with its reason and counted, nothing accepted. A second node without ``origin`` refuses
every NavSatFix as ``no_origin``.
"""

import math

from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.geodetic import DEFAULT_MAX_DISTANCE
from drone_risk_ros.tracking.geodetic import LocalFrame
from node_harness import assert_series_equal
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import scenario_for
from node_harness import wait_for
import numpy as np
import pytest
from sensor_msgs.msg import NavSatFix
from sensor_msgs.msg import NavSatStatus

DOMAIN = domain_id(21)
NS = 1_000_000_000
SIM_START_NS = 1000 * NS
LIFTOFF_S = 1010.0
LIFTOFF_NS = int(LIFTOFF_S) * NS
ORIGIN = (51.4700, -0.4543, 25.0)
FRAME = LocalFrame(*ORIGIN)
#: What the conversion is held to (tracking/geodetic.py; test/tracking/test_geodetic.py).
POSITION_ACCURACY = 1e-6
COV = np.diag([16.0, 16.0, 4.0])


class Geo:
    """A probe with a NavSatFix publisher, and its node."""

    def __init__(self, probe: Probe, node: NodeProcess) -> None:
        self.probe, self.node = probe, node
        self.pub = probe.node.create_publisher(NavSatFix, 'tracks_wgs84', 10)
        wait_for(lambda: self.pub.get_subscription_count() > 0, what='tracks_wgs84')

    def stamp(self) -> int:
        return self.probe.sim_now_ns() - NS // 20

    def send(self, track_id, stamp_ns, wgs84, covariance=None, covariance_type=None,
             status=NavSatStatus.STATUS_FIX) -> None:
        self.pub.publish(ros_convert.navsatfix_msg(track_id, stamp_ns, wgs84, covariance,
                                                   covariance_type, status))

    def refused(self, reason: str, send) -> None:
        """``send()`` a bad fix; check it is counted under ``reason`` and nothing accepted."""
        values = self.probe.fresh_diagnostics()
        count, accepted = int(values[f'refused.{reason}']), values['accepted']
        send()
        values = self.probe.wait_diagnostic(f'refused.{reason}', lambda v: int(v) == count + 1,
                                            f'refused.{reason} to reach {count + 1}')
        assert values['accepted'] == accepted, f'a {reason} fix was accepted'


def _session(tmp_path_factory, params, domain=DOMAIN):
    probe = Probe(domain, sim_clock=True)
    node = NodeProcess(domain, dict({'use_sim_time': True, 'liftoff_time': LIFTOFF_S,
                                     'diagnostics_period': 0.2}, **params),
                       tmp_path_factory.mktemp('geodetic') / 'node.log')
    probe.start_clock(SIM_START_NS)
    probe.wait_for_node()
    return probe, node


@pytest.fixture(scope='module')
def geo(tmp_path_factory):
    probe, node = _session(tmp_path_factory, {'origin': list(ORIGIN)})
    try:
        probe.wait_node_time(SIM_START_NS)
        yield Geo(probe, node)
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


def _values_list(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.strip('[]').split(',')])


def _sensitivity(t, position, covariance) -> float:
    """How much P moves when the position moves by POSITION_ACCURACY (each axis; summed)."""
    base = predicted(scenario_for([(t, position, covariance)])).probability
    moved = 0.0
    for axis in range(3):
        shifted = np.array(position, dtype=float)
        shifted[axis] += POSITION_ACCURACY
        moved += np.max(np.abs(
            predicted(scenario_for([(t, shifted, covariance)])).probability - base))
    return moved


@pytest.mark.parametrize('covariance', [None, COV], ids=['unknown', 'known'])
def test_a_navsatfix_gives_the_series_of_its_enu_fix(geo, covariance):
    probe = geo.probe
    position = (1800.0, 1500.0, 500.0) if covariance is None else (1200.0, 1100.0, 300.0)
    wgs84 = FRAME.to_wgs84(position)
    start = len(probe.statuses)
    stamp = geo.stamp()
    probe.track('enu', stamp, position, covariance)
    geo.send('geo', stamp, wgs84, covariance)
    enu = probe.wait_answer('enu', stamp, start)
    cycle = probe.wait_answer('geo', stamp, start)
    t = (stamp - LIFTOFF_NS) / NS
    want = predicted(scenario_for([(t, position, covariance)]))
    assert want.peak.probability > 0.5           # a test that can tell series apart
    assert_series_equal((enu.t, enu.track('enu')), want)
    # The converted fix is the ENU one to the conversion's accuracy; its series is exactly
    # the core's of the converted fix, and so the ENU fix's to what that accuracy moves P.
    values = cycle.tracks['geo'][2]
    got = _values_list(values['position'])
    assert np.max(np.abs(got - position)) <= POSITION_ACCURACY
    assert_series_equal((cycle.t, cycle.track('geo')),
                        predicted(scenario_for([(t, got, covariance)])))
    np.testing.assert_allclose(cycle.track('geo'), want.probability, rtol=0,
                               atol=_sensitivity(t, position, covariance) + 1e-12)
    # Both tracks in WGS84, on track_status and in the markers.
    for track_id, tracks in (('geo', cycle.tracks), ('enu', enu.tracks)):
        shown = _values_list(tracks[track_id][2]['position_wgs84'])
        np.testing.assert_allclose(shown[:2], wgs84[:2], rtol=0, atol=1e-10)
        assert shown[2] == pytest.approx(wgs84[2], abs=POSITION_ACCURACY)
    text = ros_convert.wgs84_text(FRAME.to_wgs84(got))
    wait_for(lambda: any(m.ns == 'sighting_wgs84' and m.text == text
                         for r in list(probe.markers) for m in r.msg.markers),
             what=f'a marker reading {text!r}')


def test_a_fix_beyond_the_distance_is_refused(geo):
    far = FRAME.to_wgs84((0.0, DEFAULT_MAX_DISTANCE + 100.0, 300.0))
    geo.refused('too_far', lambda: geo.send('far', geo.stamp(), far))
    assert 'input.max_origin_distance' in geo.node.output()


@pytest.mark.parametrize('reason, fix', [
    ('no_fix', {'status': NavSatStatus.STATUS_NO_FIX}),
    ('non_finite', {'wgs84': (math.nan, -0.45, 100.0)}),
    ('non_finite', {'wgs84': (51.47, -0.45, math.inf)}),
    ('absurd_coordinate', {'wgs84': (95.0, -0.45, 100.0)}),
    ('bad_covariance', {'covariance': COV, 'covariance_type': 9}),
    ('bad_covariance', {'covariance': np.array([[16.0, 0, 3.0], [0, 16.0, 0], [3.0, 0, 4.0]])}),
    ('bad_track_id', {'track_id': ''}),
    ('bad_track_id', {'track_id': 'sightings'}),
])
def test_bad_navsatfix_is_refused_with_its_reason(geo, reason, fix):
    args = {'track_id': 'bad', 'wgs84': FRAME.to_wgs84((500.0, 400.0, 200.0)), **fix}
    geo.refused(reason, lambda: geo.send(args.pop('track_id'), geo.stamp(), args.pop('wgs84'),
                                         **args))


def test_the_node_goes_on_after_bad_fixes(geo):
    stamp = geo.stamp()
    start = len(geo.probe.statuses)
    geo.send('after', stamp, FRAME.to_wgs84((2500.0, 1900.0, 400.0)))
    cycle = geo.probe.wait_answer('after', stamp, start)
    assert cycle.tracks['after'][2]['state'] == 'assessed'


def test_without_an_origin_a_navsatfix_is_refused(tmp_path_factory):
    probe, node = _session(tmp_path_factory, {}, domain_id(22))
    try:
        plain = Geo(probe, node)
        plain.refused('no_origin', lambda: plain.send('geo', plain.stamp(), ORIGIN))
        assert 'set the origin parameter' in node.output()
        values = probe.latest_diagnostics()
        assert int(values['accepted']) == 0
    finally:
        probe.close()
        assert node.stop() == 0, node.output()
