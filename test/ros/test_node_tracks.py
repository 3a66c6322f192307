"""
Several drone tracks on one node: each its own series, their combination, their life cycle.

One node on the wall clock (use_sim_time false) with the scenario's take-off lifting off a
few seconds before the module; tracks are nav_msgs/Odometry fixes on ``tracks``. Every
series is checked against ``core.assess`` of a scenario whose only sighting is the track's
fix (the node's answer names the fix in track_status), the combination against an
independent 1 - prod(1 - P_k).
"""

import time
from typing import Dict, List, Sequence, Tuple

from node_harness import Cycle
from node_harness import domain_id
from node_harness import NodeProcess
from node_harness import predicted
from node_harness import Probe
from node_harness import scenario_for
from node_harness import wait_for
import numpy as np
import pytest

DOMAIN = domain_id(5)
NS = 1_000_000_000
MAX_TRACKS = 8
TIMEOUT_S = 3.0

Fix = Tuple[str, int, Tuple[float, float, float]]   # track id, stamp, position


@pytest.fixture(scope='module')
def live(tmp_path_factory):
    """(probe, node, checker) with the node running; the checker knows every fix sent."""
    liftoff_s = float(int(time.time()) - 5)
    probe = Probe(DOMAIN)
    node = NodeProcess(DOMAIN, {'liftoff_time': liftoff_s, 'diagnostics_period': 0.2,
                                'max_tracks': MAX_TRACKS, 'track_timeout': TIMEOUT_S},
                       tmp_path_factory.mktemp('tracks') / 'node.log')
    try:
        probe.wait_for_node()
        yield probe, node, Checker(int(liftoff_s) * NS)
    finally:
        probe.close()
        assert node.stop() == 0, node.output()


class Checker:
    """Predictions of the core for the fixes sent, cached by (track, stamp)."""

    def __init__(self, liftoff_ns: int) -> None:
        self.liftoff_ns = liftoff_ns
        self.sent: Dict[Tuple[str, int], Tuple[float, float, float]] = {}
        self._want: Dict[Tuple[str, int], object] = {}

    def send(self, probe: Probe, fix: Fix) -> None:
        track_id, stamp, position = fix
        self.sent[track_id, stamp] = position
        probe.track(track_id, stamp, position)

    def want(self, track_id: str, stamp: int):
        key = (track_id, stamp)
        if key not in self._want:
            t = (stamp - self.liftoff_ns) / NS
            self._want[key] = predicted(scenario_for([(t, self.sent[key], None)]))
        return self._want[key]

    def check(self, cycle: Cycle) -> None:
        """Each track's series is its own fix's; the combination is 1 - prod(1 - P_k)."""
        assert cycle.liftoff_ns == self.liftoff_ns
        for track_id in cycle.ids:
            want = self.want(track_id, cycle.answers(track_id))
            n = cycle.t.size
            np.testing.assert_allclose(cycle.t, want.t[want.t.size - n:], rtol=0, atol=1e-9)
            np.testing.assert_allclose(cycle.track(track_id), want.probability[want.t.size - n:],
                                       rtol=0, atol=1e-12)
            values = cycle.tracks[track_id][2]
            assert float(values['peak_probability']) == want.peak.probability
        independent = 1.0 - np.prod(1.0 - cycle.each, axis=0)
        np.testing.assert_allclose(cycle.series[1], independent, rtol=0, atol=1e-12)


def position(track: int, k: int) -> Tuple[float, float, float]:
    """Return fix k of the drone of a track (one per track, 2 m per fix towards the runway)."""
    x0, y0, z0 = [(1800.0, 1500.0, 500.0), (900.0, 2500.0, 300.0), (2600.0, 900.0, 200.0),
                  (1500.0, 1500.0, 100.0)][track % 4]
    return (x0 - 1.6 * k, y0 - 1.2 * k, z0)


def now_ns(probe: Probe) -> int:
    return probe.node.get_clock().now().nanoseconds


