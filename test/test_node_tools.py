"""The recorded bags, the replay tool's helpers and the monitor's sparkline (no graph)."""

import importlib.util
from pathlib import Path

from drone_risk_ros import ros_convert
from drone_risk_ros.core import load_scenario
from drone_risk_ros.monitor import sparkline
from drone_risk_ros.monitor import summary_line
from drone_risk_ros.replay import message_class
from drone_risk_ros.replay import qos_from_bag
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path as PathMsg
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy
from rclpy.qos import ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock
import yaml

DATA = Path(__file__).resolve().parent / 'data'
NS = 1_000_000_000


def _make_bags():
    spec = importlib.util.spec_from_file_location('make_bags', DATA / 'make_bags.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


MAKE_BAGS = _make_bags()


@pytest.mark.parametrize('name', sorted(MAKE_BAGS.ENCOUNTERS))
def test_committed_bag_is_the_encounter(name):
    """Each committed bag is rosbag2 format 9, MCAP, with /clock, the plan and the sightings."""
    msgtype, sightings = MAKE_BAGS.ENCOUNTERS[name]
    bag = DATA / name
    assert (bag / f'{name}.mcap').is_file()
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    with Reader(bag) as reader:
        topics = {c.topic: c for c in reader.connections}
        sighting_topic = MAKE_BAGS.TOPICS[msgtype]
        assert set(topics) == {'/clock', '/flight_plan', sighting_topic}
        assert topics['/clock'].msgtype == 'rosgraph_msgs/msg/Clock'
        assert topics['/flight_plan'].msgtype == 'nav_msgs/msg/Path'
        assert topics[sighting_topic].msgtype == msgtype
        plan_qos = topics['/flight_plan'].ext.offered_qos_profiles[0]
        assert plan_qos.durability.name == 'TRANSIENT_LOCAL'
        got, clocks, plans = [], [], []
        for connection, timestamp, data in reader.messages():
            if connection.topic == '/clock':
                clocks.append(ros_convert.stamp_to_ns(
                    deserialize_message(bytes(data), Clock).clock))
                assert clocks[-1] == timestamp
            elif connection.topic == '/flight_plan':
                plans.append(deserialize_message(bytes(data), PathMsg))
            else:
                cls = message_class(connection.msgtype)
                msg = deserialize_message(bytes(data), cls)
                assert msg.header.frame_id == 'map'
                stamp = ros_convert.stamp_to_ns(msg.header.stamp)
                assert stamp == timestamp   # replayed at its own stamp
                if cls is PointStamped:
                    pos = ros_convert.point_stamped_fields(msg)[2]
                else:
                    _, _, pos, cov = ros_convert.pose_with_covariance_fields(msg)
                    np.testing.assert_array_equal(
                        cov, load_scenario({}).drone.sighting_covariance)
                got.append((stamp - MAKE_BAGS.LIFTOFF_NS, tuple(pos)))
    assert got == [(t, tuple(p)) for t, p in sightings]
    assert clocks == sorted(clocks) and clocks[0] < MAKE_BAGS.LIFTOFF_NS + sightings[0][0]
    assert len(plans) == 1
    _, _, stamps, positions = ros_convert.path_fields(plans[0])
    assert stamps[0] == MAKE_BAGS.LIFTOFF_NS
    plan = load_scenario({}).aircraft.flight_plan
    t = (np.array(stamps) - MAKE_BAGS.LIFTOFF_NS) / NS
    np.testing.assert_array_equal(positions, plan.position(t))
    assert t[-1] == plan.end_time


def test_make_bags_reproduces_the_committed_bags(tmp_path):
    assert MAKE_BAGS.main(['--out', str(tmp_path)]) == 0
    for name in MAKE_BAGS.ENCOUNTERS:
        with Reader(tmp_path / name) as new, Reader(DATA / name) as old:
            a = [(c.topic, t, bytes(d)) for c, t, d in new.messages()]
            b = [(c.topic, t, bytes(d)) for c, t, d in old.messages()]
            assert a == b, f'{name}: regenerate with test/data/make_bags.py --force'
    assert MAKE_BAGS.main(['--out', str(tmp_path)]) == 1   # refuses to overwrite


def test_message_class():
    assert message_class('geometry_msgs/msg/PointStamped') is PointStamped
    assert message_class('nav_msgs/Path') is PathMsg
    with pytest.raises(ValueError):
        message_class('no_such_pkg/msg/Nothing')
    with pytest.raises(ValueError):
        message_class('bad')


def test_qos_from_bag():
    with Reader(DATA / 'default_single') as reader:
        qos = {c.topic: qos_from_bag(c.ext.offered_qos_profiles) for c in reader.connections}
    assert qos['/flight_plan'].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos['/flight_plan'].reliability == ReliabilityPolicy.RELIABLE
    assert qos['/sightings'].durability == DurabilityPolicy.VOLATILE
    assert qos['/sightings'].depth >= 10
    assert qos_from_bag([]).reliability == ReliabilityPolicy.RELIABLE


def test_sparkline():
    assert sparkline([]) == ''
    assert sparkline([0.0, 0.5, 1.0], 3) == ' ▅█'
    assert sparkline([0.0, 0.0]) == '  '
    assert len(sparkline(np.random.default_rng(1).random(700), 60)) == 60
    # On a time span, a series that starts late leaves the early bins blank.
    t = np.arange(35.0, 70.0, 0.1)
    line = sparkline(np.ones_like(t), 10, times=t, span=(0.0, 70.0))
    assert line == '     █████'


def test_summary_line():
    t = np.arange(22.5, 70.0, 0.1)
    p = np.exp(-(t - 35.0) ** 2)
    line = summary_line(t, p, True, 20)
    assert 'sighting t=  22.50 s' in line and 'at t= 35.00 s' in line and 'ALERT' in line
    assert summary_line(np.empty(0), np.empty(0), None, 20) == 'empty series'
