#!/usr/bin/env python3
"""
Write the recorded encounters of test/data as rosbag2 bags (MCAP, format 9) with rosbags.

Each bag holds what a detection stack and the airport would have published:

- ``/clock`` (rosgraph_msgs/Clock) at 50 Hz from 1 s before liftoff to 2 s after the last
  sighting, so the bag replays on simulated time;
- ``/flight_plan`` (nav_msgs/Path, offered reliable + transient local), 1 s before liftoff:
  the default scenario's take-off (config/default_scenario.yaml, via the core's FlightPlan)
  sampled every second from liftoff to its end, pose stamps = liftoff + t;
- the sightings: ``/sightings`` (geometry_msgs/PointStamped) or, in fig14a_far,
  ``/sightings_with_covariance`` (geometry_msgs/PoseWithCovarianceStamped carrying the
  default sighting covariance).

Liftoff is at ROS time LIFTOFF_S (2026-01-01T00:00:00Z); every stamp is exact in integer
nanoseconds, so a sighting at 22.5 s after liftoff gives t = 22.5 exactly. The encounters
are the paper's (Zhang et al., Sec. 4, Fig. 12-14); the paper's text gives X_D1 as
(800, 1500, 500) for Fig. 14(c) but (1800, 1500, 500) for Fig. 14(a, b) and Fig. 12; we use
(1800, 1500, 500) throughout.

Run from the repository: ``.venv/bin/python test/data/make_bags.py [--force]``.
"""

import argparse
from pathlib import Path
import shutil
import sys
from typing import Dict, List, Optional, Sequence, Tuple

from drone_risk_ros import ros_convert
from drone_risk_ros.core import load_scenario
import numpy as np
from rclpy.serialization import serialize_message
from rosbags.interfaces import Qos
from rosbags.interfaces import QosDurability
from rosbags.interfaces import QosHistory
from rosbags.interfaces import QosLiveliness
from rosbags.interfaces import QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer
from rosbags.typesys import get_typestore
from rosbags.typesys import Stores
from rosgraph_msgs.msg import Clock


DATA = Path(__file__).resolve().parent
NS = 1_000_000_000
LIFTOFF_S = 1_767_225_600          # 2026-01-01T00:00:00Z
LIFTOFF_NS = LIFTOFF_S * NS
CLOCK_HZ = 50
FRAME_ID = 'map'
PLAN_STEP_S = 1.0

POINT, POSE = 'geometry_msgs/msg/PointStamped', 'geometry_msgs/msg/PoseWithCovarianceStamped'

#: name -> (sighting type, [(t since liftoff in ns, position)])
ENCOUNTERS: Dict[str, Tuple[str, List[Tuple[int, Tuple[float, float, float]]]]] = {
    # The default scenario's single sighting (DESIGN 4, paper Fig. 12).
    'default_single': (POINT, [(0, (1800.0, 1500.0, 500.0))]),
    # Fig. 14(a): one update at 22.5 s, moving away from the CA's path.
    'fig14a_far': (POSE, [(0, (1800.0, 1500.0, 500.0)),
                          (22_500_000_000, (2120.0, 2188.0, 105.7))]),
    # Fig. 14(b): one update at 22.5 s, approaching the CA's path.
    'fig14b_approach': (POINT, [(0, (1800.0, 1500.0, 500.0)),
                                (22_500_000_000, (1126.0, 1133.0, 101.6))]),
    # Fig. 14(c): two updates, at 22.5 s and 32 s.
    'fig14c_two_updates': (POINT, [(0, (1800.0, 1500.0, 500.0)),
                                   (22_500_000_000, (2120.0, 2188.0, 105.7)),
                                   (32_000_000_000, (2908.2, 2953.2, 248.3))]),
}

TOPICS = {POINT: '/sightings', POSE: '/sightings_with_covariance'}


def _qos(durability: QosDurability) -> Qos:
    default = QosTime(sec=0, nsec=0)   # 0: the rmw default (no deadline, lifespan, lease)
    return Qos(history=QosHistory.KEEP_LAST, depth=1, reliability=QosReliability.RELIABLE,
               durability=durability, deadline=default, lifespan=default,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=default,
               avoid_ros_namespace_conventions=False)


