"""
drone-risk-monitor: watch the node's output on the console.

Subscribes to ``track_status`` and ``collision_probability`` (relative names: remap or set the
namespace with ``--ros-args``) and prints, for every computation of the node, a line for each
track whose answer changed (its id, the stamp of the fix its series answers, the peak and its
time, the planning mode, its own alert) and a line for the combined risk of all tracks (the
peak and its time, the alert state and the series as a unicode sparkline on a common time
axis). Everything on one computation's lines comes from that computation: the alert state is
read from its track_status, never from the separate ``alert`` topic, so it cannot lag behind
the series it is printed with. It stands in for ``ros2 topic echo`` where ros2cli is not
installed.

Once the node names an aircraft other than the default one (several aircraft, with ids on
``flight_plan_phases``) or gives one a hold advice, the monitor prints the tower's picture
instead (:mod:`.aircraft_view`): per aircraft its combined risk, its alert and each track's
peak against it (``aircraft_status``, ``aircraft_risk``), and per departure not yet airborne
its hold advice (``hold_advice``). With the default aircraft alone the hold advice of its
departure is printed among the computations' lines, when it changes.
"""

import argparse
import collections
import math
import sys
import time
from typing import Deque, Dict, List, Optional, TextIO, Tuple

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from .aircraft_view import aircraft_risk
from .aircraft_view import aircraft_statuses
from .aircraft_view import FleetView
from .aircraft_view import hold_statuses
from .sparkline import sparkline
from ..ros.convert import LATCHED_QOS
from ..ros.convert import RESULT_QOS
from ..ros.convert import series_from_msg
from ..ros.convert import statuses_by_id
from ..tracking.stamps import stamp_from_text

#: Unpaired messages kept while waiting for their partner (a computation's series and status).
MAX_UNPAIRED = 50

Series = Tuple[np.ndarray, np.ndarray]
Values = Dict[str, str]
#: hardware_id -> (level, message, key-values), as ros_convert.statuses_by_id gives it
Statuses = Dict[str, Tuple[int, str, Values]]


def _number(values: Values, key: str) -> float:
    try:
        return float(values.get(key, 'nan'))
    except ValueError:
        return math.nan


def _flag(values: Values) -> str:
    return 'ALERT' if values.get('alert') == 'True' else 'ok   '


def _peak_text(values: Values) -> str:
    peak, at = _number(values, 'peak_probability'), _number(values, 'peak_time')
    return f'peak {peak:9.3e} at {at:6.2f} s' if math.isfinite(peak) else 'no peak'


def track_line(values: Values) -> str:
    """One console line for a track of track_status: its answer, or why it has none."""
    name = values.get('track_id', '?')
    answers = values.get('answers_stamp', '')
    if not answers:
        detail = values.get('detail', '')
        return (f'  {name}  {values.get("state", "?")}' + (f' ({detail})' if detail else '')
                + f'; latest fix {values.get("fix_stamp", "?")}')
    return (f'  {name}  fix {answers} (t={_number(values, "fix_time"):6.2f} s)  '
            f'{_peak_text(values)}  {_flag(values)}  {values.get("planning_mode", "?")}')


def combined_line(values: Values, series: Optional[Series], width: int) -> str:
    """One console line for the combined risk of a computation, with its series if known."""
    tracks = [t for t in values.get('tracks', '[]').strip('[]').split(', ') if t]
    if not tracks:
        return f'risk, no track assessed  {_flag(values)}'
    head = (f'risk, {len(tracks)} track(s) from {_number(values, "series_start"):6.2f} s  '
            f'{_peak_text(values)}  {_flag(values)}')
    if series is None or series[0].size == 0:
        return head
    t, p = series
    lo, hi = min(0.0, float(t[0])), float(t[-1])
    line = sparkline(p, width, top=1.0, times=t, span=(lo, hi))
    return f'{head}  |{line}|  {lo:.0f}..{hi:.0f} s'


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def _series_key(series: Series) -> Tuple[float, float]:
    t, p = series
    return (float(t[0]), float(np.max(p))) if t.size else (math.nan, math.nan)


