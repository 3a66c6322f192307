#!/usr/bin/env python3
"""
Benchmark drone_risk_node: sighting-to-series latency across processes, and memory.

The node runs as its own process on the default configuration (wall clock, liftoff a few
seconds before each run). A probe process (this one) publishes PointStamped sightings at a
fixed rate and times each ``collision_probability`` series from the publication of the
sighting it answers (matched by its first time, the sighting's time since liftoff) to its
arrival. At rates above the node's computation rate the node coalesces (it answers the
newest sighting only): the answered fraction says how many got their own series.
For reference the same sightings are assessed in this process with ``core.assess``
(the node's computation without ROS).

Memory: the node's RSS (/proc/<pid>/status) sampled during a long stream of sightings at
10 Hz, with a new flight plan (a new departure) every 50 s.

    .venv/bin/python bench/bench_node_latency.py                 # ~3 min
    .venv/bin/python bench/bench_node_latency.py --rss-seconds 900 --update-docs
"""

import argparse
import dataclasses
import os
from pathlib import Path
import re
import subprocess
import sys
import threading
import time
from typing import Dict, List, Optional, Tuple

from drone_risk_ros import ros_convert
from drone_risk_ros.core import assess
from drone_risk_ros.core import load_scenario
from drone_risk_ros.demo import stop_process
from drone_risk_ros.ros_convert import LATCHED_QOS
from drone_risk_ros.ros_convert import RESULT_QOS
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path as PathMsg
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import Float64MultiArray

from bench_report import machine, replace_section  # noqa: I100 - bench/ is on sys.path

ROOT = Path(__file__).resolve().parents[1]
NS = 1_000_000_000
SECTION = '## Node latency'


