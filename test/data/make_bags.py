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

``tower_two_aircraft`` is a tower's picture (issue 21): two aircraft on
``/flight_plan_phases`` (joint_names[0] = the aircraft id, offered transient local with a
depth of 2, one message per aircraft), the arrival ARR1 on final from the bag's first fix and
the departure DEP1 held at the gate, lifting off 40 s later; three drones, two on ``/tracks``
and one from a Remote ID receiver as sensor_msgs/NavSatFix on ``/tracks_wgs84`` (the track id
in header.frame_id, WGS84 through the frame's ``origin``: TOWER_ORIGIN). Beside the bag it
gets ``drone_risk_node.yaml`` (the node parameters it needs: the origin) and ``scenarios/``:
per aircraft and drone, the scenario files of the drone's first and last fix against that
plan (t since the aircraft's start), for ``drone-risk assess``: what the node assesses for
the pair at those fixes.

Liftoff is at ROS time LIFTOFF_S (2026-01-01T00:00:00Z); every stamp is exact in integer
nanoseconds, so a sighting at 22.5 s after liftoff gives t = 22.5 exactly. The single-drone
encounters are the paper's (Zhang et al., Sec. 4, Fig. 12-14); the paper's text gives X_D1 as
(800, 1500, 500) for Fig. 14(c) but (1800, 1500, 500) for Fig. 14(a, b) and Fig. 12; we use
(1800, 1500, 500) throughout.

Run from the repository: ``.venv/bin/python test/data/make_bags.py [--force]``.
"""

import argparse
from dataclasses import dataclass
import math
from pathlib import Path
import shutil
import sys
from typing import Dict, List, Optional, Sequence, Tuple

from drone_risk_ros import load_scenario
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tracking.geodetic import LocalFrame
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
import yaml


DATA = Path(__file__).resolve().parent
NS = 1_000_000_000
LIFTOFF_S = 1_767_225_600          # 2026-01-01T00:00:00Z
LIFTOFF_NS = LIFTOFF_S * NS
CLOCK_HZ = 50
FRAME_ID = 'map'
PLAN_STEP_S = 1.0

POINTS, POSES, TRACKS = '/sightings', '/sightings_with_covariance', '/tracks'
WGS84_TRACKS = '/tracks_wgs84'
PHASES, PATH, CLOCK = '/flight_plan_phases', '/flight_plan', '/clock'
#: topic -> message type of every topic a bag may hold
TOPIC_TYPES = {
    POINTS: 'geometry_msgs/msg/PointStamped',
    POSES: 'geometry_msgs/msg/PoseWithCovarianceStamped',
    TRACKS: 'nav_msgs/msg/Odometry',
    WGS84_TRACKS: 'sensor_msgs/msg/NavSatFix',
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


# --- tower_two_aircraft ---------------------------------------------------------------------

TOWER = 'tower_two_aircraft'
#: The frame's origin (lat, lon in deg, altitude above the ellipsoid in m): Heathrow, as in
#: docs/node.md; x east, y north, z up.
TOWER_ORIGIN = (51.47, -0.4543, 25.0)
#: The tracks that come as NavSatFix on /tracks_wgs84 (a Remote ID receiver).
TOWER_WGS84 = ('rid_7',)
_COS3, _SIN3 = math.cos(math.radians(3.0)), math.sin(math.radians(3.0))
_RUNWAY = (1.0 / math.sqrt(2.0), 1.0 / math.sqrt(2.0))     # both runways point north-east
_ARR_THRESHOLD = (-1000.0, 1000.0, 0.0)                    # the parallel runway, 1.41 km NW
_ARR_FINAL = 80.0 * 100.0 - 0.5 * 0.08 * 100.0 ** 2        # m flown down the glide path


@dataclass(frozen=True)
class Aircraft:
    """An aircraft of the tower bag: its id, its start (ns after LIFTOFF_NS) and its plan."""

    aircraft_id: str
    start_ns: int
    plan: Dict[str, object]          # the scenario's aircraft section: start and phases

    def flight_plan(self) -> object:
        """Return the core FlightPlan of the plan."""
        return load_scenario({'aircraft': self.plan}).aircraft.flight_plan


TOWER_AIRCRAFT = (
    # On final to the parallel runway from the bag's first fix: 3 degrees down, slowing from
    # 80 m/s, touching down at the threshold after 100 s, then braking on the runway.
    Aircraft('ARR1', 0, {
        'start': [round(_ARR_THRESHOLD[0] - _ARR_FINAL * _COS3 * _RUNWAY[0], 6),
                  round(_ARR_THRESHOLD[1] - _ARR_FINAL * _COS3 * _RUNWAY[1], 6),
                  round(_ARR_FINAL * _SIN3, 6)],
        'phases': [
            {'duration': 100.0, 'speed': 80.0, 'acceleration': -0.08, 'heading': 45.0,
             'climb': -3.0},
            {'duration': 25.0, 'speed': 72.0, 'acceleration': -2.4, 'heading': 45.0,
             'climb': 0.0}]}),
    # Held at the gate: its take-off roll starts at rest 40 s after the first fix (a
    # departure: FlightPlan.kind), then the paper's climb-out (Table 2).
    Aircraft('DEP1', 40 * NS, {
        'start': [0.0, 0.0, 0.0],
        'phases': [
            {'duration': 30.0, 'speed': 0.0, 'acceleration': 61.03 / 30.0, 'heading': 45.0,
             'climb': 0.0},
            {'duration': 3.3, 'speed': 61.03, 'acceleration': 1.471, 'heading': 45.0,
             'climb': 10.0},
            {'duration': 19.0, 'speed': 65.98, 'acceleration': 0.0, 'heading': 45.0,
             'climb': 10.0},
            {'duration': 10.0, 'speed': 65.98, 'acceleration': 2.942, 'heading': 45.0,
             'climb': 0.0},
            {'duration': 37.6, 'speed': 95.98, 'acceleration': 0.0, 'heading': 45.0,
             'climb': 7.0}]}),
)


def _runway_point(along: float, right: float, z: float) -> Vector:
    """Return the point ``along`` m up DEP1's runway axis and ``right`` m to its right."""
    ux, uy = _RUNWAY
    return (along * ux + right * uy, along * uy - right * ux, z)


def tower_drones() -> Tuple[Fix, ...]:
    """
    Return the fixes of the tower bag's three drones, in time order.

    rid_7 (Remote ID, 1 Hz) hovers 1.5 km right of DEP1's climb-out and flies off to the
    right at 18 m/s: DEP1 may not go while it is near (its risk about 0.8, no hold within
    max_delay clears it), and can once it is gone (after about 17 s). drone_c (radar, 1 Hz)
    drifts 2.5 km right of the climb-out, farther up: a risk to DEP1 that fades as its
    liftoff comes nearer. drone_a (0.5 Hz, no covariance: the default applies) shows up
    at 10 s beside ARR1's final approach: ARR1's alert goes on, and off as it flies away.
    """
    radar = ((16.0, 4.0, 0.0), (4.0, 16.0, 0.0), (0.0, 0.0, 4.0))
    rid = ((9.0, 0.0, 0.0), (0.0, 9.0, 0.0), (0.0, 0.0, 16.0))
    ux, uy = _RUNWAY
    right = (18.0 * uy, -18.0 * ux, 0.0)
    a_start = (_ARR_THRESHOLD[0] - 3000.0 * ux - 900.0 * uy,
               _ARR_THRESHOLD[1] - 3000.0 * uy + 900.0 * ux, 120.0)
    away = (-12.0 * ux - 10.0 * uy, -12.0 * uy + 10.0 * ux, 0.0)
    fixes = (drone_fixes('rid_7', 1.0, 1.0, 40.0, _runway_point(1000.0, 1500.0, 150.0),
                         right, rid)
             + drone_fixes('drone_c', 0.0, 1.0, 50.0, _runway_point(4000.0, 2500.0, 300.0),
                           (-2.0, 3.0, 0.0), radar)
             + drone_fixes('drone_a', 10.0, 2.0, 42.0, a_start, away))
    return tuple(sorted(fixes, key=lambda f: (f.t_ns, f.track_id)))


def _qos(durability: QosDurability, depth: int) -> Qos:
    default = QosTime(sec=0, nsec=0)   # 0: the rmw default (no deadline, lifespan, lease)
    return Qos(history=QosHistory.KEEP_LAST, depth=depth, reliability=QosReliability.RELIABLE,
               durability=durability, deadline=default, lifespan=default,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=default,
               avoid_ros_namespace_conventions=False)


def topic_qos(topic: str, plans: int = 1) -> Qos:
    """
    Return the QoS recorded as offered on ``topic``: plans latched, the rest volatile.

    A latched plan topic keeps one message per aircraft (``plans``), so that a node started
    late gets every aircraft's plan (docs/node.md).
    """
    if topic in LATCHED_TOPICS:
        return _qos(QosDurability.TRANSIENT_LOCAL, plans)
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


def write_messages(path: Path, topics: Sequence[str], messages: List[Tuple[int, str, object]],
                   plans: int = 1) -> int:
    """Write the messages on ``topics`` (in this order) as a bag; return their number."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {
            topic: writer.add_connection(topic, TOPIC_TYPES[topic], typestore=typestore,
                                         offered_qos_profiles=[topic_qos(topic, plans)])
            for topic in topics}
        for stamp, topic, msg in messages:
            writer.write(connections[topic], stamp, cdr(typestore, msg, TOPIC_TYPES[topic]))
    return len(messages)


def write_bag(path: Path, encounter: Encounter) -> int:
    """Write one encounter; return the number of messages."""
    return write_messages(path, (CLOCK, encounter.plan, encounter.topic),
                          bag_messages(encounter))


def tower_plan_message(aircraft: Aircraft) -> object:
    """Build an aircraft's plan of phases, its id in joint_names[0]."""
    return ros_convert.phases_msg(FRAME_ID, LIFTOFF_NS + aircraft.start_ns,
                                  aircraft.flight_plan(), aircraft.aircraft_id)


def tower_fix_message(fix: Fix, frame: LocalFrame) -> Tuple[str, object]:
    """Return (topic, message) of a fix of the tower bag: NavSatFix for TOWER_WGS84."""
    if fix.track_id not in TOWER_WGS84:
        return TRACKS, fix_message(TRACKS, fix, np.empty(0))
    return WGS84_TRACKS, ros_convert.navsatfix_msg(
        fix.track_id, LIFTOFF_NS + fix.t_ns, frame.to_wgs84(fix.position),
        np.array(fix.covariance) if fix.covariance is not None else None)


def tower_messages() -> List[Tuple[int, str, object]]:
    """Return every message of the tower bag: /clock, the plans 1 s before, the fixes."""
    frame = LocalFrame(*TOWER_ORIGIN)
    fixes = tower_drones()
    start_ns = LIFTOFF_NS - NS
    end_ns = LIFTOFF_NS + max(f.t_ns for f in fixes) + 2 * NS
    timed = [(now, 0, CLOCK, Clock(clock=ros_convert.ns_to_stamp(now)))
             for now in range(start_ns, end_ns + 1, NS // CLOCK_HZ)]
    timed += [(start_ns, 1, PHASES, tower_plan_message(a)) for a in TOWER_AIRCRAFT]
    timed += [(LIFTOFF_NS + f.t_ns, 2, *tower_fix_message(f, frame)) for f in fixes]
    timed.sort(key=lambda m: (m[0], m[1]))
    return [(t, topic, msg) for t, _, topic, msg in timed]


def tower_scenario(aircraft: Aircraft, fix: Fix) -> Dict[str, object]:
    """
    Return the scenario of one fix against one aircraft: what the node assesses for the pair.

    The sighting is at t = the fix's stamp less the aircraft's start, with its covariance
    (none: the default sighting covariance, as the node takes it).
    """
    sighting = ros_convert.sighting_dict((fix.t_ns - aircraft.start_ns) / NS, fix.position,
                                         fix.covariance)
    return {'aircraft': aircraft.plan, 'drone': {'sightings': [sighting]}}


def tower_scenarios() -> Dict[str, Dict[str, object]]:
    """Per aircraft and drone, the scenarios of its first and its last fix (name -> scenario)."""
    fixes = tower_drones()
    scenarios = {}
    for aircraft in TOWER_AIRCRAFT:
        for track in sorted({f.track_id for f in fixes}):
            own = [f for f in fixes if f.track_id == track]
            for which, fix in (('first', own[0]), ('last', own[-1])):
                scenarios[f'{aircraft.aircraft_id}_{track}_{which}'] = tower_scenario(
                    aircraft, fix)
    return scenarios


def write_tower(path: Path) -> int:
    """Write the tower bag, its node parameters and its scenarios; return its messages."""
    count = write_messages(path, (CLOCK, PHASES, TRACKS, WGS84_TRACKS), tower_messages(),
                           plans=len(TOWER_AIRCRAFT))
    params = {'/**/drone_risk': {'ros__parameters': {'origin': list(TOWER_ORIGIN)}}}
    (path / 'drone_risk_node.yaml').write_text(
        '# The node parameters of this bag (made by test/data/make_bags.py); make demo lays\n'
        '# them over config/drone_risk_node.yaml.\n'
        + yaml.safe_dump(params, default_flow_style=None),
        encoding='utf-8')
    (path / 'scenarios').mkdir()
    for name, scenario in tower_scenarios().items():
        (path / 'scenarios' / f'{name}.yaml').write_text(
            f'# {name}: made by test/data/make_bags.py (drone-risk assess this file)\n'
            + yaml.safe_dump(scenario, default_flow_style=None, sort_keys=False),
            encoding='utf-8')
    return count


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write all bags (refusing to overwrite unless --force)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--out', type=Path, default=DATA, help='directory for the bags')
    parser.add_argument('--force', action='store_true', help='replace existing bags')
    args = parser.parse_args(argv)
    names = [*ENCOUNTERS, TOWER]
    existing = [args.out / name for name in names if (args.out / name).exists()]
    if existing and not args.force:
        print(f'{", ".join(map(str, existing))}: exist(s) (use --force to replace them)',
              file=sys.stderr)
        return 1
    for name, encounter in ENCOUNTERS.items():
        path = args.out / name
        if path.exists():
            shutil.rmtree(path)
        print(f'{path}: {write_bag(path, encounter)} messages')
    path = args.out / TOWER
    if path.exists():
        shutil.rmtree(path)
    print(f'{path}: {write_tower(path)} messages')
    return 0


if __name__ == '__main__':
    sys.exit(main())
