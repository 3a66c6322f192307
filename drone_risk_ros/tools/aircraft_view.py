"""
The tower's picture on the console: every aircraft's risk, its alert and a departure's hold.

Reads the node's per-aircraft outputs (docs/node.md; the shared contract of issue 21) without
a node of its own, so that it can be tested on constructed messages:

- ``aircraft_status`` (diagnostic_msgs/DiagnosticArray): one status per live aircraft, its
  kind, start, tracks, combined peak, alert and the fixes it answers;
- ``aircraft_risk`` (trajectory_msgs/JointTrajectory): one message per aircraft and
  computation, joint 0 its combined risk, the others each track's series against it;
- ``hold_advice`` (diagnostic_msgs/DiagnosticArray, latched): one status per departure not yet
  airborne, the advised delay and the combined peak at every delay of the sweep.

:class:`FleetView` turns them into lines: per aircraft whose tracks, combined peak, alert or
airborne state changed, its combined peak, alert and each track's peak against it (from the
aircraft_risk message of the same computation), and per departure its hold advice when the
advised delay changes.
"""

from dataclasses import dataclass
import math
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from trajectory_msgs.msg import JointTrajectory

from .sparkline import sparkline
from ..core import DEPARTURE
from ..ros.convert import duration_to_ns
from ..ros.convert import stamp_to_ns
from ..ros.convert import statuses_by_id
from ..tracking.fleet import DEFAULT_AIRCRAFT
from ..tracking.hold_schedule import NO_DELAY
from ..tracking.id_lists import split_ids
from ..tracking.id_lists import split_stamped
from ..tracking.stamps import NS_PER_S
from ..tracking.stamps import stamp_from_text


def _items(text: str) -> List[str]:
    """Split a comma list (``a,b``, ``a, b`` or ``[a, b]``); empty text: no items."""
    inner = text.strip()
    if inner.startswith('[') and inner.endswith(']'):
        inner = inner[1:-1]
    return [item.strip() for item in inner.split(',') if item.strip()]


def _number(values: Dict[str, str], key: str) -> float:
    """Return a float value (NaN: missing or none); ValueError naming the key if malformed."""
    text = values.get(key, '').strip()
    if text.lower() in ('', 'none', 'nan'):
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise ValueError(f'{key}: not a number: {text!r}') from None


def _flag(values: Dict[str, str], key: str) -> bool:
    text = values.get(key, '').strip().lower()
    if text not in ('true', 'false'):
        raise ValueError(f'{key}: not true or false: {values.get(key)!r}')
    return text == 'true'


def _stamped(values: Dict[str, str], key: str) -> Dict[str, int]:
    """Parse a 'track@stamp_s' comma list into track id -> stamp (ns)."""
    out = {}
    for track, stamp in split_stamped(values.get(key, '')):
        if not track:
            raise ValueError(f'{key}: not track@stamp: {stamp!r}')
        try:
            out[track] = stamp_from_text(stamp)
        except ValueError:
            raise ValueError(f"{key}: not a stamp: {f'{track}@{stamp}'!r}") from None
    return out


@dataclass(frozen=True)
class AircraftStatus:
    """One aircraft of aircraft_status."""

    aircraft_id: str
    level: int
    kind: str                    # departure | airborne
    start: float                 # s, ROS time: liftoff or the plan's start
    airborne: bool
    tracks: Tuple[str, ...]
    peak: float                  # combined peak (NaN: none)
    peak_t: float                # s since the start
    alert: bool
    alert_tracks: Tuple[str, ...]
    answers: Dict[str, int]      # track id -> stamp (ns) of the fix answered
    newest_fix: float            # s, ROS time (NaN: none)


def _per_aircraft(msg: DiagnosticArray, what: str,
                  parse: Callable[[str, int, Dict[str, str]], Any]) -> Dict[str, Any]:
    """Parse each status of an array (hardware_id: the aircraft); ValueError names it."""
    out = {}
    for aircraft_id, (level, _, values) in statuses_by_id(msg).items():
        try:
            out[aircraft_id] = parse(aircraft_id, level, values)
        except ValueError as exc:
            raise ValueError(f'{what} {aircraft_id}: {exc}') from None
    return out


def _aircraft_status(aircraft_id: str, level: int, values: Dict[str, str]) -> AircraftStatus:
    return AircraftStatus(
        aircraft_id, level, values.get('kind', ''), _number(values, 'start'),
        _flag(values, 'airborne'), tuple(split_ids(values.get('tracks', ''))),
        _number(values, 'peak'), _number(values, 'peak_t'), _flag(values, 'alert'),
        tuple(split_ids(values.get('alert_tracks', ''))), _stamped(values, 'answers'),
        _number(values, 'newest_fix'))


def aircraft_statuses(msg: DiagnosticArray) -> Dict[str, AircraftStatus]:
    """Return aircraft id -> its status; ValueError naming what is malformed."""
    return _per_aircraft(msg, 'aircraft', _aircraft_status)


