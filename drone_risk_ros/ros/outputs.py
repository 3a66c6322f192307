"""
The node's outputs: its publishers, and how one publication goes out on them.

A :class:`Publication` is taken under the node's lock (an immutable snapshot); publishing it
needs no lock. The alert and the peak go first, so that whoever reacts to the series finds
them already updated; the per-sample track risk and the markers are built only for someone
listening (a few ms each).
"""

import dataclasses
import math
from typing import Any, Dict, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from std_msgs.msg import Bool
from std_msgs.msg import Float64
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from . import convert
from .convert import LATCHED_QOS
from .convert import RESULT_QOS
from ..core import Peak
from ..core import Scenario
from ..tracking import diagnostics

#: Samples of the CA path drawn in the markers.
CA_PATH_SAMPLES = 141


@dataclasses.dataclass(frozen=True, eq=False)
class Publication:
    """What one publication says, taken under the lock (published without it)."""

    alert: Any                     # alerting.AlertUpdate
    peak: Peak
    report: diagnostics.NodeReport
    ids: Tuple[str, ...]
    combined: Any                  # core CombinedRisk, or None
    newest_ns: Optional[int]
    drawn: Tuple[Tuple[int, Any], ...]     # (marker serial, courses) of redrawn tracks
    gone: Tuple[int, ...]
    frame_id: str
    stale_after: float
    geodetic: Any                  # tracking.geodetic's frame of the node's origin


@dataclasses.dataclass(frozen=True, eq=False)
class AircraftPublication:
    """One aircraft's risk (``aircraft_risk``): its tracks and the core's combination."""

    aircraft_id: str
    start_ns: int
    ids: Tuple[str, ...]
    combined: Any                  # core CombinedRisk, or None


#: One aircraft's status: its id, level, message and key-values.
AircraftStatus = Tuple[str, int, str, Dict[str, str]]


@dataclasses.dataclass(frozen=True, eq=False)
class FleetPublication:
    """What every publication says of the aircraft, taken under the lock."""

    alert: Any                     # alerting.AlertUpdate of the overall alert
    risks: Tuple[AircraftPublication, ...]
    departed: Tuple[str, ...]      # aircraft gone: an aircraft_risk without points each
    statuses: Tuple[AircraftStatus, ...]
    frame_id: str
    alert_text: str


