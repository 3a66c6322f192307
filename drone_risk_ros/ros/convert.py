"""
Messages <-> core types: pure functions, no node state.

Stamps are handled as integer nanoseconds of ROS time, so a time since liftoff is computed
exactly as ``(stamp_ns - liftoff_ns) / 1e9`` (the same float as the scenario file's ``t``).
Only common_interfaces messages are used; docs/node.md describes every encoding. The QoS
profiles of the node's topics are here too, for the tools that talk to it.
"""

import array
import math
import struct
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from builtin_interfaces.msg import Duration as DurationMsg
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import Point
from geometry_msgs.msg import PointStamped
from geometry_msgs.msg import PoseStamped
from geometry_msgs.msg import PoseWithCovarianceStamped
from geometry_msgs.msg import Quaternion
from geometry_msgs.msg import Transform
from geometry_msgs.msg import Twist
from geometry_msgs.msg import Vector3
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path
import numpy as np
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import NavSatFix
from sensor_msgs.msg import NavSatStatus
from std_msgs.msg import ColorRGBA
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import JointTrajectoryPoint
from trajectory_msgs.msg import MultiDOFJointTrajectory
from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint
from visualization_msgs.msg import Marker
from visualization_msgs.msg import MarkerArray

from ..tracking import diagnostics
from ..tracking.fleet import DEFAULT_AIRCRAFT
from ..tracking.geodetic import GeodeticFix
from ..tracking.geodetic import Wgs84
from ..tracking.stamps import NS_PER_S
from ..tracking.stamps import seconds_since
from ..tracking.stamps import seconds_to_ns

#: Fixes (tracks, sightings): best effort, volatile, keep last 100. A best-effort subscription
#: matches reliable and best-effort publishers alike, and an old fix is worth nothing once a
#: newer one exists, so retransmitting it would only delay the newest one. The depth only
#: buffers the cheap checks (a burst while the executor thread waits for the GIL), never
#: computations.
SIGHTING_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                          reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
#: The flight plans and the alert are states: reliable and transient local, so a node or
#: monitor that starts late still gets the current one.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Results (series, track risk and status, peak, diagnostics, markers): reliable, volatile.
RESULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)


# --- time ---------------------------------------------------------------------------------

def stamp_to_ns(stamp: TimeMsg) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> TimeMsg:
    """Integer nanoseconds (>= 0) -> builtin_interfaces/Time."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return TimeMsg(sec=sec, nanosec=nanosec)


# --- inputs -------------------------------------------------------------------------------

def duration_to_ns(duration: DurationMsg) -> int:
    """builtin_interfaces/Duration -> integer nanoseconds (negative durations too)."""
    return int(duration.sec) * NS_PER_S + int(duration.nanosec)


def ns_to_duration(ns: int) -> DurationMsg:
    """Integer nanoseconds -> builtin_interfaces/Duration (nanosec always in [0, 1e9))."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return DurationMsg(sec=sec, nanosec=nanosec)


def _position_covariance(covariance: Sequence[float]) -> Optional[np.ndarray]:
    """
    Return the 3x3 position block of a row-major 6x6 pose covariance.

    A negative first element marks it as unknown (the convention of sensor_msgs): then None
    is returned and the scenario's default sighting covariance applies.
    """
    cov6 = np.asarray(covariance, dtype=float).reshape(6, 6)
    return None if cov6[0, 0] < 0 else cov6[:3, :3].copy()


def _xyz(v: Any) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


def point_stamped_fields(msg: PointStamped) -> Tuple[str, int, np.ndarray, None]:
    """Split a PointStamped sighting into (frame_id, stamp_ns, position, None)."""
    return (msg.header.frame_id, stamp_to_ns(msg.header.stamp), _xyz(msg.point), None)


def pose_with_covariance_fields(msg: PoseWithCovarianceStamped
                                ) -> Tuple[str, int, np.ndarray, Optional[np.ndarray]]:
    """
    Split a PoseWithCovarianceStamped into (frame_id, stamp_ns, position, covariance).

    The covariance is the position block of ``pose.covariance`` (orientation ignored), or
    None when ``covariance[0] < 0``.
    """
    return (msg.header.frame_id, stamp_to_ns(msg.header.stamp), _xyz(msg.pose.pose.position),
            _position_covariance(msg.pose.covariance))


