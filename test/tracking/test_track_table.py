"""Per-track state: admission, ordering, backlog, fair scheduling, timeouts (pure Python)."""

from dataclasses import dataclass

from drone_risk_ros.core import Peak
from drone_risk_ros.tracking.track_table import ANONYMOUS_TRACK
from drone_risk_ros.tracking.track_table import ASSESSED
from drone_risk_ros.tracking.track_table import BACKLOG
from drone_risk_ros.tracking.track_table import BATCH
from drone_risk_ros.tracking.track_table import BEYOND_HORIZON
from drone_risk_ros.tracking.track_table import FAILED
from drone_risk_ros.tracking.track_table import Fix
from drone_risk_ros.tracking.track_table import MAX_ID_LENGTH
from drone_risk_ros.tracking.track_table import MAX_WAIT
from drone_risk_ros.tracking.track_table import PENDING
from drone_risk_ros.tracking.track_table import TOO_MUCH_WORK
from drone_risk_ros.tracking.track_table import TrackTable
from drone_risk_ros.tracking.track_table import WAITING
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np

NS = 1_000_000_000


@dataclass
class FakeUpdate:
    """What the table reads of a core Update: its peak."""

    peak: Peak


def fix(stamp_s: float) -> Fix:
    return Fix(int(stamp_s * NS), np.zeros(3), None)


def table(max_tracks: int = 4, timeout_s: float = 10.0) -> TrackTable:
    return TrackTable(max_tracks, int(timeout_s * NS), 0.01, 0.005)


def update(p: float) -> FakeUpdate:
    return FakeUpdate(Peak(1.0, p))


def test_ids():
    assert TrackTable.check_id('radar-1') is None
    assert TrackTable.check_id('').reason == 'bad_track_id'
    assert TrackTable.check_id('x' * (MAX_ID_LENGTH + 1)).reason == 'bad_track_id'
    assert TrackTable.check_id('x' * MAX_ID_LENGTH) is None
    # The anonymous id belongs to the sightings topics only.
    assert TrackTable.check_id(ANONYMOUS_TRACK).reason == 'bad_track_id'
    assert TrackTable.check_id(ANONYMOUS_TRACK, reserved_ok=True) is None
    # Invalid UTF-8 decodes to U+FFFD: distinct ids would merge into one track.
    refusal = TrackTable.check_id(b'radar-\xff'.decode('utf-8', 'replace'))
    assert refusal.reason == 'bad_track_id' and 'UTF-8' in refusal.detail


def test_admission_is_bounded_and_keeps_existing_tracks():
    tracks = table(max_tracks=2)
    for name in ('a', 'b'):
        assert tracks.admit(name) is None
        tracks.accept(name, fix(1.0), NS)
    refusal = tracks.admit('c')
    assert refusal.reason == 'too_many_tracks' and "'c'" in refusal.detail
    assert tracks.admit('a') is None          # a live track always gets its fixes in
    assert len(tracks) == 2 and tracks.get('c') is None


def test_each_track_keeps_its_own_latest_stamp():
    tracks = table()
    tracks.accept('a', fix(5.0), NS)
    tracks.accept('b', fix(3.0), NS)
    assert tracks.last_stamp('a') == 5 * NS and tracks.last_stamp('b') == 3 * NS
    assert tracks.last_stamp('c') is None
    assert max(t.fix.stamp_ns for t in tracks) == 5 * NS


def test_the_backlog_keeps_the_newest_fixes_oldest_first():
    tracks = table()
    stamps = [1.0 + 0.01 * i for i in range(BACKLOG + 2)]
    for s in stamps:
        tracks.accept('a', fix(s), NS)
    batches = []
    while tracks.has_dirty():
        jobs = tracks.take()
        batches.append([j.fix.stamp_ns for j in jobs])
        for job in jobs:
            tracks.finish(job, update(0.5))
            tracks.mark_published()
    assert [len(b) for b in batches[:-1]] == [BATCH] * (len(batches) - 1)
    assert sum(batches, []) == [int(s * NS) for s in stamps[2:]]
    assert tracks.take() == []
    assert tracks.coalesced == 2            # counted when the answer to the next went out


