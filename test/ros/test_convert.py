"""Messages <-> core types (pure functions)."""

import dataclasses
import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.diagnostics import track_status
from drone_risk_ros.tracking.diagnostics import TrackReport
from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rclpy.serialization import serialize_message
from sensor_msgs.msg import NavSatFix
from sensor_msgs.msg import NavSatStatus
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import Marker

NS = 1_000_000_000


@pytest.mark.parametrize('ns', [0, 1, NS - 1, NS, 1_767_225_622_500_000_000])
def test_stamp_round_trip(ns):
    stamp = ros_convert.ns_to_stamp(ns)
    assert 0 <= stamp.nanosec < NS
    assert ros_convert.stamp_to_ns(stamp) == ns


def test_stamp_to_ns():
    assert ros_convert.stamp_to_ns(Time(sec=3, nanosec=250_000_000)) == 3_250_000_000


def test_point_stamped_fields():
    msg = ros_convert.point_stamped_msg('map', 5 * NS + 7, (1.0, -2.0, 3.5))
    frame, stamp, position, cov = ros_convert.point_stamped_fields(msg)
    assert (frame, stamp, cov) == ('map', 5 * NS + 7, None)
    np.testing.assert_array_equal(position, [1.0, -2.0, 3.5])


def test_pose_with_covariance_fields():
    cov = np.array([[25.0, 1.0, 0.0], [1.0, 16.0, 0.0], [0.0, 0.0, 9.0]])
    msg = ros_convert.pose_with_covariance_msg('map', NS, (4.0, 5.0, 6.0), cov)
    # The 6x6 pose covariance holds the position block top-left, row-major.
    assert msg.pose.covariance[0] == 25.0 and msg.pose.covariance[1] == 1.0
    assert msg.pose.covariance[6 + 1] == 16.0 and msg.pose.covariance[14] == 9.0
    frame, stamp, position, got = ros_convert.pose_with_covariance_fields(msg)
    assert (frame, stamp) == ('map', NS)
    np.testing.assert_array_equal(position, [4.0, 5.0, 6.0])
    np.testing.assert_array_equal(got, cov)


def test_pose_with_unknown_covariance():
    msg = ros_convert.pose_with_covariance_msg('map', NS, (4.0, 5.0, 6.0), None)
    assert msg.pose.covariance[0] == -1.0
    assert ros_convert.pose_with_covariance_fields(msg)[3] is None


def test_sighting_dict_is_the_scenario_format():
    assert ros_convert.sighting_dict(1.0, np.array([1, 2, 3])) == {
        't': 1.0, 'position': [1.0, 2.0, 3.0]}
    entry = ros_convert.sighting_dict(1.0, [1, 2, 3], np.eye(3))
    assert entry['covariance'] == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


