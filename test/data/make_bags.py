#!/usr/bin/env python3
"""
Write the recorded encounters of test/data as rosbag2 bags (MCAP, format 9) with rosbags.

Each bag holds what a detection stack and the airport would have published:

- ``/clock`` (rosgraph_msgs/Clock) at 50 Hz from 1 s before liftoff to 2 s after the last
  fix, so the bag replays on simulated time;
- the departure, 1 s before liftoff, offered reliable + transient local (a state, like the
  node's own subscription): ``/flight_plan_phases`` (trajectory_msgs/MultiDOFJointTrajectory,
  header.stamp = liftoff, one point per phase start of config/default_scenario.yaml plus the
  end of the plan, made from the core's FlightPlan), or, in the one waypoint bag
  ``fig14c_path``, ``/flight_plan`` (nav_msgs/Path: the same take-off sampled every second,
  pose stamps = liftoff + t);
- the fixes, offered reliable + volatile, depth 10: ``/sightings`` (geometry_msgs/PointStamped),
  ``/sightings_with_covariance`` (geometry_msgs/PoseWithCovarianceStamped carrying the default
  sighting covariance) or, in ``two_drones``, ``/tracks`` (nav_msgs/Odometry, child_frame_id =
  the track id, with the tracker's velocity; one track with a covariance of its own, one
  without).

Liftoff is at ROS time LIFTOFF_S (2026-01-01T00:00:00Z); every stamp is exact in integer
nanoseconds, so a sighting at 22.5 s after liftoff gives t = 22.5 exactly. The single-drone
encounters are the paper's (Zhang et al., Sec. 4, Fig. 12-14); the paper's text gives X_D1 as
(800, 1500, 500) for Fig. 14(c) but (1800, 1500, 500) for Fig. 14(a, b) and Fig. 12; we use
(1800, 1500, 500) throughout.

Run from the repository: ``.venv/bin/python test/data/make_bags.py [--force]``.
"""

import argparse
from dataclasses import dataclass
from pathlib import Path
import shutil
import sys
from typing import Dict, List, Optional, Sequence, Tuple

from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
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

POINTS, POSES, TRACKS = '/sightings', '/sightings_with_covariance', '/tracks'
PHASES, PATH, CLOCK = '/flight_plan_phases', '/flight_plan', '/clock'
#: topic -> message type of every topic a bag may hold
TOPIC_TYPES = {
    POINTS: 'geometry_msgs/msg/PointStamped',
    POSES: 'geometry_msgs/msg/PoseWithCovarianceStamped',
    TRACKS: 'nav_msgs/msg/Odometry',
    PHASES: 'trajectory_msgs/msg/MultiDOFJointTrajectory',
    PATH: 'nav_msgs/msg/Path',
    CLOCK: 'rosgraph_msgs/msg/Clock',
}
#: Topics offered transient local (states); every other topic is volatile.
LATCHED_TOPICS = (PHASES, PATH)

Vector = Tuple[float, float, float]


@dataclass(frozen=True)
class Fix:
    """One recorded fix: ns since liftoff, position, and for /tracks its id and extras."""

    t_ns: int
    position: Vector
    track_id: str = ''
    covariance: Optional[Tuple[Vector, Vector, Vector]] = None
    velocity: Optional[Vector] = None


@dataclass(frozen=True)
class Encounter:
    """A bag: the topic of its fixes, the topic of its flight plan, the fixes in time order."""

    topic: str
    plan: str
    fixes: Tuple[Fix, ...]

    @property
    def end_ns(self) -> int:
        """Return the last fix, ns since liftoff."""
        return max(f.t_ns for f in self.fixes)


def _paper(*fixes: Tuple[float, Vector]) -> Tuple[Fix, ...]:
    return tuple(Fix(int(round(t * NS)), p) for t, p in fixes)


def drone_fixes(track_id: str, start_s: float, period_s: float, end_s: float,
                start: Vector, velocity: Vector,
                covariance: Optional[Tuple[Vector, Vector, Vector]] = None) -> List[Fix]:
    """Return the fixes of a drone flying straight at ``velocity``, one every ``period_s``."""
    fixes = []
    k = 0
    while start_s + k * period_s <= end_s + 1e-9:
        dt = k * period_s
        position = tuple(round(p + v * dt, 6) for p, v in zip(start, velocity))
        fixes.append(Fix(int(round((start_s + dt) * NS)), position, track_id, covariance,
                         velocity))
        k += 1
    return fixes


def _two_drones() -> Tuple[Fix, ...]:
    """
    Two drones for ``make demo``, at 1 Hz and 0.5 Hz, each from its own first fix.

    drone_1, well off the CA's path, stays a small risk (radar-like covariance with an x-y
    correlation); drone_2 shows up at 8.25 s near the climb-out path (the alert goes on) and
    drifts away from it as the CA passes (the alert goes off again).
    """
    radar = ((16.0, 4.0, 0.0), (4.0, 16.0, 0.0), (0.0, 0.0, 4.0))
    fixes = (drone_fixes('drone_1', 0.0, 1.0, 30.0, (3000.0, 1000.0, 150.0),
                         (-10.0, 10.0, 1.0), radar)
             + drone_fixes('drone_2', 8.25, 2.0, 30.0, (1200.0, 2100.0, 300.0),
                           (-5.0, 10.0, -2.0)))
    return tuple(sorted(fixes, key=lambda f: (f.t_ns, f.track_id)))


_FIG14C = ((0.0, (1800.0, 1500.0, 500.0)), (22.5, (2120.0, 2188.0, 105.7)),
           (32.0, (2908.2, 2953.2, 248.3)))

