#!/usr/bin/env python3
"""
Benchmark drone_risk_node: fix-to-series latency across processes, with tracks, and memory.

The node runs as its own process (wall clock, packaged defaults but ``track_timeout`` 2 s, so
that the tracks of one run are gone before the next). This process publishes track fixes
(nav_msgs/Odometry on ``tracks``) and receives the node's outputs; a fix's latency runs from
just before its ``publish()`` to the arrival here of the ``collision_probability`` series of
the computation that answers it. The answer is found through ``track_status`` (the
``answers_stamp`` of the fix's track; the k-th status belongs with the k-th series), never
through the series' first time, which is the first sample at or after the newest fix.

Runs (each ``--seconds`` long, after a departure of its own and a warm-up):

- one track at 10 Hz and at 100 Hz, the departure a 70-waypoint Path (the default take-off
  every second) or the default scenario's phases; "answered" is the fraction of fixes that
  got a series of their own (the node queues up to 16 fixes per track, each for up to
  0.25 s, beyond which it coalesces: drops the oldest);
- 1, 5 and 20 live tracks at 10 Hz each, on the phases;
- memory: the node's RSS (/proc) over ``--rss-seconds`` of 5 tracks at 10 Hz, their ids
  renewed every 20 s (the old ones time out) and a new departure every 50 s, Path and phases
  in turn.

"core" is the node's computation alone (``core.Assessor.update`` of a warm Assessor) for a
sample of the same fixes, in this process. The figures go to bench/results/node_latency.json
(for bench_targets.py) and, with ``--record FILE``, to that file's section "## Node latency".

    .venv/bin/python bench/bench_node_latency.py                      # ~6 min
    .venv/bin/python bench/bench_node_latency.py --record docs/benchmarks.md
"""

import argparse
import dataclasses
import gc
import json
import os
from pathlib import Path
import subprocess
import sys
import threading
import time
from typing import Dict, List, Optional, Sequence, Tuple

from bench_report import machine, replace_section, RESULTS  # noqa: I100 - bench/ is on sys.path
from diagnostic_msgs.msg import DiagnosticArray
from drone_risk_ros import load_scenario
from drone_risk_ros.core import Assessor
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.ros.convert import LATCHED_QOS
from drone_risk_ros.ros.convert import RESULT_QOS
from drone_risk_ros.tools.demo import stop_process
from drone_risk_ros.tools.monitor import Pairing
from drone_risk_ros.tracking.fix_assessment import make_sighting
from drone_risk_ros.tracking.stamps import stamp_from_text
from drone_risk_ros.tracking.stamps import stamp_text
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory

ROOT = Path(__file__).resolve().parents[1]
NS = 1_000_000_000
SECTION = '## Node latency'
PATH_PLAN, PHASES_PLAN = 'Path (70 waypoints)', 'phases (default)'
TRACK_TIMEOUT_S = 2.0
WARMUP_S = 1.5
#: The fix positions of 20 drones at t = 0: the paper's intruder and others around the
#: climb-out path, 1 to 3.5 km from the runway; each flies at 15 m/s towards the runway.
STARTS = [(1800.0, 1500.0, 500.0)] + [
    (r * np.cos(a), r * np.sin(a), 100.0 + 20.0 * k)
    for k, (r, a) in enumerate(zip(np.linspace(1000.0, 3500.0, 19),
                                   np.radians(np.linspace(10.0, 80.0, 19))))]


def fix_position(track: int, i: int, rate_hz: float) -> Tuple[float, float, float]:
    """Return fix ``i`` of drone ``track``: one every 1/rate_hz s, back at its start every 60 s."""
    x, y, z = STARTS[track % len(STARTS)]
    flown = 15.0 * ((i / rate_hz) % 60.0)
    d = float(np.hypot(x, y))
    return (x - flown * x / d, y - flown * y / d, z)


@dataclasses.dataclass
class Cycle:
    """One computation as received: its series' arrival, and the fix each track answers."""

    arrival: float
    answers: Dict[str, int]
    liftoff: str