@dataclass(frozen=True)
class AircraftRisk:
    """One aircraft_risk message: the combined series and each track's, s since the start."""

    aircraft_id: str
    start_ns: int
    tracks: Tuple[str, ...]
    t: np.ndarray
    combined: np.ndarray
    each: np.ndarray             # (tracks, samples)

    def peak(self) -> Tuple[float, float]:
        """Return the combined peak and its time (NaN, NaN without samples)."""
        if self.t.size == 0:
            return math.nan, math.nan
        k = int(np.argmax(self.combined))
        return float(self.combined[k]), float(self.t[k])


def aircraft_risk(msg: JointTrajectory) -> AircraftRisk:
    """Parse aircraft_risk; ValueError when its points do not fit its joints."""
    if not msg.joint_names:
        raise ValueError('aircraft_risk without joint names (joint 0 is the aircraft)')
    n = len(msg.joint_names)
    rows = []
    for k, point in enumerate(msg.points):
        if len(point.positions) != n:
            raise ValueError(f'aircraft_risk point {k}: {len(point.positions)} positions for '
                             f'{n} joints')
        rows.append(point.positions)
    values = np.array(rows, dtype=float).reshape(-1, n)
    t = np.array([duration_to_ns(p.time_from_start) / NS_PER_S for p in msg.points],
                 dtype=float)
    return AircraftRisk(msg.joint_names[0], stamp_to_ns(msg.header.stamp),
                        tuple(msg.joint_names[1:]), t, values[:, 0].copy(),
                        values[:, 1:].T.copy())


@dataclass(frozen=True)
class HoldStatus:
    """One departure of hold_advice."""

    aircraft_id: str
    level: int
    advised: Optional[float]     # s; None: none within max_delay
    max_delay: float
    step: float
    delays: np.ndarray
    peaks: np.ndarray
    off_threshold: float
    fixes: Dict[str, int]


def _hold_status(aircraft_id: str, level: int, values: Dict[str, str]) -> HoldStatus:
    text = values.get('advised_delay', '').strip()
    advised = None if text == NO_DELAY else _number(values, 'advised_delay')
    delays = np.array([float(x) for x in _items(values.get('delays', ''))])
    peaks = np.array([float(x) for x in _items(values.get('peaks', ''))])
    if delays.shape != peaks.shape:
        raise ValueError(f'{delays.size} delays but {peaks.size} peaks')
    return HoldStatus(aircraft_id, level, advised, _number(values, 'max_delay'),
                      _number(values, 'step'), delays, peaks,
                      _number(values, 'off_threshold'), _stamped(values, 'fixes'))


def hold_statuses(msg: DiagnosticArray) -> Dict[str, HoldStatus]:
    """Return aircraft id -> its hold advice; ValueError naming what is malformed."""
    return _per_aircraft(msg, 'hold', _hold_status)


def _peak_text(peak: float, at: float) -> str:
    return f'peak {peak:9.3e} at {at:6.2f} s' if math.isfinite(peak) else 'no peak'


def _risk_text(status: AircraftStatus, risk: Optional[AircraftRisk], width: int) -> str:
    """Return the sparkline and the tracks' peaks of the status's risk message, if it came."""
    if risk is None or risk.t.size == 0:
        return ''
    each = ', '.join(f'{track} {float(np.max(p)):.2e}'
                     for track, p in zip(risk.tracks, risk.each))
    lo, hi = min(0.0, float(risk.t[0])), float(risk.t[-1])
    line = sparkline(risk.combined, width, top=1.0, times=risk.t, span=(lo, hi))
    return f'  |{line}|  {lo:.0f}..{hi:.0f} s  ({each})'


def aircraft_line(status: AircraftStatus, risk: Optional[AircraftRisk] = None,
                  width: int = 40) -> str:
    """One console line for an aircraft: its kind, combined peak, alert and tracks' peaks."""
    if status.kind != DEPARTURE:
        state = status.kind
    elif status.airborne:
        state = 'departed'
    elif math.isfinite(status.newest_fix):
        state = f'departure, liftoff {status.start - status.newest_fix:.1f} s after the newest fix'
    else:
        state = 'departure, not yet airborne'
    flag = 'ALERT' if status.alert else 'ok   '
    if not status.tracks:
        return f'{status.aircraft_id}  {state}  no track assessed  {flag}'
    head = (f'{status.aircraft_id}  {state}  {len(status.tracks)} track(s)  '
            f'{_peak_text(status.peak, status.peak_t)}  {flag}')
    return head + _risk_text(status, risk, width)


def hold_line(hold: HoldStatus) -> str:
    """One console line for a departure's hold advice."""
    if hold.advised is None:
        ends = ((f'peak {hold.peaks[0]:.3e} at no delay, {hold.peaks[-1]:.3e} at '
                 f'{hold.delays[-1]:g} s') if hold.peaks.size else 'no peaks')
        return (f'{hold.aircraft_id}  HOLD: no delay up to {hold.max_delay:g} s brings the '
                f'peak below {hold.off_threshold:g} ({ends})')
    k = int(np.searchsorted(hold.delays, hold.advised))
    peak = float(hold.peaks[k]) if k < hold.peaks.size else math.nan
    if hold.advised == 0:
        return f'{hold.aircraft_id}  hold: none needed (peak {peak:.3e} at liftoff as planned)'
    return (f'{hold.aircraft_id}  HOLD {hold.advised:g} s: the earliest delay with the peak '
            f'below {hold.off_threshold:g} ({peak:.3e})')