def odometry_fields(msg: Odometry
                    ) -> Tuple[str, int, str, np.ndarray, Optional[np.ndarray]]:
    """
    Split a track fix into (frame_id, stamp_ns, track id, position, covariance).

    The track id is ``child_frame_id``; the covariance as for PoseWithCovarianceStamped.
    The twist (the tracker's velocity estimate) is not used: the worst-case planning
    assumes any course the drone can fly.
    """
    return (msg.header.frame_id, stamp_to_ns(msg.header.stamp), msg.child_frame_id,
            _xyz(msg.pose.pose.position), _position_covariance(msg.pose.covariance))


#: NavSatStatus values of a usable fix. STATUS_UNKNOWN (not set by the sender) counts as one:
#: a detection stack that is not a GNSS receiver (radar, Remote ID) need not set it.
_FIX_STATUSES = {NavSatStatus.STATUS_UNKNOWN, NavSatStatus.STATUS_FIX,
                 NavSatStatus.STATUS_SBAS_FIX, NavSatStatus.STATUS_GBAS_FIX}


def _navsat_covariance(msg: NavSatFix) -> Tuple[Optional[np.ndarray], str]:
    """
    Return (covariance or None, why unusable) of a NavSatFix by its covariance type.

    UNKNOWN: None (the scenario's ``drone.sighting_covariance`` applies); APPROXIMATED and
    KNOWN: the 3x3 ENU ``position_covariance`` as given; DIAGONAL_KNOWN: its diagonal only
    (the sender vouches for nothing else).
    """
    kind = int(msg.position_covariance_type)
    cov = np.asarray(msg.position_covariance, dtype=float).reshape(3, 3)
    if kind == NavSatFix.COVARIANCE_TYPE_UNKNOWN:
        return None, ''
    if kind == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN:
        return np.diag(np.diag(cov)), ''
    if kind in (NavSatFix.COVARIANCE_TYPE_APPROXIMATED, NavSatFix.COVARIANCE_TYPE_KNOWN):
        return cov.copy(), ''
    return None, f'position_covariance_type {kind} is none of 0 to 3'


def navsatfix_fields(msg: NavSatFix) -> GeodeticFix:
    """
    Split a WGS84 track fix: the track id is ``header.frame_id`` (NavSatFix has no other).

    ``status.status`` NO_FIX (or a value that is no NavSatStatus) says there is no fix.
    """
    status = int(msg.status.status)
    no_fix = ('' if status in _FIX_STATUSES else
              'status STATUS_NO_FIX' if status == NavSatStatus.STATUS_NO_FIX else
              f'status {status} is no NavSatStatus value')
    covariance, bad = _navsat_covariance(msg)
    return GeodeticFix(msg.header.frame_id, stamp_to_ns(msg.header.stamp), float(msg.latitude),
                       float(msg.longitude), float(msg.altitude), covariance, no_fix, bad)


def navsatfix_msg(track_id: str, stamp_ns: int, wgs84: Wgs84,
                  covariance: Optional[np.ndarray] = None,
                  covariance_type: Optional[int] = None,
                  status: int = NavSatStatus.STATUS_FIX) -> NavSatFix:
    """Build a WGS84 track fix; a covariance is KNOWN unless ``covariance_type`` says."""
    msg = NavSatFix()
    msg.header.frame_id = track_id
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.status.status = status
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = (float(v) for v in wgs84)
    if covariance is not None:
        msg.position_covariance = array.array(
            'd', np.asarray(covariance, dtype=float).reshape(-1).tobytes())
    msg.position_covariance_type = (covariance_type if covariance_type is not None
                                    else NavSatFix.COVARIANCE_TYPE_KNOWN
                                    if covariance is not None
                                    else NavSatFix.COVARIANCE_TYPE_UNKNOWN)
    return msg


