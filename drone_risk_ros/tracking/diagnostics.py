"""
What the node reports on /diagnostics and on track_status: pure functions, no rclpy.

The level of /diagnostics is the node's health, as ROS tools (aggregators,
rqt_robot_monitor) expect: OK; WARN when input is refused, stale or missing (no departure to
assess against, a track the plan no longer covers), or when fixes come faster than they are
computed and some are dropped unassessed; ERROR when something failed. The
collision alarm is not a health problem: it is the ``alert`` topic and a key-value here.
"""

import copy
import dataclasses
from dataclasses import dataclass
import math
import operator
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from .input_guard import InputGuard
from .input_guard import PLAN_REASONS
from .input_guard import REASONS
from .input_guard import SIGHTING_REASONS
from .stamps import seconds
from .stamps import seconds_since
from .stamps import stamp_text
from .track_table import ASSESSED
from .track_table import FAILED
from .track_table import PENDING
from .track_table import Track
from .track_table import TrackTable
from ..core import Peak

#: Diagnostic levels (the values of diagnostic_msgs/DiagnosticStatus).
OK, WARN, ERROR = 0, 1, 2
#: Problems named in one status message; more are counted.
MAX_NAMED = 3

NAN = math.nan
#: The key of a track's age among its key-values: of a live track's, the one that moves with
#: the clock alone.
AGE_KEY = 'age'


@dataclass(frozen=True)
class TrackReport:
    """One live track as reported."""

    track_id: str
    state: str
    detail: str
    fix_stamp_ns: int                  # its latest accepted fix
    age: float                         # s of node time since that fix's stamp
    answers_stamp_ns: Optional[int]    # the fix its series answers (None: no series)
    fix_time: float = NAN              # that fix in s since liftoff
    series_start: float = NAN          # first sample of its series (s since liftoff)
    peak: float = NAN
    peak_time: float = NAN
    mode: str = 'none'
    trajectories: int = 0
    converged: bool = True
    angles: Optional[Tuple[float, float]] = None
    alert: bool = False
    waited: int = 0                    # computations finished between its fix and its own
    compute_ms: float = NAN            # arrival of the fix to its series being ready
    superseded: bool = False           # its series predates the latest plan or setting
    position: Optional[Tuple[float, ...]] = None   # its latest accepted fix (node frame, m)
    wgs84: Optional[Tuple[float, ...]] = None      # the same in WGS84 (None: no origin)
    mode_changes: Tuple[Tuple[float, str, str], ...] = ()  # a mixed mode's (core Update)


@dataclass(frozen=True)
class Counts:
    """The node's counters since it started."""

    received: int = 0
    accepted: int = 0
    plans_received: int = 0
    plans_accepted: int = 0
    computed: int = 0
    assess_failed: int = 0
    callback_failed: int = 0
    by_reason: Optional[Mapping[str, int]] = None
    coalesced: int = 0          # accepted fixes overtaken by a newer one of their track
    unanswered: int = 0         # accepted fixes whose track left before an answer went out

    def reason(self, name: str) -> int:
        """Return the refusals counted under ``name``."""
        return (self.by_reason or {}).get(name, 0)

    @property
    def refused(self) -> int:
        """Return the refused fixes."""
        return sum(self.reason(r) for r in SIGHTING_REASONS)

    @property
    def plans_refused(self) -> int:
        """Return the refused flight plans."""
        return sum(self.reason(r) for r in PLAN_REASONS)

    @property
    def failures(self) -> int:
        """Return the failures: assessments and callbacks that raised."""
        return self.assess_failed + self.callback_failed


@dataclass(frozen=True)
class NodeReport:
    """The node's state as reported."""

    departure: str                     # where the flight plan in force came from, or 'none'
    liftoff_ns: Optional[int]
    horizon: float
    alert: bool
    alert_tracks: Tuple[str, ...]
    peak: float                        # of the combined series (0: no track in it)
    peak_time: float
    tracks: Tuple[TrackReport, ...]
    max_tracks: int
    tracks_dropped: int
    counts: Counts
    stale_after: float
    max_trajectories: int
    latest: Optional[TrackReport] = None   # the track computed last
    clock_missing: bool = False        # the node clock reads 0 (use_sim_time, no /clock yet)
    aircraft: Tuple[str, ...] = ()     # the live aircraft (see fleet), the default's included


@dataclass
class Tally:
    """What the node counts besides its input guard: computations and failures."""

    computed: int = 0
    assess_failed: int = 0
    callback_failed: int = 0


@dataclass(frozen=True)
class Departure:
    """The departure in force, as reported: where it came from, its liftoff and horizon."""

    source: str
    liftoff_ns: Optional[int]
    horizon: float
    max_trajectories: int
    geodetic: Any                      # tracking.geodetic's frame of the node's origin


