"""
drone-risk-replay: publish a rosbag2 bag into the ROS graph with its timing and /clock.

A stand-in for ``ros2 bag play`` where ros2cli is not installed (the PyPI wheels). The bag is
read with ``rosbags`` (sqlite3 or MCAP, format 8 or 9) and each message's CDR bytes are
published as they are (rclpy raw publishing), at the recorded log times divided by
``--rate``. Each topic is published with the QoS profile the bag recorded for it (so a
transient-local flight plan stays transient local), or reliable/volatile depth 10 when the
bag has none. The bag's own /clock messages drive ``use_sim_time`` nodes; with
``--clock HZ`` the tool publishes /clock itself from the bag time instead (as
``ros2 bag play --clock``), for bags recorded without it.

rosbags is an optional dependency (pip only, no rosdep key): without it the tool says so and
exits with status 2, as it does for a bag it cannot read.

Example::

    drone-risk-replay test/data/two_drones --rate 2 --wait-subscribers 10
"""

import argparse
import importlib
from pathlib import Path
import sys
import time
from typing import Any, Dict, List, Optional, Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rclpy.serialization import serialize_message
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from .arg_types import non_negative
from .arg_types import positive
from ..ros.convert import ns_to_stamp
from ..ros.convert import RESULT_QOS
from ..tracking.stamps import NS_PER_S

#: For topics the bag recorded no QoS for: reliable, volatile, depth 10.
DEFAULT_QOS = RESULT_QOS
#: What the tools say when rosbags, their bag reader, is not installed.
ROSBAGS_MISSING = ('reading a rosbag2 bag needs the Python package rosbags, which is not '
                   'installed: pip install rosbags (it has no rosdep key; where ros2cli is '
                   'installed, `ros2 bag play BAG` plays the bags without it)')


class BagError(Exception):
    """A bag that cannot be read, or a tool that cannot read bags (rosbags missing)."""


def open_bag(path: Path) -> Any:
    """
    Open a rosbag2 bag (its directory, or its .mcap/.db3 file) with rosbags; return the reader.

    Raises BagError naming what is wrong: rosbags not installed, no such bag, or a bag it
    cannot read.
    """
    try:
        from rosbags.rosbag2 import Reader
        from rosbags.rosbag2 import ReaderError
    except ModuleNotFoundError as exc:
        if (exc.name or '').partition('.')[0] != 'rosbags':
            raise
        raise BagError(ROSBAGS_MISSING) from None
    bag = path.parent if path.is_file() else path
    if not bag.exists():
        raise BagError(f'no bag at {path}')
    try:
        reader = Reader(bag)
        reader.open()
    except (ReaderError, OSError) as exc:
        raise BagError(f'cannot read the bag {bag}: {exc}') from None
    return reader


def message_class(msgtype: str) -> Any:
    """'geometry_msgs/msg/PointStamped' -> the rclpy message class."""
    parts = msgtype.split('/')
    if len(parts) == 2:   # ROS 1 style 'pkg/Type'
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3:
        raise ValueError(f'not a message type: {msgtype!r}')
    package, kind, name = parts
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError):
        raise ValueError(f'message type {msgtype} is not installed') from None


def qos_from_bag(profiles: Sequence[Any]) -> QoSProfile:
    """Return the rclpy QoS of the first recorded offered profile, or the default."""
    if not profiles:
        return DEFAULT_QOS
    q = profiles[0]
    reliability = (ReliabilityPolicy.BEST_EFFORT if q.reliability.name == 'BEST_EFFORT'
                   else ReliabilityPolicy.RELIABLE)
    durability = (DurabilityPolicy.TRANSIENT_LOCAL if q.durability.name == 'TRANSIENT_LOCAL'
                  else DurabilityPolicy.VOLATILE)
    history = HistoryPolicy.KEEP_ALL if q.history.name == 'KEEP_ALL' else HistoryPolicy.KEEP_LAST
    depth = max(int(q.depth), 1) if history == HistoryPolicy.KEEP_LAST else 1
    if durability == DurabilityPolicy.VOLATILE:
        depth = max(depth, DEFAULT_QOS.depth)   # a burst must not be cut by the depth
    return QoSProfile(history=history, depth=depth, reliability=reliability,
                      durability=durability)


def select_connections(reader: Any, topics: Optional[Sequence[str]] = None,
                       own_clock: bool = False) -> List[Any]:
    """
    Return the bag's connections to play: all, or those of ``topics``.

    With ``own_clock`` the bag's /clock is left out (the player publishes its own). Raises
    BagError for a topic the bag does not have.
    """
    recorded = sorted({c.topic for c in reader.connections})
    unknown = sorted(set(topics or ()) - set(recorded))
    if unknown:
        raise BagError(f'no topic {", ".join(unknown)} in the bag (it has '
                       f'{", ".join(recorded) or "no topics"})')
    return [c for c in reader.connections
            if (not topics or c.topic in topics) and not (own_clock and c.topic == '/clock')]