#: name -> encounter
ENCOUNTERS: Dict[str, Encounter] = {
    # The default scenario's single sighting (paper Fig. 12).
    'default_single': Encounter(POINTS, PHASES, _paper((0.0, (1800.0, 1500.0, 500.0)))),
    # Fig. 14(a): one update at 22.5 s, moving away from the CA's path.
    'fig14a_far': Encounter(POSES, PHASES, _paper((0.0, (1800.0, 1500.0, 500.0)),
                                                  (22.5, (2120.0, 2188.0, 105.7)))),
    # Fig. 14(b): one update at 22.5 s, approaching the CA's path.
    'fig14b_approach': Encounter(POINTS, PHASES, _paper((0.0, (1800.0, 1500.0, 500.0)),
                                                        (22.5, (1126.0, 1133.0, 101.6)))),
    # Fig. 14(c): two updates, at 22.5 s and 32 s.
    'fig14c_two_updates': Encounter(POINTS, PHASES, _paper(*_FIG14C)),
    # The same, with the departure as timed waypoints (the bag of a Path plan).
    'fig14c_path': Encounter(POINTS, PATH, _paper(*_FIG14C)),
    # Two tracks at different rates (make demo).
    'two_drones': Encounter(TRACKS, PHASES, _two_drones()),
}


def _qos(durability: QosDurability, depth: int) -> Qos:
    default = QosTime(sec=0, nsec=0)   # 0: the rmw default (no deadline, lifespan, lease)
    return Qos(history=QosHistory.KEEP_LAST, depth=depth, reliability=QosReliability.RELIABLE,
               durability=durability, deadline=default, lifespan=default,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=default,
               avoid_ros_namespace_conventions=False)


def topic_qos(topic: str) -> Qos:
    """Return the QoS recorded as offered on ``topic``: plans latched, the rest volatile."""
    if topic in LATCHED_TOPICS:
        return _qos(QosDurability.TRANSIENT_LOCAL, 1)
    return _qos(QosDurability.VOLATILE, 10)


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


def plan_message(topic: str) -> object:
    """Build the default take-off as the message of ``topic`` (phases or Path)."""
    if topic == PHASES:
        plan = load_scenario({}).aircraft.flight_plan
        return ros_convert.phases_msg(FRAME_ID, LIFTOFF_NS, plan)
    stamps, positions, velocities = flight_plan_path()
    return ros_convert.path_msg(FRAME_ID, stamps, positions, velocities)


def fix_message(topic: str, fix: Fix, default_cov: np.ndarray) -> object:
    """Build the fix as the message of ``topic``."""
    stamp = LIFTOFF_NS + fix.t_ns
    if topic == POINTS:
        return ros_convert.point_stamped_msg(FRAME_ID, stamp, fix.position)
    if topic == POSES:
        return ros_convert.pose_with_covariance_msg(FRAME_ID, stamp, fix.position, default_cov)
    covariance = np.array(fix.covariance) if fix.covariance is not None else None
    return ros_convert.odometry_msg(FRAME_ID, stamp, fix.track_id, fix.position, covariance,
                                    fix.velocity)


def cdr(typestore: object, msg: object, msgtype: str) -> bytes:
    """
    Serialise the message to CDR with zeroed padding (rclpy leaves it uninitialised).

    Built with the ROS messages of ros_convert, normalised through the rosbags type store so
    that the bags are byte-for-byte reproducible.
    """
    raw = serialize_message(msg)
    return bytes(typestore.serialize_cdr(typestore.deserialize_cdr(raw, msgtype), msgtype))


def bag_messages(encounter: Encounter) -> List[Tuple[int, str, object]]:
    """Return every message of the bag as (log time ns, topic, message), in time order."""
    default_cov = load_scenario({}).drone.sighting_covariance
    start_ns = LIFTOFF_NS - NS
    end_ns = LIFTOFF_NS + encounter.end_ns + 2 * NS
    timed = [(now, 0, CLOCK, Clock(clock=ros_convert.ns_to_stamp(now)))
             for now in range(start_ns, end_ns + 1, NS // CLOCK_HZ)]
    timed.append((start_ns, 1, encounter.plan, plan_message(encounter.plan)))
    timed += [(LIFTOFF_NS + f.t_ns, 2, encounter.topic,
               fix_message(encounter.topic, f, default_cov)) for f in encounter.fixes]
    timed.sort(key=lambda m: (m[0], m[1]))   # stable: fixes of one time keep their order
    return [(t, topic, msg) for t, _, topic, msg in timed]


def write_bag(path: Path, encounter: Encounter) -> int:
    """Write one encounter; return the number of messages."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    messages = bag_messages(encounter)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {
            topic: writer.add_connection(topic, TOPIC_TYPES[topic], typestore=typestore,
                                         offered_qos_profiles=[topic_qos(topic)])
            for topic in (CLOCK, encounter.plan, encounter.topic)}
        for stamp, topic, msg in messages:
            writer.write(connections[topic], stamp, cdr(typestore, msg, TOPIC_TYPES[topic]))
    return len(messages)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write all bags (refusing to overwrite unless --force)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--out', type=Path, default=DATA, help='directory for the bags')
    parser.add_argument('--force', action='store_true', help='replace existing bags')
    args = parser.parse_args(argv)
    existing = [args.out / name for name in ENCOUNTERS if (args.out / name).exists()]
    if existing and not args.force:
        print(f'{", ".join(map(str, existing))}: exist(s) (use --force to replace them)',
              file=sys.stderr)
        return 1
    for name, encounter in ENCOUNTERS.items():
        path = args.out / name
        if path.exists():
            shutil.rmtree(path)
        print(f'{path}: {write_bag(path, encounter)} messages')
    return 0


if __name__ == '__main__':
    sys.exit(main())