def path_fields(msg: Path) -> Tuple[str, List[str], List[int], np.ndarray]:
    """Split a flight plan Path into (frame_id, pose frame_ids, stamps_ns, positions)."""
    positions = np.array([_xyz(ps.pose.position) for ps in msg.poses],
                         dtype=float).reshape(-1, 3)
    return (msg.header.frame_id, [ps.header.frame_id for ps in msg.poses],
            [stamp_to_ns(ps.header.stamp) for ps in msg.poses], positions)


def waypoints_from_path(stamps_ns: Sequence[int], positions: np.ndarray
                        ) -> Tuple[int, List[Dict[str, Any]]]:
    """
    Pose stamps and positions -> (liftoff_ns, scenario waypoints ``[{t, position}]``).

    The first pose is liftoff (t = 0); the waypoints are in the scenario file's format
    (``aircraft.waypoints``), so the same plan written to a file gives the same numbers.
    """
    liftoff_ns = int(stamps_ns[0])
    waypoints = [{'t': seconds_since(int(s), liftoff_ns), 'position': [float(v) for v in p]}
                 for s, p in zip(stamps_ns, np.asarray(positions, dtype=float))]
    return liftoff_ns, waypoints


def phases_fields(msg: MultiDOFJointTrajectory
                  ) -> Tuple[str, int, List[int], np.ndarray, np.ndarray, np.ndarray, List[str]]:
    """
    Split a plan of phases into its points.

    Returns (frame_id, liftoff_ns, times_ns since liftoff, positions, velocities,
    accelerations, missing): the translation, linear velocity and linear acceleration of
    each point's first joint; ``missing`` says which points lack one (NaN there).
    """
    n = len(msg.points)
    p, v, a = (np.full((n, 3), np.nan) for _ in range(3))
    missing = []
    for k, point in enumerate(msg.points):
        if not (point.transforms and point.velocities and point.accelerations):
            missing.append(f'point {k} needs transforms, velocities and accelerations')
            continue
        p[k] = _xyz(point.transforms[0].translation)
        v[k] = _xyz(point.velocities[0].linear)
        a[k] = _xyz(point.accelerations[0].linear)
    times = [duration_to_ns(point.time_from_start) for point in msg.points]
    return msg.header.frame_id, stamp_to_ns(msg.header.stamp), times, p, v, a, missing


class PhasePlan:
    """
    A flight plan of phases from a message: the core FlightPlan, and its scenario phases.

    ``flight_plan`` is the points as they are: phase k flies from point k with its velocity
    and constant acceleration until point k + 1; after the last point the aircraft holds
    that point's velocity (its acceleration is not used), as the core's plans do. ``start``
    and ``phases`` are the same plan as scenario keys (``aircraft.start``,
    ``aircraft.phases``), for the core's checks of a scenario file.
    """

    def __init__(self, times_ns: Sequence[int], positions: np.ndarray, velocities: np.ndarray,
                 accelerations: np.ndarray) -> None:
        """Build both forms from checked points (see input_guard.check_phases)."""
        from ..core import FlightPlan, PiecewiseTrajectory   # imported on first use
        t = np.asarray(times_ns, dtype=np.int64) / NS_PER_S
        p, v, a = (np.array(x, dtype=float).reshape(-1, 3)
                   for x in (positions, velocities, accelerations))
        a[-1] = 0.0
        self.flight_plan = FlightPlan(PiecewiseTrajectory(t, p, v, a), float(t[-1]))
        self.start = [float(x) for x in p[0]]
        self.phases = [_phase_dict(t[k + 1] - t[k], v[k], a[k]) for k in range(len(t) - 1)]


def _phase_dict(duration: float, velocity: np.ndarray, acceleration: np.ndarray
                ) -> Dict[str, float]:
    speed = float(np.linalg.norm(velocity))
    size = float(np.linalg.norm(acceleration))
    direction = (velocity / speed if speed > 0 else acceleration / size if size > 0
                 else np.array([1.0, 0.0, 0.0]))
    x, y, z = (float(c) for c in direction)
    return {'duration': float(duration), 'speed': speed,
            'acceleration': float(np.dot(acceleration, direction)),
            'heading': math.degrees(math.atan2(y, x)),
            'climb': math.degrees(math.atan2(z, math.hypot(x, y)))}


