"""
make demo: the node on the default config, a bundled bag replayed, the probability shown.

Starts ``drone_risk_node`` (config/drone_risk_node.yaml, simulated time) and the console
monitor as subprocesses, waits until the monitor sees the node, replays a recorded
encounter from test/data with its /clock, waits for the last series and shuts everything
down. Exit status 0 when a series arrived for every sighting in the bag.

    python -m drone_risk_ros.demo [--bag test/data/fig14c_two_updates] [--rate 2]
"""

import argparse
import os
from pathlib import Path
import queue
import signal
import subprocess
import sys
import threading
import time
from typing import List, Optional

from . import paths

BAGS = ('fig14c_two_updates', 'fig14a_far', 'fig14b_approach', 'default_single')
SIGHTING_TOPICS = ('/sightings', '/sightings_with_covariance')


def bundled_bag(name: str) -> Path:
    """Return the path of the bag ``name`` in test/data (a source checkout)."""
    path = paths.share_dir() / 'test' / 'data' / name
    if not path.is_dir():
        raise FileNotFoundError(f'no bundled bag {path} (the bags ship with the source '
                                'tree; pass --bag DIR)')
    return path


def sighting_count(bag: Path) -> int:
    """Count the sightings recorded in the bag."""
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        return sum(c.msgcount for c in reader.connections if c.topic in SIGHTING_TOPICS)


def _pump(stream, lines: 'queue.Queue[Optional[str]]') -> None:
    for line in stream:
        lines.put(line)
    lines.put(None)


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


def main(args: Optional[List[str]] = None) -> int:
    """Run the demo."""
    parser = argparse.ArgumentParser(prog='python -m drone_risk_ros.demo',
                                     description=__doc__.split('\n')[0])
    parser.add_argument('--bag', type=Path, help=f'bag directory (default: test/data/{BAGS[0]})')
    parser.add_argument('--rate', type=float, default=2.0, help='replay speed (default 2)')
    parser.add_argument('--timeout', type=float, default=60.0,
                        help='give up after this many seconds of waiting (default 60)')
    opts = parser.parse_args(args)
    bag = opts.bag or bundled_bag(BAGS[0])
    expected = sighting_count(bag)
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env['PYTHONUNBUFFERED'] = '1'
    python = sys.executable
    params = paths.config_file('drone_risk_node.yaml')
    print(f'demo: drone_risk_node with {params}, replaying {bag} at rate {opts.rate:g} '
          f'({expected} sightings)', flush=True)
    node = subprocess.Popen([python, '-m', 'drone_risk_ros.node', '--ros-args',
                             '--params-file', str(params), '-p', 'use_sim_time:=true'],
                            env=env)
    monitor = subprocess.Popen([python, '-m', 'drone_risk_ros.monitor', '--count',
                                str(expected)], env=env, stdout=subprocess.PIPE, text=True)
    lines: 'queue.Queue[Optional[str]]' = queue.Queue()
    threading.Thread(target=_pump, args=(monitor.stdout, lines), daemon=True).start()
    replay = None
    series = 0
    try:
        deadline = time.monotonic() + opts.timeout
        while time.monotonic() < deadline and node.poll() is None:
            try:
                line = lines.get(timeout=0.2)
            except queue.Empty:
                if replay is not None and replay.poll() is not None and monitor.poll() is not None:
                    break
                continue
            if line is None:
                break
            print(line, end='', flush=True)
            if line.startswith('monitor: connected') and replay is None:
                replay = subprocess.Popen([python, '-m', 'drone_risk_ros.replay', str(bag),
                                           '--rate', str(opts.rate), '--wait-subscribers',
                                           '20'], env=env)
            elif line.startswith('sighting t='):
                series += 1
        if replay is not None:
            replay.wait(max(deadline - time.monotonic(), 1.0))
    except KeyboardInterrupt:
        pass
    finally:
        for proc in (replay, monitor, node):
            if proc is not None:
                stop_process(proc)
    ok = series >= expected
    print(f'demo: {series} of {expected} series received' + ('' if ok else ' (incomplete)'),
          flush=True)
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