class BagPlayer:
    """Publishes a bag's messages on a node, timed against a monotonic clock."""

    def __init__(self, node: Node, reader: Any, rate: float = 1.0,
                 topics: Optional[Sequence[str]] = None, clock_hz: float = 0.0) -> None:
        """Create one publisher per topic of an opened bag (``topics``: only these)."""
        if not rate > 0:
            raise ValueError(f'rate must be > 0 (got {rate})')
        self.node = node
        self.rate = rate
        self.clock_hz = clock_hz
        self._reader = reader
        self.connections = select_connections(reader, topics, clock_hz > 0)
        self.publishers: Dict[str, Any] = {}
        for c in self.connections:
            if c.topic not in self.publishers:
                self.publishers[c.topic] = node.create_publisher(
                    message_class(c.msgtype), c.topic,
                    qos_from_bag(getattr(c.ext, 'offered_qos_profiles', [])))
        self._clock_pub = (node.create_publisher(Clock, '/clock', DEFAULT_QOS)
                           if clock_hz > 0 else None)
        self.published = 0

    @property
    def start_ns(self) -> int:
        """Log time of the bag's first message."""
        return int(self._reader.start_time)

    @property
    def duration_s(self) -> float:
        """Length of the bag in log time (s)."""
        return (self._reader.end_time - self._reader.start_time) / NS_PER_S

    def wait_for_subscribers(self, timeout: float, topics: Optional[Sequence[str]] = None
                             ) -> List[str]:
        """Wait until every topic (but /clock) has a subscriber; return those that have none."""
        names = [t for t in (topics or self.publishers) if t != '/clock' and
                 t in self.publishers]
        deadline = time.monotonic() + timeout
        while True:
            missing = [t for t in names if self.publishers[t].get_subscription_count() == 0]
            if not missing or time.monotonic() >= deadline:
                return missing
            time.sleep(0.02)

    def _sleep_until(self, target: float) -> None:
        while True:
            left = target - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, 0.05))

    def _publish_clock_until(self, bag_ns: int, wall_start: float, next_clock_ns: int) -> int:
        """Publish generated /clock ticks up to ``bag_ns``; return the next tick time."""
        step = int(NS_PER_S / self.clock_hz)
        while next_clock_ns <= bag_ns:
            self._sleep_until(wall_start + (next_clock_ns - self.start_ns) / NS_PER_S / self.rate)
            self._clock_pub.publish(serialize_message(Clock(clock=ns_to_stamp(next_clock_ns))))
            next_clock_ns += step
        return next_clock_ns

    def play(self) -> int:
        """Publish everything with the recorded timing; return the number of messages."""
        wall_start = time.monotonic()
        next_clock = self.start_ns
        for connection, timestamp, data in self._reader.messages(connections=self.connections):
            if self._clock_pub is not None:
                next_clock = self._publish_clock_until(timestamp, wall_start, next_clock)
            self._sleep_until(wall_start + (timestamp - self.start_ns) / NS_PER_S / self.rate)
            self.publishers[connection.topic].publish(bytes(data))
            self.published += 1
        if self._clock_pub is not None:
            self._publish_clock_until(int(self._reader.end_time), wall_start, next_clock)
        return self.published

    def wait_for_acks(self, timeout: float) -> None:
        """Give reliable subscribers up to ``timeout`` s to acknowledge everything."""
        for pub in self.publishers.values():
            pub.wait_for_all_acked(Duration(nanoseconds=int(timeout * NS_PER_S)))

    def close(self) -> None:
        """Close the bag."""
        self._reader.close()


def build_parser() -> argparse.ArgumentParser:
    """Build the command line parser."""
    parser = argparse.ArgumentParser(
        prog='drone-risk-replay',
        description='Publish a rosbag2 bag (MCAP or sqlite3) with its timing and /clock.')
    parser.add_argument('bag', type=Path, help='bag directory (or its .mcap/.db3 file)')
    parser.add_argument('--rate', type=positive, default=1.0,
                        help='playback speed factor (default 1)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC', help='only these topics')
    parser.add_argument('--clock', type=non_negative, default=0.0, metavar='HZ',
                        help="publish /clock at HZ from the bag time instead of the bag's own")
    parser.add_argument('--delay', type=non_negative, default=0.0, metavar='S',
                        help='wait S seconds before playing (e.g. for discovery)')
    parser.add_argument('--wait-subscribers', type=non_negative, default=0.0, metavar='S',
                        help='wait up to S seconds until every topic but /clock has a '
                             'subscriber')
    parser.add_argument('--linger', type=non_negative, default=1.0, metavar='S',
                        help='after the last message, wait up to S seconds for reliable '
                             'subscribers to acknowledge (default 1)')
    parser.add_argument('--quiet', action='store_true', help='print nothing')
    return parser


def _play(node: Node, reader: Any, opts: argparse.Namespace) -> int:
    """Play the opened bag as the options say; return the number of messages published."""
    player = BagPlayer(node, reader, opts.rate, opts.topics, opts.clock)
    say = (lambda *_: None) if opts.quiet else (lambda text: print(text, flush=True))
    say(f'replay {opts.bag}: {sum(c.msgcount for c in player.connections)} messages on '
        f'{", ".join(sorted(player.publishers))}, {player.duration_s:.1f} s at rate '
        f'{opts.rate:g}')
    if opts.delay > 0:
        time.sleep(opts.delay)
    if opts.wait_subscribers > 0:
        missing = player.wait_for_subscribers(opts.wait_subscribers)
        if missing:
            say(f'no subscriber on {", ".join(missing)}; playing anyway')
    count = player.play()
    player.wait_for_acks(opts.linger)
    say(f'replay done: {count} messages')
    return count


def main(args: Optional[List[str]] = None) -> int:
    """Replay a bag; exit status 2 for a bag that cannot be read (or no rosbags)."""
    argv = sys.argv if args is None else ['drone-risk-replay', *args]
    opts = build_parser().parse_args(remove_ros_args(argv)[1:])
    try:
        reader = open_bag(opts.bag)
    except BagError as exc:
        print(f'drone-risk-replay: {exc}', file=sys.stderr)
        return 2
    rclpy.init(args=argv)
    node = Node('drone_risk_replay')
    code = 0
    try:
        _play(node, reader, opts)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (BagError, ValueError, OSError) as exc:
        print(f'drone-risk-replay: {exc}', file=sys.stderr)
        code = 2
    finally:
        reader.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