# Sizes read from the serialized bytes (CDR) before a plan is deserialized, so that a huge
# one is refused without building its Python objects.
_MAX_JOINT_NAMES = 1024


def _cdr_u32(body: memoryview, offset: int, endian: str) -> Tuple[int, int]:
    offset = (offset + 3) & ~3
    if offset + 4 > len(body):
        raise ValueError('message truncated')
    return struct.unpack_from(endian + 'I', body, offset)[0], offset + 4


def _cdr_after_string(body: memoryview, offset: int, endian: str) -> int:
    length, offset = _cdr_u32(body, offset, endian)
    if offset + length > len(body):
        raise ValueError('message truncated')
    return offset + length


def _cdr_after_header(data: bytes) -> Tuple[memoryview, int, str]:
    if len(data) < 4:
        raise ValueError('message truncated')
    endian = '<' if data[1] & 1 else '>'
    body = memoryview(data)[4:]
    return body, _cdr_after_string(body, 8, endian), endian


def path_pose_count(data: bytes) -> int:
    """Return the number of poses of a serialized nav_msgs/Path (ValueError if malformed)."""
    body, offset, endian = _cdr_after_header(data)
    return _cdr_u32(body, offset, endian)[0]


def phases_point_count(data: bytes) -> int:
    """Return the number of points of a serialized MultiDOFJointTrajectory."""
    return phases_head(data)[1]


def phases_head(data: bytes, default_id: str = DEFAULT_AIRCRAFT) -> Tuple[str, int]:
    """
    Return (aircraft id, number of points) of a serialized MultiDOFJointTrajectory.

    The id is the first joint name (``default_id`` without joint names), decoded as UTF-8
    with invalid bytes replaced (U+FFFD, which the id check refuses); ValueError if malformed.
    """
    body, offset, endian = _cdr_after_header(data)
    names, offset = _cdr_u32(body, offset, endian)
    if names > _MAX_JOINT_NAMES:
        raise ValueError(f'{names} joint names')
    aircraft_id = default_id
    for k in range(names):
        start = offset
        offset = _cdr_after_string(body, offset, endian)
        if k == 0:
            raw = bytes(body[(start + 3 & ~3) + 4:offset])
            aircraft_id = raw.rstrip(b'\0').decode('utf-8', errors='replace')
    return aircraft_id, _cdr_u32(body, offset, endian)[0]


def sighting_dict(t: float, position: Sequence[float],
                  covariance: Optional[np.ndarray] = None) -> Dict[str, Any]:
    """Return a sighting in the scenario file's format (a ``drone.sightings`` entry)."""
    entry: Dict[str, Any] = {'t': float(t), 'position': [float(v) for v in position]}
    if covariance is not None:
        entry['covariance'] = np.asarray(covariance, dtype=float).tolist()
    return entry


# --- outputs ------------------------------------------------------------------------------

def _point(p: Sequence[float]) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def series_msg(t: np.ndarray, probability: np.ndarray) -> Float64MultiArray:
    """
    Pack times and probabilities into a Float64MultiArray, 2 x N row-major (docs/node.md).

    ``layout.dim[0] = {series, 2, 2N}``, ``layout.dim[1] = {sample, N, N}``; row 0 the times
    (s since liftoff), row 1 the probabilities.
    """
    t = np.ascontiguousarray(t, dtype=np.float64).reshape(-1)
    probability = np.ascontiguousarray(probability, dtype=np.float64).reshape(-1)
    if t.shape != probability.shape:
        raise ValueError(f'{t.size} times but {probability.size} probabilities')
    n = t.size
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='series', size=2, stride=2 * n),
                      MultiArrayDimension(label='sample', size=n, stride=n)]
    msg.layout.data_offset = 0
    msg.data = array.array('d', np.concatenate((t, probability)).tobytes())
    return msg


