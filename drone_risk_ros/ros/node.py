"""
drone_risk_node: drone track fixes and flight plans in, collision probability and alerts out.

A thin adapter around the numerical core (docs/node.md): every track's accepted fix is
assessed with the core's ``Assessor`` of each aircraft's flight plan and the parameters in
force, so each pair's series is exactly what ``drone-risk assess`` computes for that fix
against that plan; each aircraft's combination over the tracks is the core's too
(``core.combine``). The node converts messages, checks input, keeps per-aircraft and
per-track state (:mod:`..tracking.fleet`, :mod:`..tracking.track_table`) and publishes
(:mod:`.outputs`); plans and models are :mod:`.plans`, :mod:`.plan_reader` and
:mod:`.model`, the hold advice :mod:`.hold_thread`.

Threading: all ROS callbacks run on a SingleThreadedExecutor and do only cheap work (check a
fix, queue it for every aircraft, size a plan and read its aircraft id from its bytes); a
plan thread reads, checks and takes the plans (:mod:`..tracking.plan_intake`);
``compute_threads`` worker threads (:mod:`..tracking.compute_threads`: a track and aircraft
in one computation at a time, results stored and published one computation at a time) each
compute up to ``track_table.BATCH`` queued fixes of one aircraft in one call
(:mod:`..tracking.fix_assessment`), the aircraft served least recently first, taken in
rounds over its dirty tracks, the one served least recently first, and publish once per
fix of a track (fixes of different tracks share a publication). A flood never queues more
than ``track_table.BACKLOG`` fixes per track and aircraft: older ones are dropped, and so are
queued fixes that waited longer than ``track_table.MAX_WAIT`` (but the newest). A hold
thread computes the departures' hold advice at most every ``hold.period``. (rclpy's
MultiThreadedExecutor was measured here to take only about half of 1 kHz sightings even with
an empty callback, the SingleThreadedExecutor all of them; see docs/node.md.) One lock
guards what the callbacks share with the threads.
"""

import dataclasses
import gc
import sys
import threading
import time
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Sequence, Set, Tuple

from geometry_msgs.msg import PointStamped
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import Bool

from . import convert as ros_convert
from . import params as node_params
from .convert import SIGHTING_QOS
from .hold_thread import HoldAdvising
from .model import build_model
from .model import Model
from .model import model_key
from .outputs import AircraftPublication
from .outputs import FleetPublication
from .outputs import Outputs
from .outputs import Publication
from .plan_reader import PlanReading
from .plans import Plan
from .plans import PLAN_TOPICS
from ..core import ScenarioError
from ..core import warm_up
from ..share import default_scenario_path, read_scenario_dict
from ..tracking import diagnostics
from ..tracking.alerting import AlertUpdate
from ..tracking.compute_threads import ComputeThreads
from ..tracking.fix_assessment import assess_fixes
from ..tracking.fix_assessment import Outcome
from ..tracking.fleet import Aircraft
from ..tracking.fleet import aircraft_status
from ..tracking.fleet import alert_text
from ..tracking.fleet import Fleet
from ..tracking.fleet import MAX_AIRCRAFT_LIMIT
from ..tracking.hold_schedule import HoldSchedule
from ..tracking.input_guard import check_sighting
from ..tracking.input_guard import InputGuard
from ..tracking.input_guard import REASONS
from ..tracking.input_guard import Refusal
from ..tracking.plan_intake import PlanMailbox
from ..tracking.stamps import seconds_since
from ..tracking.throttle import Throttle
from ..tracking.track_table import ANONYMOUS_TRACK
from ..tracking.track_table import Fix
from ..tracking.track_table import Job
from ..tracking.track_table import Track
from ..tracking.track_table import TrackTable

#: Messages of one kind (a refusal reason, a failure) are logged at most once per this many s.
WARN_THROTTLE_S = 2.0
#: During a re-plan (fixes queued again by a new plan or setting, none of them new), the
#: outputs are published at most this often (s): each publication costs in the number of
#: tracks, and one per computation made a re-plan's cost grow as N^2.
REPLAN_PUBLISH_PERIOD = 0.1


# A fix as (frame_id, stamp_ns, track id, position, covariance), and whether the track id may
# be the reserved anonymous one (only the sightings topics give it).
_FixFields = Tuple[Tuple[str, int, str, np.ndarray, Optional[np.ndarray]], bool]


def _track_fix(msg: Odometry) -> _FixFields:
    return ros_convert.odometry_fields(msg), False


