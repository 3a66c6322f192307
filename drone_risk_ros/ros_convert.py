"""
Messages <-> core types: pure functions, no node state.

Stamps are handled as integer nanoseconds of ROS time, so a time since liftoff is computed
exactly as ``(stamp_ns - liftoff_ns) / 1e9`` (the same float as the scenario file's ``t``).
Only common_interfaces messages are used (DESIGN 3.2). The QoS profiles of the node's topics
are here too, for the tools that talk to it.
"""

import array
import math
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import Point
from geometry_msgs.msg import PointStamped
from geometry_msgs.msg import PoseStamped
from geometry_msgs.msg import PoseWithCovarianceStamped
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Path
import numpy as np
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from std_msgs.msg import ColorRGBA
from std_msgs.msg import Float64MultiArray
from std_msgs.msg import MultiArrayDimension
from visualization_msgs.msg import Marker
from visualization_msgs.msg import MarkerArray

from .alerting import ERROR
from .alerting import OK
from .alerting import WARN
from .input_guard import NS_PER_S

#: Sightings: best effort, volatile, keep last 100. A best-effort subscription matches reliable
#: and best-effort publishers alike, and an old sighting is worth nothing once a newer one
#: exists, so retransmitting it would only delay the newest one. The depth only buffers the
#: cheap checks (a burst while the executor thread waits for the GIL), never computations.
SIGHTING_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                          reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
#: The flight plan and the alert are states: reliable and transient local, so a node or
#: monitor that starts late still gets the current one.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Results (series, peak, diagnostics, markers): reliable, volatile.
RESULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)

#: Diagnostic levels as ints, those of ``alerting.status`` (DiagnosticStatus.level is a
#: one-byte ``bytes`` in rclpy).
LEVEL_OK, LEVEL_WARN, LEVEL_ERROR = OK, WARN, ERROR


# --- time ---------------------------------------------------------------------------------

def stamp_to_ns(stamp: TimeMsg) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> TimeMsg:
    """Integer nanoseconds (>= 0) -> builtin_interfaces/Time."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return TimeMsg(sec=sec, nanosec=nanosec)


def seconds_to_ns(seconds: float) -> int:
    """Seconds (float, e.g. a parameter) -> integer nanoseconds, rounded to the nearest ns."""
    return int(round(seconds * NS_PER_S))


def seconds_since(stamp_ns: int, origin_ns: int) -> float:
    """Seconds from ``origin_ns`` to ``stamp_ns`` (e.g. time since liftoff)."""
    return (stamp_ns - origin_ns) / NS_PER_S


# --- inputs -------------------------------------------------------------------------------

def point_stamped_fields(msg: PointStamped) -> Tuple[str, int, np.ndarray, None]:
    """Split a PointStamped sighting into (frame_id, stamp_ns, position, None)."""
    p = msg.point
    return (msg.header.frame_id, stamp_to_ns(msg.header.stamp),
            np.array([p.x, p.y, p.z], dtype=float), None)


def pose_with_covariance_fields(msg: PoseWithCovarianceStamped
                                ) -> Tuple[str, int, np.ndarray, Optional[np.ndarray]]:
    """
    Split a PoseWithCovarianceStamped into (frame_id, stamp_ns, position, covariance).

    The covariance is the 3x3 position block of the row-major 6x6 pose covariance. A
    negative first element marks it as unknown (the convention of sensor_msgs): then None is
    returned and the scenario's default sighting covariance applies.
    """
    p = msg.pose.pose.position
    cov6 = np.asarray(msg.pose.covariance, dtype=float).reshape(6, 6)
    covariance = None if cov6[0, 0] < 0 else cov6[:3, :3].copy()
    return (msg.header.frame_id, stamp_to_ns(msg.header.stamp),
            np.array([p.x, p.y, p.z], dtype=float), covariance)


def path_fields(msg: Path) -> Tuple[str, List[str], List[int], np.ndarray]:
    """Split a flight plan Path into (frame_id, pose frame_ids, stamps_ns, positions)."""
    positions = np.array([[ps.pose.position.x, ps.pose.position.y, ps.pose.position.z]
                          for ps in msg.poses], dtype=float).reshape(-1, 3)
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


def sighting_dict(t: float, position: Sequence[float],
                  covariance: Optional[np.ndarray] = None) -> Dict[str, Any]:
    """Return a sighting in the scenario file's format (a ``drone.sightings`` entry)."""
    entry: Dict[str, Any] = {'t': float(t), 'position': [float(v) for v in position]}
    if covariance is not None:
        entry['covariance'] = np.asarray(covariance, dtype=float).tolist()
    return entry


