"""
Per-track state of the node: each drone track's latest fix, its place in the queue, its result.

Pure Python, no rclpy: the node keeps one :class:`TrackTable` under its lock. A track is
named by the detection stack's id (``child_frame_id`` of its Odometry fixes); the
``sightings`` topics feed the one anonymous track :data:`ANONYMOUS_TRACK`.

Scheduling: a track with fixes newer than its result is *dirty*. It keeps up to
:data:`BACKLOG` of them, oldest first, dropping the oldest beyond (coalescing), and when
it is taken, those that have waited longer than :data:`MAX_WAIT` (but the newest). The next
computation takes at most :data:`BATCH` fixes in rounds over the dirty tracks, least
recently served first: each track's oldest queued fix, then each one's next, and so on. So
a burst of fixes, or a computation held up for a few fix periods, still gets every fix a
series of its own; many tracks reporting at once share computations (the fixes of one are
assessed together, which costs less than one by one); a flood never queues more than
BACKLOG fixes per track; a node with more work than it can do answers fresh fixes, not ever
older ones; and a track reporting at 100 Hz cannot delay one reporting at 1 Hz by more than
the computation already running (of at most BATCH fixes). With several computing threads, a
second computation of a table starts only on a full BATCH of ready fixes (see ``take``).

Results belong to a *generation* (one flight plan and one set of parameters): a new plan or
setting starts a new generation and queues every track again, and each track keeps its
previous result, marked *superseded*, until its new one exists (so the combined risk and the
alert never lose a track to a re-plan). A superseded result is combined with the new ones
only when it lies on the new generation's time *grid* (liftoff, time step and horizon); if
one does not, :meth:`TrackTable.held` says so and the node holds its outputs until that
track is re-planned.

Accounting: each accepted fix ends in exactly one of three counts. It is *answered* when a
publication carries its answer: a series (``result_fix``) or, for its track's newest fix, the
state that kept it from one (beyond the horizon, too much work, failed). It is *coalesced*
when its track's answer to a newer fix goes out first (dropped from a full or stale queue,
computed on a plan replaced meanwhile, or replaced before the held outputs went out). It is
*unanswered* when its track leaves (timed out, or dropped by a frame change) before either.
One mechanism does it all: the fixes of a track are numbered (``Fix.seq``), and
:meth:`TrackTable.mark_published`, called for each publication, counts the numbers between
the track's last published answer and this one as coalesced; nothing is counted earlier, so a
fix whose answer is still to go out (queued, computed, re-planned, held) is not counted yet,
and an answer published again (a superseded series, a re-plan of the same fix) is no new one.
"""

from collections import Counter
from dataclasses import dataclass
from dataclasses import field
import heapq
from typing import Any, Dict, Hashable, Iterator, List, Optional, Tuple

import numpy as np

from .alerting import AlertState
from .input_guard import Refusal

#: Track id of fixes from ``sightings`` and ``sightings_with_covariance`` (no id of their own).
ANONYMOUS_TRACK = 'sightings'
#: Longest track id accepted (ids are kept per live track and shown in every output).
MAX_ID_LENGTH = 128
#: Fixes a track keeps queued; beyond, the oldest is dropped unassessed (coalesced). 16 absorb
#: a burst of 0.16 s of fixes at 100 Hz (a sender or network stall that delivers them at once).
BACKLOG = 16
#: Most fixes assessed in one computation: what a 1 Hz track may wait behind.
BATCH = 4
#: A queued fix that has waited longer than this (s since its arrival) is dropped when taken,
#: unless it is its track's newest: an overloaded node answers fresh fixes.
MAX_WAIT = 0.25

# What a track's latest fix has come to.
WAITING = 'waiting_for_departure'   # kept: no flight plan or liftoff time to assess it against
PENDING = 'pending'                 # queued for a computation (a new fix, plan or setting)
ASSESSED = 'assessed'               # its result answers its latest fix
BEYOND_HORIZON = 'beyond_horizon'   # the plan in force ends before the fix
TOO_MUCH_WORK = 'too_much_work'     # the series from the fix exceeds the core's work limits
FAILED = 'failed'                   # the core raised on it (see the log)
STATES = (WAITING, PENDING, ASSESSED, BEYOND_HORIZON, TOO_MUCH_WORK, FAILED)
#: The states that answer a track's newest fix without a series.
NO_SERIES = (BEYOND_HORIZON, TOO_MUCH_WORK, FAILED)


