"""
make demo: the node on the packaged parameters, a recorded encounter replayed, the risk shown.

Starts ``drone_risk_node`` (config/drone_risk_node.yaml, simulated time; a bag that needs
parameters of its own carries them as ``drone_risk_node.yaml`` in its directory, laid over
the packaged ones) as a subprocess, watches it with the console monitor (:mod:`.monitor`, in
this process), replays a bag from test/data with its /clock and its flight plans
(drone-risk-replay, a subprocess) once the monitor sees the node, and shuts everything down
when the node has answered the last fix of every track in the bag, for every aircraft of the
bag. Exit status 0 when it did, 1 when it did not within ``--timeout``, 2 when the bag cannot
be read (or rosbags, the bag reader, is not installed).

    python -m drone_risk_ros.tools.demo [--bag test/data/two_drones] [--rate 2]
"""

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any, Dict, Iterator, List, Optional, Tuple

from .arg_types import positive
from .replay import BagError
from .replay import message_class
from .replay import open_bag
from .. import share
from ..tracking.fleet import DEFAULT_AIRCRAFT
from ..tracking.track_table import ANONYMOUS_TRACK

DEFAULT_BAG = 'two_drones'
#: The topics of fixes (docs/node.md, "Topics").
FIX_TOPICS = ('/tracks', '/tracks_wgs84', '/sightings', '/sightings_with_covariance')
#: The topics of flight plans.
PLAN_TOPICS = ('/flight_plan', '/flight_plan_phases')
#: The node parameters a bag may carry in its directory, laid over the packaged ones.
BAG_PARAMS = 'drone_risk_node.yaml'


def bundled_bag(name: str) -> Path:
    """Return the path of the bag ``name`` in test/data (a source checkout)."""
    path = share.share_dir() / 'test' / 'data' / name
    if not path.is_dir():
        raise BagError(f'no bundled bag {path} (the bags ship with the source tree; '
                       'pass --bag DIR)')
    return path


def _bag_messages(bag: Path, topics: Tuple[str, ...]) -> Iterator[Tuple[str, Any]]:
    """Yield (topic, message) of the bag's messages on ``topics``."""
    from rclpy.serialization import deserialize_message
    reader = open_bag(bag)
    try:
        connections = [c for c in reader.connections if c.topic in topics]
        for connection, _, data in reader.messages(connections=connections):
            yield connection.topic, deserialize_message(bytes(data),
                                                        message_class(connection.msgtype))
    finally:
        reader.close()


def _track_id(topic: str, msg: Any) -> str:
    """Return the track of a fix (docs/node.md): NavSatFix's frame_id, Odometry's child."""
    if topic == '/tracks_wgs84':
        return msg.header.frame_id
    return getattr(msg, 'child_frame_id', ANONYMOUS_TRACK)


def last_fixes(bag: Path) -> Dict[str, int]:
    """Return the stamp (ns) of the last fix of each track in the bag."""
    from ..ros.convert import stamp_to_ns
    last: Dict[str, int] = {}
    for topic, msg in _bag_messages(bag, FIX_TOPICS):
        track_id = _track_id(topic, msg)
        last[track_id] = max(last.get(track_id, 0), stamp_to_ns(msg.header.stamp))
    return last


def bag_aircraft(bag: Path) -> List[str]:
    """Return the aircraft of the bag's plans: joint_names[0] of phases, else the default."""
    ids = {msg.joint_names[0] if topic == '/flight_plan_phases' and msg.joint_names
           else DEFAULT_AIRCRAFT for topic, msg in _bag_messages(bag, PLAN_TOPICS)}
    return sorted(ids)


def node_params(bag: Path) -> List[Path]:
    """Return the node's parameter files: the packaged ones, then the bag's own if it has."""
    own = (bag if bag.is_dir() else bag.parent) / BAG_PARAMS
    return [share.config_file('drone_risk_node.yaml')] + ([own] if own.is_file() else [])


