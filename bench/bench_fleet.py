#!/usr/bin/env python3
"""
Benchmark drone_risk_node with several aircraft: pairs answered at 10 Hz, and the hold advice.

The node runs as its own process (wall clock, packaged defaults, hold advice at its defaults:
31 delays, 0 to 300 s in steps of 10 s, every 1 s). This process publishes ``--aircraft``
plans of phases (the first a departure held at the gate, lifting off in 200 s: it gets the
hold advice; the others arrivals on final) and streams ``--tracks`` tracks at ``--rate`` Hz for
``--seconds`` s. A pair (track, aircraft) fix is *answered* when that aircraft's
``aircraft_status`` names it in ``answers``; its latency runs from just before the fix's
``publish()`` to the arrival here of the first such status. Also: the interval between the
hold advice's ``computed_at``, and the node's CPU time per wall second (from /proc: above 1.0
means more than one core).

"core" is, in this process, the core's cost of one pair (``Assessor.updates`` of 4 sightings
against the departure, per sighting) and of one hold advice (``advise_hold`` of the tracks at
31 delays).

    .venv/bin/python bench/bench_fleet.py --aircraft 1 2 4 --tracks 5
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import threading
import time
from typing import Dict, List, Optional, Sequence, Tuple

from bench_report import machine, publish  # noqa: I100 - bench/ on path
from diagnostic_msgs.msg import DiagnosticArray
from drone_risk_ros import load_scenario
from drone_risk_ros.core import Assessor
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tools.demo import stop_process
from drone_risk_ros.tracking.fix_assessment import make_sighting
from drone_risk_ros.tracking.hold_advice import advise_hold
from drone_risk_ros.tracking.hold_advice import hold_delays
from drone_risk_ros.tracking.stamps import stamp_from_text
from drone_risk_ros.tracking.track_table import Fix
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from trajectory_msgs.msg import MultiDOFJointTrajectory

ROOT = Path(__file__).resolve().parents[1]
NS = 1_000_000_000
DEPARTURE = {'start': [0.0, 0.0, 0.0], 'phases': [
    {'duration': 30.0, 'speed': 0.0, 'acceleration': 2.5, 'heading': 45.0, 'climb': 0.0},
    {'duration': 60.0, 'speed': 75.0, 'acceleration': 0.0, 'heading': 45.0, 'climb': 8.0}]}
ARRIVAL = {'start': [-7000.0, 0.0, 340.0], 'phases': [
    {'duration': 100.0, 'speed': 75.0, 'acceleration': -0.2, 'heading': 0.0, 'climb': -3.0}]}
PLANS_QOS = QoSProfile(depth=64, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
STATUS_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def plan_msg(aircraft_id: str, plan: dict, start_ns: int) -> MultiDOFJointTrajectory:
    """Return a plan of phases named ``aircraft_id``."""
    return ros_convert.phases_msg('map', start_ns,
                                  load_scenario({'aircraft': plan}).aircraft.flight_plan,
                                  aircraft_id)


def position(track: int, i: int) -> Tuple[float, float, float]:
    """Return track ``track``'s i-th position: near both plans, drifting."""
    return (-2000.0 + 900.0 * track + 2.0 * i, 300.0 - 200.0 * track, 250.0)


