"""
drone_risk_node: live sightings and flight plans in, collision probability and alerts out.

A thin adapter around the numerical core (DESIGN 3.2): every accepted sighting is re-planned
with ``core.assess`` on the scenario built from the ``scenario`` file and the parameters, so
the node publishes exactly what ``drone-risk assess`` computes for the same inputs. The node
does no model maths itself.

Threading: all ROS callbacks run on a SingleThreadedExecutor and only check and store the
latest accepted sighting; one worker thread computes, always for the newest stored one. A
flood of sightings therefore never queues computations: while one runs, newer sightings
overwrite the pending one, and the next computation takes the newest. Every message is still
checked and counted on arrival, because the executor thread never waits for a computation.
(rclpy's MultiThreadedExecutor was measured here to take only about half of 1 kHz sightings
even with an empty callback, the SingleThreadedExecutor all of them; see docs/node.md.)
"""

import dataclasses
import math
import sys
import threading
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Path
import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Bool
from std_msgs.msg import Float64
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from . import node_params
from . import ros_convert
from .alerting import AlertState
from .alerting import status
from .core import assess
from .core import load_scenario
from .core import read_scenario_dict
from .core import Scenario
from .core import ScenarioError
from .input_guard import check_horizon
from .input_guard import InputGuard
from .input_guard import REASONS
from .input_guard import Refusal
from .paths import default_scenario_path
from .ros_convert import LATCHED_QOS
from .ros_convert import RESULT_QOS
from .ros_convert import SIGHTING_QOS

#: Refusals of one reason are warned about at most once per this many seconds.
WARN_THROTTLE_S = 2.0
#: Samples of the CA path drawn in the markers.
CA_PATH_SAMPLES = 141


@dataclasses.dataclass(frozen=True)
class _Fix:
    """An accepted sighting as received: absolute stamp, position, covariance or None."""

    stamp_ns: int
    position: np.ndarray
    covariance: Optional[np.ndarray]
    received: float   # time.perf_counter() at arrival, for the compute-time diagnostics


@dataclasses.dataclass(frozen=True)
class _Result:
    """What the latest re-plan produced, for diagnostics."""

    fix: _Fix
    t: float                  # sighting time since liftoff
    peak: float
    peak_time: float
    mode: str
    trajectories: int
    angles: Optional[Tuple[float, float]]
    compute_ms: float