def stop_process(proc: subprocess.Popen, timeout: float = 10.0) -> int:
    """Stop a ROS process as Ctrl-C would (SIGINT), SIGKILL after ``timeout``; return status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def build_parser() -> argparse.ArgumentParser:
    """Build the command line parser."""
    parser = argparse.ArgumentParser(prog='python -m drone_risk_ros.tools.demo',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--bag', type=Path,
                        help=f'bag directory (default: test/data/{DEFAULT_BAG})')
    parser.add_argument('--rate', type=positive, default=2.0, help='replay speed (default 2)')
    parser.add_argument('--timeout', type=positive, default=120.0,
                        help='give up after this many seconds (default 120)')
    parser.add_argument('--width', type=int, default=50,
                        help='sparkline width (characters, default 50)')
    return parser


def _start(module: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, '-m', f'drone_risk_ros.{module}', *args],
                            env=dict(os.environ, PYTHONUNBUFFERED='1'))


def _pending(monitor, expected: Dict[str, int], aircraft: List[str]) -> List[str]:
    """
    Return the tracks whose last fix the monitor has not seen answered yet.

    One default aircraft: as track_status says; several: by every aircraft, as
    aircraft_status says.
    """
    if aircraft != [DEFAULT_AIRCRAFT]:
        return monitor.fleet.pending(expected, aircraft)
    return sorted(k for k, stamp in expected.items() if monitor.view.answered.get(k) != stamp)


def _watch(monitor, bag: Path, opts: argparse.Namespace, expected: Dict[str, int],
           aircraft: List[str], node: subprocess.Popen) -> Optional[subprocess.Popen]:
    """Spin the monitor; start the replay once connected; return when all is answered."""
    import rclpy
    deadline = time.monotonic() + opts.timeout
    replay = None
    while (time.monotonic() < deadline and node.poll() is None
           and _pending(monitor, expected, aircraft)):
        rclpy.spin_once(monitor, timeout_sec=0.1)
        if replay is None and monitor.check_connection():
            replay = _start('tools.replay', str(bag), '--rate', f'{opts.rate:g}',
                            '--wait-subscribers', '20')
        elif replay is not None and replay.poll() not in (None, 0):
            break               # the replay failed (it said why)
    return replay


def _run(bag: Path, opts: argparse.Namespace, expected: Dict[str, int],
         aircraft: List[str]) -> List[str]:
    """Run node, monitor and replay; return the tracks left unanswered."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from .monitor import Monitor
    params = node_params(bag)
    planes = '' if aircraft == [DEFAULT_AIRCRAFT] else f', aircraft {", ".join(aircraft)}'
    print(f'demo: drone_risk_node with {", ".join(map(str, params))}, replaying {bag} at rate '
          f'{opts.rate:g} ({len(expected)} track(s): {", ".join(sorted(expected))}{planes})',
          flush=True)
    files = [arg for path in params for arg in ('--params-file', str(path))]
    node = _start('ros.node', '--ros-args', *files, '-p', 'use_sim_time:=true')
    rclpy.init()
    monitor = Monitor(width=opts.width)
    replay = None
    try:
        replay = _watch(monitor, bag, opts, expected, aircraft, node)
        if node.poll() is not None:
            print(f'demo: drone_risk_node exited with status {node.returncode}', flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for proc in (replay, node):
            if proc is not None:
                stop_process(proc)
        monitor.destroy_node()
        rclpy.try_shutdown()
    return _pending(monitor, expected, aircraft)


def main(args: Optional[List[str]] = None) -> int:
    """Run the demo."""
    opts = build_parser().parse_args(args)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        bag = opts.bag or bundled_bag(DEFAULT_BAG)
        expected = last_fixes(bag)
        aircraft = bag_aircraft(bag)
    except BagError as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 2
    if not expected:
        print(f'demo: no fixes in {bag} (on {", ".join(FIX_TOPICS)})', file=sys.stderr)
        return 2
    missing = _run(bag, opts, expected, aircraft or [DEFAULT_AIRCRAFT])
    if missing:
        print(f'demo: no answer to the last fix of {", ".join(missing)} (incomplete)',
              flush=True)
        return 1
    print(f'demo: the last fix of every track answered ({len(expected)} track(s))', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