def test_path_round_trip_and_waypoints():
    liftoff = 1_767_225_600 * NS
    stamps = [liftoff + k * NS // 2 for k in range(4)]
    positions = np.arange(12.0).reshape(4, 3)
    velocities = np.array([[1.0, 1.0, 0.0]] * 4)
    msg = ros_convert.path_msg('map', stamps, positions, velocities)
    msg = deserialize_message(serialize_message(msg), Path)
    frame, frames, got_stamps, got_positions = ros_convert.path_fields(msg)
    assert frame == 'map' and frames == ['map'] * 4 and got_stamps == stamps
    np.testing.assert_array_equal(got_positions, positions)
    assert ros_convert.stamp_to_ns(msg.header.stamp) == liftoff
    lift, waypoints = ros_convert.waypoints_from_path(got_stamps, got_positions)
    assert lift == liftoff
    assert [w['t'] for w in waypoints] == [0.0, 0.5, 1.0, 1.5]
    assert waypoints[2]['position'] == [6.0, 7.0, 8.0]
    # A waypoint plan loads in the core exactly as a scenario file would give it.
    plan = load_scenario({'aircraft': {'waypoints': waypoints}}).aircraft.flight_plan
    np.testing.assert_array_equal(plan.position(1.0), [6.0, 7.0, 8.0])


def test_empty_path_fields():
    frame, frames, stamps, positions = ros_convert.path_fields(Path())
    assert stamps == [] and positions.shape == (0, 3)


@pytest.mark.parametrize('velocity, forward', [
    ((1.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
    ((0.0, 2.0, 0.0), (0.0, 1.0, 0.0)),
    ((1.0, 1.0, math.sqrt(2.0)), (0.5, 0.5, math.sqrt(0.5))),
    ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
])
def test_heading_quaternion_points_x_along_velocity(velocity, forward):
    q = ros_convert.heading_quaternion(velocity)
    w, x, y, z = q.w, q.x, q.y, q.z
    # First column of the rotation matrix: the body x axis in the world frame.
    axis = (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y))
    np.testing.assert_allclose(axis, forward, atol=1e-12)
    assert w * w + x * x + y * y + z * z == pytest.approx(1.0)


def test_series_layout():
    t = np.array([22.5, 22.6, 22.7])
    p = np.array([0.0, 1e-3, 0.5])
    msg = ros_convert.series_msg(t, p)
    dims = msg.layout.dim
    assert [(d.label, d.size, d.stride) for d in dims] == [('series', 2, 6), ('sample', 3, 3)]
    assert msg.layout.data_offset == 0
    assert list(msg.data) == [22.5, 22.6, 22.7, 0.0, 1e-3, 0.5]
    msg = deserialize_message(serialize_message(msg), Float64MultiArray)
    got_t, got_p = ros_convert.series_from_msg(msg)
    np.testing.assert_array_equal(got_t, t)
    np.testing.assert_array_equal(got_p, p)


def test_series_mismatch_and_bad_layout():
    with pytest.raises(ValueError):
        ros_convert.series_msg(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError):
        ros_convert.series_from_msg(Float64MultiArray())
    msg = ros_convert.series_msg(np.zeros(3), np.zeros(3))
    msg.data = msg.data[:4]
    with pytest.raises(ValueError):
        ros_convert.series_from_msg(msg)


def test_diagnostic_array():
    status = ros_convert.diagnostic_status(
        'drone_risk: collision risk', '/drone_risk', 1, 'hello',
        {'peak': 0.25, 'mode': 'envelope', 'n': 3, 'angles': [1.5, -2.0], 'none': math.nan,
         'flag': True})
    msg = ros_convert.diagnostic_array(3 * NS, [status, ros_convert.diagnostic_status(
        'drone_risk: track a', 'a', 2, 'failed', {'state': 'failed'})])
    assert ros_convert.diagnostic_level(msg) == 1
    assert msg.status[0].level == b'\x01'
    assert ros_convert.diagnostic_values(msg) == {
        'peak': '0.25', 'mode': 'envelope', 'n': '3', 'angles': '[1.5, -2.0]', 'none': 'nan',
        'flag': 'True'}
    assert ros_convert.stamp_to_ns(msg.header.stamp) == 3 * NS
    by_id = ros_convert.statuses_by_id(msg)
    assert by_id['a'] == (2, 'failed', {'state': 'failed'})
    assert by_id['/drone_risk'][0] == 1


def test_markers():
    segments = [((1.0, 2.0, 3.0), (4.0, 5.0, 6.0))] * 2
    msg = ros_convert.markers_msg(NS, 'map', [(7, (1.0, 2.0, 3.0), segments)], [3],
                                  np.zeros((10, 3)), (7.0, 8.0, 9.0), 500.0, 300.0, True)
    markers = msg.markers
    # The markers of a track gone are deleted by id; the others replaced, never all deleted.
    assert [(m.ns, m.id, m.action) for m in markers[:2]] == [
        ('sighting', 3, Marker.DELETE), ('drone_courses', 3, Marker.DELETE)]
    by_ns = {m.ns: m for m in markers[2:]}
    assert set(by_ns) == {'sighting', 'drone_courses', 'aircraft_path', 'collision_zone'}
    assert by_ns['sighting'].id == by_ns['drone_courses'].id == 7
    assert len(by_ns['drone_courses'].points) == 4
    zone = by_ns['collision_zone']
    assert zone.type == Marker.CYLINDER and zone.action == Marker.ADD
    assert (zone.scale.x, zone.scale.y, zone.scale.z) == (1000.0, 1000.0, 300.0)
    assert (zone.pose.position.x, zone.pose.position.z) == (7.0, 9.0)
    assert all(m.header.frame_id == 'map' for m in markers)
    no_zone = ros_convert.markers_msg(NS, 'map', [], [], np.zeros((1, 3)), None, 1.0, 1.0,
                                      False)
    assert [(m.ns, m.action) for m in no_zone.markers] == [('collision_zone', Marker.DELETE)]


def test_odometry_fields():
    cov = np.diag([16.0, 9.0, 4.0])
    msg = ros_convert.odometry_msg('map', 7 * NS + 3, 'radar-17', (4.0, 5.0, 6.0), cov,
                                   velocity=(1.0, 2.0, 0.5))
    frame, stamp, track_id, position, got = ros_convert.odometry_fields(msg)
    assert (frame, stamp, track_id) == ('map', 7 * NS + 3, 'radar-17')
    np.testing.assert_array_equal(position, [4.0, 5.0, 6.0])
    np.testing.assert_array_equal(got, cov)
    assert msg.twist.twist.linear.y == 2.0     # carried, not used
    unknown = ros_convert.odometry_msg('map', NS, 'x', (0.0, 0.0, 0.0))
    assert unknown.pose.covariance[0] == -1.0
    assert ros_convert.odometry_fields(unknown)[4] is None


def test_phases_round_trip_is_exact():
    """A phases message of the default take-off flies exactly the scenario's FlightPlan."""
    plan = load_scenario({}).aircraft.flight_plan
    liftoff = 1_767_225_600 * NS
    msg = deserialize_message(serialize_message(ros_convert.phases_msg('map', liftoff, plan)),
                              MultiDOFJointTrajectory)
    assert len(msg.points) == 5                  # 4 phases and the end of the plan
    frame, got_liftoff, times, p, v, a, missing = ros_convert.phases_fields(msg)
    assert (frame, got_liftoff, missing) == ('map', liftoff, [])
    assert times[-1] == 69_900_000_000
    phase_plan = ros_convert.PhasePlan(times, p, v, a)
    got, want = phase_plan.flight_plan.trajectory, plan.trajectory
    for name in ('start_times', 'positions', 'velocities', 'accelerations'):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    assert phase_plan.flight_plan.end_time == plan.end_time
    # The same plan as scenario phases (for the core's checks): Table 2 of the paper.
    assert phase_plan.start == [0.0, 0.0, 0.0]
    speeds = [ph['speed'] for ph in phase_plan.phases]
    np.testing.assert_allclose(speeds, [61.03, 65.98, 65.98, 95.98], rtol=1e-12)
    np.testing.assert_allclose([ph['climb'] for ph in phase_plan.phases], [10, 10, 0, 7],
                               atol=1e-9)
    np.testing.assert_allclose([ph['acceleration'] for ph in phase_plan.phases],
                               [1.471, 0.0, 2.942, 0.0], atol=1e-12)


def test_phases_fields_names_missing_data():
    msg = ros_convert.phases_msg('map', 0, load_scenario({}).aircraft.flight_plan)
    msg.points[2].velocities = []
    *_, v, a, missing = ros_convert.phases_fields(msg)
    assert missing == ['point 2 needs transforms, velocities and accelerations']
    assert np.isnan(v[2]).all()


def test_sizes_read_from_the_bytes():
    path = ros_convert.path_msg('map', list(range(1, 8)), np.zeros((7, 3)))
    assert ros_convert.path_pose_count(serialize_message(path)) == 7
    assert ros_convert.path_pose_count(serialize_message(Path())) == 0
    phases = ros_convert.phases_msg('a_longer_frame', 0, load_scenario({}).aircraft.flight_plan)
    phases.joint_names = ['aircraft', 'x', 'abcdefg']
    assert ros_convert.phases_point_count(serialize_message(phases)) == 5
    with pytest.raises(ValueError):
        ros_convert.path_pose_count(serialize_message(path)[:14])
    with pytest.raises(ValueError):
        ros_convert.phases_point_count(b'\x00\x01')


def test_track_risk_round_trip():
    t = 0.1 * np.arange(-5, 700)
    each = np.random.default_rng(1).uniform(size=(3, t.size))
    msg = ros_convert.track_risk_msg('map', 1_767_225_600 * NS, ['b', 'a', 'c'], t, each)
    assert msg.header.frame_id == 'map' and len(msg.points) == t.size
    assert list(msg.points[10].positions) == list(each[:, 10])
    liftoff, ids, got_t, got = ros_convert.track_risk_from_msg(
        deserialize_message(serialize_message(msg), JointTrajectory))
    assert (liftoff, ids) == (1_767_225_600 * NS, ['b', 'a', 'c'])
    np.testing.assert_allclose(got_t, t, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got, each)
    empty = ros_convert.track_risk_msg('map', 0, [], np.empty(0), np.empty((0, 0)))
    assert empty.points == [] and empty.joint_names == []
    with pytest.raises(ValueError):
        ros_convert.track_risk_msg('map', 0, ['a'], t, each)


def test_track_risk_messages_reuse_their_points():
    builder = ros_convert.TrackRiskMessages()
    rng = np.random.default_rng(2)
    for n, ids in ((700, ['a', 'b']), (12, ['c']), (800, ['a', 'b', 'c'])):
        t = 0.1 * np.arange(100, 100 + n)
        each = rng.uniform(size=(len(ids), n))
        data = serialize_message(builder.build('map', 5 * NS, ids, t, each))
        liftoff, got_ids, got_t, got = ros_convert.track_risk_from_msg(
            deserialize_message(data, JointTrajectory))
        assert (liftoff, got_ids) == (5 * NS, ids)
        np.testing.assert_allclose(got_t, t, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(got, each)


def test_track_status_messages_are_those_built_anew():
    """Key-values are reused for a track changed in its age alone; the message is the same."""
    builder = ros_convert.TrackStatusMessages()

    def built(reports, stale_after=5.0):
        got = builder.build('drone_risk', reports, stale_after)
        want = [ros_convert.diagnostic_status(f'drone_risk: track {r.track_id}', r.track_id,
                                              *track_status(r, stale_after)) for r in reports]
        assert fields(got) == fields(want)
        return got

    def fields(statuses):       # as received (the bytes' padding is not the message's)
        msg = deserialize_message(serialize_message(ros_convert.diagnostic_array(NS, statuses)),
                                  DiagnosticArray)
        return [(s.name, s.hardware_id, s.level, s.message,
                 [(kv.key, kv.value) for kv in s.values]) for s in msg.status]

    stamp = 1_767_225_610 * NS
    a = TrackReport('a', 'assessed', '', stamp, 0.5, stamp, fix_time=10.0, peak=0.2,
                    peak_time=40.0, mode='envelope', trajectories=9, position=(1.0, 2.0, 3.0))
    b = TrackReport('b', 'pending', '', stamp, 0.25, None)
    first = built([a, b])
    older = dataclasses.replace(a, age=7.25)            # stale now: WARN, the same otherwise
    second = built([older, b])
    assert second[0].level != first[0].level
    ages = [k for k, kv in enumerate(second[0].values) if kv.key == 'age']
    assert [k for k, (x, y) in enumerate(zip(first[0].values, second[0].values))
            if x is not y] == ages                      # only the age's key-value is new
    built([dataclasses.replace(older, state='failed', detail='raised'), b])    # changed
    built([b])                                          # 'a' left ...
    assert built([older])[0].values[0] is not second[0].values[0]    # ... and is forgotten
    built([older, b], stale_after=10.0)                 # another stale_after: the level


COV = np.array([[4.0, 1.0, 0.0], [1.0, 9.0, 0.0], [0.0, 0.0, 2.0]])


@pytest.mark.parametrize('kind, want', [
    (NavSatFix.COVARIANCE_TYPE_UNKNOWN, None),
    (NavSatFix.COVARIANCE_TYPE_APPROXIMATED, COV),
    (NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN, np.diag([4.0, 9.0, 2.0])),
    (NavSatFix.COVARIANCE_TYPE_KNOWN, COV),
])
def test_navsatfix_covariance_by_its_type(kind, want):
    msg = serialize_message(ros_convert.navsatfix_msg('d1', 7 * NS, (51.5, -0.45, 80.0), COV,
                                                      kind))
    fix = ros_convert.navsatfix_fields(deserialize_message(msg, NavSatFix))
    assert (fix.track_id, fix.stamp_ns) == ('d1', 7 * NS)
    assert (fix.latitude, fix.longitude, fix.altitude) == (51.5, -0.45, 80.0)
    assert fix.no_fix == fix.bad_covariance == ''
    if want is None:
        assert fix.covariance is None
    else:
        np.testing.assert_array_equal(fix.covariance, want)


def test_navsatfix_without_a_fix_or_with_an_unknown_covariance_type():
    msg = ros_convert.navsatfix_msg('d1', NS, (51.5, -0.45, 80.0),
                                    status=NavSatStatus.STATUS_NO_FIX)
    assert ros_convert.navsatfix_fields(msg).no_fix == 'status STATUS_NO_FIX'
    msg.status.status = 5
    assert 'no NavSatStatus value' in ros_convert.navsatfix_fields(msg).no_fix
    for status in (NavSatStatus.STATUS_UNKNOWN, NavSatStatus.STATUS_SBAS_FIX,
                   NavSatStatus.STATUS_GBAS_FIX):
        msg.status.status = status
        assert ros_convert.navsatfix_fields(msg).no_fix == ''
    msg.position_covariance_type = 4
    assert 'position_covariance_type 4' in ros_convert.navsatfix_fields(msg).bad_covariance


def test_markers_carry_the_wgs84_position_when_given():
    drones = [(3, (10.0, 20.0, 30.0), [])]
    args = (5, 'map', drones, [7], np.zeros((0, 3)), None, 500.0, 300.0, False)
    plain = ros_convert.markers_msg(*args)
    assert not [m for m in plain.markers if m.ns == 'sighting_wgs84']
    labelled = ros_convert.markers_msg(*args, wgs84=[(51.4700001, -0.4543, 55.0)])
    labels = [m for m in labelled.markers if m.ns == 'sighting_wgs84']
    assert [(m.id, m.action) for m in labels] == [(7, Marker.DELETE), (3, Marker.ADD)]
    assert labels[1].text == '51.4700001 -0.4543000 55.0 m'
    assert labels[1].type == Marker.TEXT_VIEW_FACING