def series_from_msg(msg: Float64MultiArray) -> Tuple[np.ndarray, np.ndarray]:
    """Float64MultiArray of :func:`series_msg` -> (times, probabilities); checks the layout."""
    dims = msg.layout.dim
    if (len(dims) != 2 or dims[0].label != 'series' or dims[0].size != 2
            or dims[1].label != 'sample'):
        raise ValueError('not a collision-probability series (layout series x sample)')
    n = int(dims[1].size)
    data = np.asarray(msg.data, dtype=float)
    offset = int(msg.layout.data_offset)
    if data.size < offset + 2 * n:
        raise ValueError(f'layout says 2 x {n} samples but data has {data.size - offset}')
    return data[offset:offset + n].copy(), data[offset + n:offset + 2 * n].copy()


def track_risk_msg(frame_id: str, liftoff_ns: int, track_ids: Sequence[str], t: np.ndarray,
                   each: np.ndarray) -> JointTrajectory:
    """
    Pack the tracks' series into a JointTrajectory: one joint per track, one point per time.

    ``header.stamp`` is liftoff, ``joint_names`` the track ids, and point i holds
    ``time_from_start`` = t[i] (s since liftoff) and ``positions`` = every track's P(t[i]).
    """
    return TrackRiskMessages().build(frame_id, liftoff_ns, track_ids, t, each)


class TrackRiskMessages:
    """
    Build track_risk messages (:func:`track_risk_msg`) reusing their point objects.

    Creating a point costs microseconds, hundreds of them per message; refilling one a
    fraction of that. A message is serialized when it is published, so the points of one
    message are refilled for the next: a message built here is valid until the next build.
    """

    def __init__(self) -> None:
        """Start with no points."""
        self._points: List[JointTrajectoryPoint] = []

    def build(self, frame_id: str, liftoff_ns: int, track_ids: Sequence[str], t: np.ndarray,
              each: np.ndarray) -> JointTrajectory:
        """Return the message of :func:`track_risk_msg`."""
        t = np.asarray(t, dtype=float).reshape(-1)
        each = np.asarray(each, dtype=np.float64)
        k = len(track_ids)
        if each.size != k * t.size:
            raise ValueError(f'{k} track ids and {t.size} times but {each.size} '
                             'probabilities')
        while len(self._points) < t.size:
            self._points.append(JointTrajectoryPoint())
        rows = np.ascontiguousarray(each.reshape(k, t.size).T).tobytes()
        width = 8 * k
        sec, nanosec = np.divmod(np.round(t * NS_PER_S).astype(np.int64), NS_PER_S)
        for i, (s_i, n_i) in enumerate(zip(sec.tolist(), nanosec.tolist())):
            point = self._points[i]
            point.positions = array.array('d', rows[i * width:(i + 1) * width])
            point.time_from_start.sec, point.time_from_start.nanosec = s_i, n_i
        msg = JointTrajectory()
        msg.header.frame_id = frame_id
        msg.header.stamp = ns_to_stamp(liftoff_ns)
        msg.joint_names = [str(i) for i in track_ids]
        msg.points = self._points[:t.size]
        return msg


def track_risk_from_msg(msg: JointTrajectory
                        ) -> Tuple[int, List[str], np.ndarray, np.ndarray]:
    """Unpack :func:`track_risk_msg`: (liftoff_ns, track ids, t, P as K x N)."""
    ids = list(msg.joint_names)
    t = np.array([duration_to_ns(p.time_from_start) / NS_PER_S for p in msg.points])
    each = np.array([np.asarray(p.positions, dtype=float) for p in msg.points]).reshape(
        len(msg.points), len(ids)).T
    return stamp_to_ns(msg.header.stamp), ids, t, each


def _level_bytes(level: int) -> bytes:
    return bytes([int(level)])


def diagnostic_status(name: str, hardware_id: str, level: int, message: str,
                      values: Mapping[str, Any]) -> DiagnosticStatus:
    """Build one DiagnosticStatus; values are formatted as strings."""
    return _status(name, hardware_id, level, message, _key_values(values))


