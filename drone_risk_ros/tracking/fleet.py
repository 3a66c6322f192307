"""
The aircraft the node holds: per aircraft its plan, model, track results, alert and peak.

Pure Python, no rclpy: the node keeps one :class:`Fleet` under its lock. Each aircraft (named
by its id: the first joint name of its plan of phases, :data:`DEFAULT_AIRCRAFT` for the
``flight_plan`` Path and the ``liftoff_time`` parameter) has its own model (scenario and
Assessor of its plan) and its own :class:`~.track_table.TrackTable`: every accepted fix is
queued in every aircraft's table, so each pair of track and aircraft has its result, its
superseded result during a re-plan and its generation, exactly as one aircraft had before.

The default aircraft always exists (its plan may be none: then its tracks wait, as the node's
did without a departure); it carries the one-aircraft outputs. Its table is the reference for
what is per track only (admission, last stamps, expiry), which is the same in every table.

Scheduling: a computation takes the jobs of one aircraft (up to ``track_table.BATCH`` fixes,
in the table's rounds over its tracks), the aircraft served least recently first. So the
work, which grows as tracks x aircraft, is shared fairly across both: no aircraft waits
behind another's re-plan by more than one computation per other aircraft.
"""

from dataclasses import dataclass
from dataclasses import field
import math
from typing import Any, Dict, Iterator, List, Optional, Tuple

from .alerting import alert_tracks
from .alerting import AlertState
from .alerting import AlertUpdate
from .diagnostics import OK
from .diagnostics import WARN
from .id_lists import id_list
from .id_lists import stamped_list
from .input_guard import check_horizon
from .input_guard import Refusal
from .stamps import seconds_since
from .stamps import stamp_text
from .track_table import Job
from .track_table import MAX_ID_LENGTH
from .track_table import Track
from .track_table import TrackTable
from ..core import AIRBORNE
from ..core import combine
from ..core import Peak

#: The aircraft of the ``flight_plan`` Path, of the scenario's plan (``liftoff_time``) and
#: of a plan of phases without joint names.
DEFAULT_AIRCRAFT = 'aircraft'
#: The largest ``max_aircraft``: the depth of the plan subscription's history, which keeps
#: one plan per aircraft for a node that starts late.
MAX_AIRCRAFT_LIMIT = 64


def check_aircraft_id(aircraft_id: str) -> Optional[Refusal]:
    """Refuse an empty, overlong or invalid (U+FFFD) aircraft id, as track ids are."""
    why = ('is empty' if not aircraft_id
           else f'has {len(aircraft_id)} characters (limit {MAX_ID_LENGTH})'
           if len(aircraft_id) > MAX_ID_LENGTH
           else 'is not valid UTF-8 (or holds U+FFFD)' if '\ufffd' in aircraft_id else None)
    if why is None:
        return None
    return Refusal('plan_bad_aircraft_id', f'aircraft id {aircraft_id[:MAX_ID_LENGTH]!r} '
                                           f'(joint_names[0]) {why}')


@dataclass(eq=False)
class Aircraft:
    """One aircraft: its plan and model, the results of every track against it, its alert."""

    aircraft_id: str
    model: Any                     # ros.model.Model: scenario, assessor, liftoff_ns, ...
    table: TrackTable
    alert: AlertState
    plan: Any = None               # ros.plans.Plan in force (None: the parameters')
    peak: Peak = field(default_factory=lambda: Peak(None, None))   # of its combination
    alert_ids: Tuple[str, ...] = ()
    answers: Tuple[Tuple[str, int], ...] = ()   # (track id, fix stamp) of its combination
    redrawn: List[str] = field(default_factory=list)   # tracks re-planned, not yet published
    recombine: bool = False        # publish again (a track or the plan left)
    published_at: float = -math.inf    # time.monotonic() of its last publication
    served: int = -1               # computation number of its latest jobs

    @property
    def live(self) -> bool:
        """Return whether it has a plan to assess fixes against."""
        return self.model.liftoff_ns is not None

    @property
    def start_ns(self) -> Optional[int]:
        """Return its start (liftoff, or the plan's start), None without a plan."""
        return self.model.liftoff_ns

    @property
    def end_ns(self) -> Optional[int]:
        """Return when its plan's assessment ends (start + horizon), None without a plan."""
        if self.model.liftoff_ns is None:
            return None
        return self.model.liftoff_ns + int(round(self.model.scenario.horizon * 1e9))

    @property
    def kind(self) -> str:
        """Return core DEPARTURE or AIRBORNE, as ``FlightPlan.kind`` says of its plan."""
        return self.model.scenario.aircraft.flight_plan.kind

    def combine(self) -> Tuple[List[Track], Any, AlertUpdate]:
        """
        Combine its assessed tracks (``core.combine``), update its peak and alert.

        Returns the tracks, the core's combination (None without tracks) and the alert update.
        """
        assessed = self.table.assessed()
        combined = combine([t.result for t in assessed]) if assessed else None
        self.peak = combined.peak if combined is not None else Peak(None, None)
        alert = self.alert.update(self.peak.value)
        self.alert_ids = tuple(alert_tracks(alert.active, [
            (t.track_id, t.alert.active, t.result.peak.value) for t in assessed]))
        self.answers = tuple((t.track_id, t.result_fix.stamp_ns) for t in assessed)
        return assessed, combined, alert