def _shown(status: AircraftStatus) -> Tuple[object, ...]:
    """Return what an aircraft's line shows (a new fix that changes none of it: no line)."""
    peak = tuple(None if math.isnan(x) else x for x in (status.peak, status.peak_t))
    return (status.tracks, peak, status.alert, status.airborne)


def _same_computation(status: AircraftStatus, risk: AircraftRisk) -> bool:
    peak, at = risk.peak()
    return (status.tracks == risk.tracks and math.isclose(peak, status.peak, rel_tol=1e-9)
            and math.isclose(at, status.peak_t, rel_tol=1e-9, abs_tol=1e-9))


class FleetView:
    """
    What the monitor prints of the per-aircraft outputs (no ROS: testable on its own).

    ``active`` turns true once an aircraft other than the default one (DEFAULT_AIRCRAFT: a
    node with it alone is today's one-aircraft picture), or a hold advice, is seen.
    ``answered`` maps (aircraft id, track id) to the stamp (ns) of the latest fix answered
    for that pair.

    The node publishes an aircraft's risk before its status, but the two topics are separate
    streams: a status whose risk has not come yet waits for it, and is printed without its
    series when the aircraft's next status comes first.
    """

    def __init__(self, width: int = 40) -> None:
        """Start with no aircraft."""
        self.width = width
        self.active = False
        self.answered: Dict[Tuple[str, str], int] = {}
        self._status: Dict[str, AircraftStatus] = {}
        self._risk: Dict[str, AircraftRisk] = {}
        self._hold: Dict[str, Tuple[Optional[float], int]] = {}   # advised delay, level
        self._waiting: Dict[str, AircraftStatus] = {}

    def on_risk(self, risk: AircraftRisk) -> List[str]:
        """Keep an aircraft's risk; return the line of its status if that waited for it."""
        self._risk[risk.aircraft_id] = risk
        waiting = self._waiting.get(risk.aircraft_id)
        if waiting is None or not _same_computation(waiting, risk):
            return []
        del self._waiting[risk.aircraft_id]
        return [aircraft_line(waiting, risk, self.width)]

    def on_status(self, statuses: Dict[str, AircraftStatus]) -> List[str]:
        """Return the lines of one aircraft_status: alert changes, aircraft that changed."""
        if any(a != DEFAULT_AIRCRAFT for a in statuses):
            self.active = True
        out = []
        for aircraft_id in sorted(set(self._status) - set(statuses)):
            del self._status[aircraft_id]
            out += self._flush(aircraft_id)
            out.append(f'{aircraft_id}  gone (its plan ended or was withdrawn)')
        for aircraft_id, status in sorted(statuses.items()):
            out += self._aircraft_lines(status)
        return out

    def _aircraft_lines(self, status: AircraftStatus) -> List[str]:
        before = self._status.get(status.aircraft_id)
        self._status[status.aircraft_id] = status
        for track, stamp in status.answers.items():
            self.answered[status.aircraft_id, track] = stamp
        out = []
        if status.alert != (before.alert if before else False):
            out.append(f'*** {status.aircraft_id} alert ON ({", ".join(status.alert_tracks)})'
                       if status.alert else f'*** {status.aircraft_id} alert off')
        if before is None or _shown(before) != _shown(status):
            out += self._flush(status.aircraft_id)
            risk = self._risk.get(status.aircraft_id)
            if not status.tracks or (risk is not None and _same_computation(status, risk)):
                out.append(aircraft_line(status, risk, self.width))
            else:
                self._waiting[status.aircraft_id] = status
        return out

    def _flush(self, aircraft_id: str) -> List[str]:
        """Return the line of a status that waited for its risk in vain (without it)."""
        waiting = self._waiting.pop(aircraft_id, None)
        return [] if waiting is None else [aircraft_line(waiting, None, self.width)]

    def on_hold(self, holds: Dict[str, HoldStatus]) -> List[str]:
        """
        Return the lines of one hold_advice: each departure whose advised delay changed.

        The default aircraft's advice alone does not switch to the tower's picture: the
        one-aircraft view prints these lines too (see the monitor).
        """
        if any(a != DEFAULT_AIRCRAFT for a in holds):
            self.active = True
        out = []
        for aircraft_id in sorted(set(self._hold) - set(holds)):
            del self._hold[aircraft_id]
            out.append(f'{aircraft_id}  no hold advice (airborne, or its plan is gone)')
        for aircraft_id, hold in sorted(holds.items()):
            if self._hold.get(aircraft_id, ()) != (hold.advised, hold.level):
                self._hold[aircraft_id] = (hold.advised, hold.level)
                out.append(hold_line(hold))
        return out

    def pending(self, expected: Dict[str, int], aircraft: Sequence[str]) -> List[str]:
        """Return the tracks whose last fix (``expected``) one of ``aircraft`` has not answered."""
        return sorted(track for track, stamp in expected.items()
                      if any(self.answered.get((a, track)) != stamp for a in aircraft))