@dataclass(frozen=True, eq=False)
class Fix:
    """An accepted fix as received: absolute stamp (ns), position, covariance or None."""

    stamp_ns: int
    position: np.ndarray
    covariance: Optional[np.ndarray]
    received: float = 0.0      # time.perf_counter() on arrival, for compute_ms
    done_before: int = 0       # computations finished when it was accepted
    seq: int = 0               # its number among its track's accepted fixes (1, 2, ...)


@dataclass(eq=False)
class Track:
    """One live track."""

    track_id: str
    serial: int                 # unique per track for the node's life (RViz marker ids)
    fix: Fix                    # latest accepted fix
    updated_ns: int             # node time of the latest accepted fix
    alert: AlertState
    backlog: List[Fix] = field(default_factory=list)   # queued fixes, oldest first
    served: int = -1            # job number of its latest computation (-1: none yet)
    state: str = PENDING
    detail: str = ''
    result: Any = None          # core Update answering result_fix
    result_fix: Optional[Fix] = None
    result_grid: Hashable = None    # the time grid of the generation that computed it
    superseded: bool = False    # result is of an older generation (a re-plan is queued)
    requeued: Optional[Fix] = None  # the fix queued again by the latest new generation
    published_seq: int = 0      # seq of the newest fix whose answer went out (0: none)
    waited: int = 0             # computations finished between result_fix and its own
    compute_ms: float = float('nan')   # arrival of result_fix to its result
    computing: int = 0          # the computation (Job.computation) that has it; 0: none

    @property
    def dirty(self) -> bool:
        """Return whether fixes wait for a computation."""
        return bool(self.backlog)

    @property
    def ready(self) -> bool:
        """Return whether fixes wait and no computation has the track (it may be taken)."""
        return bool(self.backlog) and not self.computing

    @property
    def answer_seq(self) -> int:
        """Return the seq of the fix a publication now answers (0: none, see the module)."""
        if self.result_fix is not None:
            return self.result_fix.seq
        return self.fix.seq if self.state in NO_SERIES else 0


@dataclass(frozen=True)
class Job:
    """One fix of a track to assess, for one generation (made by :meth:`TrackTable.take`)."""

    track_id: str
    fix: Fix
    generation: int
    waited: int
    last: bool = True           # the last fix of its computation
    replan: bool = False        # a fix queued again by a new generation (not a new fix)
    serial: int = 0             # Track.serial of its track (a track of the same id may follow)
    computation: int = 0        # the computation's number (TrackTable.take counts them)