def test_a_long_backlog_shares_its_computations_in_rounds():
    tracks = table()
    for s in range(BATCH + 1):
        tracks.accept('fast', fix(1.0 + 0.01 * s), NS)
    tracks.accept('slow', fix(1.0), NS)
    jobs = tracks.take()
    assert [j.track_id for j in jobs] == ['fast', 'slow'] + ['fast'] * (BATCH - 2)
    assert [j.fix.stamp_ns for j in jobs if j.track_id == 'fast'] == [
        int((1.0 + 0.01 * s) * NS) for s in range(BATCH - 1)]      # oldest first
    assert [j.last for j in jobs] == [False] * (BATCH - 1) + [True]
    tracks.release(jobs)                    # the computation ended (here: without results)
    assert [j.track_id for j in tracks.take()] == ['fast', 'fast']
    assert not tracks.has_dirty()


def test_stale_queued_fixes_are_dropped_but_the_newest():
    tracks = table()
    for received in (0.0, 0.1, 0.5):
        tracks.accept('a', Fix(int((1.0 + received) * NS), np.zeros(3), None, received), NS)
    jobs = tracks.take(now=0.1 + MAX_WAIT + 0.01)
    assert [j.fix.received for j in jobs] == [0.5]
    tracks.finish(jobs[0], update(0.5))
    tracks.mark_published()
    assert tracks.coalesced == 2
    tracks.accept('a', Fix(2 * NS, np.zeros(3), None, 1.0), NS)
    assert [j.fix.received for j in tracks.take(now=100.0)] == [1.0]   # the newest stays


def test_each_queued_fix_gets_its_own_result():
    tracks = table()
    for s in (1.0, 2.0):
        tracks.accept('a', fix(s), NS)
    first, second = tracks.take()
    track = tracks.finish(first, update(0.5))
    # Answered, but a newer fix waits for its own result: still pending.
    assert track.result_fix is first.fix and track.state == PENDING
    tracks.mark_published()                      # the node publishes before the next result
    track = tracks.finish(second, update(0.001))
    assert track.result_fix is second.fix and track.state == ASSESSED
    assert not track.alert.active              # the newest result's peak is below threshold
    assert tracks.done == 1 and tracks.coalesced == 0      # one computation for both


def test_least_recently_served_goes_first():
    """A track reporting often cannot delay another by more than the running computation."""
    tracks = table()
    tracks.accept('fast', fix(1.00), NS)
    [running] = tracks.take()                  # 'fast' is being computed ...
    tracks.accept('fast', fix(1.01), NS)       # ... while its next fix arrives first,
    tracks.accept('slow', fix(1.005), NS)      # then one of the slow track.
    tracks.finish(running, update(0.0))
    jobs = tracks.take()
    assert [j.track_id for j in jobs] == ['slow', 'fast']
    assert jobs[0].waited == 1                 # only the computation that was running


def test_a_computation_of_queued_fixes_counts_once_in_waited():
    tracks = table()
    for s in (1.00, 1.01, 1.02):
        tracks.accept('fast', fix(s), NS)
    running = tracks.take()                    # three fixes in one computation ...
    tracks.accept('slow', fix(1.015), NS)      # ... while a slow fix arrives
    for job in running:
        tracks.finish(job, update(0.0))
    [job] = tracks.take()
    assert job.track_id == 'slow' and job.waited == 1