class Outputs:
    """The node's publishers; :meth:`publish` sends one publication, :meth:`health` one report."""

    def __init__(self, node: Node) -> None:
        self._name = node.get_name()
        self._full_name = node.get_fully_qualified_name()
        self._series = _publisher(node, Float64MultiArray, 'collision_probability')
        self._risk = _publisher(node, JointTrajectory, 'track_risk')
        self._status = _publisher(node, DiagnosticArray, 'track_status')
        self._peak = _publisher(node, Float64, 'peak')
        self.alert = _publisher(node, Bool, 'alert', LATCHED_QOS)
        self._diagnostics = _publisher(node, DiagnosticArray, '/diagnostics')
        self._markers = _publisher(node, MarkerArray, 'markers')
        self._aircraft_risk = _publisher(node, JointTrajectory, 'aircraft_risk')
        self._aircraft_status = _publisher(node, DiagnosticArray, 'aircraft_status')
        self._holds = _publisher(node, DiagnosticArray, 'hold_advice', LATCHED_QOS)
        # Used by one publication at a time (the compute threads publish in turn).
        self._risk_messages = convert.TrackRiskMessages()
        self._track_statuses = convert.TrackStatusMessages()

    def publish(self, out: Publication, scenario: Scenario, liftoff_ns: Optional[int],
                now_ns: int) -> None:
        """Publish the alert, the peak, the series, the statuses and (if wanted) markers."""
        self.alert.publish(Bool(data=out.alert.active))
        self._peak.publish(Float64(data=out.peak.value))
        combined = out.combined
        if combined is not None:
            t, probability, each = combined.t, combined.probability, combined.each
        else:
            t, probability, each = np.empty(0), np.empty(0), np.empty((0, 0))
        self._series.publish(convert.series_msg(t, probability))
        if self._risk.get_subscription_count():
            self._risk.publish(self._risk_messages.build(
                out.frame_id, liftoff_ns or 0, list(out.ids), t, each))
        statuses = [convert.diagnostic_status(
            f'{self._name}: combined risk', '', *diagnostics.combined_status(
                out.report, out.ids, float(t[0]) if t.size else math.nan, out.newest_ns))]
        statuses += self._track_statuses.build(self._name, out.report.tracks, out.stale_after)
        self._status.publish(convert.diagnostic_array(now_ns, statuses))
        if self._markers.get_subscription_count():
            self._publish_markers(scenario, out, now_ns)

    def publish_fleet(self, out: FleetPublication, now_ns: int, alert: bool) -> None:
        """Publish (``alert``: the overall alert,) the aircraft's risk and their statuses."""
        if alert:
            self.alert.publish(Bool(data=out.alert.active))
        if self._aircraft_risk.get_subscription_count():
            for risk in out.risks:
                self._aircraft_risk.publish(self._aircraft_risk_msg(out.frame_id, risk))
            for aircraft_id in out.departed:
                self._aircraft_risk.publish(self._aircraft_risk_msg(
                    out.frame_id, AircraftPublication(aircraft_id, 0, (), None)))
        self._aircraft_status.publish(self._per_aircraft('aircraft', out.statuses, now_ns))

    def publish_holds(self, statuses: Sequence[AircraftStatus], now_ns: int) -> None:
        """Publish the hold advice: one status per departure not yet airborne."""
        self._holds.publish(self._per_aircraft('hold', statuses, now_ns))

    def _per_aircraft(self, what: str, statuses: Sequence[AircraftStatus],
                      now_ns: int) -> DiagnosticArray:
        """Return one status per aircraft, named '<node>: <what> <id>', its id the hardware."""
        return convert.diagnostic_array(now_ns, [
            convert.diagnostic_status(f'{self._name}: {what} {aircraft_id}', aircraft_id,
                                      level, message, values)
            for aircraft_id, level, message, values in statuses])

    def _aircraft_risk_msg(self, frame_id: str, risk: AircraftPublication) -> JointTrajectory:
        """Joint 0 the aircraft's combined risk, then its tracks' (as track_risk)."""
        combined = risk.combined
        if combined is None:
            t, rows = np.empty(0), np.empty((1, 0))
        else:
            t = combined.t
            rows = np.vstack([np.reshape(combined.probability, (1, -1)),
                              np.reshape(combined.each, (len(risk.ids), -1))])
        return self._risk_messages.build(frame_id, risk.start_ns,
                                         (risk.aircraft_id,) + risk.ids, t, rows)

    def _publish_markers(self, scenario: Scenario, out: Publication, now_ns: int) -> None:
        plan = scenario.aircraft.flight_plan
        drones = [(serial, courses.start, convert.course_lines(courses, scenario.horizon))
                  for serial, courses in out.drawn]
        zone = scenario.collision_zone
        peak_t = out.peak.t
        self._markers.publish(convert.markers_msg(
            now_ns, out.frame_id, drones, list(out.gone),
            plan.position(np.linspace(0.0, scenario.horizon, CA_PATH_SAMPLES)),
            plan.position(float(peak_t)) if peak_t is not None else None,
            zone.radius, zone.height, out.alert.active,
            [out.geodetic.to_wgs84(d[1]) for d in drones] if out.geodetic.frame else None))

    def health(self, report: diagnostics.NodeReport,
               previous: Optional[diagnostics.Counts], now_ns: int) -> None:
        """Publish the node's health on /diagnostics."""
        level, message, values = diagnostics.node_status(report, previous)
        self._diagnostics.publish(convert.diagnostic_array(now_ns, [
            convert.diagnostic_status(f'{self._name}: collision risk', self._full_name,
                                      level, message, values)]))


def _publisher(node: Node, msg_type: Any, topic: str, qos: Any = RESULT_QOS) -> Any:
    """
    Create a publisher without rclpy's default QoS-event handlers.

    Each handler is a waitable that rclpy's executor adds to its wait set, in Python, on
    every wake-up: the outputs' 14 handlers nearly doubled the cost of a wake-up (see
    docs/node.md).  An incompatible subscriber is still reported in its own process
    (``ros2 topic echo`` does so); the subscriptions keep their handlers, so that a
    detection stack publishing with an incompatible QoS or type is reported here.
    """
    return node.create_publisher(msg_type, topic, qos, event_callbacks=(
        PublisherEventCallbacks(use_default_callbacks=False)))