class Probe:
    """Publishes fixes and plans, records the node's series and statuses (own context)."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node('bench_probe', context=self.context)
        self.track_pub = self.node.create_publisher(Odometry, 'tracks', 100)
        self.path_pub = self.node.create_publisher(PathMsg, 'flight_plan', LATCHED_QOS)
        self.phases_pub = self.node.create_publisher(MultiDOFJointTrajectory,
                                                     'flight_plan_phases', LATCHED_QOS)
        # Both topics' messages in the order they arrived, with the time (cheap callbacks:
        # the parsing is done later, outside the timed path).
        self.events: List[Tuple[float, bool, object]] = []
        self.series_sub = self.node.create_subscription(
            Float64MultiArray, 'collision_probability',
            lambda m: self.events.append((time.perf_counter(), True, m)), RESULT_QOS)
        self.node.create_subscription(
            DiagnosticArray, 'track_status',
            lambda m: self.events.append((time.perf_counter(), False, m)), RESULT_QOS)
        # The node's own counters (its 1 Hz status): how many fixes reached it.
        self.counters: List[Tuple[float, Dict[str, str]]] = []
        self.node.create_subscription(
            DiagnosticArray, '/diagnostics', lambda m: self.counters.append(
                (time.perf_counter(), ros_convert.diagnostic_values(m))), RESULT_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._parsed: List[Cycle] = []
        self._read = 0
        self._pairing = Pairing()
        self._arrival: Dict[int, float] = {}
        self.unpaired = 0      # statuses whose series never came (lost or not yet here)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # noqa: B902 - ends with the context
            pass

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def wait_matched(self, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while (self.track_pub.get_subscription_count() == 0
               or self.path_pub.get_subscription_count() == 0
               or self.phases_pub.get_subscription_count() == 0
               or self.series_sub.get_publisher_count() == 0):
            if time.monotonic() > deadline:
                raise RuntimeError('the node was not discovered')
            time.sleep(0.05)

    def fix_counts(self, timeout: float = 10.0) -> Tuple[int, int]:
        """Return the node's counts of fixes received and coalesced (its next status)."""
        after = time.perf_counter()
        deadline = after + timeout
        while not self.counters or self.counters[-1][0] <= after:
            if time.perf_counter() > deadline:
                raise RuntimeError("no status of the node's counters")
            time.sleep(0.05)
        values = self.counters[-1][1]
        return int(values['received']), int(values['coalesced'])

    def fix(self, track_id: str, stamp_ns: int, position: Sequence[float]) -> None:
        self.track_pub.publish(ros_convert.odometry_msg('map', stamp_ns, track_id, position))

    def cycles(self) -> List[Cycle]:
        """
        Return the computations received so far, in order.

        A computation's status and series are paired by content (the monitor's Pairing), so
        that a message lost on one topic (results are reliable but keep only the last 10)
        cannot shift the pairs.
        """
        events, self._read = self.events[self._read:], len(self.events)
        for arrival, is_series, msg in events:
            if is_series:
                series = ros_convert.series_from_msg(msg)
                self._arrival[id(series)] = arrival
                done = self._pairing.add_series(series)
            else:
                done = self._pairing.add_status(ros_convert.statuses_by_id(msg))
            for statuses, paired in done:
                self._add(statuses, paired)
        return self._parsed

    def _add(self, statuses: dict, series: Optional[tuple]) -> None:
        if series is None:
            self.unpaired += 1
            return
        combined = statuses.pop('')[2]
        answers = {name: stamp_from_text(v[2]['answers_stamp'])
                   for name, v in statuses.items() if v[2].get('answers_stamp')}
        self._parsed.append(Cycle(self._arrival.pop(id(series)), answers,
                                  combined['liftoff_stamp']))

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def start_node(domain: int, log: Optional[Path] = None, threads: Optional[int] = None
               ) -> subprocess.Popen:
    """Start drone_risk_node (packaged defaults, wall clock, short track timeout)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    args = [sys.executable, '-m', 'drone_risk_ros.ros.node', '--ros-args', '-p',
            f'track_timeout:={TRACK_TIMEOUT_S!r}', '--log-level', 'warn' if log else 'error']
    if threads is not None:
        args += ['-p', f'compute_threads:={threads}']
    if log is None:
        return subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    with open(log, 'w') as out:          # the node writes to its own copy of the file
        return subprocess.Popen(args, cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT)


def node_cpu_s(pid: int) -> float:
    """Return the CPU time (user + system, s) the process has used."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def rss_mb(pid: int) -> float:
    """Return the resident set size of a process in MB."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024.0
    raise RuntimeError(f'no VmRSS for process {pid}')


# --- departures --------------------------------------------------------------------------------

def path_plan(liftoff_ns: int) -> PathMsg:
    """Build the default take-off as a Path of 70 waypoints, one a second from liftoff."""
    plan = load_scenario({}).aircraft.flight_plan
    t = np.arange(70.0)
    return ros_convert.path_msg('map', [liftoff_ns + int(x) * NS for x in t], plan.position(t),
                                plan.velocity(t))


def plan_scenario(plan: str) -> dict:
    """Return the scenario file the node's departure amounts to (for the core reference)."""
    if plan == PHASES_PLAN:
        return {}
    msg = path_plan(0)
    _, waypoints = ros_convert.waypoints_from_path(*ros_convert.path_fields(msg)[2:])
    return {'aircraft': {'waypoints': waypoints}}