def test_round_robin_over_more_dirty_tracks_than_a_computation_takes():
    """Tracks that always have a newer fix are served in turn, the flooding one too."""
    names = 'abcdef'
    tracks = table(max_tracks=len(names))
    for name in names:
        tracks.accept(name, fix(1.0), NS)
    served, stamp = [], 1.0
    for _ in range(6):
        jobs = tracks.take()
        served.append(''.join(j.track_id for j in jobs))
        for job in jobs:
            tracks.finish(job, update(0.0))
        for name in ['a', 'a'] + [j.track_id for j in jobs]:   # 'a' floods, the others
            stamp += 0.01                                       # report again once served
            tracks.accept(name, fix(stamp), NS)
    # BATCH tracks a computation, one fix each while other tracks wait; none waits longer
    # than one computation for its turn.
    assert served[:2] == ['abcd', 'efab']
    assert all(len(set(s)) == BATCH for s in served)
    assert all(set(a + b) == set(names) for a, b in zip(served, served[1:]))


def test_a_track_is_never_in_two_computations_at_once():
    """With several computing threads: a track's next fix waits for its computation's end."""
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    running = tracks.take()                    # 'a' is being computed ...
    tracks.accept('a', fix(1.1), NS)           # ... its next fix comes, and a full batch
    for k in range(BATCH):                     # of another track's
        tracks.accept('b', fix(1.01 + 0.01 * k), NS)
    other = tracks.take()                      # a second thread takes only 'b'
    assert [j.track_id for j in other] == ['b'] * BATCH and tracks.take() == []
    assert tracks.get('a').dirty and not tracks.get('a').ready
    tracks.release(other)
    tracks.finish(running[0], update(0.5))     # the first computation's last job ends it
    [job] = tracks.take()
    assert (job.track_id, job.fix.stamp_ns) == ('a', int(1.1 * NS))
    # A computation that fails before its last job is finished is released explicitly.
    tracks.release([job])
    tracks.release([job])                      # idempotent
    tracks.accept('b', fix(1.2), NS)
    assert [j.track_id for j in tracks.take()] == ['b']
    # A track that left during its computation: a new track of its id is not held by it.
    tracks.clear()
    tracks.accept('c', fix(1.3), NS)
    [c_job] = tracks.take()
    tracks.clear()
    tracks.accept('c', fix(1.4), NS)
    assert [j.fix.stamp_ns for j in tracks.take()] == [int(1.4 * NS)]
    assert tracks.finish(c_job, update(0.5)) is None


def test_a_short_queue_is_left_to_the_computation_running():
    """A second thread starts only on a full batch: fewer, fuller computations and outputs."""
    tracks = table(max_tracks=BATCH + 1)
    tracks.accept('a', fix(1.0), NS)
    running = tracks.take()                    # one thread computes 'a' ...
    for k in range(BATCH - 1):                 # ... while fixes of other tracks come
        tracks.accept(f'b{k}', fix(1.01 + 0.01 * k), NS)
        assert tracks.take() == []             # left to the thread computing 'a'
    tracks.accept('b0', fix(1.1), NS)          # a full batch waits: a second thread joins
    assert sorted(j.track_id for j in tracks.take()) == ['b0', 'b0', 'b1', 'b2']
    assert tracks.take() == []
    tracks.finish(running[0], update(0.5))
    # Without a computation running, a single fix is taken at once (one thread: as before).
    tracks.accept('a', fix(1.2), NS)
    assert tracks.take() == []                 # the second one still runs
    solo = table()
    solo.accept('a', fix(1.0), NS)
    assert [j.track_id for j in solo.take()] == ['a']


def test_results_and_states():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    [job] = tracks.take()
    track = tracks.finish(job, update(0.5))
    assert track.state == ASSESSED and track.result_fix.stamp_ns == NS
    assert track.alert.active                  # its own peak is above the on threshold
    assert [t.track_id for t in tracks.assessed()] == ['a']
    # A newer fix while computing: the result is kept, the track stays queued.
    tracks.accept('a', fix(2.0), NS)
    assert tracks.get('a').state == PENDING and tracks.assessed()
    [job] = tracks.take()
    track = tracks.finish(job, None, BEYOND_HORIZON, 'too late')
    assert (track.state, track.detail, track.result) == (BEYOND_HORIZON, 'too late', None)
    assert not track.alert.active and tracks.assessed() == []