def _seconds_text(ns: Optional[int]) -> str:
    return stamp_text(ns) if ns is not None else ''


def aircraft_status(aircraft: Aircraft, now_ns: int) -> Tuple[int, str, Dict[str, str]]:
    """
    Return (level, message, key-values) of a live aircraft's status (``aircraft_status``).

    As of its latest publication: WARN while its alert is on. Lists are comma separated.
    """
    start = aircraft.start_ns
    assert start is not None, 'only a live aircraft has a status'
    peak, kind = aircraft.peak, aircraft.kind
    peak_text = f'{peak.value:.3g}' if peak.value is not None else 'none (no track assessed)'
    if aircraft.alert.active:
        level, message = WARN, (f'alert: combined peak {peak_text}; track(s) '
                                + ', '.join(aircraft.alert_ids))
    else:
        level, message = OK, (f'combined peak {peak_text} over '
                              f'{len(aircraft.answers)} track(s)')
    return level, message, {
        'kind': kind,
        'start': stamp_text(start),
        'airborne': str(kind == AIRBORNE or now_ns >= start).lower(),
        'tracks': id_list(t for t, _ in aircraft.answers),
        'peak': repr(peak.value),
        'peak_t': repr(peak.t) if peak.t is not None else '',
        'alert': str(aircraft.alert.active).lower(),
        'alert_tracks': id_list(aircraft.alert_ids),
        'answers': stamped_list(aircraft.answers),
        'newest_fix': _seconds_text(max((s for _, s in aircraft.answers), default=None)),
    }


def alert_text(aircraft: List[Aircraft], active: bool) -> str:
    """Return the log line of the overall alert: the aircraft and tracks that raise it."""
    if not active:
        return 'alert off: ' + ('; '.join(f'aircraft {a.aircraft_id} combined peak '
                                          f'{a.peak.value:.3g}' for a in aircraft)
                                or 'no aircraft')
    return 'alert ON: ' + '; '.join(
        f'aircraft {a.aircraft_id} combined peak {a.peak.value:.3g} at t = {a.peak.t:.1f} s, '
        f'track(s) {", ".join(a.alert_ids)}' for a in aircraft if a.alert.active)