@dataclass
class TrackTable:
    """The live tracks, at most ``max_tracks``, dropped ``timeout_ns`` after their last fix."""

    max_tracks: int
    timeout_ns: int
    on_threshold: float
    off_threshold: float
    generation: int = 0
    grid: Hashable = None       # the current generation's time grid (see invalidate)
    done: int = 0               # computations finished (stored or discarded), not fixes
    dropped: int = 0            # tracks timed out
    coalesced: int = 0          # fixes overtaken by a newer one of their track, unanswered
    unanswered: int = 0         # fixes whose track left before they were answered
    _tracks: Dict[str, Track] = field(default_factory=dict)
    _jobs: int = 0
    _serials: int = 0

    # --- admission -------------------------------------------------------------------------

    @staticmethod
    def check_id(track_id: str, reserved_ok: bool = False) -> Optional[Refusal]:
        """Refuse an empty, overlong or (on the tracks topic) the anonymous track id."""
        if not track_id:
            return Refusal('bad_track_id', 'no track id (child_frame_id is empty)')
        if len(track_id) > MAX_ID_LENGTH:
            return Refusal('bad_track_id', f'track id of {len(track_id)} characters (limit '
                                           f'{MAX_ID_LENGTH})')
        if '\ufffd' in track_id:
            return Refusal('bad_track_id', f'track id {track_id!r} is not valid UTF-8 (or '
                                           'holds U+FFFD): ids that differ only in invalid '
                                           'bytes would merge')
        if track_id == ANONYMOUS_TRACK and not reserved_ok:
            return Refusal('bad_track_id', f'{ANONYMOUS_TRACK!r} is reserved for the fixes '
                                           'of the sightings topics')
        return None

    def admit(self, track_id: str) -> Optional[Refusal]:
        """Refuse a new track id when the table is full (existing tracks always pass)."""
        if track_id in self._tracks or len(self._tracks) < self.max_tracks:
            return None
        return Refusal('too_many_tracks', f'{len(self._tracks)} live tracks (max_tracks '
                                          f'{self.max_tracks}): new track {track_id!r} '
                                          'refused until one times out')

    def last_stamp(self, track_id: str) -> Optional[int]:
        """Stamp of the track's latest accepted fix (None: no such track)."""
        track = self._tracks.get(track_id)
        return track.fix.stamp_ns if track is not None else None

    def accept(self, track_id: str, fix: Fix, now_ns: int, waiting: bool = False) -> Track:
        """Store the track's newest fix (creating the track) and queue it (see BACKLOG)."""
        track = self._tracks.get(track_id)
        fix = Fix(fix.stamp_ns, fix.position, fix.covariance, fix.received, self.done,
                  track.fix.seq + 1 if track is not None else 1)
        if track is None:
            self._serials += 1
            track = Track(track_id, self._serials, fix, now_ns,
                          AlertState(self.on_threshold, self.off_threshold))
            self._tracks[track_id] = track
        track.fix, track.updated_ns = fix, now_ns
        track.backlog.append(fix)
        if len(track.backlog) > BACKLOG:
            del track.backlog[0]        # coalesced when a newer answer goes out
        track.state, track.detail = WAITING if waiting else PENDING, ''
        return track

    # --- life cycle ------------------------------------------------------------------------

    def expire(self, now_ns: int) -> List[Track]:
        """
        Drop the tracks without a fix for longer than the timeout; return them.

        A track updated after ``now_ns`` goes too: the clock went back (a bag played
        again), and its newer stamps would refuse every fix to come as out of order.
        """
        old = [t for t in self._tracks.values()
               if not 0 <= now_ns - t.updated_ns <= self.timeout_ns]
        for track in old:
            del self._tracks[track.track_id]
        self.dropped += len(old)
        self._leave(old)
        return old

    def clear(self) -> List[Track]:
        """Drop every track (e.g. when the frame changes); return them."""
        old = list(self._tracks.values())
        self._tracks.clear()
        self._leave(old)
        return old

    def _leave(self, gone: List[Track]) -> None:
        """Count the fixes of tracks gone that no publication answered, nor a newer one."""
        self.unanswered += sum(t.fix.seq - t.published_seq for t in gone)

    def invalidate(self, grid: Hashable = None, keep: bool = True) -> None:
        """
        Start a new generation on time grid ``grid``: queue every track again.

        Each track keeps its result, marked superseded, until its new one is stored (with
        ``keep`` False, e.g. without a departure to compute them on, the results go). The
        grid is whatever identifies the samples of a series (the node gives liftoff, time
        step and horizon): results of different grids cannot be combined.
        """
        self.generation += 1
        self.grid = grid
        for track in self._tracks.values():
            if not keep:
                track.result, track.result_fix = None, None
                track.alert.reset()
            track.superseded = track.result is not None
            if not track.backlog:
                track.backlog = [track.fix]
                track.requeued = track.fix
            track.state, track.detail = PENDING, ''

    def mark_published(self) -> None:
        """
        Note that every track's answer in force has gone out (call once per publication).

        The fixes of a track between its answer published last and this one got none of
        their own: they are counted coalesced now. An answer no newer than the last (a
        superseded series again, a re-plan of the same fix) answers nothing new.
        """
        for track in self._tracks.values():
            seq = track.answer_seq
            if seq > track.published_seq:
                self.coalesced += seq - track.published_seq - 1
                track.published_seq = seq

    def held(self) -> bool:
        """Return whether a superseded result lies on another grid than the current one."""
        return any(t.result is not None and t.result_grid != self.grid
                   for t in self._tracks.values())

    def replanning(self) -> int:
        """Return how many tracks still wait for their result of the current generation."""
        return sum(t.superseded for t in self._tracks.values())

    def set_thresholds(self, on_threshold: float, off_threshold: float) -> None:
        """Change the alert thresholds of every track (and of tracks to come), apply them."""
        self.on_threshold, self.off_threshold = on_threshold, off_threshold
        for track in self._tracks.values():
            track.alert.set_thresholds(on_threshold, off_threshold)
            if track.result is not None:
                track.alert.update(track.result.peak.value)

    def mark_waiting(self) -> None:
        """Mark the queued tracks as waiting for a departure (there is none)."""
        for track in self._tracks.values():
            if track.dirty:
                track.state = WAITING

    # --- scheduling ------------------------------------------------------------------------

    def has_dirty(self) -> bool:
        """Return whether some track waits for a computation."""
        return any(t.dirty for t in self._tracks.values())

    def take(self, now: float = 0.0) -> List[Job]:
        """
        Take at most BATCH queued fixes, in rounds over the dirty tracks served least recently.

        Each round takes the oldest queued fix of each dirty track, the track served least
        recently first (ties: the oldest track first). Empty when no track is dirty. A track
        with fixes left stays dirty, behind the other dirty tracks. ``now`` is on the clock of
        ``Fix.received``; the fixes that have waited longer than MAX_WAIT, but the newest,
        are dropped first.

        The tracks taken are *computing* until their computation's last job is finished (or
        :meth:`release`): no other computation takes them meanwhile, so that with several
        computing threads a track is never in two computations at once. While one runs,
        another starts only on a full BATCH of ready fixes (:meth:`_short_queue`).
        """
        ready = [t for t in self._tracks.values() if t.ready]
        if self._short_queue(ready):
            return []
        # At most BATCH fixes, and round one takes one of each track: only the first BATCH
        # tracks can be served, so only theirs are pruned of stale fixes.
        # nsmallest: linear in the tracks (a sort of them all per computation made a re-plan
        # of N tracks cost N^2 log N); it keeps the order of ties (the oldest track first).
        dirty = heapq.nsmallest(BATCH, ready, key=lambda t: t.served)
        if not dirty:
            return []
        self._jobs += 1
        for track in dirty:
            self._drop_stale(track, now)
        taken: List[Tuple[Track, Fix]] = []
        for depth in range(BATCH):
            taken += [(t, t.backlog[depth]) for t in dirty if depth < len(t.backlog)]
        taken = taken[:BATCH]
        for track, count in Counter(t for t, _ in taken).items():
            track.backlog = track.backlog[count:]
            track.served, track.state, track.computing = self._jobs, PENDING, self._jobs
        return [Job(t.track_id, f, self.generation, self.done - f.done_before,
                    k == len(taken) - 1, f is t.requeued, t.serial, self._jobs)
                for k, (t, f) in enumerate(taken)]

    def _short_queue(self, ready: List[Track]) -> bool:
        """
        Whether to leave the ready fixes to the computation running: fewer than a BATCH.

        With several computing threads, a free thread would otherwise take each fix as it
        comes, one a computation, and each computation publishes: at many tracks that many
        more publications, each costing in the number of tracks, under the GIL. The thread
        computing this table takes them when it is done (as a single thread would); a
        second joins in only when a full batch waits. No computation running: never.
        """
        if not any(t.computing for t in self._tracks.values()):
            return False
        return sum(len(t.backlog) for t in ready) < BATCH

    def release(self, jobs: List[Job]) -> None:
        """
        End the computation of these jobs (of one :meth:`take`): its tracks may be taken again.

        Finishing its last job does it; call this where a computation may end without (it
        failed): a track left out would never be computed again. Idempotent.
        """
        computations = {j.computation for j in jobs}
        for track in self._tracks.values():
            if track.computing in computations:
                track.computing = 0

    @staticmethod
    def _drop_stale(track: Track, now: float) -> None:
        """Drop the queued fixes that waited longer than MAX_WAIT, except the newest."""
        fresh = [f for f in track.backlog[:-1] if now - f.received <= MAX_WAIT]
        track.backlog = fresh + track.backlog[-1:]

    def finish(self, job: Job, result: Any = None, state: str = ASSESSED, detail: str = '',
               compute_ms: float = float('nan')) -> Optional[Track]:
        """
        Store what a job gave: a result, or the state that kept it from one.

        Returns the track, or None when the result no longer applies (the track was
        dropped, even if a new track of its id followed, or a new generation started
        meanwhile: the track keeps its previous result). A track with a newer fix keeps the
        result and stays ``pending``.
        """
        self.done += job.last
        if job.last:
            self.release([job])
        track = self._tracks.get(job.track_id)
        if track is None or track.serial != job.serial:
            return None
        if job.generation != self.generation:
            # The result is of the plan before: its fix is answered anew if the new
            # generation queued it again; if not, a newer fix's answer counts it coalesced.
            return None
        track.superseded = False
        if job.fix is track.requeued:
            track.requeued = None
        if result is not None:
            track.result, track.result_fix, track.waited = result, job.fix, job.waited
            track.result_grid, track.compute_ms = self.grid, compute_ms
            track.alert.update(result.peak.value)
        else:
            track.result, track.result_fix = None, None
            track.alert.reset()
        if job.fix is track.fix:
            track.state, track.detail = state, detail
        return track

    # --- reading ---------------------------------------------------------------------------

    def __len__(self) -> int:
        """Return the number of live tracks."""
        return len(self._tracks)

    def __iter__(self) -> Iterator[Track]:
        """Iterate over the live tracks, sorted by id."""
        return iter(sorted(self._tracks.values(), key=lambda t: t.track_id))

    def get(self, track_id: str) -> Optional[Track]:
        """Return the track of that id, or None."""
        return self._tracks.get(track_id)

    def assessed(self) -> List[Track]:
        """Return the tracks with a result (superseded ones too), sorted by id."""
        return [t for t in self if t.result is not None]