def test_new_generation_requeues_and_discards_results_of_the_old_one():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    [old] = tracks.take()
    tracks.invalidate()                        # a new flight plan while 'a' was computed
    assert tracks.finish(old, update(0.5)) is None
    assert tracks.assessed() == [] and tracks.has_dirty()
    [job] = tracks.take()
    assert job.generation == tracks.generation and job.fix.stamp_ns == NS
    tracks.release([job])
    # Fixes still queued stay queued, each to be assessed on the new plan.
    for s in (2.0, 3.0):
        tracks.accept('a', fix(s), NS)
    tracks.invalidate()
    assert [j.fix.stamp_ns for j in tracks.take()] == [2 * NS, 3 * NS]
    tracks.accept('b', fix(2.0), NS, waiting=True)
    assert tracks.get('b').state == WAITING
    tracks.mark_waiting()
    assert tracks.get('b').state == WAITING


def assessed_table(names: str, grid=('liftoff', 0.1, 69.9)) -> TrackTable:
    """Return a table whose tracks have results (peak 0.5 for 'a', 0.001 for others)."""
    tracks = table(max_tracks=len(names))
    tracks.invalidate(grid)
    for name in names:
        tracks.accept(name, fix(1.0), NS)
    while tracks.has_dirty():
        for job in tracks.take():
            tracks.finish(job, update(0.5 if job.track_id == 'a' else 0.001))
    return tracks


def test_a_new_generation_keeps_each_result_until_its_new_one_exists():
    """A re-plan of more tracks than a computation takes never leaves one out."""
    grid = ('liftoff', 0.1, 69.9)
    tracks = assessed_table('abcdef', grid)
    results = {t.track_id: t.result for t in tracks}
    tracks.invalidate(grid)                    # a new plan on the same time grid
    assert [t.track_id for t in tracks.assessed()] == list('abcdef')
    assert tracks.replanning() == 6 and not tracks.held()
    assert all(t.superseded and t.state == PENDING for t in tracks)
    assert tracks.get('a').alert.active        # its alert stays until its new result
    jobs = tracks.take()
    assert len(jobs) == BATCH and all(j.replan for j in jobs)
    for job in jobs:
        tracks.finish(job, update(0.002))
    # Each computation replaces the results it made; the others stay, superseded.
    assert len(tracks.assessed()) == 6 and tracks.replanning() == 6 - BATCH
    for track in tracks:
        new = track.track_id in {j.track_id for j in jobs}
        assert track.superseded is not new
        assert (track.result is results[track.track_id]) is not new
    assert not tracks.get('a').alert.active    # re-planned: its new peak is low
    tracks.accept('e', fix(2.0), NS)           # a new fix is not a re-plan
    jobs = tracks.take()
    assert [(j.track_id, j.fix.stamp_ns, j.replan) for j in jobs] == [
        ('e', NS, True), ('f', NS, True), ('e', 2 * NS, False)]
    for job in jobs:
        tracks.finish(job, update(0.002))
    assert tracks.replanning() == 0 and not tracks.has_dirty()


def test_results_of_another_grid_hold_the_combination():
    tracks = assessed_table('abcde')
    tracks.invalidate(('liftoff', 0.2, 69.9))  # a new time step: the old series do not fit
    assert tracks.held() and len(tracks.assessed()) == 5
    while tracks.held():
        for job in tracks.take():
            tracks.finish(job, update(0.1))
    assert tracks.replanning() == 0 and len(tracks.assessed()) == 5


def test_without_a_departure_a_new_generation_drops_the_results():
    tracks = assessed_table('ab')
    tracks.invalidate(None, keep=False)
    assert tracks.assessed() == [] and tracks.replanning() == 0 and not tracks.held()
    assert not tracks.get('a').alert.active