def track_report(track: Track, now_ns: int, liftoff_ns: Optional[int],
                 geodetic: Any) -> TrackReport:
    """Return one track as the diagnostics functions read it (``geodetic``: to WGS84)."""
    base = TrackReport(track.track_id, track.state, track.detail, track.fix.stamp_ns,
                       _age(track, now_ns), None,
                       alert=track.alert.active, superseded=track.superseded,
                       position=tuple(map(float, track.fix.position)),
                       wgs84=geodetic.to_wgs84(track.fix.position))
    result, fix = track.result, track.result_fix
    if result is None or fix is None or liftoff_ns is None:
        return base
    peak = result.peak
    return dataclasses.replace(
        base, answers_stamp_ns=fix.stamp_ns, fix_time=seconds_since(fix.stamp_ns, liftoff_ns),
        series_start=float(result.t[0]) if len(result.t) else NAN,
        peak=peak.probability if peak.probability is not None else NAN,
        peak_time=peak.time_or_nan, mode=result.mode, mode_changes=result.mode_changes,
        trajectories=result.trajectories,
        converged=result.converged, angles=result.collision_angle_deg, waited=track.waited,
        compute_ms=track.compute_ms)


#: The fields of a TrackReport but its age.
_BUT_AGE = operator.attrgetter(*(f.name for f in dataclasses.fields(TrackReport)
                                 if f.name != AGE_KEY))


def same_but_age(a: TrackReport, b: TrackReport) -> bool:
    """Return whether two reports hold the same objects in every field but the age."""
    return all(x is y for x, y in zip(_BUT_AGE(a), _BUT_AGE(b)))


def _report_inputs(track: Track, liftoff_ns: Optional[int], geodetic: Any) -> Tuple[Any, ...]:
    """Return what :func:`track_report` reads of a track, but the clock."""
    return (track.state, track.detail, track.fix, track.alert.active, track.superseded,
            track.result, track.result_fix, track.waited, track.compute_ms, liftoff_ns,
            geodetic)


class TrackReports:
    """
    :func:`track_report` of every live track, rebuilt only for the tracks that changed.

    The node reports all its tracks in every publication, and most have not changed since
    the last one (at 20 tracks building the reports anew cost about 1 ms a publication):
    a track whose inputs to :func:`track_report` are the same objects as last time gets its
    last report with only the age renewed. Keeps only the live tracks' (bounded memory).
    """

    def __init__(self) -> None:
        """Start with no reports."""
        self._kept: Dict[int, Tuple[Tuple[Any, ...], TrackReport]] = {}

    def reports(self, table: TrackTable, now_ns: int, liftoff_ns: Optional[int],
                geodetic: Any) -> Tuple[TrackReport, ...]:
        """Return the reports of the table's tracks (in its order), as of ``now_ns``."""
        kept, self._kept = self._kept, {}
        out = []
        for track in table:
            inputs = _report_inputs(track, liftoff_ns, geodetic)
            old = kept.get(track.serial)
            if old is not None and all(x is y for x, y in zip(old[0], inputs)):
                report = _aged(old[1], _age(track, now_ns))
            else:
                report = track_report(track, now_ns, liftoff_ns, geodetic)
            self._kept[track.serial] = (inputs, report)
            out.append(report)
        return tuple(out)


def _age(track: Track, now_ns: int) -> float:
    return seconds_since(now_ns, track.fix.stamp_ns)


def _aged(report: TrackReport, age: float) -> TrackReport:
    """Return a copy of a report with another age (a third of dataclasses.replace's cost)."""
    aged = copy.copy(report)
    object.__setattr__(aged, AGE_KEY, age)     # a new object, frozen from here on
    return aged


def node_report(departure: Departure, table: TrackTable, guard: InputGuard, tally: Tally,
                alert: bool, alert_tracks: Tuple[str, ...], peak: Peak,
                latest_id: Optional[str], stale_after: float, now_ns: int,
                reports: Optional[TrackReports] = None) -> NodeReport:
    """Return the node's state as the diagnostics functions read it (``reports``: kept)."""
    tracks = (reports or TrackReports()).reports(table, now_ns, departure.liftoff_ns,
                                                 departure.geodetic)
    counts = Counts(guard.received, guard.accepted, guard.plans_received, guard.plans_accepted,
                    tally.computed, tally.assess_failed, tally.callback_failed,
                    dict(guard.counts), table.coalesced, table.unanswered)
    return NodeReport(
        departure=departure.source, liftoff_ns=departure.liftoff_ns,
        horizon=departure.horizon, alert=alert, alert_tracks=alert_tracks,
        peak=peak.value, peak_time=peak.time_or_nan, tracks=tracks,
        max_tracks=table.max_tracks, tracks_dropped=table.dropped, counts=counts,
        stale_after=stale_after, max_trajectories=departure.max_trajectories,
        latest=next((r for r in tracks if r.track_id == latest_id), None))