class Probe:
    """Publishes sightings and plans, records series arrivals (own context, own thread)."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node('bench_probe', context=self.context)
        self.sight_pub = self.node.create_publisher(PointStamped, 'sightings', 10)
        self.plan_pub = self.node.create_publisher(PathMsg, 'flight_plan', LATCHED_QOS)
        self.arrivals: List[Tuple[float, float]] = []   # (perf_counter, series t[0])
        self.sub = self.node.create_subscription(Float64MultiArray, 'collision_probability',
                                                 self._on_series, RESULT_QOS)
        self.params = AsyncParameterClient(self.node, '/drone_risk')
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # noqa: B902 - ends with the context
            pass

    def _on_series(self, msg: Float64MultiArray) -> None:
        now = time.perf_counter()
        self.arrivals.append((now, float(msg.data[0]) if len(msg.data) else float('nan')))

    def set_liftoff(self, liftoff_ns: int) -> None:
        """Set the node's liftoff_time parameter (the default flight plan's liftoff)."""
        future = self.params.set_parameters([Parameter('liftoff_time',
                                                       value=liftoff_ns / NS)])
        deadline = time.monotonic() + 30.0
        while not future.done():
            if time.monotonic() > deadline:
                raise RuntimeError('no answer to set_parameters')
            time.sleep(0.01)
        result = future.result().results[0]
        if not result.successful:
            raise RuntimeError(result.reason)

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def wait_matched(self, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while (self.sight_pub.get_subscription_count() == 0
               or self.plan_pub.get_subscription_count() == 0
               or self.sub.get_publisher_count() == 0
               or not self.params.services_are_ready()):
            if time.monotonic() > deadline:
                raise RuntimeError('the node was not discovered')
            time.sleep(0.05)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def start_node(domain: int, liftoff_s: float) -> subprocess.Popen:
    """Start drone_risk_node (default configuration, wall clock)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return subprocess.Popen(
        [sys.executable, '-m', 'drone_risk_ros.node', '--ros-args', '-p',
         f'liftoff_time:={liftoff_s!r}', '--log-level', 'error'],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def rss_mb(pid: int) -> float:
    """Return the resident set size of a process in MB."""
    text = Path(f'/proc/{pid}/status').read_text()
    return int(re.search(r'VmRSS:\s+(\d+) kB', text).group(1)) / 1024.0


def sighting_position(i: int) -> Tuple[float, float, float]:
    """Return fix ``i`` of a drone flying at 20 m/s from the paper's (1800, 1500, 500)."""
    k = i % 600
    return (1800.0 - 1.2 * k, 1500.0 - 1.0 * k, 500.0 - 0.2 * k)


@dataclasses.dataclass
class LatencyResult:
    plan: str
    rate_hz: float
    sent: int
    answered: int
    latency_ms: np.ndarray
    core_ms: np.ndarray


def default_plan_path(liftoff_ns: int) -> PathMsg:
    """Build the default take-off as a Path, 1 s waypoints, lifting off at ``liftoff_ns``."""
    plan = load_scenario({}).aircraft.flight_plan
    t = np.arange(0.0, plan.end_time, 1.0)
    return ros_convert.path_msg('map', [liftoff_ns + int(x) * NS for x in t], plan.position(t),
                                plan.velocity(t))


def measure_latency(probe: Probe, plan: str, rate_hz: float, seconds: float, warmup: int = 3
                    ) -> 'LatencyResult':
    """
    Publish at ``rate_hz`` for ``seconds``; match series to the sightings they answer.

    ``plan``: 'default' (the scenario's 4 phases, liftoff set by parameter) or 'path' (a
    flight_plan Path of the same take-off with 1 s waypoints).
    """
    # A departure that lifted off 2 s ago: the run stays well within its 70 s. Whole
    # seconds, so that the liftoff_time parameter (a double) holds it exactly.
    liftoff_ns = (probe.now_ns() // NS - 2) * NS
    waypoints = None
    if plan == 'default':
        probe.set_liftoff(liftoff_ns)
    else:
        path = default_plan_path(liftoff_ns)
        probe.plan_pub.publish(path)
        waypoints = ros_convert.waypoints_from_path(*ros_convert.path_fields(path)[2:])[1]
    time.sleep(1.0)
    sent: Dict[float, Tuple[float, Tuple[float, float, float]]] = {}
    for i in range(warmup):   # first computations (imports, caches) are not measured
        stamp = probe.now_ns()
        probe.sight_pub.publish(ros_convert.point_stamped_msg('map', stamp, sighting_position(i)))
        time.sleep(0.5)
    probe.arrivals.clear()
    count = int(rate_hz * seconds)
    start = time.perf_counter()
    for i in range(count):
        delay = start + i / rate_hz - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        stamp = probe.now_ns()
        position = sighting_position(i)
        t = round((stamp - liftoff_ns) / NS, 9)
        sent[t] = (time.perf_counter(), position)
        probe.sight_pub.publish(ros_convert.point_stamped_msg('map', stamp, position))
    time.sleep(1.0)
    latencies = []
    for arrival, t0 in list(probe.arrivals):
        key = round(t0, 9)
        if key in sent:
            latencies.append((arrival - sent[key][0]) * 1e3)
    # The node's computation alone, in this process, for a sample of the same sightings.
    aircraft = {'aircraft': {'waypoints': waypoints}} if waypoints else {}
    core = []
    for t, (_, position) in list(sent.items())[:: max(1, len(sent) // 30)]:
        scenario = load_scenario(dict(aircraft, drone={
            'sightings': [{'t': t, 'position': list(position)}]}))
        t0 = time.perf_counter()
        assess(scenario)
        core.append((time.perf_counter() - t0) * 1e3)
    return LatencyResult(plan, rate_hz, count, len(latencies), np.array(latencies),
                         np.array(core))


def measure_memory(probe: Probe, pid: int, seconds: float, rate_hz: float = 10.0,
                   cycle_s: float = 50.0) -> List[Tuple[float, float, int]]:
    """Stream sightings, a new departure every ``cycle_s``; sample (time, RSS MB, series)."""
    samples = []
    start = time.perf_counter()
    next_sample = start
    i = 0
    cycle_start = -1e9
    while True:
        now = time.perf_counter()
        if now - start >= seconds:
            break
        if now - cycle_start >= cycle_s:
            cycle_start = now
            liftoff_ns = probe.now_ns() - 2 * NS
            probe.plan_pub.publish(default_plan_path(liftoff_ns))
        if now >= next_sample:
            samples.append((now - start, rss_mb(pid), len(probe.arrivals)))
            next_sample += 5.0
        probe.sight_pub.publish(ros_convert.point_stamped_msg('map', probe.now_ns(),
                                                              sighting_position(i)))
        i += 1
        delay = start + i / rate_hz - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    samples.append((time.perf_counter() - start, rss_mb(pid), len(probe.arrivals)))
    return samples


def report(results: List[LatencyResult], memory: List[Tuple[float, float, int]],
           machine_line: str) -> str:
    """Format the markdown section."""
    lines = [SECTION, '',
             f'`bench/bench_node_latency.py`, {time.strftime("%Y-%m-%d")}. Machine: '
             f'{machine_line}.', '',
             'Sighting-to-series latency: from `publish()` of a PointStamped in one process to '
             'the arrival of the `collision_probability` series that answers it in the same '
             'process, through drone_risk_node in another (default configuration: 70 s '
             'horizon, 0.1 s step). Flight plan: the default 4 phases, or the same take-off '
             'received as a `flight_plan` Path with 1 s waypoints (70 segments, like the '
             'bags in test/data). "core" is `core.assess` alone for a sample of the same '
             'sightings and plan, in one process: the part of the latency that is '
             "computation. Above the node's computation rate the node coalesces: "
             '"answered" counts the sightings that got a series of their own.', '',
             '| flight plan | rate | sightings | answered | latency p50 | latency p99 | max '
             '| core p50 | core p99 |',
             '|---|---|---|---|---|---|---|---|---|']
    names = {'default': 'default (4 phases)', 'path': 'Path, 1 s waypoints'}
    for r in results:
        lat = r.latency_ms if r.latency_ms.size else np.array([np.nan])
        lines.append(
            f'| {names[r.plan]} | {r.rate_hz:g} Hz | {r.sent} '
            f'| {r.answered} ({100 * r.answered / r.sent:.0f} %) '
            f'| {np.percentile(lat, 50):.1f} ms | {np.percentile(lat, 99):.1f} ms '
            f'| {np.max(lat):.1f} ms | {np.percentile(r.core_ms, 50):.1f} ms '
            f'| {np.percentile(r.core_ms, 99):.1f} ms |')
    t = np.array([m[0] for m in memory])
    rss = np.array([m[1] for m in memory])
    settled = t >= min(60.0, t[-1] / 2)
    slope = (np.polyfit(t[settled], rss[settled], 1)[0] * 3600.0
             if settled.sum() >= 3 else float('nan'))
    lines += ['', f'Node memory over a {t[-1]:.0f} s stream (10 Hz sightings, a new flight '
              f'plan every 50 s, {memory[-1][2]} series published): RSS {rss[0]:.1f} MB at '
              f'the start, {rss[settled][0]:.1f} MB after {t[settled][0]:.0f} s, '
              f'{rss[-1]:.1f} MB at the end (max {rss.max():.1f} MB); trend after the first '
              f'minute {slope:+.1f} MB/hour.', '']
    return '\n'.join(lines)


def main(argv: Optional[List[str]] = None) -> int:
    """Run the benchmark and print (or write) the markdown section."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0,
                        help='duration of each latency run (default 20)')
    parser.add_argument('--rss-seconds', type=float, default=120.0,
                        help='duration of the memory run (default 120)')
    parser.add_argument('--update-docs', action='store_true',
                        help='write the section into docs/benchmarks.md')
    parser.add_argument('--domain', type=int, default=201 + os.getpid() % 30)
    args = parser.parse_args(argv)
    info = machine()
    machine_line = (f'{info["cpu"]}, {info["cores"]} logical CPUs (shared; load average '
                    f'{info["load"]} at start), Linux {info["linux"]}, Python '
                    f'{info["python"]}, rclpy (Jazzy wheels) with rmw_fastrtps_cpp')
    liftoff_s = float(int(time.time()) - 5)
    probe = Probe(args.domain)
    node = start_node(args.domain, liftoff_s)
    try:
        probe.wait_matched()
        results = []
        for plan in ('default', 'path'):   # the default plan only until a Path arrives
            for rate in (10.0, 100.0):
                results.append(measure_latency(probe, plan, rate, args.seconds))
                r = results[-1]
                print(f'{plan} {rate:g} Hz: {r.answered}/{r.sent} answered, p50 '
                      f'{np.percentile(r.latency_ms, 50) if r.answered else np.nan:.1f} ms',
                      file=sys.stderr, flush=True)
        memory = measure_memory(probe, node.pid, args.rss_seconds)
    finally:
        probe.close()
        stop_process(node, 15.0)
    section = report(results, memory, machine_line)
    print(section)
    if args.update_docs:
        replace_section(ROOT / 'docs' / 'benchmarks.md', SECTION, section)
    return 0


if __name__ == '__main__':
    sys.exit(main())