def test_timeout_drops_tracks_on_node_time():
    tracks = table(timeout_s=10.0)
    tracks.accept('a', fix(1.0), 1 * NS)
    tracks.accept('b', fix(1.0), 5 * NS)
    assert tracks.expire(11 * NS) == []        # exactly the timeout: kept
    gone = tracks.expire(11 * NS + 1)
    assert [t.track_id for t in gone] == ['a'] and tracks.dropped == 1
    assert [t.track_id for t in tracks] == ['b']
    [job] = tracks.take()
    tracks.expire(100 * NS)
    assert tracks.finish(job, update(0.1)) is None    # dropped while computed


def test_a_clock_that_goes_back_drops_the_tracks():
    tracks = table(timeout_s=10.0)
    tracks.accept('a', fix(50.0), 50 * NS)
    assert tracks.expire(55 * NS) == []
    assert [t.track_id for t in tracks.expire(2 * NS)] == ['a']     # a bag played again


def test_thresholds_reach_every_track():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    tracks.set_thresholds(0.6, 0.4)
    tracks.finish(*tracks.take(), update(0.5))
    assert not tracks.get('a').alert.active
    tracks.accept('b', fix(1.0), NS)
    assert tracks.get('b').alert.on_threshold == 0.6


def test_new_thresholds_apply_to_the_results_in_force():
    """A threshold change needs no re-plan: each track's alert reads its peak again."""
    tracks = assessed_table('ab')
    assert tracks.get('a').alert.active
    tracks.set_thresholds(0.6, 0.55)
    assert not tracks.get('a').alert.active and not tracks.has_dirty()
    tracks.set_thresholds(0.5, 0.4)
    assert tracks.get('a').alert.active and not tracks.get('b').alert.active


def test_counts_by_state():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    tracks.accept('b', fix(1.0), NS, waiting=True)
    assert len(tracks) == 2
    assert [(t.track_id, t.state) for t in tracks] == [('a', PENDING), ('b', WAITING)]
    assert [t.track_id for t in tracks.clear()] == ['a', 'b'] and len(tracks) == 0


def test_a_fix_overtaken_during_a_replan_is_counted_coalesced():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    old = tracks.take()
    tracks.accept('a', fix(2.0), 2 * NS)        # a newer fix, queued behind the computation
    tracks.invalidate('another grid')           # a new plan while fix 1 is computed
    assert tracks.finish(old[0], update(0.5)) is None
    [job] = tracks.take()
    assert job.fix.stamp_ns == 2 * NS           # the newest is answered
    tracks.finish(job, update(0.5))
    tracks.mark_published()
    assert tracks.coalesced == 1


def test_the_newest_fix_computed_on_the_plan_before_is_answered_anew():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    old = tracks.take()
    tracks.invalidate('another grid')
    assert tracks.finish(old[0], update(0.5)) is None
    [job] = tracks.take()
    assert job.fix.stamp_ns == NS
    tracks.finish(job, update(0.5))
    tracks.mark_published()
    assert tracks.coalesced == 0


def test_a_result_replaced_before_it_went_out_is_counted_coalesced():
    tracks = table()
    for k in (1, 2):
        tracks.accept('a', fix(k), k * NS)
        tracks.finish(tracks.take()[0], update(0.5))    # not published (outputs held)
    tracks.mark_published()
    assert tracks.coalesced == 1
    tracks.accept('a', fix(3.0), 3 * NS)
    tracks.finish(tracks.take()[0], update(0.5))
    assert tracks.coalesced == 1                        # fix 2's result went out


def test_a_fix_answered_then_replanned_and_overtaken_counts_once_as_answered():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    tracks.finish(tracks.take()[0], update(0.5))
    tracks.mark_published()                      # fix 1 answered
    tracks.invalidate('grid 1')
    replan = tracks.take()                       # fix 1 again, on the new plan
    tracks.accept('a', fix(2.0), 2 * NS)
    tracks.invalidate('grid 2')
    assert tracks.finish(replan[0], update(0.5)) is None
    tracks.finish(tracks.take()[0], update(0.5))
    tracks.mark_published()
    assert tracks.coalesced == 0