def _status(name: str, hardware_id: str, level: int, message: str,
            values: List[KeyValue]) -> DiagnosticStatus:
    status = DiagnosticStatus(level=_level_bytes(level), name=name, message=message,
                              hardware_id=hardware_id)
    status.values = values
    return status


def _key_values(values: Mapping[str, Any]) -> List[KeyValue]:
    return [KeyValue(key=str(k), value=_format_value(v)) for k, v in values.items()]


class TrackStatusMessages:
    """
    Build the tracks' statuses of track_status, reusing the key-values of unchanged tracks.

    Every publication has a status of some 20 key-values per track, and most tracks have
    not changed since the last one: at 20 tracks building them all anew cost about 1 ms a
    publication. A track whose report differs from its last one in the age alone
    (:func:`~..tracking.diagnostics.same_but_age`) gets its last key-values again, with a
    new one for the age (the messages are serialized when published, and never changed
    afterwards: sharing their parts is safe). Keeps only the tracks of the last build.
    """

    def __init__(self) -> None:
        """Start with no statuses."""
        # track id -> (report, message, key-values, index of the age among them)
        self._kept: Dict[str, Tuple[Any, str, List[KeyValue], int]] = {}

    def build(self, node_name: str, reports: Sequence[Any], stale_after: float
              ) -> List[DiagnosticStatus]:
        """Return the status of each track's report (``diagnostics.track_status``)."""
        kept, self._kept = self._kept, {}
        statuses = []
        for report in reports:
            old = kept.get(report.track_id)
            if old is not None and diagnostics.same_but_age(old[0], report):
                _, message, values, age = old
                values = list(values)
                values[age] = KeyValue(key=diagnostics.AGE_KEY,
                                       value=_format_value(report.age))
            else:
                _, message, items = diagnostics.track_status(report, stale_after)
                values = _key_values(items)
                age = list(items).index(diagnostics.AGE_KEY)
            self._kept[report.track_id] = (report, message, values, age)
            statuses.append(_status(f'{node_name}: track {report.track_id}', report.track_id,
                                    diagnostics.track_level(report, stale_after), message,
                                    values))
        return statuses


def diagnostic_array(stamp_ns: int, statuses: Sequence[DiagnosticStatus]) -> DiagnosticArray:
    """Build a DiagnosticArray of the statuses, stamped ``stamp_ns``."""
    msg = DiagnosticArray(status=list(statuses))
    msg.header.stamp = ns_to_stamp(max(stamp_ns, 0))
    return msg


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_format_value(v) for v in value) + ']'
    return str(value)


def diagnostic_values(msg: DiagnosticArray, index: int = 0) -> Dict[str, str]:
    """Return the key-values of one status of a DiagnosticArray as a dict ({}: none)."""
    return {kv.key: kv.value for kv in msg.status[index].values} if msg.status else {}


def diagnostic_level(msg: DiagnosticArray, index: int = 0) -> int:
    """Return the level of one status of a DiagnosticArray as an int."""
    level = msg.status[index].level
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


def statuses_by_id(msg: DiagnosticArray) -> Dict[str, Tuple[int, str, Dict[str, str]]]:
    """Return hardware_id -> (level, message, key-values) for every status of an array."""
    return {s.hardware_id: (diagnostic_level(msg, i), s.message, diagnostic_values(msg, i))
            for i, s in enumerate(msg.status)}


def heading_quaternion(velocity: Sequence[float]) -> Quaternion:
    """Orientation whose x axis points along ``velocity`` (identity for a zero velocity)."""
    vx, vy, vz = (float(v) for v in velocity)
    horizontal = math.hypot(vx, vy)
    if horizontal == 0.0 and vz == 0.0:
        return Quaternion(w=1.0)
    yaw = math.atan2(vy, vx)
    pitch = -math.atan2(vz, horizontal)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return Quaternion(w=cy * cp, x=-sy * sp, y=cy * sp, z=sy * cp)


