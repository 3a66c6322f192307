"""
Shared helpers of the node's integration tests: the node as a process, and a probe node.

The node under test runs as a separate process (``python -m drone_risk_ros.ros.node``); the test
talks to it through a probe node in its own rclpy Context and domain, spun by a background
executor thread. Every wait is a bounded poll; nothing asserts on timing.
"""

import contextlib
import dataclasses
import os
from pathlib import Path
import subprocess
import sys
import threading
import time
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticArray
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.ros.convert import LATCHED_QOS
from drone_risk_ros.ros.convert import RESULT_QOS
from drone_risk_ros.tools.demo import stop_process
from drone_risk_ros.tracking.stamps import stamp_from_text
from geometry_msgs.msg import PointStamped
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool
from std_msgs.msg import Float64
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray
import yaml

ROOT = Path(__file__).resolve().parents[1]
NS = 1_000_000_000
WAIT = 60.0   # s: the generous bound of every wait (never reached when things work)

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

#: The probe's results subscriptions: reliable as the node's, but with a deep reader history.
#: Under load the probe's executor may fall behind, and a reader that kept only the last 10
#: would lose a message on one topic and not on another, and :meth:`Probe.cycle` would wait
#: for the lost one.
PROBE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def domain_id(offset: int) -> int:
    """
    Pick a ROS domain (101..200) for one test module.

    Derived from ROS_DOMAIN_ID when the caller set one (``make test`` does), else from the
    PID, so that concurrent runs and the modules of one run are unlikely to share one.
    """
    base = int(os.environ.get('ROS_DOMAIN_ID') or os.getpid())
    return 101 + (base * 5 + offset) % 100


def wait_for(condition: Callable[[], Any], timeout: float = WAIT, what: str = 'condition'
             ) -> Any:
    """Poll ``condition`` until it returns something truthy; fail after ``timeout``."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')
        time.sleep(0.01)


class NodeProcess:
    """``python -m drone_risk_ros.ros.node`` with parameters, stderr kept in a file."""

    def __init__(self, domain: int, params: Dict[str, Any], log: Path,
                 extra: Sequence[str] = ()) -> None:
        """Start the node."""
        args = [sys.executable, '-m', 'drone_risk_ros.ros.node', '--ros-args']
        for name, value in params.items():
            args += ['-p', f'{name}:={_param_text(value)}']
        args += list(extra)
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
        self.log = log
        self._log_file = open(log, 'w')
        self.proc = subprocess.Popen(args, cwd=ROOT, env=env, stdout=self._log_file,
                                     stderr=subprocess.STDOUT)

    def output(self) -> str:
        """Return what the node logged so far."""
        if not self._log_file.closed:
            self._log_file.flush()
        return self.log.read_text()

    def rss_mb(self) -> float:
        """Resident memory of the node process (MB), from /proc."""
        for line in Path(f'/proc/{self.proc.pid}/status').read_text().splitlines():
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024
        raise AssertionError('no VmRSS for the node process')

    def alive(self) -> bool:
        """Return whether the node process is still running."""
        return self.proc.poll() is None

    def stop(self) -> int:
        """SIGINT, then SIGKILL if it does not end within 15 s; return the exit status."""
        code = stop_process(self.proc, 15.0)
        self._log_file.close()
        return code


def _param_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_param_text(v) for v in value) + ']'
    return str(value)


@dataclasses.dataclass
class Received:
    """One message as received by the probe, with its wall arrival time."""

    at: float
    msg: Any


@dataclasses.dataclass
class Cycle:
    """
    What one computation of the node published (paired across the topics by content).

    ``series`` the combined (t, P); ``liftoff_ns``, ``ids``, ``t``, ``each`` the per-track
    series of track_risk; ``combined`` the combination's key-values and ``tracks`` id ->
    (level, message, key-values) of track_status.
    """

    series: Tuple[np.ndarray, np.ndarray]
    liftoff_ns: int
    ids: List[str]
    t: np.ndarray
    each: np.ndarray
    combined: Dict[str, str]
    tracks: Dict[str, Tuple[int, str, Dict[str, str]]]

    def track(self, track_id: str) -> np.ndarray:
        """Return one track's series on the cycle's samples."""
        return self.each[self.ids.index(track_id)]

    def answers(self, track_id: str) -> Optional[int]:
        """Return the stamp of the fix that the track's series answers, or None."""
        values = self.tracks.get(track_id, (0, '', {}))[2]
        text = values.get('answers_stamp', '')
        return stamp_from_text(text) if text else None