def mode_change_text(changes: Sequence[Tuple[float, str, str]]) -> str:
    """Say where a mixed update's mode changes along the tolerance L ('' for none)."""
    return '; '.join(f'{below} for L < {tol:.6g} m, {above} from there'
                     for tol, below, above in changes)


def _stale(track: TrackReport, stale_after: float) -> bool:
    return track.age > stale_after


def _since(now: Counts, before: Optional[Counts]) -> Tuple[int, int, Dict[str, int]]:
    """Failures, coalesced fixes and refusals (by reason) since ``before`` (None: start)."""
    before = before or Counts()
    refusals = {r: now.reason(r) - before.reason(r) for r in REASONS}
    return (now.failures - before.failures, now.coalesced - before.coalesced,
            {r: n for r, n in refusals.items() if n > 0})


def _named(items: Sequence[str]) -> str:
    more = len(items) - MAX_NAMED
    return ', '.join(items[:MAX_NAMED]) + (f' and {more} more' if more > 0 else '')


def _problems(report: NodeReport, previous: Optional[Counts]
              ) -> Tuple[List[str], List[str]]:
    """Return (errors, warnings) as message fragments."""
    failures, dropped, refusals = _since(report.counts, previous)
    errors, warnings = [], []
    if failures:
        errors.append(f'{failures} failure(s) since the last report (see the log)')
    failed = [t.track_id for t in report.tracks if t.state == FAILED]
    if failed:
        errors.append(f'assessment failed for track(s) {_named(failed)}')
    if report.clock_missing:
        warnings.append('no clock: use_sim_time is set and no /clock has come; fixes are '
                        'refused (no_clock) until one does')
    if report.departure == 'none' and not report.aircraft:
        kept = len(report.tracks)
        warnings.append('no departure: waiting for flight_plan or flight_plan_phases (or set '
                        'liftoff_time)' + (f'; {kept} track(s) kept until one comes'
                                           if kept else ''))
    if dropped:
        warnings.append(f'fell behind: {dropped} fix(es) dropped unassessed since the last '
                        "report (fixes come faster than they are computed; each track's "
                        'newest is kept)')
    if refusals:
        ranked = sorted(refusals.items(), key=lambda kv: -kv[1])
        detail = _named([f'{r}: {n}' for r, n in ranked])
        warnings.append(f'refused {sum(refusals.values())} input(s) since the last report '
                        f'({detail})')
    stale = [f'{t.track_id} ({t.age:.1f} s)' for t in report.tracks
             if _stale(t, report.stale_after)]
    if stale:
        warnings.append(f'stale track(s): {_named(stale)}')
    left_out = [f'{t.track_id} ({t.state})' for t in report.tracks
                if t.state not in (ASSESSED, PENDING, FAILED) and report.departure != 'none']
    if left_out:
        warnings.append(f'not assessed: {_named(left_out)}')
    return errors, warnings


def _summary(report: NodeReport) -> str:
    if not report.tracks:
        return 'no tracks'
    text = f'{len(report.tracks)} track(s)'
    if not math.isnan(report.peak_time):
        text += f', combined peak {report.peak:.3g} at t = {report.peak_time:.1f} s'
    if report.alert:
        text = f'collision alert (track(s) {_named(list(report.alert_tracks))}); ' + text
    return text


def node_status(report: NodeReport, previous: Optional[Counts]
                ) -> Tuple[int, str, Dict[str, Any]]:
    """
    Level, message and key-values of /diagnostics.

    ``previous`` are the counts of the last report: refusals and failures since then set
    the level (None: since start).
    """
    errors, warnings = _problems(report, previous)
    level = ERROR if errors else WARN if warnings else OK
    message = '; '.join(errors + warnings + [_summary(report)])
    return level, message, _node_values(report)