def make_sighting(t: float, position: Sequence[float], covariance: Optional[np.ndarray],
                  default_covariance: np.ndarray) -> Any:
    """Build a core ``Sighting``; without a covariance, the given default one."""
    from .core import Sighting  # the core is numpy-only; imported on first use
    cov = default_covariance if covariance is None else covariance
    return Sighting(t=float(t), position=np.array(position, dtype=float),
                    covariance=np.array(cov, dtype=float).reshape(3, 3))


# --- outputs ------------------------------------------------------------------------------

def _point(p: Sequence[float]) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


def series_msg(t: np.ndarray, probability: np.ndarray) -> Float64MultiArray:
    """
    Pack times and probabilities into a Float64MultiArray, 2 x N row-major (DESIGN 3.2).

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


def _level_bytes(level: int) -> bytes:
    return bytes([int(level)])


def diagnostic_array(stamp_ns: int, name: str, hardware_id: str, level: int, message: str,
                     values: Mapping[str, Any]) -> DiagnosticArray:
    """One DiagnosticStatus in a DiagnosticArray; values are formatted as strings."""
    status = DiagnosticStatus(level=_level_bytes(level), name=name, message=message,
                              hardware_id=hardware_id)
    status.values = [KeyValue(key=str(k), value=_format_value(v)) for k, v in values.items()]
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = ns_to_stamp(max(stamp_ns, 0))
    return msg


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_format_value(v) for v in value) + ']'
    return str(value)


def diagnostic_values(msg: DiagnosticArray) -> Dict[str, str]:
    """Return the key-values of the first status of a DiagnosticArray as a dict."""
    return {kv.key: kv.value for kv in msg.status[0].values} if msg.status else {}


def diagnostic_level(msg: DiagnosticArray) -> int:
    """Return the level of the first status of a DiagnosticArray as an int."""
    level = msg.status[0].level
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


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
    cov6 = np.zeros((6, 6))
    if covariance is None:
        cov6[0, 0] = -1.0
    else:
        cov6[:3, :3] = np.asarray(covariance, dtype=float).reshape(3, 3)
    msg.pose.covariance = array.array('d', cov6.reshape(-1).tobytes())
    return msg


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def markers_msg(stamp_ns: int, frame_id: str, sighting: Sequence[float],
                courses: Sequence[Tuple[Sequence[float], Sequence[float]]],
                ca_path: np.ndarray, zone_center: Optional[Sequence[float]],
                zone_radius: float, zone_height: float, alert: bool) -> MarkerArray:
    """
    Build the markers: sighting, planned drone courses, CA path, collision zone (RViz).

    ``courses`` are (start, end) segments; ``zone_center`` is the CA's nominal position at the
    time of the peak (None: no zone drawn). The first marker deletes the previous set.
    """
    stamp = ns_to_stamp(max(stamp_ns, 0))
    markers: List[Marker] = [Marker(action=Marker.DELETEALL)]

    def new(ns: str, marker_id: int, marker_type: int) -> Marker:
        m = Marker(ns=ns, id=marker_id, type=marker_type, action=Marker.ADD)
        m.header.frame_id = frame_id
        m.header.stamp = stamp
        m.pose.orientation.w = 1.0
        return m

    drone = new('sighting', 0, Marker.SPHERE)
    drone.pose.position = _point(sighting)
    drone.scale.x = drone.scale.y = drone.scale.z = 30.0
    drone.color = _color(1.0, 0.5, 0.0)
    markers.append(drone)

    lines = new('drone_courses', 0, Marker.LINE_LIST)
    lines.scale.x = 3.0
    lines.color = _color(1.0, 0.5, 0.0, 0.6)
    for start, end in courses:
        lines.points.extend([_point(start), _point(end)])
    if lines.points:
        markers.append(lines)

    ca = new('aircraft_path', 0, Marker.LINE_STRIP)
    ca.scale.x = 5.0
    ca.color = _color(0.1, 0.4, 1.0)
    ca.points = [_point(p) for p in np.asarray(ca_path, dtype=float).reshape(-1, 3)]
    if len(ca.points) >= 2:
        markers.append(ca)

    if zone_center is not None:
        zone = new('collision_zone', 0, Marker.CYLINDER)
        zone.pose.position = _point(zone_center)
        zone.scale.x = zone.scale.y = 2.0 * zone_radius
        zone.scale.z = zone_height
        zone.color = _color(1.0, 0.0, 0.0, 0.35) if alert else _color(0.0, 0.8, 0.2, 0.25)
        markers.append(zone)
    return MarkerArray(markers=markers)
