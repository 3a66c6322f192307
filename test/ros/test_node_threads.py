"""
Two computing threads publish what one does: the same series, bit for bit, in each track's order.

The same fixes (stamped the same time after liftoff) go to a node with ``compute_threads`` 1
and to one with 2, on the wall clock: waves of one fix for each of six tracks sent back to
back (so that both threads have work), each wave answered before the next, then a wave of two
fixes per track. Within a wave the node is free to answer the tracks in any grouping, so the
publications may differ in how many there are and which tracks each newly answers; what must
not differ, and is compared: the series published for each fix (every publication of it), the
combination after each wave, and the counts. Each track's answers go out in the order of its
fixes, each fix its own; the series agree with ``core.assess`` of the fix.
"""

from typing import Dict, List, Tuple

from node_harness import Cycle
from node_harness import domain_id
from node_harness import predicted
from node_harness import Probe
from node_harness import scenario_for
from node_harness import wait_for
from node_harness import wall_clock_node
import numpy as np

DOMAIN = domain_id(17)
NS = 1_000_000_000
TRACKS = 'abcdef'
WAVES = 4
#: Fixes are stamped this long after liftoff and later (s): in the past when sent (liftoff
#: is 5 s before the node starts), within the widened stale window.
FIRST_S = 0.5
PARAMS = {'input.stale_after': 300.0, 'diagnostics_period': 0.2}

Key = Tuple[str, int]               # track id, ns after liftoff


def position(track: int, k: int) -> Tuple[float, float, float]:
    """Return fix k of a track's drone: six drones around the climb-out, each drifting."""
    angle = np.radians(20.0 + 10.0 * track)
    r = 1500.0 + 300.0 * track - 3.0 * k
    return (float(r * np.cos(angle)), float(r * np.sin(angle)), 150.0 + 60.0 * track)


def waves() -> List[List[Tuple[str, int, Tuple[float, float, float]]]]:
    """Return the waves of fixes: (track, ns after liftoff, position)."""
    out, k = [], 0
    for wave in range(WAVES + 1):
        fixes = []
        for repeat in range(2 if wave == WAVES else 1):
            for n, track in enumerate(TRACKS):
                k += 1
                fixes.append((track, int((FIRST_S + 0.01 * k) * NS), position(n, k)))
        out.append(fixes)
    return out


def longest(a: Tuple[np.ndarray, np.ndarray], b: Tuple[np.ndarray, np.ndarray], key: Key
            ) -> Tuple[np.ndarray, np.ndarray]:
    """Assert that one series is the other's tail, bit for bit; return the longer."""
    if a is None:
        return b
    short, long = sorted((a, b), key=lambda s: s[0].size)
    n = short[0].size
    assert (short[0].tobytes() == long[0][long[0].size - n:].tobytes()
            and short[1].tobytes() == long[1][long[1].size - n:].tobytes()), key
    return long


def answering(probe: Probe, latest: Dict[str, int], start: int) -> Tuple[Cycle, int]:
    """Wait for the computation that answers every one of these fixes; return it, its index."""
    def find():
        for k in range(start, len(probe.statuses)):
            cycle = probe.cycle(k)
            if all(cycle.answers(n) == s for n, s in latest.items()):
                return cycle, k
        return None
    return wait_for(find, what=f'the answers to {sorted(latest)}')


def run(threads: int, tmp_path) -> dict:
    """Send the waves to a node of ``threads`` compute threads; return what it published."""
    with wall_clock_node(DOMAIN, tmp_path / f'node{threads}.log', compute_threads=threads,
                         **PARAMS) as (node, probe, liftoff_ns):
        finals, start = [], 0
        for fixes in waves():
            for track, offset, xyz in fixes:
                probe.track(track, liftoff_ns + offset, xyz)
            final, start = answering(probe, {t: liftoff_ns + o for t, o, _ in fixes}, start)
            finals.append((final.ids, final.t.tobytes(), final.series[1].tobytes()))
            start += 1
        cycles = [probe.cycle(k) for k in range(start)]
        probe.wait_diagnostic('computed', lambda v: int(v) >= len(cycles))
        values = probe.fresh_diagnostics()     # made after the last answer went out
        assert f'{threads} compute thread(s)' in node.output()
    series: Dict[Key, Tuple[np.ndarray, np.ndarray]] = {}
    order: Dict[str, List[int]] = {t: [] for t in TRACKS}
    for cycle in cycles:
        for track in cycle.ids:
            key = (track, cycle.answers(track) - liftoff_ns)
            # Every publication of a fix's series is the same series (on the samples from
            # the newest fix of the publication on): keep the longest.
            series[key] = longest(series.get(key), (cycle.t, cycle.track(track)), key)
            if not order[track] or order[track][-1] != key[1]:
                order[track].append(key[1])
    return {'series': series, 'order': order, 'finals': finals, 'cycles': cycles,
            'liftoff_ns': liftoff_ns,
            'counts': {k: values[k] for k in ('accepted', 'computed', 'coalesced',
                                              'unanswered', 'refused')}}


def test_two_threads_publish_what_one_does(tmp_path):
    one, two = run(1, tmp_path), run(2, tmp_path)
    sent = [(t, o) for fixes in waves() for t, o, _ in fixes]
    # Each fix answered by a series of its own, each track's in the order of its fixes.
    for got in (one, two):
        assert sorted(got['series']) == sorted(sent)
        for track in TRACKS:
            assert got['order'][track] == [o for t, o in sent if t == track]
        assert got['counts'] == {'accepted': str(len(sent)), 'computed': str(len(sent)),
                                 'coalesced': '0', 'unanswered': '0', 'refused': '0'}
    # Bit for bit the same: every fix's series, and the combination after every wave.
    for key in sent:
        longest(one['series'][key], two['series'][key], key)
    assert one['finals'] == two['finals']
    # And they are the core's: each track's last series against assess of its fix.
    final = two['cycles'][-1]
    positions = {(t, o): xyz for fixes in waves() for t, o, xyz in fixes}
    for track in TRACKS:
        offset = final.answers(track) - two['liftoff_ns']
        want = predicted(scenario_for([(offset / NS, positions[track, offset], None)]))
        n = final.t.size
        np.testing.assert_allclose(final.track(track), want.probability[want.t.size - n:],
                                   rtol=0, atol=1e-12)