def test_a_fix_whose_replan_and_kept_result_are_both_overtaken_counts_once():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    tracks.finish(tracks.take()[0], update(0.5))     # fix 1's result, held: never out
    tracks.invalidate('grid 1')
    replan = tracks.take()                           # fix 1 again
    tracks.accept('a', fix(2.0), 2 * NS)
    tracks.invalidate('grid 2')
    assert tracks.finish(replan[0], update(0.5)) is None     # overtaken by fix 2
    tracks.finish(tracks.take()[0], update(0.5))     # fix 2's result replaces fix 1's
    tracks.mark_published()
    assert tracks.coalesced == 1


def test_a_fix_whose_kept_result_goes_out_after_its_replan_is_overtaken_is_answered():
    tracks = table()
    tracks.accept('a', fix(1.0), NS)
    tracks.finish(tracks.take()[0], update(0.5))     # fix 1's result, held for now
    tracks.invalidate('grid 1')
    replan = tracks.take()
    tracks.accept('a', fix(2.0), 2 * NS)
    tracks.invalidate('grid 2')
    assert tracks.finish(replan[0], update(0.5)) is None
    tracks.mark_published()                          # fix 1's kept result goes out
    tracks.finish(tracks.take()[0], update(0.5))
    tracks.mark_published()
    assert tracks.coalesced == 0


class Node:
    """
    Drives a table as the node does, and records what its publications answer.

    Fixes and plans come on one side; the worker takes a computation (when it has none),
    finishes its jobs one by one (publishing before a track's second result of it) and
    publishes after the last, unless a new plan came meanwhile or the outputs are held.
    What a publication answers is read as a track_status shows it: the fix its series
    answers, or its newest fix when its state says why there is no series.
    """

    def __init__(self, timeout_s: float = 1e9) -> None:
        self.tracks = table(max_tracks=3, timeout_s=timeout_s)
        self.tracks.invalidate('grid 0')
        self.clock = 0
        self.accepted = 0
        self.answered: set = set()
        self.jobs: list = []
        self.generation = 0
        self.unpublished: set = set()

    def fix(self, name: str) -> None:
        self.clock += 1
        self.tracks.accept(name, Fix(self.clock * NS, np.zeros(3), None, self.clock * 0.1),
                           self.clock * NS)
        self.accepted += 1

    def take(self) -> None:
        if not self.jobs:
            self.jobs = self.tracks.take(now=self.clock * 0.1)
            self.generation, self.unpublished = self.tracks.generation, set()

    def finish(self, outcome=(update(0.5),)) -> None:
        self.take()
        if not self.jobs:
            return
        job = self.jobs.pop(0)
        if job.track_id in self.unpublished:
            self.publish(self.generation)
            self.unpublished.clear()
        self.tracks.finish(job, *outcome)
        self.unpublished.add(job.track_id)
        if not self.jobs:
            self.publish(self.generation)

    def publish(self, generation: int) -> None:
        if generation != self.tracks.generation or self.tracks.held():
            return
        for track in self.tracks:
            if track.result is not None:
                self.answered.add((track.track_id, track.result_fix.stamp_ns))
            elif track.state in (BEYOND_HORIZON, TOO_MUCH_WORK, FAILED):
                self.answered.add((track.track_id, track.fix.stamp_ns))
        self.tracks.mark_published()

    def recombine(self) -> None:
        if not self.jobs:
            self.publish(self.tracks.generation)

    def drain(self) -> None:
        while self.jobs or self.tracks.has_dirty():
            self.finish()
        self.recombine()

    def counted(self) -> int:
        return len(self.answered) + self.tracks.coalesced + self.tracks.unanswered