def _status_key(statuses: Statuses) -> Tuple[float, float]:
    values = statuses.get('', (0, '', {}))[2]
    return _number(values, 'series_start'), _number(values, 'peak_probability')


def _matches(statuses: Statuses, series: Series) -> bool:
    return all(_same(a, b) for a, b in zip(_status_key(statuses), _series_key(series)))


class Pairing:
    """
    Pairs each computation's track_status with its collision_probability series.

    The two topics are separate streams, so one may arrive before the other, and a monitor
    that starts late may miss the first of either. A status and a series belong together
    when the series starts at the combination's ``series_start`` and peaks at its
    ``peak_probability`` (both exact: the node formats floats with repr).
    """

    def __init__(self) -> None:
        """Start with nothing waiting."""
        self._series: Deque[Series] = collections.deque()
        self._statuses: Deque[Statuses] = collections.deque()

    def add_series(self, series: Series) -> List[Tuple[Statuses, Optional[Series]]]:
        """Take a series; return the computations now complete, in order."""
        self._series.append(series)
        return self._drain()

    def add_status(self, statuses: Statuses) -> List[Tuple[Statuses, Optional[Series]]]:
        """Take a status; return the computations now complete, in order."""
        self._statuses.append(statuses)
        return self._drain()

    def _drain(self) -> List[Tuple[Statuses, Optional[Series]]]:
        done: List[Tuple[Statuses, Optional[Series]]] = []
        while self._statuses and self._series:
            k = self._match(self._statuses[0])
            if k is not None:
                for _ in range(k):
                    self._series.popleft()      # series whose status was missed
                done.append((self._statuses.popleft(), self._series.popleft()))
            elif any(self._match(s) is not None for s in self._statuses):
                # A later status has its series: this one's came before it, or never will.
                done.append((self._statuses.popleft(), None))
            else:
                break
        while len(self._series) > MAX_UNPAIRED:
            self._series.popleft()
        while len(self._statuses) > MAX_UNPAIRED:
            done.append((self._statuses.popleft(), None))
        return done

    def _match(self, statuses: Statuses) -> Optional[int]:
        """Return the index of the waiting series of this status, or None."""
        return next((i for i, s in enumerate(self._series) if _matches(statuses, s)), None)


class MonitorView:
    """
    What the monitor prints for each computation (no ROS: testable on its own).

    ``answered`` maps each track id to the stamp (ns) of the fix its latest printed series
    answers; ``computations`` counts the computations printed.
    """

    def __init__(self, width: int = 50) -> None:
        """Start with no track and the alert off (the node's initial state)."""
        self.width = width
        self.alert = False
        self.answered: Dict[str, int] = {}
        self.computations = 0
        self._shown: Dict[str, Tuple[str, str]] = {}

    def lines(self, statuses: Statuses, series: Optional[Series]) -> List[str]:
        """Return the lines of one computation: alert change, tracks that changed, risk."""
        combined = statuses.get('', (0, '', {}))[2]
        tracks = {k: v[2] for k, v in statuses.items() if k != ''}
        out = self._alert_lines(combined)
        for name in sorted(set(self._shown) - set(tracks)):
            del self._shown[name]
            out.append(f'  {name}  gone (timed out, or the clock went back)')
        for name, values in sorted(tracks.items()):
            out += self._track_lines(name, values)
        out.append(combined_line(combined, series, self.width))
        self.computations += 1
        return out

    def _alert_lines(self, combined: Values) -> List[str]:
        alert = combined.get('alert') == 'True'
        if alert == self.alert:
            return []
        self.alert = alert
        raising = combined.get('alert_tracks', '[]').strip('[]')
        return [f'*** alert ON ({raising})' if alert else '*** alert off']

    def _track_lines(self, name: str, values: Values) -> List[str]:
        answers = values.get('answers_stamp', '')
        state = values.get('state', '')
        shown = (answers, '' if state in ('assessed', 'pending') else state)
        if self._shown.get(name) == shown:
            return []
        self._shown[name] = shown
        if answers:
            self.answered[name] = stamp_from_text(answers)
        return [track_line(values)]