def interleave(rates: Dict[str, float], seconds: float, probe: Probe,
               checker: Checker) -> List[Fix]:
    """Send fixes of each track at its own rate (Hz) for ``seconds``; return them in order."""
    plan = sorted((k / rate, name) for name, rate in rates.items()
                  for k in range(int(seconds * rate)))
    names = sorted(rates)
    start, sent = time.monotonic(), []
    for at, name in plan:
        delay = start + at - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        fix = (name, now_ns(probe), position(names.index(name), len(sent)))
        checker.send(probe, fix)
        sent.append(fix)
    return sent


def last_fixes(sent: Sequence[Fix]) -> Dict[str, int]:
    return {name: stamp for name, stamp, _ in sent}


def wait_all_answered(probe: Probe, latest: Dict[str, int], start: int = 0) -> Cycle:
    """Wait for a computation whose series answer all these fixes."""
    def find():
        for k in range(start, min(len(probe.series), len(probe.risks), len(probe.statuses))):
            cycle = probe.cycle(k)
            if all(cycle.answers(n) == s for n, s in latest.items()):
                return cycle
        return None
    return wait_for(find, what=f'the answers to {sorted(latest)}')


def test_three_tracks_at_different_rates(live):
    probe, _, checker = live
    start = len(probe.series)
    sent = interleave({'a': 5.0, 'b': 2.0, 'c': 1.0}, 3.0, probe, checker)
    final = wait_all_answered(probe, last_fixes(sent), start)
    assert final.ids == ['a', 'b', 'c']
    # Every computation's outputs, not only the last: each track's series is assess of the
    # fix it answers, the combined one their combination.
    for k in range(start, len(probe.series)):
        checker.check(probe.cycle(k))
    assert len(set(final.each.max(axis=1))) == 3          # three distinct risks


def test_alert_on_a_healthy_node_is_not_an_error(live):
    probe, _, checker = live
    fix = ('a', now_ns(probe), position(0, 0))
    start = len(probe.series)
    checker.send(probe, fix)
    checker.check(probe.wait_answer('a', fix[1], start))
    wait_for(lambda: probe.alerts and probe.alerts[-1].msg.data is True, what='the alert')
    probe.fresh_diagnostics()
    diag = probe.diagnostics[-1].msg
    values = probe.latest_diagnostics()
    assert values['alert'] == 'True' and 'a' in values['alert_tracks']
    level = diag.status[0].level[0]
    assert level == 0, diag.status[0].message          # OK: the node is healthy


def test_a_track_times_out_and_its_risk_leaves_the_combination(live):
    probe, node, checker = live
    start = len(probe.series)
    dropped = int(probe.fresh_diagnostics()['tracks_dropped'])
    first = [('x', now_ns(probe), position(1, 0)), ('y', now_ns(probe), position(2, 0))]
    for fix in first:
        checker.send(probe, fix)
    both = wait_all_answered(probe, last_fixes(first), start)
    assert {'x', 'y'} <= set(both.ids)
    checker.check(both)
    # Only y keeps reporting; x times out after TIMEOUT_S of node time.
    deadline = time.monotonic() + TIMEOUT_S + 30.0
    k = 0
    while 'x' in probe.cycle(len(probe.series) - 1).ids and time.monotonic() < deadline:
        k += 1
        fix = ('y', now_ns(probe), position(2, k))
        checker.send(probe, fix)
        probe.wait_answer('y', fix[1], what='y')
        time.sleep(0.3)
    last = probe.cycle(len(probe.series) - 1)
    assert 'x' not in last.ids and 'x' not in last.tracks and 'y' in last.ids
    checker.check(last)                       # the combination of the tracks left
    values = probe.wait_diagnostic('tracks_dropped', lambda v: int(v) > dropped)
    assert 'x' in node.output() and 'timed out' in node.output()
    assert int(values['tracks']) <= MAX_TRACKS