def test_a_fix_replanned_then_overtaken_is_answered_not_also_coalesced():
    """The order of a flood of new plans that counted a fix twice: answered and coalesced."""
    node = Node()
    node.fix('a')
    node.take()                                  # fix 1 computed ...
    node.tracks.invalidate('grid 1')             # ... when a new plan queues it again,
    node.fix('a')                                # ... and fix 2 comes behind it
    node.finish()                                # fix 1's result of the plan before: dropped
    node.take()                                  # fix 1 again, and fix 2
    assert [j.fix.stamp_ns for j in node.jobs] == [NS, 2 * NS]
    node.finish()
    node.finish()
    assert node.answered == {('a', NS), ('a', 2 * NS)}
    assert len(node.answered) + node.tracks.coalesced == node.accepted == 2


def test_an_answer_without_a_series_counts_as_answered():
    node = Node()
    node.fix('a')
    node.take()
    node.finish((None, BEYOND_HORIZON, 'too late'))
    node.fix('a')
    node.take()
    node.finish()
    assert len(node.answered) == 2 and node.tracks.coalesced == 0


def test_fixes_of_a_track_that_leaves_unanswered_are_counted_once():
    tracks = table(timeout_s=10.0)
    tracks.accept('b', fix(1.0), NS)
    tracks.finish(tracks.take()[0], update(0.5))
    tracks.mark_published()                                 # b's fix answered
    for k in (2, 3, 4):
        tracks.accept('a', fix(k), k * NS, waiting=True)    # no departure: kept, not computed
    tracks.accept('b', fix(2.0), 20 * NS)
    assert [t.track_id for t in tracks.expire(20 * NS)] == ['a']
    assert tracks.unanswered == 3 and tracks.coalesced == 0
    tracks.mark_published()                                 # 'a' is not counted again
    assert [t.track_id for t in tracks.clear()] == ['b']    # b's fix 2: never answered
    assert tracks.unanswered == 4 and tracks.coalesced == 0


def test_a_result_for_a_track_that_left_does_not_reach_a_new_track_of_its_id():
    tracks = table(timeout_s=10.0)
    tracks.accept('a', fix(50.0), 50 * NS)
    [job] = tracks.take()
    tracks.expire(2 * NS)                         # the clock went back while it was computed
    tracks.accept('a', fix(3.0), 3 * NS)          # a new track of the same id
    assert tracks.finish(job, update(0.5)) is None
    assert tracks.get('a').result is None and tracks.has_dirty()
    tracks.mark_published()
    assert tracks.coalesced == 0 and tracks.unanswered == 1


EVENTS = ('fix a', 'fix b', 'same plan', 'new grid', 'no departure', 'take', 'finish',
          'no series', 'publish', 'expire', 'clear')


@settings(max_examples=400, deadline=None, derandomize=True, database=None)
@given(st.lists(st.sampled_from(EVENTS), max_size=60))
def test_every_accepted_fix_is_answered_coalesced_or_unanswered_once(events):
    """Any order of fixes, plans, computations and publications: each fix counted once."""
    node = Node(timeout_s=5.0)
    grid, departure = 0, True
    for event in events:
        if event.startswith('fix'):
            node.fix(event[-1])
        elif event in ('same plan', 'new grid'):
            grid += event == 'new grid'
            departure = True
            node.tracks.invalidate(f'grid {grid}')
        elif event == 'no departure':
            departure = False
            node.tracks.invalidate(None, keep=False)
            node.tracks.mark_waiting()
        elif event == 'take' and departure:
            node.take()
        elif event in ('finish', 'no series') and departure:
            node.finish((update(0.5),) if event == 'finish' else (None, FAILED, 'raised'))
        elif event == 'publish':
            node.recombine()
        elif event == 'expire':
            node.tracks.expire(node.clock * NS)
        elif event == 'clear':
            node.tracks.clear()
        assert node.counted() <= node.accepted       # never counted ahead, nor twice
    if not departure:
        node.tracks.invalidate(f'grid {grid}')
    node.drain()
    assert node.counted() == node.accepted