def path_msg(frame_id: str, stamps_ns: Sequence[int], positions: np.ndarray,
             velocities: Optional[np.ndarray] = None) -> Path:
    """
    Build a flight plan Path: one stamped pose per waypoint, header = first stamp.

    With ``velocities`` each pose faces the direction of flight (for RViz); the node reads
    positions and stamps only.
    """
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = ns_to_stamp(int(stamps_ns[0])) if len(stamps_ns) else TimeMsg()
    for k, (stamp, pos) in enumerate(zip(stamps_ns, np.asarray(positions, dtype=float))):
        pose = PoseStamped()
        pose.header.frame_id = frame_id
        pose.header.stamp = ns_to_stamp(int(stamp))
        pose.pose.position = _point(pos)
        pose.pose.orientation = (heading_quaternion(velocities[k]) if velocities is not None
                                 else Quaternion(w=1.0))
        msg.poses.append(pose)
    return msg


def point_stamped_msg(frame_id: str, stamp_ns: int, position: Sequence[float]) -> PointStamped:
    """Build a sighting as geometry_msgs/PointStamped."""
    msg = PointStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.point = _point(position)
    return msg


def pose_with_covariance_msg(frame_id: str, stamp_ns: int, position: Sequence[float],
                             covariance: Optional[np.ndarray] = None
                             ) -> PoseWithCovarianceStamped:
    """Build a PoseWithCovarianceStamped sighting; no covariance: first element -1."""
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.pose.pose.position = _point(position)
    msg.pose.pose.orientation = Quaternion(w=1.0)
    msg.pose.covariance = _covariance6(covariance)
    return msg


def odometry_msg(frame_id: str, stamp_ns: int, track_id: str, position: Sequence[float],
                 covariance: Optional[np.ndarray] = None,
                 velocity: Optional[Sequence[float]] = None) -> Odometry:
    """Build a track fix as nav_msgs/Odometry; no covariance: first element -1."""
    msg = Odometry()
    msg.header.frame_id = frame_id
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.child_frame_id = track_id
    msg.pose.pose.position = _point(position)
    msg.pose.pose.orientation = Quaternion(w=1.0)
    msg.pose.covariance = _covariance6(covariance)
    if velocity is not None:
        msg.twist.twist.linear = _vector(velocity)
    return msg


def _covariance6(covariance: Optional[np.ndarray]) -> array.array:
    cov6 = np.zeros((6, 6))
    if covariance is None:
        cov6[0, 0] = -1.0
    else:
        cov6[:3, :3] = np.asarray(covariance, dtype=float).reshape(3, 3)
    return array.array('d', cov6.reshape(-1).tobytes())


def _vector(v: Sequence[float]) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def phases_msg(frame_id: str, liftoff_ns: int, flight_plan: Any,
               aircraft_id: str = DEFAULT_AIRCRAFT) -> MultiDOFJointTrajectory:
    """
    Build a plan of phases from a core FlightPlan: one point per segment of its trajectory.

    The core's plans end with a segment that holds the final velocity: that is the point at
    the end of the plan. ``header.stamp`` is liftoff; the one joint is named ``aircraft_id``.
    """
    traj = flight_plan.trajectory
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = frame_id
    msg.header.stamp = ns_to_stamp(liftoff_ns)
    msg.joint_names = [aircraft_id]
    for k in range(traj.segment_count):
        point = MultiDOFJointTrajectoryPoint()
        point.transforms = [Transform(translation=_vector(traj.positions[k]),
                                      rotation=heading_quaternion(traj.velocities[k]))]
        point.velocities = [Twist(linear=_vector(traj.velocities[k]))]
        point.accelerations = [Twist(linear=_vector(traj.accelerations[k]))]
        point.time_from_start = ns_to_duration(seconds_to_ns(float(traj.start_times[k])))
        msg.points.append(point)
    return msg


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def course_lines(courses: Any, horizon: float) -> List[Tuple[np.ndarray, np.ndarray]]:
    """Each course as a line from the sighting to its target (or where it is at the horizon)."""
    ends = np.where(np.isfinite(courses.target_times), courses.target_times, horizon)
    return [(courses.start, courses.start + v * (end - courses.start_time))
            for v, end in zip(courses.velocities, ends)]