class Probe:
    """Publishers of plans and fixes, recorders of aircraft_status and hold_advice."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node('bench_fleet', context=self.context)
        self.plans = self.node.create_publisher(MultiDOFJointTrajectory, 'flight_plan_phases',
                                                PLANS_QOS)
        self.tracks = self.node.create_publisher(Odometry, 'tracks', 100)
        self.lock = threading.Lock()
        self.first: Dict[Tuple[str, str, int], float] = {}
        self.computed: List[int] = []
        self.node.create_subscription(DiagnosticArray, 'aircraft_status', self._status,
                                      STATUS_QOS)
        self.node.create_subscription(DiagnosticArray, 'hold_advice', self._hold, STATUS_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _status(self, msg: DiagnosticArray) -> None:
        at = time.monotonic()
        with self.lock:
            for aircraft_id, (_, _, values) in ros_convert.statuses_by_id(msg).items():
                for answer in filter(None, values.get('answers', '').split(',')):
                    track, _, stamp = answer.rpartition('@')
                    self.first.setdefault((aircraft_id, track, stamp_from_text(stamp)), at)

    def _hold(self, msg: DiagnosticArray) -> None:
        with self.lock:
            for _, (_, _, values) in ros_convert.statuses_by_id(msg).items():
                self.computed.append(stamp_from_text(values['computed_at']))

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def close(self) -> None:
        self.executor.shutdown()
        self.thread.join(5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def node_cpu_s(pid: int) -> float:
    """Return the process's user + system CPU time (s)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def run(domain: int, aircraft: int, tracks: int, rate: float, seconds: float,
        threads: Optional[int] = None) -> dict:
    """Run one configuration (``threads``: compute_threads, None: the default)."""
    probe = Probe(domain)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    extra = ['-p', f'compute_threads:={threads}'] if threads is not None else []
    proc = subprocess.Popen([sys.executable, '-m', 'drone_risk_ros.ros.node', '--ros-args',
                             '-p', f'max_aircraft:={max(aircraft, 1)}', '-p',
                             'track_timeout:=2.0'] + extra, cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60.0
        while probe.tracks.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.1)
        now = probe.now_ns()
        ids = ['DEP'] + [f'ARR{k}' for k in range(1, aircraft)]
        for k, aircraft_id in enumerate(ids):
            probe.plans.publish(plan_msg(aircraft_id, DEPARTURE, now + 200 * NS) if k == 0
                                else plan_msg(aircraft_id, ARRIVAL, now - NS))
        time.sleep(3.0)
        sent: Dict[Tuple[str, int], float] = {}
        cpu0, wall0 = node_cpu_s(proc.pid), time.monotonic()
        period, i = 1.0 / rate, 0
        while time.monotonic() - wall0 < seconds:
            tick = wall0 + i * period
            time.sleep(max(0.0, tick - time.monotonic()))
            stamp = probe.now_ns()
            for t in range(tracks):
                sent[(f'd{t}', stamp + t)] = time.monotonic()
                probe.tracks.publish(ros_convert.odometry_msg('map', stamp + t, f'd{t}',
                                                              position(t, i)))
            i += 1
        cpu = (node_cpu_s(proc.pid) - cpu0) / (time.monotonic() - wall0)
        time.sleep(2.0)
        with probe.lock:
            first, computed = dict(probe.first), list(probe.computed)
        answered, lat = 0, []
        for aircraft_id in ids:
            for (track, stamp), at in sent.items():
                got = first.get((aircraft_id, track, stamp))
                if got is not None:
                    answered += 1
                    lat.append((got - at) * 1e3)
        intervals = np.diff(sorted(set(computed))) / NS if len(set(computed)) > 1 else []
        return {'aircraft': aircraft, 'tracks': tracks, 'pairs': aircraft * tracks,
                'answered': answered / (len(sent) * aircraft),
                'latency_ms_median': float(np.median(lat)) if lat else float('nan'),
                'latency_ms_p95': float(np.percentile(lat, 95)) if lat else float('nan'),
                'hold_interval_s_median': float(np.median(intervals)) if len(intervals)
                else float('nan'),
                'hold_interval_s_max': float(np.max(intervals)) if len(intervals)
                else float('nan'),
                'node_cpu': cpu, 'load': os.getloadavg()}
    finally:
        stop_process(proc, 15.0)
        probe.close()


def core_costs(tracks: int) -> Tuple[float, float]:
    """Return the core's ms per pair fix (batches of 4) and ms per hold advice (31 delays)."""
    scenario = load_scenario({'aircraft': DEPARTURE})
    assessor = Assessor(scenario)
    cov = scenario.drone.sighting_covariance
    sightings = [make_sighting(-100.0 + 0.1 * k, position(k % tracks, k), None, cov)
                 for k in range(40)]
    assessor.updates(sightings[:4])
    t0 = time.perf_counter()
    for k in range(0, 40, 4):
        assessor.updates(sightings[k:k + 4])
    pair_ms = (time.perf_counter() - t0) * 1e3 / 40
    fixes = [(f'd{t}', Fix(int(-100 * NS) + t, np.array(position(t, 0)), None))
             for t in range(tracks)]
    delays = hold_delays(300.0, 10.0)
    advise_hold(assessor, 0, fixes, delays, 0.005)
    t0 = time.perf_counter()
    for _ in range(3):
        advise_hold(assessor, 0, fixes, delays, 0.005)
    return pair_ms, (time.perf_counter() - t0) * 1e3 / 3