def _belong_together(combined: Dict[str, str], series: Tuple[np.ndarray, np.ndarray],
                     risk: Tuple[int, List[str], np.ndarray, np.ndarray]) -> bool:
    """Whether a status's combination, a series and a track_risk come from one computation."""
    _, ids, t, each = risk
    if combined['tracks'] != '[' + ', '.join(ids) + ']' or series[0].shape != t.shape:
        return False
    if t.size and (abs(t[0] - float(combined['series_start'])) > 1e-6
                   or not np.allclose(series[0], t, rtol=0, atol=1e-9)):
        return False
    probability = np.zeros(t.shape)
    for p in each:      # the core's fold of 1 - prod(1 - P_k)
        probability = probability + (1.0 - probability) * p
    return bool(np.allclose(series[1], probability, rtol=0, atol=1e-12))


class Probe:
    """
    The test's side of the graph: publishers of the node's inputs, recorders of its outputs.

    ``namespace`` is the node's namespace (its relative topics live there); diagnostics are
    kept only for the node ``/namespace/drone_risk``.
    """

    def __init__(self, domain: int, namespace: str = '', sim_clock: bool = False) -> None:
        """Create the probe in its own context and spin it in a background thread."""
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node('probe', namespace=namespace or '/', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.node_name = (namespace.rstrip('/') + '/drone_risk') if namespace else '/drone_risk'
        self.series: List[Received] = []
        self.peaks: List[Received] = []
        self.alerts: List[Received] = []
        self.diagnostics: List[Received] = []
        self.markers: List[Received] = []
        self.risks: List[Received] = []
        self.statuses: List[Received] = []
        self._cycles: Dict[int, Cycle] = {}
        self._next_series = self._next_risk = 0     # the first not paired yet
        self._parsed_cache: Dict[Tuple[int, int], Any] = {}
        n = self.node
        self.series_sub = n.create_subscription(
            Float64MultiArray, 'collision_probability', self._keep(self.series), PROBE_QOS)
        n.create_subscription(Float64, 'peak', self._keep(self.peaks), RESULT_QOS)
        n.create_subscription(Bool, 'alert', self._keep(self.alerts), LATCHED_QOS)
        n.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, RESULT_QOS)
        self.markers_sub = n.create_subscription(MarkerArray, 'markers',
                                                 self._keep(self.markers), PROBE_QOS)
        self.risk_sub = n.create_subscription(JointTrajectory, 'track_risk',
                                              self._keep(self.risks), PROBE_QOS)
        n.create_subscription(DiagnosticArray, 'track_status', self._keep(self.statuses),
                              PROBE_QOS)
        self.point_pub = n.create_publisher(PointStamped, 'sightings', 10)
        self.track_pub = n.create_publisher(Odometry, 'tracks', 10)
        self.phases_pub = n.create_publisher(MultiDOFJointTrajectory, 'flight_plan_phases',
                                             LATCHED_QOS)
        self.pose_pub = n.create_publisher(PoseWithCovarianceStamped,
                                           'sightings_with_covariance', 10)
        self.plan_pub = n.create_publisher(PathMsg, 'flight_plan', LATCHED_QOS)
        self.clock_pub = n.create_publisher(Clock, '/clock', 10)
        self._sim_base_ns: Optional[int] = None
        self._sim_wall0 = 0.0
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        if sim_clock:
            n.create_timer(0.01, self._tick)
        self.params = AsyncParameterClient(n, self.node_name)

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # noqa: B902 - shutdown from the test thread ends the spin
            pass

    def _keep(self, store: List[Received]) -> Callable[[Any], None]:
        return lambda msg: store.append(Received(time.monotonic(), msg))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        if msg.status and msg.status[0].hardware_id == self.node_name:
            self.diagnostics.append(Received(time.monotonic(), msg))

    # --- simulated time ---------------------------------------------------------------------

    def start_clock(self, base_ns: int) -> None:
        """Publish /clock every 10 ms from now on, running at wall speed from ``base_ns``."""
        self._sim_wall0 = time.monotonic()
        self._sim_base_ns = base_ns

    def sim_now_ns(self) -> int:
        """Return the simulated time the probe publishes now."""
        assert self._sim_base_ns is not None
        return self._sim_base_ns + int((time.monotonic() - self._sim_wall0) * NS)

    def _tick(self) -> None:
        if self._sim_base_ns is not None:
            self.clock_pub.publish(Clock(clock=ros_convert.ns_to_stamp(self.sim_now_ns())))

    # --- graph ------------------------------------------------------------------------------

    def wait_for_node(self) -> None:
        """Wait until the node's inputs and outputs are matched with the probe."""
        wait_for(lambda: (self.point_pub.get_subscription_count() > 0
                          and self.pose_pub.get_subscription_count() > 0
                          and self.plan_pub.get_subscription_count() > 0
                          and self.track_pub.get_subscription_count() > 0
                          and self.phases_pub.get_subscription_count() > 0
                          and self.series_sub.get_publisher_count() > 0
                          # The node builds these two only for a subscriber: each
                          # computation's must reach the probe (Probe.cycle pairs them).
                          and self.risk_sub.get_publisher_count() > 0
                          and self.markers_sub.get_publisher_count() > 0
                          and self.params.services_are_ready()),
                 what=f'{self.node_name} to be discovered')
        wait_for(lambda: self.alerts, what='the initial (transient-local) alert')

    def close(self) -> None:
        """Shut the probe down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._thread.join(5)

    # --- inputs -----------------------------------------------------------------------------

    def point(self, stamp_ns: int, position: Sequence[float], frame_id: str = 'map') -> None:
        """Publish a PointStamped sighting."""
        self.point_pub.publish(ros_convert.point_stamped_msg(frame_id, stamp_ns, position))

    def pose(self, stamp_ns: int, position: Sequence[float],
             covariance: Optional[np.ndarray] = None, frame_id: str = 'map') -> None:
        """Publish a PoseWithCovarianceStamped sighting."""
        self.pose_pub.publish(ros_convert.pose_with_covariance_msg(frame_id, stamp_ns, position,
                                                                   covariance))

    def track(self, track_id: str, stamp_ns: int, position: Sequence[float],
              covariance: Optional[np.ndarray] = None, frame_id: str = 'map') -> None:
        """Publish a track fix (nav_msgs/Odometry)."""
        self.track_pub.publish(ros_convert.odometry_msg(frame_id, stamp_ns, track_id, position,
                                                        covariance))

    def plan(self, msg: PathMsg) -> None:
        """Publish a flight plan."""
        self.plan_pub.publish(msg)

    def phases(self, msg: MultiDOFJointTrajectory) -> None:
        """Publish a flight plan of phases."""
        self.phases_pub.publish(msg)

    # --- outputs ----------------------------------------------------------------------------

    def series_arrays(self) -> List[Tuple[np.ndarray, np.ndarray]]:
        """Every received series as (t, probability)."""
        return [ros_convert.series_from_msg(r.msg) for r in list(self.series)]

    def wait_series(self, count: int, what: str = 'series') -> Tuple[np.ndarray, np.ndarray]:
        """Wait until ``count`` series arrived; return the last one."""
        wait_for(lambda: len(self.series) >= count, what=f'{what} (#{count})')
        return ros_convert.series_from_msg(self.series[count - 1].msg)

    def cycle(self, k: int) -> Cycle:
        """
        Return the outputs of the computation of the k-th track_status, once all have come.

        The node publishes collision_probability, track_risk and track_status in this order
        after every computation. Results are reliable, but the node keeps only its last 10, so
        a loaded probe can miss one of them: each status is paired with the next series and
        track_risk (in their order of arrival) that agree with it, with the same tracks and
        samples and a series that is the combination of the per-track ones.
        """
        while len(self._cycles) <= k:
            self._cycles[len(self._cycles)] = self._pair(len(self._cycles))
        return self._cycles[k]

    def _pair(self, k: int) -> Cycle:
        """Pair the k-th status with its series and track_risk (after the earlier pairs')."""
        wait_for(lambda: len(self.statuses) > k, what=f'the status of computation #{k + 1}')
        statuses = ros_convert.statuses_by_id(self.statuses[k].msg)
        combined = statuses.pop('')[2]

        def find() -> Optional[Tuple[int, int, Tuple[np.ndarray, np.ndarray], Any]]:
            for i in range(self._next_series, len(self.series)):
                series = self._parsed(self.series, i, ros_convert.series_from_msg)
                for j in range(self._next_risk, len(self.risks)):
                    risk = self._parsed(self.risks, j, ros_convert.track_risk_from_msg)
                    if _belong_together(combined, series, risk):
                        return i, j, series, risk
            return None
        i, j, series, (liftoff_ns, ids, t, each) = wait_for(
            find, what=f'the series and track_risk of computation #{k + 1}')
        self._next_series, self._next_risk = i + 1, j + 1
        return Cycle(series, liftoff_ns, ids, t, each, combined, statuses)

    def _parsed(self, store: List[Received], k: int, parse: Callable[[Any], Any]) -> Any:
        """
        Return message ``k`` of ``store`` parsed, each parsed once.

        Pairing after a flood reads hundreds of cycles: parsing every message left at every
        pair took tens of seconds, longer than a track's timeout.
        """
        key = (id(store), k)
        if key not in self._parsed_cache:
            self._parsed_cache[key] = parse(store[k].msg)
        return self._parsed_cache[key]

    def wait_answer(self, track_id: str, stamp_ns: int, start: int = 0,
                    what: str = '') -> Cycle:
        """Wait for the first computation from ``start`` on that answers this fix."""
        def find() -> Optional[Cycle]:
            for k in range(start, len(self.statuses)):
                cycle = self.cycle(k)
                if cycle.answers(track_id) == stamp_ns:
                    return cycle
            return None
        return wait_for(find, what=what or f'the answer to {track_id} at {stamp_ns}')

    def latest_diagnostics(self) -> Dict[str, str]:
        """Key-values of the latest diagnostics ({} if none yet)."""
        return ros_convert.diagnostic_values(self.diagnostics[-1].msg) if self.diagnostics \
            else {}

    def wait_node_time(self, ns: int) -> None:
        """Wait until the node's diagnostics are stamped ``ns`` or later (its clock)."""
        wait_for(lambda: self.diagnostics and ros_convert.stamp_to_ns(
            self.diagnostics[-1].msg.header.stamp) >= ns, what='the node clock')

    def fresh_diagnostics(self) -> Dict[str, str]:
        """Wait for diagnostics made after this call (the second new message); return them."""
        count = len(self.diagnostics)
        wait_for(lambda: len(self.diagnostics) >= count + 2, what='fresh diagnostics')
        return self.latest_diagnostics()

    def wait_diagnostic(self, key: str, predicate: Callable[[str], bool], what: str = ''
                        ) -> Dict[str, str]:
        """Wait for diagnostics whose ``key`` satisfies ``predicate``; return them."""
        def check() -> Optional[Dict[str, str]]:
            values = self.latest_diagnostics()
            return values if key in values and predicate(values[key]) else None
        return wait_for(check, what=what or f'diagnostics {key}')

    def refused(self, reason: str) -> int:
        """Return the node's latest count of refusals for ``reason`` (0: no diagnostics yet)."""
        return int(self.latest_diagnostics().get(f'refused.{reason}', '0'))

    def set_parameters(self, params: Sequence[Parameter]) -> List[Any]:
        """Set parameters on the node; return the SetParametersResult of each."""
        future = self.params.set_parameters(list(params))
        wait_for(future.done, what='set_parameters response')
        return list(future.result().results)

    def set_parameters_atomically(self, params: Sequence[Parameter]) -> Any:
        """Set parameters on the node all at once; return the SetParametersResult."""
        future = self.params.set_parameters_atomically(list(params))
        wait_for(future.done, what='set_parameters_atomically response')
        return future.result().result

    def get_parameters(self, names: Sequence[str]) -> List[Any]:
        """Get parameter values (rcl_interfaces ParameterValue) from the node."""
        future = self.params.get_parameters(list(names))
        wait_for(future.done, what='get_parameters response')
        return list(future.result().values)


# --- what the core predicts --------------------------------------------------------------------

@contextlib.contextmanager
def wall_clock_node(domain: int, log: Path, **params: Any) -> Iterator[Tuple[Any, Any, int]]:
    """
    Run the node on the wall clock with a departure 5 s ago; yield (node, probe, liftoff_ns).

    ``params`` are node parameters beside ``liftoff_time``; the node must stop cleanly.
    """
    liftoff_s = float(int(time.time()) - 5)
    probe = Probe(domain)
    node = NodeProcess(domain, {'liftoff_time': liftoff_s, **params}, log)
    try:
        probe.wait_for_node()
        yield node, probe, int(liftoff_s) * NS
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


def scenario_for(sightings: Sequence[Tuple[float, Sequence[float], Optional[np.ndarray]]],
                 waypoints: Optional[List[Dict[str, Any]]] = None,
                 overrides: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """
    Build the scenario file (as a dict) that ``drone-risk assess`` would evaluate.

    Built independently of the node's code: the default scenario file, ``overrides``
    (dotted keys), the flight plan as waypoints, and the sightings as (t, position,
    covariance or None).
    """
    data = yaml.safe_load((ROOT / 'config' / 'default_scenario.yaml').read_text())
    for dotted, value in (overrides or {}).items():
        node = data
        parts = dotted.split('.')
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    if waypoints is not None:
        data['aircraft'].pop('phases', None)
        data['aircraft']['waypoints'] = waypoints
    entries = []
    for t, position, covariance in sightings:
        entry: Dict[str, Any] = {'t': t, 'position': [float(v) for v in position]}
        if covariance is not None:
            entry['covariance'] = np.asarray(covariance, dtype=float).tolist()
        entries.append(entry)
    data['drone']['sightings'] = entries
    return data


def predicted(scenario: Dict[str, Any]) -> Any:
    """``drone-risk assess`` on the scenario: core.load_scenario + core.assess."""
    from drone_risk_ros.core import assess
    from drone_risk_ros import load_scenario
    return assess(load_scenario(scenario))


def assert_series_equal(got: Tuple[np.ndarray, np.ndarray], want: Any,
                        atol: float = 1e-12) -> None:
    """Assert that the node's series equals the core's assessment (t and P)."""
    t, p = got
    assert t.shape == want.t.shape, f'{t.size} samples, core has {want.t.size}'
    np.testing.assert_allclose(t, want.t, rtol=0, atol=atol)
    np.testing.assert_allclose(p, want.probability, rtol=0, atol=atol)