def _point_fix(msg: PointStamped) -> _FixFields:
    frame_id, stamp_ns, position, covariance = ros_convert.point_stamped_fields(msg)
    return (frame_id, stamp_ns, ANONYMOUS_TRACK, position, covariance), True


def _pose_fix(msg: PoseWithCovarianceStamped) -> _FixFields:
    frame_id, stamp_ns, position, covariance = ros_convert.pose_with_covariance_fields(msg)
    return (frame_id, stamp_ns, ANONYMOUS_TRACK, position, covariance), True


class _PendingChange(NamedTuple):
    """A parameter change checked by the set-parameters callback, applied after it."""

    values: Dict[str, Any]
    settings: node_params.NodeSettings
    model: Model
    changes: Dict[str, Any]
    version: int                   # of the parameters and plan it was checked against


class DroneRiskNode(PlanReading, HoldAdvising, Node):
    """
    The collision-risk node.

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
        self._wake = threading.Condition(self._lock)
        self._hold_wake = threading.Condition(self._lock)
        self._hold = HoldSchedule(settings.hold_period)
        self._values: Dict[str, Any] = values
        self._settings = settings
        self._fleet = Fleet(build_model(self._base, values, settings, None),
                            settings.max_tracks, settings.track_timeout_ns,
                            settings.on_threshold, settings.off_threshold,
                            settings.max_aircraft)
        self._guard = InputGuard(settings.limits)
        self._tally = diagnostics.Tally()
        self._track_reports = diagnostics.TrackReports()      # the default's, lock held
        self._latest_id: Optional[str] = None
        self._previous: Optional[diagnostics.Counts] = None
        self._gone_markers: List[int] = []      # of the default aircraft's tracks
        self._departed: List[str] = []          # aircraft gone since the last publication
        self._alert_on = False                  # the overall alert: any aircraft's
        self._stopping = False
        self._candidate: Optional[_PendingChange] = None
        self._version = 0               # changes of parameters or plan in force
        # One plan per aircraft, and the Path of the default one.
        self._plans = PlanMailbox(MAX_AIRCRAFT_LIMIT + 1)
        self._throttle = Throttle(WARN_THROTTLE_S)
        self._loggers = {k: self.get_logger().get_child(k)
                         for k in REASONS + ('assess_failed', 'callback_failed', 'departure')}
        # Compile the kernels (or load them from numba's cache) before any input can come:
        # the first fix is then answered as fast as the next ones.
        ready = warm_up(self._fleet.default.model.scenario)
        self.get_logger().info(f'numerical kernels ready in {ready:.2f} s')
        self._create_interfaces(settings)
        self._workers = ComputeThreads(settings.compute_threads, self._work,
                                       'drone_risk_compute')
        self._workers.start()
        self._plan_reader = threading.Thread(target=self._read_plans, name='drone_risk_plans',
                                             daemon=True)
        self._plan_reader.start()
        self._holder = threading.Thread(target=self._advise_holds, name='drone_risk_hold',
                                        daemon=True)
        self._holder.start()
        self.get_logger().info(f'scenario {path}; frame {settings.frame_id!r}; '
                               f'{len(self._workers)} compute thread(s)')
        self._log_departure(self._fleet.default)

    def _create_interfaces(self, settings: node_params.NodeSettings) -> None:
        self._outputs = Outputs(self)
        for msg_type, topic, convert in ((Odometry, 'tracks', _track_fix),
                                         (PointStamped, 'sightings', _point_fix),
                                         (PoseWithCovarianceStamped,
                                          'sightings_with_covariance', _pose_fix),
                                         (NavSatFix, 'tracks_wgs84', self._wgs84_fix)):
            self.create_subscription(msg_type, topic, self._fix_callback(convert),
                                     SIGHTING_QOS)
        # Raw: a plan's size is read from its bytes before it is deserialized (see plans).
        for topic, kind in PLAN_TOPICS.items():
            self.create_subscription(kind.msg_type, topic, self._plan_callback(topic),
                                     kind.qos, raw=True)
        # On the steady clock: health is reported even while the ROS clock stands still
        # (use_sim_time and no /clock), which is what it must then report.
        self.create_timer(settings.diagnostics_period, self._guarded('timer', self._on_timer),
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._guarded('parameters',
                                                            self._apply_parameters))
        self._outputs.alert.publish(Bool(data=False))

    # --- failures and logging --------------------------------------------------------------

    def _guarded(self, kind: str, callback: Callable[..., Any]) -> Callable[..., Any]:
        """Wrap a callback: a failure is logged and counted, and the node goes on."""
        def run(*args: Any) -> Any:
            try:
                return callback(*args)
            except Exception as exc:  # noqa: B902 - no input may stop the node
                self.report_failure(kind, exc)
                return None
        return run

    def report_failure(self, kind: str, exc: BaseException) -> None:
        """Log (throttled) and count a failure the node survived."""
        with self._lock:
            self._tally.callback_failed += 1
        if self._throttle.ready('callback_failed'):
            self._loggers['callback_failed'].error(f'{kind} failed: {exc!r}')

    def _refused(self, what: str, refusal: Refusal) -> None:
        if self._throttle.ready(refusal.reason):
            self._loggers[refusal.reason].warning(f'refused {what} ({refusal.reason}): '
                                                  f'{refusal.detail}')

    def _log_departure(self, aircraft: Aircraft) -> None:
        model = aircraft.model
        if model.liftoff_ns is None and not self._fleet.live():
            self._loggers['departure'].warning(
                'no departure: fixes are kept, and assessed once a flight plan arrives on '
                'flight_plan or flight_plan_phases, or liftoff_time is set')
        elif model.liftoff_ns is not None:
            named = ('departure from the' if aircraft is self._fleet.default
                     else f'aircraft {aircraft.aircraft_id} ({aircraft.kind}) from the')
            self.get_logger().info(
                f'{named} {model.departure}: liftoff (or start) at '
                f'{seconds_since(model.liftoff_ns, 0):.3f} s, horizon '
                f'{model.scenario.horizon:g} s')

    # --- fixes -----------------------------------------------------------------------------

    def _fix_callback(self, convert: Callable[[Any], _FixFields]) -> Callable[[Any], None]:
        def callback(msg: Any) -> None:
            try:
                refusal = self._on_fix(*convert(msg))
            except Exception as exc:  # noqa: B902 - counted as refused: the counts add up
                with self._lock:
                    self._guard.fix(Refusal('internal_error', repr(exc)))
                self.report_failure('fix', exc)
                return
            if refusal is not None:
                self._refused('fix', refusal)
        return callback

    def _wgs84_fix(self, msg: NavSatFix) -> Tuple[Any, bool, Optional[Refusal]]:
        refusal, fields = self._settings.geodetic.fix(ros_convert.navsatfix_fields(msg))
        return fields, False, refusal

    def _on_fix(self, fields: Tuple[Any, ...], reserved_ok: bool,
                refusal: Optional[Refusal] = None) -> Optional[Refusal]:
        """Check one fix and keep it as its track's newest; return the refusal or None."""
        frame_id, stamp_ns, track_id, position, covariance = fields
        received = time.perf_counter()
        now_ns = self.get_clock().now().nanoseconds
        with self._lock:
            table = self._fleet.default.table       # what is per track is the same in all
            refusal = (refusal
                       or check_sighting(self._guard.limits, frame_id, stamp_ns, now_ns, position,
                                         covariance, table.last_stamp(track_id))
                       or self._fleet.beyond_horizon(stamp_ns)
                       or TrackTable.check_id(track_id, reserved_ok)
                       or table.admit(track_id))
            waiting = not self._fleet.live()
            if refusal is None:
                self._fleet.accept(track_id, Fix(stamp_ns, position, covariance, received),
                                   now_ns)
                self._notify()
            self._guard.fix(refusal)
        if refusal is None and waiting and self._throttle.ready('kept'):
            self._loggers['departure'].warning(f'kept the fix of track {track_id!r}: no '
                                               'departure to assess it against yet')
        return refusal

    # --- parameters ------------------------------------------------------------------------

    def _check_parameters(self, params: Sequence[Parameter]) -> SetParametersResult:
        """Refuse a change that makes no valid scenario or node settings, with the reason."""
        # rclpy has checked types and ranges already; here the combination is checked.
        mine = {p.name: p.value for p in params if p.name in node_params.SPECS_BY_NAME}
        if not mine:
            return SetParametersResult(successful=True)
        try:
            version = self._version
            values = dict(self._values, **mine)
            settings, reason = node_params.node_settings(values)
            if settings is None:
                return SetParametersResult(successful=False, reason=reason)
            plan = self._kept_plan(mine, settings)
            key = model_key(values, settings, plan)
            in_force = self._fleet.default.model
            model = (in_force if key == in_force.key
                     else build_model(self._base, values, settings, plan, key))
        except ScenarioError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        except Exception as exc:  # noqa: B902 - a bug must not stop the node
            self.report_failure('parameter check', exc)
            return SetParametersResult(successful=False, reason=f'internal error: {exc!r}')
        self._candidate = _PendingChange(values, settings, model, mine, version)
        return SetParametersResult(successful=True)

    def _kept_plan(self, changes: Dict[str, Any], settings: node_params.NodeSettings
                   ) -> Optional[Plan]:
        """Return the plan message that stays in force after a parameter change, if any."""
        if settings.frame_id != self._settings.frame_id:
            return None      # its coordinates mean nothing in the new frame
        if 'liftoff_time' in changes and settings.liftoff_ns is not None:
            return None      # set liftoff_time: fly the scenario's plan from then on
        return self._fleet.default.plan

    def _apply_parameters(self, params: Sequence[Parameter]) -> None:
        """Take a validated change into use; assess every track again if the model changed."""
        if self._candidate is None or not any(p.name in node_params.SPECS_BY_NAME
                                              for p in params):
            return
        values, settings, model, mine, version = self._candidate
        self._candidate = None
        if version != self._version:
            model = self._rebuilt(values, settings, mine, model)
        with self._lock:
            default = self._fleet.default
            published = bool(default.table.assessed())
            new_frame = settings.frame_id != self._settings.frame_id
            if new_frame:
                # Fixes and plans of the old frame mean nothing in the new one.
                self._gone_markers += [t.serial for t in default.table.clear()]
            self._version += 1
            default.plan = self._kept_plan(mine, settings)
            self._values, self._settings = values, settings
            self._guard.limits = settings.limits
            self._hold.period = settings.hold_period
            self._fleet.set_limits(settings.max_tracks, settings.track_timeout_ns,
                                   settings.on_threshold, settings.off_threshold,
                                   settings.max_aircraft)
            if not self._new_generation(default, model) or not default.table.assessed():
                # Publish again: the alerts under new thresholds, or no tracks left.
                default.recombine = default.recombine or published
                self._notify()
            self._replan_others(new_frame)
        self.get_logger().info('parameters changed: ' + ', '.join(
            f'{p.name}={p.value!r}' for p in params))

    def _rebuilt(self, values: Dict[str, Any], settings: node_params.NodeSettings,
                 mine: Dict[str, Any], checked: Model) -> Model:
        """Return the model of a change whose check a new plan overtook, on that plan."""
        plan = self._kept_plan(mine, settings)
        try:
            return build_model(self._base, values, settings, plan)
        except ScenarioError as exc:
            self._loggers['departure'].warning(
                f'the plan that came during the parameter check is refused with the new '
                f'parameters ({exc}); the plan checked with them is in force')
            return checked

    # --- computing -------------------------------------------------------------------------

    def _notify(self) -> None:
        """Wake the worker, and note a change for the hold advice. Call with the lock held."""
        self._wake.notify()
        self._hold.touch()
        self._hold_wake.notify()

    def _work(self) -> None:
        """Run a worker thread: compute the queued fixes a batch at a time, then publish."""
        while True:
            with self._wake:
                item = self._next_jobs()
            if item is None:
                return
            aircraft, jobs, model = item
            try:
                if aircraft is None:
                    with self._workers.ordered:
                        self._publish_departures()
                    continue
                outcomes = self._assess(jobs, model) if jobs else []
                with self._workers.ordered:
                    if jobs:
                        self._store(aircraft, jobs, outcomes, model)
                    if not self._quiet(aircraft, jobs):
                        self._publish(aircraft, model)
            except Exception as exc:  # noqa: B902 - e.g. publishing while shutting down
                if self._stopping or not self.context.ok():
                    return
                self.report_failure('worker', exc)
            finally:
                if jobs:        # finishing its last job did it, unless something failed
                    with self._lock:
                        aircraft.table.release(jobs)

    def _store(self, aircraft: Aircraft, jobs: List[Job], outcomes: List[Outcome],
               model: Model) -> None:
        """
        Store the jobs' results, publishing before a track's next result.

        Each fix gets a series of its own: one publication answers the fixes of different
        tracks, but a track's newer result waits until its older one went out.
        """
        done = time.perf_counter()
        unpublished: Set[str] = set()
        for job, outcome in zip(jobs, outcomes):
            if job.track_id in unpublished:
                self._publish(aircraft, model)
                unpublished.clear()
            self._finish(aircraft, job, outcome, (done - job.fix.received) * 1e3)
            unpublished.add(job.track_id)

    def _quiet(self, aircraft: Aircraft, jobs: List[Job]) -> bool:
        """
        Whether to skip publishing after a computation: one of a re-plan, not its last.

        A re-plan answers no new fix, and each publication costs in the number of tracks:
        during one the outputs go out at most every REPLAN_PUBLISH_PERIOD.
        """
        if not jobs or not all(j.replan for j in jobs):
            return False
        with self._lock:
            return (aircraft.table.replanning() > 0
                    and time.monotonic() - aircraft.published_at < REPLAN_PUBLISH_PERIOD)

    def _next_jobs(self) -> Optional[Tuple[Optional[Aircraft], List[Job], Optional[Model]]]:
        """
        Wait for fixes to compute or outputs to refresh; None: stop.

        (aircraft, jobs, its model): compute (no jobs: publish again); (None, [], None):
        publish that aircraft left.
        """
        while not self._stopping:
            taken = self._fleet.take(time.perf_counter())
            if taken is not None:
                if len(self._workers) > 1:
                    self._wake.notify()     # another thread, for what this one left
                return taken[0], taken[1], taken[0].model
            aircraft = self._fleet.to_recombine()
            if aircraft is not None:
                return aircraft, [], aircraft.model
            if self._departed:
                return None, [], None
            self._wake.wait()
        return None

    def _assess(self, jobs: List[Job], model: Model) -> List[Outcome]:
        """Assess the jobs' fixes in one call (see fix_assessment)."""
        return assess_fixes(model.assessor, model.liftoff_ns, [j.fix for j in jobs],
                            lambda k, t, exc: self._assess_error(jobs[k].track_id, t, exc))

    def _finish(self, aircraft: Aircraft, job: Job, outcome: Outcome,
                compute_ms: float) -> None:
        """Store what a job gave in its track (the node's health counts the default's)."""
        with self._lock:
            track = aircraft.table.finish(job, *outcome, compute_ms)
            if aircraft is not self._fleet.default:
                return
            if track is not None and outcome.result is not None:
                self._tally.computed += 1
                self._latest_id = track.track_id
                aircraft.redrawn.append(track.track_id)
            elif track is not None:
                self._gone_markers.append(track.serial)

    def _assess_error(self, track_id: str, t: float, exc: BaseException) -> None:
        with self._lock:
            self._tally.assess_failed += 1
        if self._throttle.ready('assess_failed'):
            self._loggers['assess_failed'].error(
                f'assessment failed for track {track_id!r} at t = {t:.3f} s: {exc!r}')

    def destroy_node(self) -> None:
        """Stop the worker threads (after their current computations), destroy the node."""
        with self._wake:
            self._stopping = True
            self._notify()
            self._wake.notify_all()         # every worker thread
        self._plans.close()
        self._workers.join(timeout=10.0)
        for thread in (self._plan_reader, self._holder):
            if thread.is_alive() and thread is not threading.current_thread():
                thread.join(timeout=10.0)
        super().destroy_node()

    # --- outputs ---------------------------------------------------------------------------

    def _publish(self, aircraft: Aircraft, model: Model) -> None:
        """Publish an aircraft's combination, series and statuses (the default's: all)."""
        now_ns = self.get_clock().now().nanoseconds
        with self._lock:
            if (model is not aircraft.model or aircraft.table.held()
                    or self._fleet.get(aircraft.aircraft_id) is not aircraft):
                # Superseded: the new generation's jobs publish. Held: a track's result
                # cannot join the new grid's until it is re-planned (see track_table).
                # Gone: its departure is published.
                return
            aircraft.table.mark_published()
            assessed, combined, _ = aircraft.combine()
            aircraft.published_at = time.monotonic()
            fleet = self._fleet_output(now_ns, AircraftPublication(
                aircraft.aircraft_id, model.liftoff_ns or 0,
                tuple(t.track_id for t in assessed), combined))
            out = (self._output(now_ns, assessed, combined, fleet.alert)
                   if aircraft is self._fleet.default else None)
        if out is not None:
            self._outputs.publish(out, model.scenario, model.liftoff_ns, now_ns)
        self._outputs.publish_fleet(fleet, now_ns, alert=out is None)
        self._log_alert(fleet)

    def _publish_departures(self) -> None:
        """Publish that aircraft left: their empty risk, the others' status, the alert."""
        now_ns = self.get_clock().now().nanoseconds
        with self._lock:
            if not self._departed:      # another thread's publication took them
                return
            fleet = self._fleet_output(now_ns)
        self._outputs.publish_fleet(fleet, now_ns, alert=True)
        self._log_alert(fleet)

    def _fleet_output(self, now_ns: int, risk: Optional[AircraftPublication] = None
                      ) -> FleetPublication:
        """Take the overall alert, the aircraft's statuses and departures. Lock held."""
        live = self._fleet.live()
        was, self._alert_on = self._alert_on, any(a.alert.active for a in live)
        departed, self._departed = tuple(self._departed), []
        return FleetPublication(
            AlertUpdate(self._alert_on, self._alert_on != was), (risk,) if risk else (),
            departed, tuple((a.aircraft_id,) + aircraft_status(a, now_ns) for a in live),
            self._settings.frame_id, alert_text(live, self._alert_on))

    def _log_alert(self, fleet: FleetPublication) -> None:
        if fleet.alert.changed:
            self.get_logger().warning(fleet.alert_text)

    def _output(self, now_ns: int, assessed: List[Track], combined: Any,
                alert: AlertUpdate) -> Publication:
        """Take what the default aircraft's publication needs. Lock held."""
        default = self._fleet.default
        redrawn, default.redrawn = dict.fromkeys(default.redrawn), []
        drawn = tuple((t.serial, t.result.courses) for t in map(default.table.get, redrawn)
                      if t is not None and t.result is not None)
        gone, self._gone_markers = tuple(self._gone_markers), []
        return Publication(
            alert, default.peak, self._report(now_ns), tuple(t.track_id for t in assessed),
            combined, max((t.result_fix.stamp_ns for t in assessed), default=None), drawn,
            gone, self._settings.frame_id, self._settings.limits.stale_after,
            self._settings.geodetic)

    def _on_timer(self) -> None:
        """Drop timed-out tracks and ended aircraft, publish /diagnostics."""
        now_ns = self.get_clock().now().nanoseconds
        with self._lock:
            expired = self._fleet.expire(now_ns) if now_ns > 0 else []
            for aircraft, gone in expired:
                if any(t.result is not None for t in gone):
                    aircraft.recombine = True   # their risk leaves the published combination
                    self._notify()
            gone = expired[0][1] if expired else []
            self._gone_markers += [t.serial for t in gone]
            ended = self._fleet.ended(now_ns) if now_ns > 0 else []
            for aircraft in ended:
                self._depart(aircraft.aircraft_id)
            report = dataclasses.replace(self._report(now_ns), clock_missing=now_ns == 0)
            previous, self._previous = self._previous, report.counts
        for track in gone:
            self.get_logger().info(f'track {track.track_id!r} timed out (or the clock went back): '
                                   'dropped')
        for aircraft in ended:
            self.get_logger().info(f'aircraft {aircraft.aircraft_id!r}: its plan ended (start '
                                   '+ horizon passed): it leaves')
        self._outputs.health(report, previous, now_ns)

    def _report(self, now_ns: int) -> diagnostics.NodeReport:
        """Collect the default aircraft's state for the diagnostics. Call with the lock held."""
        default = self._fleet.default
        model = default.model
        departure = diagnostics.Departure(model.departure, model.liftoff_ns,
                                          model.scenario.horizon,
                                          model.scenario.planning.max_trajectories,
                                          self._settings.geodetic)
        report = diagnostics.node_report(departure, default.table, self._guard, self._tally,
                                         default.alert.active, default.alert_ids,
                                         default.peak, self._latest_id,
                                         self._settings.limits.stale_after, now_ns,
                                         self._track_reports)
        return dataclasses.replace(report, aircraft=tuple(a.aircraft_id
                                                          for a in self._fleet.live()))


def _spin(executor: SingleThreadedExecutor, node: DroneRiskNode) -> None:
    """Spin until shutdown; a failure outside the node's callbacks is logged and counted."""
    while executor.context.ok():
        try:
            executor.spin()
            return
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except Exception as exc:  # noqa: B902 - e.g. a message rclpy could not take
            node.report_failure('executor', exc)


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
        # What exists now (modules, rclpy, the scenario) lives as long as the node: kept out
        # of the cyclic collector, whose full collections would otherwise traverse it all
        # (some 50,000 objects, 5-10 ms here) in the middle of a computation.
        gc.freeze()
        _spin(executor, node)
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
