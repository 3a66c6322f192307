"""
Flight-plan messages: their size from the raw bytes, and the checked plan each one says.

A Path of timed waypoints (``flight_plan``) or a MultiDOFJointTrajectory of phases
(``flight_plan_phases``) becomes a :class:`Plan`: where it came from, its liftoff, what it
says (to tell an identical plan) and the waypoints or phases the scenario is built from.
"""

import dataclasses
from typing import Any, Callable, Dict, List, Optional, Tuple

from nav_msgs.msg import Path
import numpy as np
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from trajectory_msgs.msg import MultiDOFJointTrajectory

from . import convert
from .convert import LATCHED_QOS
from ..tracking.fleet import DEFAULT_AIRCRAFT
from ..tracking.fleet import MAX_AIRCRAFT_LIMIT
from ..tracking.input_guard import check_flight_plan
from ..tracking.input_guard import check_phases
from ..tracking.input_guard import check_plan_size
from ..tracking.input_guard import GuardLimits
from ..tracking.input_guard import Refusal

# Where the departure in force comes from (the ``flight_plan`` key-value of /diagnostics).
FROM_PATH = 'flight_plan topic'
FROM_PHASES = 'flight_plan_phases topic'
FROM_PARAMETER = 'liftoff_time parameter'
NO_DEPARTURE = 'none'


@dataclasses.dataclass(frozen=True, eq=False)
class Plan:
    """A flight plan received on a topic: its liftoff and its waypoints or phases."""

    source: str
    liftoff_ns: int
    content: Tuple[Any, ...]       # what it says, to tell an identical plan
    waypoints: Optional[List[Dict[str, Any]]] = None
    phase_plan: Optional[convert.PhasePlan] = None
    raw: bytes = b''               # its message


Converted = Tuple[Optional[Refusal], Optional[Plan]]


def _from_path(msg: Path, limits: GuardLimits) -> Converted:
    frame_id, pose_frames, stamps_ns, positions = convert.path_fields(msg)
    refusal = check_flight_plan(limits, frame_id, pose_frames, stamps_ns, positions)
    if refusal is not None:
        return refusal, None
    liftoff_ns, waypoints = convert.waypoints_from_path(stamps_ns, positions)
    content = (tuple(stamps_ns), np.asarray(positions, dtype=float).tobytes())
    return None, Plan(FROM_PATH, liftoff_ns, content, waypoints=waypoints)


def _from_phases(msg: MultiDOFJointTrajectory, limits: GuardLimits) -> Converted:
    frame_id, liftoff_ns, times_ns, p, v, a, missing = convert.phases_fields(msg)
    refusal = check_phases(limits, frame_id, times_ns, p, v, a, missing)
    if refusal is not None:
        return refusal, None
    content = (tuple(times_ns),) + tuple(np.asarray(x, dtype=float).tobytes()
                                         for x in (p, v, a))
    return None, Plan(FROM_PHASES, liftoff_ns, content,
                      phase_plan=convert.PhasePlan(times_ns, p, v, a))


@dataclasses.dataclass(frozen=True)
class PlanTopic:
    """A plan topic: message type, size check and aircraft id of its raw bytes, conversion."""

    msg_type: Any
    size: Callable[[bytes], Optional[Refusal]]
    convert: Callable[[Any, GuardLimits], Converted]
    qos: Any                        # of its subscription
    aircraft: Callable[[bytes], str] = lambda data: DEFAULT_AIRCRAFT
    empty: Callable[[Any], bool] = lambda msg: False    # a message that removes its aircraft


#: The plan of phases subscription: one plan per aircraft kept for a node that starts late
#: (a publisher must keep as many: TRANSIENT_LOCAL with a depth of its number of aircraft).
PHASES_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=MAX_AIRCRAFT_LIMIT,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


#: The plan topics. Their size is read from the raw bytes before anything is deserialized
#: (a Path of 100,000 poses takes seconds to turn into Python objects).
PLAN_TOPICS: Dict[str, PlanTopic] = {
    'flight_plan': PlanTopic(
        Path, lambda data: check_plan_size(convert.path_pose_count(data)), _from_path,
        LATCHED_QOS),
    'flight_plan_phases': PlanTopic(
        MultiDOFJointTrajectory,
        lambda data: check_plan_size(convert.phases_point_count(data), end_points=1),
        _from_phases, PHASES_QOS, lambda data: convert.phases_head(data)[0],
        lambda msg: not msg.points),
}
PHASES_TOPIC = 'flight_plan_phases'


def aircraft_of(topic: str, data: bytes) -> str:
    """Return the aircraft id of a plan's raw message whose size passed (see size_refusal)."""
    return PLAN_TOPICS[topic].aircraft(data)


def size_refusal(topic: str, data: bytes) -> Optional[Refusal]:
    """Return why a plan's raw message is refused by its size alone, or None."""
    try:
        return PLAN_TOPICS[topic].size(data)
    except ValueError as exc:
        return Refusal('plan_malformed', str(exc))