def test_burst_of_new_ids_is_bounded(live):
    """10,000 distinct ids (a spoofer): refused and counted; memory and table stay bounded."""
    probe, node, checker = live
    legit = ('legit', now_ns(probe), position(0, 0))
    checker.send(probe, legit)
    probe.wait_answer('legit', legit[1])
    rss = node.rss_mb()
    for i in range(10_000):
        checker.send(probe, (f'spoof-{i}', now_ns(probe), position(3, i % 50)))
        if i % 200 == 199:
            # The legit drone keeps reporting: under load the node takes longer than
            # track_timeout to read the burst, and a track silent that long is dropped
            # (its place then goes to a spoofed id, as it would to any new one).
            checker.send(probe, ('legit', now_ns(probe), position(0, 1)))
    # The node answers the next valid fix of a track it knows.
    fix = ('legit', now_ns(probe), position(0, 1))
    checker.send(probe, fix)
    checker.check(probe.wait_answer('legit', fix[1], what='the answer after the burst'))

    def settled():
        values = probe.fresh_diagnostics()
        counts = [int(values[k]) for k in ('received', 'accepted', 'refused')]
        return values if counts[0] == counts[1] + counts[2] else None
    values = wait_for(settled, what='counts that add up')
    assert int(values['tracks']) <= MAX_TRACKS
    assert int(values['refused.too_many_tracks']) > 0
    assert node.rss_mb() < rss + 100.0, (rss, node.rss_mb())
    # Once the spoofed tracks time out, a new id gets in again.
    wait_for(lambda: int(probe.fresh_diagnostics()['tracks']) <= 1, what='the timeouts')
    newcomer = ('newcomer', now_ns(probe), position(1, 0))
    checker.send(probe, newcomer)
    checker.check(probe.wait_answer('newcomer', newcomer[1]))


def test_fast_track_does_not_delay_a_slow_one(live):
    """100 Hz beside 1 Hz: the slow track's fix waits at most for the running computation."""
    probe, _, checker = live
    start = len(probe.series)
    sent = interleave({'fast': 100.0, 'slow': 1.0}, 4.0, probe, checker)
    wait_all_answered(probe, last_fixes(sent), start)
    cycles = [probe.cycle(k) for k in range(start, len(probe.series))]
    slow = [stamp for name, stamp, _ in sent if name == 'slow']
    for stamp in slow:
        # Every slow fix gets its own answer (1 Hz is never coalesced away) ...
        j = next(i for i, c in enumerate(cycles) if c.answers('slow') == stamp)
        # ... before the answer to any fast fix sent after it: only the computation that
        # was running when it arrived went first.
        assert all((c.answers('fast') or 0) < stamp for c in cycles[:j])
        assert int(cycles[j].tracks['slow'][2]['waited']) <= 1
    checker.check(cycles[-1])
    fast_answers = {c.answers('fast') for c in cycles}
    assert len(fast_answers) > len(slow)          # the fast track is served too


def test_tracks_reporting_together_share_computations(live):
    """Fixes of several tracks at once: computed together, each answered, fewer series."""
    probe, _, checker = live
    wait_for(lambda: int(probe.fresh_diagnostics()['tracks']) == 0,
             what="the other tests' tracks to time out")        # room for MAX_TRACKS more
    start, first_marker = len(probe.series), len(probe.markers)
    burst = [(f'group-{k}', now_ns(probe), position(k, 0)) for k in range(MAX_TRACKS)]
    for fix in burst:
        checker.send(probe, fix)
    wait_all_answered(probe, last_fixes(burst), start)
    cycles = [probe.cycle(k) for k in range(start, len(probe.series))]
    for cycle in cycles:
        checker.check(cycle)
    answered, seen = [], set()              # per cycle, the burst's fixes it answers first
    for cycle in cycles:
        first = {name for name, stamp, _ in burst if cycle.answers(name) == stamp} - seen
        answered.append(first)
        seen |= first
    # Each fix first answered by one series; at most four fixes a computation, so eight
    # arriving together need fewer series than fixes, one answering several tracks.
    assert sum(map(len, answered)) == len(burst)
    assert max(map(len, answered)) >= 2
    assert len([a for a in answered if a]) < len(burst)
    # Every track computed is redrawn, not only the last of its publication: a sighting
    # marker (id: the track's number) at its fix for each of the eight.
    fixes = {tuple(p) for _, _, p in burst}

    def drawn():
        return {m.id for r in probe.markers[first_marker:] for m in r.msg.markers
                if m.ns == 'sighting' and m.action == m.ADD
                and (m.pose.position.x, m.pose.position.y, m.pose.position.z) in fixes}
    wait_for(lambda: len(drawn()) >= len(burst), what='a marker for every track')