class Fleet:
    """The aircraft, at most ``max_aircraft`` live ones; the default one always there."""

    def __init__(self, default_model: Any, max_tracks: int, timeout_ns: int,
                 on_threshold: float, off_threshold: float, max_aircraft: int) -> None:
        """Start with the default aircraft on ``default_model`` (its liftoff may be None)."""
        self.max_aircraft = max_aircraft
        self._limits = (max_tracks, timeout_ns, on_threshold, off_threshold)
        self.default = self._new(DEFAULT_AIRCRAFT, default_model, None)
        self._aircraft: Dict[str, Aircraft] = {DEFAULT_AIRCRAFT: self.default}
        self._computations = 0

    def _new(self, aircraft_id: str, model: Any, plan: Any) -> Aircraft:
        max_tracks, timeout_ns, on, off = self._limits
        return Aircraft(aircraft_id, model, TrackTable(max_tracks, timeout_ns, on, off),
                        AlertState(on, off), plan)

    # --- the aircraft ------------------------------------------------------------------------

    def __iter__(self) -> Iterator[Aircraft]:
        """Iterate over the aircraft, the default first, the others by id."""
        others = sorted((a for a in self._aircraft.values() if a is not self.default),
                        key=lambda a: a.aircraft_id)
        return iter([self.default] + others)

    def live(self) -> List[Aircraft]:
        """Return the aircraft with a plan, the default first."""
        return [a for a in self if a.live]

    def get(self, aircraft_id: str) -> Optional[Aircraft]:
        """Return the aircraft of that id, or None."""
        return self._aircraft.get(aircraft_id)

    def admit(self, aircraft_id: str) -> Optional[Refusal]:
        """Refuse a plan of a new aircraft while ``max_aircraft`` are live."""
        known = self._aircraft.get(aircraft_id)
        if known is not None and known.live:
            return None
        count = len(self.live())
        if count < self.max_aircraft:
            return None
        return Refusal('too_many_aircraft', f'{count} live aircraft (max_aircraft '
                                            f'{self.max_aircraft}): the plan of new aircraft '
                                            f'{aircraft_id!r} is refused until one leaves')

    def add(self, aircraft_id: str, model: Any, plan: Any) -> Aircraft:
        """Add a new aircraft (not the default one), its table holding every live track."""
        aircraft = self._new(aircraft_id, model, plan)
        for track in self.default.table:
            aircraft.table.accept(track.track_id, track.fix, track.updated_ns)
        aircraft.table.invalidate(model.grid)
        self._aircraft[aircraft_id] = aircraft
        return aircraft

    def remove(self, aircraft_id: str) -> Optional[Aircraft]:
        """Remove an aircraft (not the default one); return it, or None if there is none."""
        if aircraft_id == DEFAULT_AIRCRAFT:
            raise ValueError('the default aircraft is never removed')
        return self._aircraft.pop(aircraft_id, None)

    def ended(self, now_ns: int) -> List[Aircraft]:
        """Return the aircraft but the default whose plan's assessment ended before now."""
        return [a for a in self if a is not self.default and a.end_ns is not None
                and a.end_ns <= now_ns]

    def set_limits(self, max_tracks: int, timeout_ns: int, on_threshold: float,
                   off_threshold: float, max_aircraft: int) -> None:
        """Apply new track limits and thresholds to every aircraft (and those to come)."""
        self._limits = (max_tracks, timeout_ns, on_threshold, off_threshold)
        self.max_aircraft = max_aircraft
        for aircraft in self:
            aircraft.alert.set_thresholds(on_threshold, off_threshold)
            aircraft.table.set_thresholds(on_threshold, off_threshold)
            aircraft.table.max_tracks = max_tracks
            aircraft.table.timeout_ns = timeout_ns

    # --- tracks ------------------------------------------------------------------------------

    def beyond_horizon(self, stamp_ns: int) -> Optional[Refusal]:
        """Refuse a fix at or after the horizon of every live aircraft (None: none is live)."""
        refusals = [check_horizon(seconds_since(stamp_ns, a.model.liftoff_ns),
                                  a.model.scenario.horizon) for a in self.live()]
        if refusals and all(refusals):
            return refusals[0]
        return None

    def accept(self, track_id: str, fix: Any, now_ns: int) -> None:
        """Queue an accepted fix of a track for every aircraft."""
        for aircraft in self:
            aircraft.table.accept(track_id, fix, now_ns, waiting=not aircraft.live)

    def expire(self, now_ns: int) -> List[Tuple[Aircraft, List[Track]]]:
        """Drop the timed-out tracks of every aircraft; return (aircraft, its dropped)."""
        return [(a, a.table.expire(now_ns)) for a in self]

    # --- scheduling --------------------------------------------------------------------------

    def take(self, now: float) -> Optional[Tuple[Aircraft, List[Job]]]:
        """Return the next jobs: of the live aircraft served least recently that has some."""
        for aircraft in sorted(self.live(), key=lambda a: a.served):
            jobs = aircraft.table.take(now)
            if jobs:
                self._computations += 1
                aircraft.served = self._computations
                return aircraft, jobs
        return None

    def to_recombine(self) -> Optional[Aircraft]:
        """Return an aircraft whose outputs are to be published again (clearing its flag)."""
        for aircraft in self:
            if aircraft.recombine:
                aircraft.recombine = False
                return aircraft
        return None