class Monitor(Node):
    """Prints the node's output as it arrives."""

    def __init__(self, out: TextIO = sys.stdout, width: int = 50, **kwargs) -> None:
        """Subscribe to the combined series and the track status."""
        super().__init__('drone_risk_monitor', **kwargs)
        self.out = out
        self.view = MonitorView(width)
        self.fleet = FleetView(width)
        self.pairing = Pairing()
        self.last_output = time.monotonic()
        self.connected = False
        self._series_sub = self.create_subscription(
            Float64MultiArray, 'collision_probability', self._on_series, RESULT_QOS)
        self._status_sub = self.create_subscription(
            DiagnosticArray, 'track_status', self._on_status, RESULT_QOS)
        self.create_subscription(DiagnosticArray, 'aircraft_status', self._on_aircraft,
                                 RESULT_QOS)
        self.create_subscription(JointTrajectory, 'aircraft_risk', self._on_aircraft_risk,
                                 RESULT_QOS)
        self.create_subscription(DiagnosticArray, 'hold_advice', self._on_hold, LATCHED_QOS)

    def check_connection(self) -> bool:
        """Say once when the node's outputs are matched; return whether they are."""
        if (not self.connected and self._series_sub.get_publisher_count() > 0
                and self._status_sub.get_publisher_count() > 0):
            self.connected = True
            self._print(f'monitor: connected to {self._status_sub.topic_name} and '
                        f'{self._series_sub.topic_name}')
        return self.connected

    def _print(self, text: str) -> None:
        print(text, file=self.out, flush=True)

    def _on_series(self, msg: Float64MultiArray) -> None:
        try:
            series = series_from_msg(msg)
        except ValueError as exc:
            self._print(f'bad series: {exc}')
            return
        self._show(self.pairing.add_series(series))

    def _on_status(self, msg: DiagnosticArray) -> None:
        self._show(self.pairing.add_status(statuses_by_id(msg)))

    def _show(self, computations: List[Tuple[Statuses, Optional[Series]]]) -> None:
        for statuses, series in computations:
            lines = self.view.lines(statuses, series)
            if not self.fleet.active:       # else the tower's picture says it per aircraft
                self._show_lines(lines)

    def _show_lines(self, lines: List[str]) -> None:
        for line in lines:
            self._print(line)
        self.last_output = time.monotonic()

    def _on_aircraft(self, msg: DiagnosticArray) -> None:
        self._parsed('aircraft_status', aircraft_statuses, self.fleet.on_status, msg)

    def _on_aircraft_risk(self, msg: JointTrajectory) -> None:
        self._parsed('aircraft_risk', aircraft_risk, self.fleet.on_risk, msg)

    def _on_hold(self, msg: DiagnosticArray) -> None:
        self._parsed('hold_advice', hold_statuses, self.fleet.on_hold, msg)

    def _parsed(self, topic: str, parse, show, msg) -> None:
        try:
            lines = show(parse(msg))
        except ValueError as exc:
            self._print(f'bad {topic}: {exc}')
            return
        if self.fleet.active or topic == 'hold_advice':
            self._show_lines(lines)


def build_parser() -> argparse.ArgumentParser:
    """Build the command line parser."""
    parser = argparse.ArgumentParser(prog='drone-risk-monitor',
                                     description=__doc__.strip().split('\n')[0])
    parser.add_argument('--width', type=int, default=50,
                        help='sparkline width (characters, default 50)')
    parser.add_argument('--count', type=int, default=0,
                        help='exit after this many computations')
    parser.add_argument('--idle', type=float, default=0.0, metavar='S',
                        help='exit after S seconds without a computation (once one arrived)')
    return parser


def _done(node: Monitor, opts: argparse.Namespace) -> bool:
    computations = node.view.computations
    if opts.count and computations >= opts.count:
        return True
    return bool(opts.idle and computations
                and time.monotonic() - node.last_output > opts.idle)


def main(args: Optional[List[str]] = None) -> int:
    """Print until interrupted, or until --count computations or --idle seconds without one."""
    argv = sys.argv if args is None else ['drone-risk-monitor', *args]
    opts = build_parser().parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = Monitor(width=opts.width)
    try:
        while rclpy.ok() and not _done(node, opts):
            rclpy.spin_once(node, timeout_sec=0.1)
            node.check_connection()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