class DroneRiskNode(Node):
    """
    The collision-risk node (DESIGN 3.2).

    Spin it on a SingleThreadedExecutor (as :func:`main` does): the callbacks rely on running
    one at a time; the lock only guards what they share with the worker thread.
    """

    def __init__(self, **kwargs: Any) -> None:
        """Read the scenario and parameters, create the interfaces; raise on bad config."""
        super().__init__('drone_risk', **kwargs)
        self.declare_parameter('scenario', '',
                               node_params.descriptor(node_params.SPECS_BY_NAME['scenario']))
        path = self.get_parameter('scenario').value or str(default_scenario_path())
        merged = read_scenario_dict(path)
        self._base = node_params.without_sightings(merged)
        values = node_params.declare(self, merged)
        settings, reason = node_params.node_settings(values)
        if settings is None:
            raise ScenarioError(reason)

        self._lock = threading.Lock()
        self._values: Dict[str, Any] = values
        self._settings = settings
        self._waypoints: Optional[List[Dict[str, Any]]] = None   # from flight_plan
        self._plan_liftoff_ns: Optional[int] = None
        self._scenario: Scenario = load_scenario(node_params.scenario_dict(self._base, values))
        self._guard = InputGuard(settings.limits)
        self._alert = AlertState(settings.on_threshold, settings.off_threshold)
        self._latest: Optional[_Fix] = None     # latest accepted sighting
        self._pending: Optional[_Fix] = None    # accepted, not yet computed
        self._result: Optional[_Result] = None
        self._computed = 0
        self._candidate: Optional[Tuple[Any, ...]] = None
        self._warners = {r: self.get_logger().get_child(r) for r in REASONS + ('assess_failed',)}
        self._assess_failed = 0
        self._last_warning: Dict[str, float] = {}

        self._wake = threading.Condition(self._lock)
        self._stopping = False
        self._series_pub = self.create_publisher(Float64MultiArray, 'collision_probability',
                                                 RESULT_QOS)
        self._peak_pub = self.create_publisher(Float64, 'peak', RESULT_QOS)
        self._alert_pub = self.create_publisher(Bool, 'alert', LATCHED_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RESULT_QOS)
        self._markers_pub = self.create_publisher(MarkerArray, 'markers', RESULT_QOS)
        self.create_subscription(PointStamped, 'sightings', self._on_point, SIGHTING_QOS)
        self.create_subscription(PoseWithCovarianceStamped, 'sightings_with_covariance',
                                 self._on_pose, SIGHTING_QOS)
        self.create_subscription(Path, 'flight_plan', self._on_plan, LATCHED_QOS)
        self.create_timer(settings.diagnostics_period, self._publish_diagnostics)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._alert_pub.publish(Bool(data=False))
        self._worker = threading.Thread(target=self._work, name='drone_risk_compute',
                                        daemon=True)
        self._worker.start()
        self.get_logger().info(
            f'scenario {path}; frame {settings.frame_id!r}; flight plan: '
            + (f'default until one arrives, liftoff at {values["liftoff_time"]:.3f} s'
               if settings.default_flight_plan else 'waiting for flight_plan'))

    # --- inputs --------------------------------------------------------------------------

    def _liftoff_ns(self) -> Optional[int]:
        """Liftoff of the flight plan in force (None: none). Call with the lock held."""
        if self._plan_liftoff_ns is not None:
            return self._plan_liftoff_ns
        return self._settings.liftoff_ns if self._settings.default_flight_plan else None

    def _refused(self, what: str, refusal: Refusal) -> None:
        """Warn about a refusal, at most once per WARN_THROTTLE_S per reason."""
        # Throttled here rather than by rclpy (throttle_duration_sec), whose throttling
        # inspects the caller's stack frame on every call: a flood of bad input stays cheap.
        now = time.monotonic()
        if now - self._last_warning.get(refusal.reason, -math.inf) < WARN_THROTTLE_S:
            return
        self._last_warning[refusal.reason] = now
        self._warners[refusal.reason].warning(f'refused {what} ({refusal.reason}): '
                                              f'{refusal.detail}')

    def _on_point(self, msg: PointStamped) -> None:
        self._on_sighting(*ros_convert.point_stamped_fields(msg))

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        self._on_sighting(*ros_convert.pose_with_covariance_fields(msg))

    def _on_sighting(self, frame_id: str, stamp_ns: int, position: np.ndarray,
                     covariance: Optional[np.ndarray]) -> None:
        received = time.perf_counter()
        now_ns = self.get_clock().now().nanoseconds
        with self._lock:
            refusal = self._guard.sighting(frame_id, stamp_ns, now_ns, position, covariance,
                                           self._liftoff_ns(), self._scenario.horizon)
            if refusal is None:
                self._latest = self._pending = _Fix(stamp_ns, position, covariance, received)
                self._wake.notify()
        if refusal is not None:
            self._refused('sighting', refusal)

    def _on_plan(self, msg: Path) -> None:
        frame_id, pose_frames, stamps_ns, positions = ros_convert.path_fields(msg)
        with self._lock:
            refusal = self._guard.flight_plan(frame_id, pose_frames, stamps_ns, positions)
        if refusal is None:
            liftoff_ns, waypoints = ros_convert.waypoints_from_path(stamps_ns, positions)
            try:
                scenario = load_scenario(node_params.scenario_dict(self._base, self._values,
                                                                   waypoints))
            except ScenarioError as exc:
                with self._lock:
                    self._guard.count('plan_rejected')
                refusal = Refusal('plan_rejected', str(exc))
        if refusal is not None:
            self._refused('flight plan', refusal)
            return
        with self._lock:
            self._waypoints, self._plan_liftoff_ns, self._scenario = (
                waypoints, liftoff_ns, scenario)
            self._pending = self._latest
            self._wake.notify()
        self.get_logger().info(
            f'flight plan: {len(waypoints)} waypoints, liftoff at '
            f'{ros_convert.seconds_since(liftoff_ns, 0):.3f} s, horizon {scenario.horizon:g} s')

    # --- parameters ----------------------------------------------------------------------

    def _check_parameters(self, params: Sequence[Parameter]) -> SetParametersResult:
        """Refuse a change that makes no valid scenario or node settings, with the reason."""
        # rclpy has checked types and ranges already; here the combination is checked.
        mine = {p.name: p.value for p in params if p.name in node_params.SPECS_BY_NAME}
        if not mine:
            return SetParametersResult(successful=True)
        with self._lock:
            values = dict(self._values)
            waypoints = self._waypoints
        values.update(mine)
        settings, reason = node_params.node_settings(values)
        if settings is None:
            return SetParametersResult(successful=False, reason=reason)
        try:
            scenario = load_scenario(node_params.scenario_dict(self._base, values, waypoints))
        except ScenarioError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._candidate = (values, settings, scenario)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: Sequence[Parameter]) -> None:
        """Take a validated change into use and re-plan the latest sighting."""
        if self._candidate is None or not any(p.name in node_params.SPECS_BY_NAME
                                              for p in params):
            return
        values, settings, scenario = self._candidate
        self._candidate = None
        with self._lock:
            self._values, self._settings, self._scenario = values, settings, scenario
            self._guard.limits = settings.limits
            self._alert.set_thresholds(settings.on_threshold, settings.off_threshold)
            self._pending = self._latest
            self._wake.notify()
        self.get_logger().info('parameters changed: ' + ', '.join(
            f'{p.name}={p.value!r}' for p in params))

    # --- computing -----------------------------------------------------------------------

    def _work(self) -> None:
        """Run the worker thread: re-plan the newest pending sighting whenever there is one."""
        while True:
            with self._wake:
                while self._pending is None and not self._stopping:
                    self._wake.wait()
                if self._stopping:
                    return
                fix, self._pending = self._pending, None
                scenario = self._scenario
                liftoff_ns = self._liftoff_ns()
            if liftoff_ns is None:
                continue
            try:
                self._replan(scenario, fix, ros_convert.seconds_since(fix.stamp_ns, liftoff_ns))
            except Exception as exc:  # noqa: B902 - e.g. publishing while shutting down
                if self._stopping or not self.context.ok():
                    return
                self.get_logger().error(f're-plan failed: {exc!r}')

    def destroy_node(self) -> None:
        """Stop the worker thread (after its current computation), then destroy the node."""
        with self._wake:
            self._stopping = True
            self._wake.notify()
        if self._worker.is_alive() and self._worker is not threading.current_thread():
            self._worker.join(timeout=10.0)
        super().destroy_node()

    def _replan(self, scenario: Scenario, fix: _Fix, t: float) -> None:
        # Checked on arrival too, but a new flight plan or horizon may have come since.
        refusal = check_horizon(t, scenario.horizon)
        if refusal is not None:
            with self._lock:
                self._guard.count(refusal.reason)
            self._refused('sighting', refusal)
            return
        sighting = ros_convert.make_sighting(t, fix.position, fix.covariance,
                                             scenario.drone.sighting_covariance)
        try:
            result = assess(dataclasses.replace(
                scenario, drone=dataclasses.replace(scenario.drone, sightings=(sighting,))))
        except Exception as exc:  # noqa: B902 - the node must survive any input
            with self._lock:
                self._assess_failed += 1
            self._warners['assess_failed'].error(
                f'assessment failed for the sighting at t = {t:.3f} s: {exc!r}',
                throttle_duration_sec=WARN_THROTTLE_S)
            return
        peak = result.peak
        update = result.updates[0]
        with self._lock:
            alert = self._alert.update(float(peak['probability']))
            self._computed += 1
            self._result = _Result(fix, t, float(peak['probability']), float(peak['t']),
                                   update.mode, update.trajectories,
                                   update.collision_angle_deg,
                                   (time.perf_counter() - fix.received) * 1e3)
        # Alert and peak first: whoever reacts to the series finds them already updated.
        self._alert_pub.publish(Bool(data=alert.active))
        self._peak_pub.publish(Float64(data=float(peak['probability'])))
        self._series_pub.publish(ros_convert.series_msg(result.t, result.probability))
        if alert.changed:
            self.get_logger().warning(
                f'alert {"ON" if alert.active else "off"}: peak {peak["probability"]:.3g} at '
                f't = {peak["t"]:.1f} s')
        self._publish_diagnostics()
        self._publish_markers(scenario, update, peak, alert.active)

    # --- outputs -------------------------------------------------------------------------

    def _publish_markers(self, scenario: Scenario, update: Any, peak: Dict[str, Any],
                         alert: bool) -> None:
        plan = scenario.aircraft.flight_plan
        courses = update.courses
        ends = np.where(np.isfinite(courses.target_times), courses.target_times,
                        scenario.horizon)
        segments = [(courses.start, courses.start + v * (end - courses.start_time))
                    for v, end in zip(courses.velocities, ends)]
        zone = scenario.collision_zone
        self._markers_pub.publish(ros_convert.markers_msg(
            self.get_clock().now().nanoseconds, self._settings.frame_id, courses.start,
            segments, plan.position(np.linspace(0.0, scenario.horizon, CA_PATH_SAMPLES)),
            plan.position(float(peak['t'])), zone.radius, zone.height, alert))

    def _publish_diagnostics(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        with self._lock:
            result = self._result
            settings = self._settings
            staleness = self._guard.staleness(now_ns)
            liftoff_ns = self._liftoff_ns()
            counts = dict(self._guard.counts)
            accepted = self._guard.accepted
            refused = self._guard.refused
            alert = self._alert.active
            computed = self._computed
            failed = self._assess_failed
            source = ('flight_plan topic' if self._plan_liftoff_ns is not None else
                      'default' if settings.default_flight_plan else 'none')
            max_trajectories = self._scenario.planning.max_trajectories
        level, message = status(alert, result.peak if result else None,
                                settings.off_threshold, staleness,
                                settings.limits.stale_after, liftoff_ns is not None)
        nan = math.nan
        values: Dict[str, Any] = {
            'alert': alert,
            'peak_probability': result.peak if result else nan,
            'peak_time': result.peak_time if result else nan,
            'collision_angle_deg': (list(result.angles) if result and result.angles
                                    else [nan, nan]),
            'planning_mode': result.mode if result else 'none',
            'trajectories': result.trajectories if result else 0,
            'max_trajectories': max_trajectories,
            'sighting_time': result.t if result else nan,
            'staleness': staleness,
            'flight_plan': source,
            'liftoff_time': (ros_convert.seconds_since(liftoff_ns, 0) if liftoff_ns is not None
                             else nan),
            'accepted': accepted,
            'computed': computed,
            'refused': refused,
            'assess_failed': failed,
            'compute_ms': result.compute_ms if result else nan,
        }
        values.update({f'refused.{reason}': n for reason, n in counts.items()})
        self._diag_pub.publish(ros_convert.diagnostic_array(
            now_ns, f'{self.get_name()}: collision risk', self.get_fully_qualified_name(),
            level, message, values))


def main(args: Optional[List[str]] = None) -> int:
    """Run the node until shut down; return 2 on a configuration error."""
    rclpy.init(args=args)
    node = None
    executor = None
    code = 0
    try:
        node = DroneRiskNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ScenarioError, ParameterException, FileNotFoundError) as exc:
        rclpy.logging.get_logger('drone_risk').fatal(f'configuration error: {exc}')
        code = 2
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