def depart(probe: Probe, plan: str) -> int:
    """Publish a departure that lifted off 2 s ago (whole seconds); return its liftoff."""
    liftoff_ns = (probe.now_ns() // NS - 2) * NS
    if plan == PATH_PLAN:
        probe.path_pub.publish(path_plan(liftoff_ns))
    else:
        probe.phases_pub.publish(ros_convert.phases_msg(
            'map', liftoff_ns, load_scenario({}).aircraft.flight_plan))
    return liftoff_ns


# --- one run -----------------------------------------------------------------------------------

@dataclasses.dataclass
class Run:
    """What one run measured."""

    plan: str
    rate_hz: float
    tracks: int
    sent: int
    latency_ms: np.ndarray
    core_ms: np.ndarray
    node_cpu: float        # node CPU time / wall time during the run
    received: int          # of the sent fixes, those that reached the node ...
    coalesced: int         # ... and that it dropped unassessed from a full or stale queue
    pause_ms: float        # the longest pause of the sender between two fixes

    @property
    def answered(self) -> float:
        return self.latency_ms.size / self.sent if self.sent else float('nan')

    def row(self) -> dict:
        lat = self.latency_ms if self.latency_ms.size else np.array([np.nan])
        return {'plan': self.plan, 'rate_hz': self.rate_hz, 'tracks': self.tracks,
                'p50_ms': float(np.percentile(lat, 50)), 'p99_ms': float(np.percentile(lat, 99)),
                'answered': self.answered, 'sent': self.sent, 'received': self.received,
                'coalesced': self.coalesced, 'pause_ms': self.pause_ms}


Sent = Dict[Tuple[str, int], Tuple[float, Tuple[float, float, float]]]


def stream(probe: Probe, ids: Sequence[str], rate_hz: float, seconds: float) -> Sent:
    """Publish fixes of every track at ``rate_hz``, staggered; return them with their times."""
    schedule = sorted((i / rate_hz + k / (rate_hz * len(ids)), k, i)
                      for k in range(len(ids)) for i in range(int(seconds * rate_hz)))
    sent: Sent = {}
    start = time.perf_counter()
    for at, k, i in schedule:
        delay = start + at - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        stamp, position = probe.now_ns(), fix_position(k, i, rate_hz)
        sent[ids[k], stamp] = (time.perf_counter(), position)
        probe.fix(ids[k], stamp, position)
    return sent


def longest_pause_ms(sent: Sent) -> float:
    """Return the longest time between two consecutive fixes sent (ms)."""
    times = np.sort([when for when, _ in sent.values()])
    return float(np.max(np.diff(times), initial=0.0)) * 1e3


def paced_stream(probe: Probe, ids: Sequence[str], rate_hz: float, seconds: float) -> Sent:
    """
    Run :func:`stream` with this process's cyclic collector off.

    A full collection of the messages received so far stalls the sender for 0.1-0.2 s, which
    then sends the overdue fixes at once: a burst a detection stack would not send.
    """
    gc.collect()
    gc.disable()
    try:
        return stream(probe, ids, rate_hz, seconds)
    finally:
        gc.enable()


def latencies(cycles: Sequence[Cycle], sent: Sent) -> np.ndarray:
    """Return the latency (ms) of every sent fix that got a series of its own."""
    seen: Dict[Tuple[str, int], float] = {}
    for cycle in cycles:
        for key in cycle.answers.items():
            if key in sent and key not in seen:
                seen[key] = (cycle.arrival - sent[key][0]) * 1e3
    return np.array(list(seen.values()))


def wait_answers(probe: Probe, last: Dict[str, int], timeout: float = 10.0) -> None:
    """Wait (bounded) until the last fix of every track is answered."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        answered = {k: v for c in probe.cycles() for k, v in c.answers.items()}
        if all(answered.get(k) == v for k, v in last.items()):
            return
        time.sleep(0.05)


def core_reference(plan: str, liftoff_ns: int, sent: Sent, samples: int = 30) -> np.ndarray:
    """Time the node's computation alone for a sample of the fixes: warm Assessor.update."""
    scenario = load_scenario(plan_scenario(plan))
    assessor = Assessor(scenario)
    keys = list(sent)[:: max(1, len(sent) // samples)]
    times = []
    for n, key in enumerate(keys):
        sighting = make_sighting((key[1] - liftoff_ns) / NS, sent[key][1], None,
                                 scenario.drone.sighting_covariance)
        t0 = time.perf_counter()
        assessor.update(sighting)
        if n:                       # the first builds the CA's grid: the node's warm-up
            times.append((time.perf_counter() - t0) * 1e3)
    return np.array(times)


def measure(probe: Probe, pid: int, plan: str, rate_hz: float, tracks: int, seconds: float,
            tag: str) -> Run:
    """One run: wait out the old tracks, depart, warm up, stream, collect."""
    time.sleep(TRACK_TIMEOUT_S + 1.5)               # timeout + the node's 1 s timer
    liftoff_ns = depart(probe, plan)
    ids = [f'{tag}-{k}' for k in range(tracks)]
    stream(probe, ids, min(rate_hz, 10.0), WARMUP_S)   # imports, caches, the plan's grid
    time.sleep(0.5)
    received0, coalesced0 = probe.fix_counts()
    start, cpu0, wall0 = len(probe.cycles()), node_cpu_s(pid), time.perf_counter()
    sent = paced_stream(probe, ids, rate_hz, seconds)
    wait_answers(probe, dict(sent.keys()))          # track id -> its last stamp
    cpu = (node_cpu_s(pid) - cpu0) / (time.perf_counter() - wall0)
    received1, coalesced1 = probe.fix_counts()
    cycles = probe.cycles()[start:]
    if any(c.liftoff != stamp_text(liftoff_ns) for c in cycles):
        raise RuntimeError("a computation on another departure than this run's")
    return Run(plan, rate_hz, tracks, len(sent), latencies(cycles, sent),
               core_reference(plan, liftoff_ns, sent), cpu, received1 - received0,
               coalesced1 - coalesced0, longest_pause_ms(sent))


# --- memory ------------------------------------------------------------------------------------

def measure_memory(probe: Probe, pid: int, seconds: float, tracks: int = 5,
                   rate_hz: float = 10.0) -> List[Tuple[float, float, int]]:
    """Stream tracks, ids renewed every 20 s, a new departure every 50 s; sample the RSS."""
    samples: List[Tuple[float, float, int]] = []
    plans = [PHASES_PLAN, PATH_PLAN]
    start = time.perf_counter()
    i = 0
    while True:
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            break
        if i % int(50 * rate_hz) == 0:
            depart(probe, plans[(i // int(50 * rate_hz)) % 2])
        if i % int(5 * rate_hz) == 0:
            samples.append((elapsed, rss_mb(pid), len(probe.cycles())))
        for k in range(tracks):
            probe.fix(f'mem{int(elapsed // 20)}-{k}', probe.now_ns(), fix_position(k, i, rate_hz))
        i += 1
        delay = start + i / rate_hz - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    samples.append((time.perf_counter() - start, rss_mb(pid), len(probe.cycles())))
    return samples


def memory_summary(samples: Sequence[Tuple[float, float, int]], computed: int) -> dict:
    """Summarise the RSS samples: start, middle, end, trend; flat = at most 1 MB more."""
    t = np.array([s[0] for s in samples])
    rss = np.array([s[1] for s in samples])
    mid = int(np.searchsorted(t, t[-1] / 2))
    half = t >= t[mid]
    slope = np.polyfit(t[half], rss[half], 1)[0] * 3600.0 if half.sum() >= 3 else float('nan')
    growth = float(rss[-1] - rss[mid])
    text = (f'{t[-1]:.0f} s of 5 tracks at 10 Hz (ids renewed every 20 s, a new departure '
            f'every 50 s, {computed} computations): RSS {rss[0]:.1f} MB at the start, '
            f'{rss[mid]:.1f} MB at {t[mid]:.0f} s, {rss[-1]:.1f} MB at the end (max '
            f'{rss.max():.1f} MB); {growth:+.1f} MB over the second half, trend '
            f'{slope:+.1f} MB/hour')
    return {'text': text, 'flat': growth <= 1.0}


# --- report ------------------------------------------------------------------------------------

def _ms(values: np.ndarray, q: float) -> str:
    return f'{np.percentile(values, q):.1f} ms' if values.size else '-'


def table_row(run: Run) -> str:
    """One markdown row of a run."""
    lat = run.latency_ms
    return (f'| {run.plan} | {run.rate_hz:g} Hz | {run.tracks} | {run.sent} '
            f'| {run.received} | {run.coalesced} | {run.answered:.1%} | {_ms(lat, 50)} '
            f'| {_ms(lat, 99)} '
            f'| {f"{lat.max():.1f} ms" if lat.size else "-"} | {_ms(run.core_ms, 50)} '
            f'| {_ms(run.core_ms, 99)} | {run.node_cpu:.0%} | {run.pause_ms:.0f} ms |')


INTRO = (
    'Fix-to-series latency: from just before `publish()` of a track fix (nav_msgs/Odometry) '
    'in the benchmark process to the arrival there of the `collision_probability` series of '
    'the computation that answers it, through drone_risk_node in a process of its own '
    '(wall clock; the packaged parameters, 0.1 s step to the end of the plan, but a 2 s '
    'track_timeout, so that the tracks of one run are gone before the next). The answer '
    'is found through `track_status` (`answers_stamp`). Departure: the default take-off as '
    "a `flight_plan` Path of 70 waypoints (one a second) or as the scenario's phases on "
    '`flight_plan_phases`, lifting off 2 s before the run. "answered": the fraction of '
    'fixes sent that got a series of their own; "reached the node": the fixes its '
    'counters (`received` on /diagnostics) saw during the run (sightings are best effort: '
    'a fix can be lost on the way); "coalesced": accepted fixes the node dropped unassessed '
    'from a full or stale queue (its `coalesced` counter: a track queues up to 16 fixes, '
    'each for up to 0.25 s); "sender\'s longest pause": the longest time between two fixes '
    'sent (one period at 10 Hz is 100 ms; the sender runs with its cyclic garbage collector '
    'off, whose full collections stalled it for 0.1-0.2 s, after which it sent the overdue '
    'fixes at once); latencies are those of the answered fixes. "core": '
    '`Assessor.update` alone (warm) for a sample of the same fixes, in one process. '
    '"node CPU": the CPU time of the node over the wall time of the run.')

HEADER = ('| departure | rate per track | tracks | fixes | reached the node | coalesced '
          "| answered | p50 | p99 | max | core p50 | core p99 | node CPU | sender's longest "
          'pause |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')


def report(runs: Sequence[Run], memory: dict, machine_line: str,
           threads: Optional[int] = None) -> str:
    """Format the markdown section."""
    how = f' (`--compute-threads {threads}`)' if threads is not None else ''
    return '\n'.join([SECTION, '', f'`bench/bench_node_latency.py`{how}, {machine_line}.', '',
                      INTRO, '', HEADER] + [table_row(r) for r in runs]
                     + ['', f'Memory: {memory["text"]}; flat (at most 1 MB more over the '
                        f'second half): {"yes" if memory["flat"] else "no"}.', '',
                        f'Computations whose series this process did not receive (results are '
                        f'reliable, but the node keeps only its last 10): {memory["unpaired"]} '
                        f'in the whole benchmark.', ''])


def machine_text(at_start: dict) -> str:
    """Return the date, machine and load (at the start and now) of the run."""
    now = machine()
    return (f'{now["date"]}. Machine: {now["cpu"]}, {now["cores"]} logical CPUs (shared; load '
            f'average {at_start["load"]} at the start, {now["load"]} at the end), Linux '
            f'{now["linux"]}, Python {now["python"]}, numpy {now["numpy"]}, rclpy (Jazzy '
            'wheels) with rmw_fastrtps_cpp')


# --- main --------------------------------------------------------------------------------------

RUNS = [(PATH_PLAN, 10.0, 1), (PATH_PLAN, 100.0, 1), (PHASES_PLAN, 10.0, 1),
        (PHASES_PLAN, 100.0, 1), (PHASES_PLAN, 10.0, 5), (PHASES_PLAN, 10.0, 20)]


def run_all(domain: int, seconds: float, rss_seconds: float, log: Optional[Path] = None,
            threads: Optional[int] = None, runs_wanted: Optional[Sequence[int]] = None
            ) -> Tuple[List[Run], dict]:
    """
    Start the node, do every run and the memory run, stop the node.

    The memory summary says how many computations came without their series (none, unless
    the benchmark process fell more than 10 messages behind the node). ``threads``: the
    node's ``compute_threads`` (None: its default); ``runs_wanted``: indices into RUNS.
    """
    probe = Probe(domain)
    node = start_node(domain, log, threads)
    try:
        probe.wait_matched()
        runs = []
        for n, (plan, rate, tracks) in enumerate(RUNS):
            if runs_wanted is not None and n not in runs_wanted:
                continue
            runs.append(measure(probe, node.pid, plan, rate, tracks, seconds, f'run{n}'))
            r = runs[-1]
            print(f'{plan}, {rate:g} Hz, {tracks} track(s): {r.answered:.0%} answered, p50 '
                  f'{_ms(r.latency_ms, 50)}, p99 {_ms(r.latency_ms, 99)}', file=sys.stderr,
                  flush=True)
        before = len(probe.cycles())
        samples = measure_memory(probe, node.pid, rss_seconds)
        memory = memory_summary(samples, len(probe.cycles()) - before)
        memory['unpaired'] = probe.unpaired
        print(memory['text'], file=sys.stderr, flush=True)
    finally:
        probe.close()
        stop_process(node, 15.0)
    return runs, memory


def main(argv: Optional[List[str]] = None) -> int:
    """Run the benchmark, print the section, leave the figures for bench_targets.py."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0,
                        help='duration of each latency run (default 20)')
    parser.add_argument('--rss-seconds', type=float, default=120.0,
                        help='duration of the memory run (default 120)')
    parser.add_argument('--record', type=Path, help='markdown file whose section to replace')
    parser.add_argument('--domain', type=int, default=201 + os.getpid() % 30)
    parser.add_argument('--node-log', type=Path, metavar='FILE',
                        help="write the node's warnings and errors to FILE")
    parser.add_argument('--compute-threads', type=int, metavar='N',
                        help="the node's compute_threads (default: the node's default)")
    parser.add_argument('--runs', type=int, nargs='+', metavar='K',
                        help='only these runs (0-based, in the order of the table)')
    args = parser.parse_args(argv)
    at_start = machine()
    runs, memory = run_all(args.domain, args.seconds, args.rss_seconds, args.node_log,
                           args.compute_threads, args.runs)
    section = report(runs, memory, machine_text(at_start), args.compute_threads)
    print(section)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / 'node_latency.json').write_text(json.dumps(
        {'rows': [r.row() for r in runs], 'memory': memory}, indent=1) + '\n')
    if args.record:
        replace_section(args.record, SECTION, section)
        print(f'recorded in {args.record}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
