"""
drone-risk-monitor: watch the node's output on the console.

Subscribes to ``collision_probability``, ``peak`` and ``alert`` (relative names: remap or set
the namespace with ``--ros-args``) and prints one line per published series: the sighting
time, the peak and its time, the alert state and the series as a unicode sparkline. It
stands in for ``ros2 topic echo`` where ros2cli is not installed.
"""

import argparse
import sys
import time
from typing import List, Optional, Sequence, TextIO, Tuple

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Bool
from std_msgs.msg import Float64
from std_msgs.msg import Float64MultiArray

from .ros_convert import LATCHED_QOS
from .ros_convert import RESULT_QOS
from .ros_convert import series_from_msg

BARS = '▁▂▃▄▅▆▇█'


def sparkline(values: Sequence[float], width: int = 60, top: Optional[float] = None,
              times: Optional[Sequence[float]] = None,
              span: Optional[Tuple[float, float]] = None) -> str:
    """
    Draw the values as ``width`` bars, each the maximum of its bin, scaled to ``top``.

    ``top`` defaults to the maximum. With ``times`` and ``span`` the bins cover the time
    span (so the lines of successive series line up in time) and bins without samples are
    blank; otherwise they split the samples evenly. An exact 0 is a blank, so "no risk at
    all" and "tiny risk" look different.
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0 or width <= 0:
        return ''
    if times is None or span is None:
        width = min(width, v.size)
        edges = np.linspace(0, v.size, width + 1).astype(int)
    else:
        t = np.asarray(times, dtype=float)
        lo, hi = span
        cuts = np.linspace(lo, hi, width + 1)
        cuts[-1] = np.inf
        edges = np.searchsorted(t, cuts, side='left')
        edges[0] = np.searchsorted(t, lo, side='left')
    binned = np.array([np.max(v[a:b]) if b > a else 0.0
                       for a, b in zip(edges[:-1], edges[1:])])
    scale = float(np.max(binned)) if top is None else float(top)
    out = []
    for x in binned:
        if not x > 0 or not scale > 0:
            out.append(' ')
        else:
            out.append(BARS[min(int(x / scale * (len(BARS) - 1) + 0.5), len(BARS) - 1)])
    return ''.join(out)


def summary_line(t: np.ndarray, p: np.ndarray, alert: Optional[bool], width: int) -> str:
    """One console line for a series; the sparkline spans liftoff (or the sighting) to the end."""
    if t.size == 0:
        return 'empty series'
    i = int(np.argmax(p))
    state = {True: 'ALERT', False: 'ok   ', None: '?    '}[alert]
    line = sparkline(p, width, times=t, span=(min(0.0, float(t[0])), float(t[-1])))
    return (f'sighting t={t[0]:7.2f} s  peak {p[i]:9.3e} at t={t[i]:6.2f} s  [{state}]  '
            f'|{line}|  {min(0.0, t[0]):.0f}..{t[-1]:.0f} s')


class Monitor(Node):
    """Prints the node's output as it arrives."""

    def __init__(self, out: TextIO = sys.stdout, width: int = 60) -> None:
        """Subscribe to the series, the peak and the alert."""
        super().__init__('drone_risk_monitor')
        self.out = out
        self.width = width
        self.alert: Optional[bool] = None
        self.peak: Optional[float] = None
        self.series = 0
        self.last_series_time = time.monotonic()
        self.connected = False
        self._series_sub = self.create_subscription(
            Float64MultiArray, 'collision_probability', self._on_series, RESULT_QOS)
        self.create_subscription(Float64, 'peak', self._on_peak, RESULT_QOS)
        self.create_subscription(Bool, 'alert', self._on_alert, LATCHED_QOS)

    def check_connection(self) -> bool:
        """Say once when a publisher of the series is matched; return whether one is."""
        if not self.connected and self._series_sub.get_publisher_count() > 0:
            self.connected = True
            self._print(f'monitor: connected to {self._series_sub.topic_name}')
        return self.connected

    def _print(self, text: str) -> None:
        print(text, file=self.out, flush=True)

    def _on_series(self, msg: Float64MultiArray) -> None:
        try:
            t, p = series_from_msg(msg)
        except ValueError as exc:
            self._print(f'bad series: {exc}')
            return
        self.series += 1
        self.last_series_time = time.monotonic()
        self._print(summary_line(t, p, self.alert, self.width))

    def _on_peak(self, msg: Float64) -> None:
        self.peak = msg.data

    def _on_alert(self, msg: Bool) -> None:
        if msg.data != self.alert:
            if self.alert is not None or msg.data:
                self._print(f'*** alert {"ON" if msg.data else "off"}')
            self.alert = msg.data


def main(args: Optional[List[str]] = None) -> int:
    """Print until interrupted, or until --count series or --idle seconds without one."""
    argv = sys.argv if args is None else ['drone-risk-monitor', *args]
    parser = argparse.ArgumentParser(prog='drone-risk-monitor', description=__doc__.split('\n')[0])
    parser.add_argument('--width', type=int, default=60, help='sparkline width (characters)')
    parser.add_argument('--count', type=int, default=0, help='exit after this many series')
    parser.add_argument('--idle', type=float, default=0.0, metavar='S',
                        help='exit after S seconds without a series (once one arrived)')
    opts = parser.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = Monitor(width=opts.width)
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
            node.check_connection()
            if opts.count and node.series >= opts.count:
                break
            if (opts.idle and node.series
                    and time.monotonic() - node.last_series_time > opts.idle):
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