def _node_values(report: NodeReport) -> Dict[str, Any]:
    c = report.counts
    latest = report.latest
    ages = [t.age for t in report.tracks]
    values: Dict[str, Any] = {
        'alert': report.alert,
        'alert_tracks': list(report.alert_tracks),
        'peak_probability': report.peak,
        'peak_time': report.peak_time,
        'tracks': len(report.tracks),
        'max_tracks': report.max_tracks,
        'tracks_dropped': report.tracks_dropped,
        'flight_plan': report.departure,
        'aircraft': list(report.aircraft),
        'liftoff_time': seconds(report.liftoff_ns) if report.liftoff_ns is not None else NAN,
        'horizon': report.horizon,
        'staleness': min(ages) if ages else NAN,
        'track': latest.track_id if latest else '',
        'sighting_time': latest.fix_time if latest else NAN,
        'planning_mode': latest.mode if latest else 'none',
        'mode_changes': mode_change_text(latest.mode_changes) if latest else '',
        'trajectories': latest.trajectories if latest else 0,
        'max_trajectories': report.max_trajectories,
        'collision_angle_deg': list(latest.angles) if latest and latest.angles else '',
        'compute_ms': latest.compute_ms if latest else NAN,
        'received': c.received,
        'accepted': c.accepted,
        'refused': c.refused,
        'plans_received': c.plans_received,
        'plans_accepted': c.plans_accepted,
        'plans_refused': c.plans_refused,
        'computed': c.computed,
        'coalesced': c.coalesced,
        'unanswered': c.unanswered,
        'assess_failed': c.assess_failed,
        'callback_failed': c.callback_failed,
    }
    values.update({f'refused.{r}': c.reason(r) for r in REASONS})
    return values


def track_status(track: TrackReport, stale_after: float) -> Tuple[int, str, Dict[str, Any]]:
    """
    Level, message and key-values of one track on track_status.

    The level is the track's health: ERROR when its assessment failed, WARN when its fix is
    stale or could not be assessed (no departure, beyond the horizon, too much work), OK
    otherwise. Its alert is a key-value, as on /diagnostics.
    """
    return track_level(track, stale_after), _track_message(track), _track_values(track)


def track_level(track: TrackReport, stale_after: float) -> int:
    """Return the level of a track's status (see :func:`track_status`)."""
    return (ERROR if track.state == FAILED else
            WARN if track.state not in (ASSESSED, PENDING) or _stale(track, stale_after)
            else OK)


def _track_message(track: TrackReport) -> str:
    message = track.state + (f': {track.detail}' if track.detail else '')
    if track.answers_stamp_ns is not None:
        message += f'; peak {track.peak:.3g} at t = {track.peak_time:.1f} s'
    if track.superseded:
        message += '; superseded (re-planning after a change)'
    if track.alert:
        message += '; ALERT'
    return message


def _track_values(track: TrackReport) -> Dict[str, Any]:
    return {
        'track_id': track.track_id,
        'state': track.state,
        'detail': track.detail,
        'fix_stamp': stamp_text(track.fix_stamp_ns),
        'position': list(track.position) if track.position is not None else '',
        'position_wgs84': list(track.wgs84) if track.wgs84 is not None else '',
        AGE_KEY: track.age,
        'answers_stamp': (stamp_text(track.answers_stamp_ns)
                          if track.answers_stamp_ns is not None else ''),
        'fix_time': track.fix_time,
        'series_start': track.series_start,
        'peak_probability': track.peak,
        'peak_time': track.peak_time,
        'planning_mode': track.mode,
        'mode_changes': mode_change_text(track.mode_changes),
        'trajectories': track.trajectories,
        'converged': track.converged,
        'collision_angle_deg': list(track.angles) if track.angles else '',
        'alert': track.alert,
        'superseded': track.superseded,
        'waited': track.waited,
        'compute_ms': track.compute_ms,
    }


def combined_status(report: NodeReport, track_ids: Sequence[str], series_start: float,
                    newest_ns: Optional[int]) -> Tuple[int, str, Dict[str, Any]]:
    """
    Level, message and key-values of the combination published with a series.

    ``track_ids`` are the tracks in it (the joints of track_risk), ``series_start`` its
    first sample and ``newest_ns`` the stamp of the newest fix in it. WARN when live
    tracks are left out of it (not yet assessed, or not assessable). ``superseded`` names
    the tracks in it whose series is of the plan or settings before the latest change.
    """
    ids = set(track_ids)
    left_out = [t.track_id for t in report.tracks if t.track_id not in ids]
    superseded = [t.track_id for t in report.tracks if t.superseded and t.track_id in ids]
    level = WARN if left_out else OK
    message = (f'{len(track_ids)} track(s) combined'
               + (f'; left out: {_named(left_out)}' if left_out else '')
               + (f'; {len(superseded)} superseded, re-planning after a change'
                  if superseded else '')
               + (f'; collision alert ({_named(list(report.alert_tracks))})'
                  if report.alert else ''))
    return level, message, {
        'liftoff_stamp': stamp_text(report.liftoff_ns) if report.liftoff_ns is not None else '',
        'series_start': series_start,
        'newest_fix_stamp': stamp_text(newest_ns) if newest_ns is not None else '',
        'tracks': list(track_ids),
        'left_out': left_out,
        'superseded': superseded,
        'peak_probability': report.peak,
        'peak_time': report.peak_time,
        'alert': report.alert,
        'alert_tracks': list(report.alert_tracks),
    }