def wgs84_text(where: Wgs84) -> str:
    """Return a WGS84 position as a marker's text: degrees to 1e-7 (about 1 cm), m."""
    lat, lon, alt = where
    return f'{lat:.7f} {lon:.7f} {alt:.1f} m'


def markers_msg(stamp_ns: int, frame_id: str,
                drones: Sequence[Tuple[int, Sequence[float],
                                       Sequence[Tuple[Sequence[float], Sequence[float]]]]],
                deleted: Sequence[int], ca_path: np.ndarray,
                zone_center: Optional[Sequence[float]], zone_radius: float, zone_height: float,
                alert: bool, wgs84: Optional[Sequence[Wgs84]] = None) -> MarkerArray:
    """
    Build the markers: per track its fix and planned courses, the CA path and the zone (RViz).

    ``drones`` are (marker id, fix position, courses as (start, end) segments) of the tracks
    re-planned; their markers (namespaces ``sighting`` and ``drone_courses``, that id)
    replace the previous ones. ``deleted`` are the marker ids of tracks gone. The CA path and
    the collision zone (at the CA's nominal position at the time of the combined peak; None:
    not drawn) have id 0. With ``wgs84`` (the drones' fixes as latitude, longitude,
    altitude: the node has an origin) each drone also gets a text marker (namespace
    ``sighting_wgs84``, its id) above its fix, reading ``<lat> <lon> <alt> m``.
    """
    stamp = ns_to_stamp(max(stamp_ns, 0))
    markers: List[Marker] = []

    def new(ns: str, marker_id: int, marker_type: int, action: int = Marker.ADD) -> Marker:
        m = Marker(ns=ns, id=int(marker_id), type=marker_type, action=action)
        m.header.frame_id = frame_id
        m.header.stamp = stamp
        m.pose.orientation.w = 1.0
        return m

    namespaces = ('sighting', 'drone_courses') + (('sighting_wgs84',) if wgs84 else ())
    for marker_id in deleted:
        markers += [new(ns, marker_id, Marker.SPHERE, Marker.DELETE) for ns in namespaces]
    for marker_id, position, courses in drones:
        drone = new('sighting', marker_id, Marker.SPHERE)
        drone.pose.position = _point(position)
        drone.scale.x = drone.scale.y = drone.scale.z = 30.0
        drone.color = _color(1.0, 0.5, 0.0)
        lines = new('drone_courses', marker_id, Marker.LINE_LIST)
        lines.scale.x = 3.0
        lines.color = _color(1.0, 0.5, 0.0, 0.6)
        for start, end in courses:
            lines.points.extend([_point(start), _point(end)])
        if not lines.points:
            lines.action = Marker.DELETE
        markers += [drone, lines]
    for (marker_id, position, _), where in zip(drones, wgs84 or ()):
        label = new('sighting_wgs84', marker_id, Marker.TEXT_VIEW_FACING)
        label.pose.position = _point(np.asarray(position, dtype=float) + (0.0, 0.0, 40.0))
        label.scale.z = 20.0
        label.color = _color(1.0, 1.0, 1.0)
        label.text = wgs84_text(where)
        markers.append(label)

    ca = new('aircraft_path', 0, Marker.LINE_STRIP)
    ca.scale.x = 5.0
    ca.color = _color(0.1, 0.4, 1.0)
    ca.points = [_point(p) for p in np.asarray(ca_path, dtype=float).reshape(-1, 3)]
    if len(ca.points) >= 2:
        markers.append(ca)

    zone = new('collision_zone', 0, Marker.CYLINDER,
               Marker.ADD if zone_center is not None else Marker.DELETE)
    if zone_center is not None:
        zone.pose.position = _point(zone_center)
        zone.scale.x = zone.scale.y = 2.0 * zone_radius
        zone.scale.z = zone_height
        zone.color = _color(1.0, 0.0, 0.0, 0.35) if alert else _color(0.0, 0.8, 0.2, 0.25)
    markers.append(zone)
    return MarkerArray(markers=markers)