def flight_plan_path() -> Tuple[List[int], np.ndarray, np.ndarray]:
    """Sample the default take-off every PLAN_STEP_S: (stamps_ns, positions, velocities)."""
    plan = load_scenario({}).aircraft.flight_plan
    steps = int(np.floor(plan.end_time / PLAN_STEP_S))
    offsets_ns = [k * int(PLAN_STEP_S * NS) for k in range(steps + 1)]
    end_ns = int(round(plan.end_time * NS))
    if end_ns > offsets_ns[-1]:
        offsets_ns.append(end_ns)
    t = np.array([o / NS for o in offsets_ns])
    return [LIFTOFF_NS + o for o in offsets_ns], plan.position(t), plan.velocity(t)


def sighting_message(msgtype: str, stamp_ns: int, position: Sequence[float],
                     covariance: Optional[np.ndarray]) -> object:
    """Build the sighting as the ROS message of ``msgtype``."""
    if msgtype == POINT:
        return ros_convert.point_stamped_msg(FRAME_ID, stamp_ns, position)
    return ros_convert.pose_with_covariance_msg(FRAME_ID, stamp_ns, position, covariance)


def cdr(typestore: object, msg: object, msgtype: str) -> bytes:
    """
    Serialise the message to CDR with zeroed padding (rclpy leaves it uninitialised).

    Built with the ROS messages of ros_convert, normalised through the rosbags type store so
    that the bags are byte-for-byte reproducible.
    """
    raw = serialize_message(msg)
    return bytes(typestore.serialize_cdr(typestore.deserialize_cdr(raw, msgtype), msgtype))


def write_bag(path: Path, msgtype: str, sightings: Sequence[Tuple[int, Sequence[float]]]
              ) -> int:
    """Write one encounter; return the number of messages."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    default_cov = load_scenario({}).drone.sighting_covariance
    stamps, positions, velocities = flight_plan_path()
    start_ns = LIFTOFF_NS - NS
    end_ns = LIFTOFF_NS + sightings[-1][0] + 2 * NS
    messages: List[Tuple[int, int, str, bytes]] = []   # (time, order, topic, cdr)
    plan = ros_convert.path_msg(FRAME_ID, stamps, positions, velocities)
    messages.append((start_ns, 1, '/flight_plan', cdr(typestore, plan, 'nav_msgs/msg/Path')))
    step = NS // CLOCK_HZ
    for now in range(start_ns, end_ns + 1, step):
        clock = Clock()
        clock.clock = ros_convert.ns_to_stamp(now)
        messages.append((now, 0, '/clock', cdr(typestore, clock, 'rosgraph_msgs/msg/Clock')))
    for offset, position in sightings:
        stamp = LIFTOFF_NS + offset
        msg = sighting_message(msgtype, stamp, position, default_cov)
        messages.append((stamp, 2, TOPICS[msgtype], cdr(typestore, msg, msgtype)))
    messages.sort(key=lambda m: (m[0], m[1]))
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        volatile, latched = _qos(QosDurability.VOLATILE), _qos(QosDurability.TRANSIENT_LOCAL)
        connections = {
            '/clock': writer.add_connection('/clock', 'rosgraph_msgs/msg/Clock',
                                            typestore=typestore,
                                            offered_qos_profiles=[volatile]),
            '/flight_plan': writer.add_connection('/flight_plan', 'nav_msgs/msg/Path',
                                                  typestore=typestore,
                                                  offered_qos_profiles=[latched]),
            TOPICS[msgtype]: writer.add_connection(TOPICS[msgtype], msgtype,
                                                   typestore=typestore,
                                                   offered_qos_profiles=[volatile]),
        }
        for stamp, _, topic, data in messages:
            writer.write(connections[topic], stamp, data)
    return len(messages)


def main(argv: Optional[List[str]] = None) -> int:
    """Write all bags (refusing to overwrite unless --force)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', type=Path, default=DATA, help='directory for the bags')
    parser.add_argument('--force', action='store_true', help='replace existing bags')
    args = parser.parse_args(argv)
    for name, (msgtype, sightings) in ENCOUNTERS.items():
        path = args.out / name
        if path.exists():
            if not args.force:
                print(f'{path} exists (use --force to replace it)', file=sys.stderr)
                return 1
            shutil.rmtree(path)
        count = write_bag(path, msgtype, sightings)
        print(f'{path}: {count} messages')
    return 0


if __name__ == '__main__':
    sys.exit(main())