SECTION = '## Several aircraft'


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the configurations, print one line each; optionally record the section."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--aircraft', type=int, nargs='+', default=[1, 2, 4])
    parser.add_argument('--tracks', type=int, default=5)
    parser.add_argument('--rate', type=float, default=10.0)
    parser.add_argument('--seconds', type=float, default=15.0)
    parser.add_argument('--domain', type=int, default=201 + os.getpid() % 30)
    parser.add_argument('--compute-threads', type=int, metavar='N',
                        help="the node's compute_threads (default: the node's default)")
    parser.add_argument('--record', type=Path, help='markdown file whose section to replace')
    args = parser.parse_args(argv)
    info = machine()
    pair_ms, hold_ms = core_costs(args.tracks)
    lines = [f'core: {pair_ms:.1f} ms per pair fix (batches of 4); {hold_ms:.0f} ms per hold '
             f'advice ({args.tracks} tracks x 31 delays)']
    print(lines[0], flush=True)
    runs = []
    for aircraft in args.aircraft:
        r = run(args.domain, aircraft, args.tracks, args.rate, args.seconds,
                args.compute_threads)
        runs.append(r)
        print(_line(r, args.rate, args.compute_threads), flush=True)
    publish(SECTION, _section(info, args, lines[0], runs), args.record, 'fleet',
            {'rate_hz': args.rate, 'compute_threads': args.compute_threads, 'runs': runs})
    return 0


def _line(r: dict, rate: float, threads: Optional[int]) -> str:
    return (f"compute_threads {threads or 'default'}: {r['aircraft']} aircraft x "
            f"{r['tracks']} tracks = {r['pairs']} pairs at {rate:g} Hz: answered "
            f"{r['answered']:.1%}, latency median {r['latency_ms_median']:.0f} ms, p95 "
            f"{r['latency_ms_p95']:.0f} ms; hold advice every "
            f"{r['hold_interval_s_median']:.2f} s (max {r['hold_interval_s_max']:.2f} s); node "
            f"CPU {r['node_cpu']:.2f} cores; load {', '.join(f'{x:.2f}' for x in r['load'])}")


def _section(info: dict, args: argparse.Namespace, core_line: str, runs: List[dict]) -> str:
    """Return the markdown section of this run."""
    threads = args.compute_threads or 'the default'
    rows = [f"| {r['aircraft']} x {r['tracks']} | {r['answered']:.1%} | "
            f"{r['latency_ms_median']:.0f} / {r['latency_ms_p95']:.0f} ms | "
            f"{r['hold_interval_s_median']:.2f} s (max {r['hold_interval_s_max']:.2f} s) | "
            f"{r['node_cpu']:.2f} | {', '.join(f'{x:.2f}' for x in r['load'])} |"
            for r in runs]
    return '\n'.join([
        SECTION, '',
        f'`bench/bench_fleet.py` ({info["date"]}): {info["cpu"]}, {info["cores"]} cores '
        f'(shared; load average at start {info["load"]}), Python {info["python"]}, numpy '
        f'{info["numpy"]}. The node with compute_threads {threads}, hold advice at its '
        f'defaults; {args.tracks} tracks at {args.rate:g} Hz for {args.seconds:g} s against '
        'each number of aircraft (the first a departure held at the gate). In this process, '
        f'{core_line}.', '',
        '| aircraft x tracks | pair fixes answered | latency median / p95 | hold advice '
        'every | node CPU [cores] | load during the run |',
        '|---|---:|---:|---|---:|---|', *rows, ''])


if __name__ == '__main__':
    sys.exit(main())
