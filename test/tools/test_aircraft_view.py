"""
The monitor's tower picture (tools/aircraft_view.py) on messages built as the contract says.

aircraft_status, aircraft_risk and hold_advice are built with the node's own message builders
(ros.convert) and the key-values of docs/node.md; the parsers read them back exactly, refuse
malformed ones with the reason, and the view prints per aircraft its risk, its alert and
each track's peak, and per departure its hold advice, when they change.
"""

import math
from typing import Dict, Sequence

from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.tools.aircraft_view import aircraft_risk
from drone_risk_ros.tools.aircraft_view import aircraft_statuses
from drone_risk_ros.tools.aircraft_view import FleetView
from drone_risk_ros.tools.aircraft_view import hold_statuses
from drone_risk_ros.tools.aircraft_view import NO_DELAY
from drone_risk_ros.tracking.stamps import stamp_text
import numpy as np
import pytest

NS = 1_000_000_000
T0 = 1_767_225_600 * NS
DEP_START = T0 + 40 * NS


def _array(kind: str, entries: Dict[str, Dict[str, str]], levels: Dict[str, int]):
    statuses = [ros_convert.diagnostic_status(f'drone_risk: {kind} {a}', a, levels.get(a, 0),
                                              '', values) for a, values in entries.items()]
    return ros_convert.diagnostic_array(T0, statuses)


def _status(kind: str, start_ns: int, tracks: Sequence[str], peak: float, peak_t: float,
            alert: Sequence[str], answers: Dict[str, int], newest_ns: int,
            airborne: bool = True) -> Dict[str, str]:
    """Return the key-values of one aircraft of aircraft_status, as the contract writes them."""
    return {'kind': kind, 'start': stamp_text(start_ns), 'airborne': str(airborne).lower(),
            'tracks': ','.join(tracks), 'peak': repr(peak), 'peak_t': repr(peak_t),
            'alert': str(bool(alert)).lower(), 'alert_tracks': ','.join(alert),
            'answers': ','.join(f'{k}@{stamp_text(v)}' for k, v in answers.items()),
            'newest_fix': stamp_text(newest_ns)}


def _hold(advised, delays, peaks, fixes: Dict[str, int]) -> Dict[str, str]:
    return {'advised_delay': NO_DELAY if advised is None else repr(advised),
            'max_delay': '300.0', 'step': '10.0', 'off_threshold': '0.005',
            'delays': ','.join(repr(float(d)) for d in delays),
            'peaks': ','.join(repr(float(p)) for p in peaks),
            'fixes': ','.join(f'{k}@{stamp_text(v)}' for k, v in fixes.items()),
            'computed_at': stamp_text(T0 + 2 * NS)}


def _risk(aircraft_id: str, start_ns: int, tracks: Sequence[str], t: np.ndarray,
          each: np.ndarray):
    """Build aircraft_risk of one aircraft: joint 0 the combination 1 - prod(1 - P)."""
    combined = 1.0 - np.prod(1.0 - each, axis=0)
    return ros_convert.track_risk_msg('map', start_ns, [aircraft_id, *tracks], t,
                                      np.vstack([combined, each]))


def test_aircraft_status_is_read_back_exactly():
    answers = {'drone_a': T0 + 10 * NS, 'rid_7': T0 + 9 * NS + 1}
    msg = _array('aircraft', {
        'ARR1': _status('airborne', T0, ['drone_a', 'rid_7'], 0.6365, 54.4, ['drone_a'],
                        answers, T0 + 10 * NS),
        'DEP1': _status('departure', DEP_START, ['drone_a', 'rid_7'], 0.8142, 36.7,
                        ['rid_7'], answers, T0 + 10 * NS, airborne=False)}, {'ARR1': 1})
    got = aircraft_statuses(msg)
    arr, dep = got['ARR1'], got['DEP1']
    assert (arr.level, arr.kind, arr.airborne, arr.alert) == (1, 'airborne', True, True)
    assert arr.tracks == ('drone_a', 'rid_7') and arr.alert_tracks == ('drone_a',)
    assert (arr.peak, arr.peak_t) == (0.6365, 54.4)
    assert arr.answers == answers                     # exact to the nanosecond
    assert dep.start == DEP_START / NS and dep.newest_fix == (T0 + 10 * NS) / NS
    assert (dep.kind, dep.airborne) == ('departure', False)


def test_id_lists_exactly_and_flags_in_either_spelling():
    """Ids are read exactly (commas escaped, spaces kept); 'True' is true (a bool's repr)."""
    values = _status('airborne', T0, [], math.nan, math.nan, [], {}, T0)
    values.update(tracks='drone_a,rid 7%2C b', alert='True', alert_tracks='drone_a,rid 7%2C b',
                  airborne='False', answers='', peak='None', peak_t='')
    (status,) = aircraft_statuses(_array('aircraft', {'A': values}, {})).values()
    assert status.tracks == status.alert_tracks == ('drone_a', 'rid 7, b')
    assert status.alert and not status.airborne and status.answers == {}
    assert math.isnan(status.peak)


@pytest.mark.parametrize('key, value, reason', [
    ('peak', 'high', "aircraft A: peak: not a number: 'high'"),
    ('alert', 'yes', "aircraft A: alert: not true or false: 'yes'"),
    ('answers', 'drone_a', "aircraft A: answers: not track@stamp: 'drone_a'"),
    ('answers', 'drone_a@soon', "aircraft A: answers: not a stamp: 'drone_a@soon'"),
])
def test_malformed_aircraft_status_is_refused_with_its_reason(key, value, reason):
    values = _status('airborne', T0, ['drone_a'], 0.1, 1.0, [], {'drone_a': T0}, T0)
    values[key] = value
    with pytest.raises(ValueError) as info:
        aircraft_statuses(_array('aircraft', {'A': values}, {}))
    assert str(info.value) == reason


def test_aircraft_risk_is_read_back_exactly():
    t = np.round(np.arange(-39.0, 10.0, 0.1), 10)       # a departure's, from before liftoff
    each = np.vstack([0.8 * np.exp(-(t - 5.0) ** 2), 1e-6 * np.ones_like(t)])
    risk = aircraft_risk(_risk('DEP1', DEP_START, ['rid_7', 'drone_c'], t, each))
    assert (risk.aircraft_id, risk.start_ns, risk.tracks) == ('DEP1', DEP_START,
                                                              ('rid_7', 'drone_c'))
    np.testing.assert_allclose(risk.t, t, rtol=0, atol=1e-9)     # ns on the wire
    np.testing.assert_array_equal(risk.each, each)
    np.testing.assert_array_equal(risk.combined, 1.0 - (1.0 - each[0]) * (1.0 - each[1]))
    peak, at = risk.peak()
    assert peak == float(np.max(risk.combined)) and at == pytest.approx(5.0, abs=1e-9)


def test_malformed_aircraft_risk_is_refused():
    msg = _risk('A', T0, ['x'], np.array([0.0, 0.1]), np.array([[0.1, 0.2]]))
    msg.points[1].positions = [0.2]
    with pytest.raises(ValueError, match='point 1: 1 positions for 2 joints'):
        aircraft_risk(msg)
    msg.joint_names = []
    with pytest.raises(ValueError, match='without joint names'):
        aircraft_risk(msg)


def test_hold_advice_is_read_back():
    delays = np.arange(0.0, 301.0, 10.0)
    fixes = {'rid_7': T0 + NS, 'drone_c': T0 + NS}
    msg = _array('hold', {'DEP1': _hold(None, delays, np.linspace(0.81, 1.0, delays.size),
                                        fixes)}, {'DEP1': 2})
    (hold,) = hold_statuses(msg).values()
    assert (hold.aircraft_id, hold.level, hold.advised) == ('DEP1', 2, None)
    np.testing.assert_array_equal(hold.delays, delays)
    assert hold.peaks[0] == 0.81 and hold.fixes == fixes and hold.off_threshold == 0.005
    values = _hold(20.0, delays, np.ones_like(delays), fixes)
    assert hold_statuses(_array('hold', {'DEP1': values}, {}))['DEP1'].advised == 20.0
    values['peaks'] = '0.5'
    with pytest.raises(ValueError, match='hold DEP1: 31 delays but 1 peaks'):
        hold_statuses(_array('hold', {'DEP1': values}, {}))


def test_view_of_two_aircraft_and_a_hold():
    """The tower's picture: lines per aircraft that changed, alerts named, the hold advice."""
    view = FleetView(width=10)
    t = np.round(np.arange(10.0, 125.05, 0.1), 10)
    each = np.vstack([0.6 * np.exp(-(t - 54.4) ** 2 / 30.0), np.zeros_like(t)])
    risk = _risk('ARR1', T0, ['drone_a', 'rid_7'], t, each)
    parsed = aircraft_risk(risk)
    peak, at = parsed.peak()
    answers = {'drone_a': T0 + 10 * NS, 'rid_7': T0 + 10 * NS}
    statuses = _array('aircraft', {
        'ARR1': _status('airborne', T0, ['drone_a', 'rid_7'], peak, at, ['drone_a'],
                        answers, T0 + 10 * NS),
        'DEP1': _status('departure', DEP_START, ['drone_a', 'rid_7'], 0.0, -30.0, [],
                        answers, T0 + 10 * NS, airborne=False)}, {'ARR1': 1})
    assert view.on_risk(parsed) == []
    lines = view.on_status(aircraft_statuses(statuses))
    assert view.active
    assert lines[0] == '*** ARR1 alert ON (drone_a)'
    assert lines[1].startswith(f'ARR1  airborne  2 track(s)  peak {peak:9.3e} at {at:6.2f} s'
                               '  ALERT  |')
    assert lines[1].endswith('|  0..125 s  (drone_a 6.00e-01, rid_7 0.00e+00)')
    assert len(lines) == 2                       # DEP1's waits for its risk ...
    t_dep = np.round(np.arange(-30.0, 99.95, 0.1), 10)
    (line,) = view.on_risk(aircraft_risk(_risk('DEP1', DEP_START, ['drone_a', 'rid_7'], t_dep,
                                               np.zeros((2, t_dep.size)))))
    assert line.startswith('DEP1  departure, liftoff 30.0 s after the newest fix  '
                           '2 track(s)  peak 0.000e+00 at -30.00 s  ok     |')   # ... drawn
    assert view.answered == {(a, k): v for a in ('ARR1', 'DEP1') for k, v in answers.items()}
    # The same answers again print nothing; ARR1 gone is said.
    again = _array('aircraft', {'DEP1': _status('departure', DEP_START, ['drone_a', 'rid_7'],
                                                0.0, -30.0, [], answers, T0 + 10 * NS,
                                                airborne=False)}, {})
    assert view.on_status(aircraft_statuses(again)) == [
        'ARR1  gone (its plan ended or was withdrawn)']
    # The hold advice: printed when it changes, gone when the departure lifts off.
    delays = np.arange(0.0, 301.0, 10.0)
    held = hold_statuses(_array('hold', {'DEP1': _hold(None, delays, np.full(31, 0.8),
                                                       answers)}, {'DEP1': 2}))
    assert view.on_hold(held) == ['DEP1  HOLD: no delay up to 300 s brings the peak below '
                                  '0.005 (peak 8.000e-01 at no delay, 8.000e-01 at 300 s)']
    assert view.on_hold(held) == []
    worse = hold_statuses(_array('hold', {'DEP1': _hold(None, delays, np.full(31, 0.9),
                                                        answers)}, {'DEP1': 2}))
    assert view.on_hold(worse) == []             # the same advice: no line
    later = np.concatenate(([0.01, 0.006], np.full(29, 0.001)))
    assert view.on_hold(hold_statuses(_array('hold', {'DEP1': _hold(20.0, delays, later,
                                                                    answers)}, {}))) == [
        'DEP1  HOLD 20 s: the earliest delay with the peak below 0.005 (1.000e-03)']
    go = hold_statuses(_array('hold', {'DEP1': _hold(0.0, delays, np.full(31, 1e-4),
                                                     answers)}, {}))
    assert view.on_hold(go) == ['DEP1  hold: none needed (peak 1.000e-04 at liftoff as '
                                'planned)']
    assert view.on_hold({}) == ['DEP1  no hold advice (airborne, or its plan is gone)']


def test_view_stays_quiet_for_the_default_aircraft_alone():
    """One aircraft of the default id: today's one-aircraft view says it all."""
    view = FleetView()
    statuses = _array('aircraft', {'aircraft': _status('airborne', T0, ['drone_1'], 0.1, 40.0,
                                                       ['drone_1'], {'drone_1': T0}, T0)},
                      {})
    view.on_status(aircraft_statuses(statuses))
    assert not view.active and view.answered == {('aircraft', 'drone_1'): T0}


def test_risk_of_another_computation_is_not_drawn():
    """A status is drawn with the aircraft_risk of its own computation only."""
    view = FleetView(width=10)
    t = np.array([10.0, 10.1])
    view.on_risk(aircraft_risk(_risk('ARR1', T0, ['drone_a'], t, np.array([[0.1, 0.2]]))))
    statuses = _array('aircraft', {'ARR1': _status('airborne', T0, ['drone_a'], 0.3, 10.1,
                                                   ['drone_a'], {'drone_a': T0}, T0)}, {})
    assert view.on_status(aircraft_statuses(statuses)) == ['*** ARR1 alert ON (drone_a)']
    # Its risk never comes: the aircraft's next status prints it without a series, and
    # itself with the series of its own computation.
    statuses = _array('aircraft', {'ARR1': _status('airborne', T0, ['drone_a'], 0.2, 10.1,
                                                   ['drone_a'], {'drone_a': T0 + NS}, T0)}, {})
    (first, second) = view.on_status(aircraft_statuses(statuses))
    assert first.endswith('peak 3.000e-01 at  10.10 s  ALERT') and '|' not in first
    assert 'peak 2.000e-01 at  10.10 s  ALERT  |' in second


def test_pending_until_every_aircraft_answers_the_last_fixes():
    view = FleetView()
    expected = {'drone_a': T0 + 42 * NS, 'rid_7': T0 + 40 * NS}
    statuses = {a: _status('airborne', T0, list(expected), 0.0, 0.0, [], answers, T0)
                for a, answers in (('ARR1', expected), ('DEP1', {'drone_a': T0 + 42 * NS}))}
    view.on_status(aircraft_statuses(_array('aircraft', statuses, {})))
    assert view.pending(expected, ['ARR1']) == []
    assert view.pending(expected, ['ARR1', 'DEP1']) == ['rid_7']


def test_a_fix_that_changes_nothing_shown_prints_no_line():
    view = FleetView(width=10)
    for k, answers in enumerate(({'drone_c': T0}, {'drone_c': T0 + NS})):
        statuses = _array('aircraft', {'ARR1': _status('airborne', T0, ['drone_c'], 0.0, 0.0,
                                                       [], answers, T0 + k * NS)}, {})
        t = np.array([float(k), k + 0.1])
        view.on_risk(aircraft_risk(_risk('ARR1', T0, ['drone_c'], t, np.zeros((1, 2)))))
        lines = view.on_status(aircraft_statuses(statuses))
        assert len(lines) == (1 if k == 0 else 0)
    assert view.answered == {('ARR1', 'drone_c'): T0 + NS}
    # No track yet (no peak): printed once, not again.
    values = _status('departure', DEP_START, [], math.nan, math.nan, [], {}, 0, airborne=False)
    values.update(newest_fix='', peak='None', peak_t='')     # as the node writes no answer
    empty = _array('aircraft', {'DEP1': values}, {})
    assert view.on_status(aircraft_statuses(empty)) == [
        'ARR1  gone (its plan ended or was withdrawn)',
        'DEP1  departure, not yet airborne  no track assessed  ok   ']
    assert view.on_status(aircraft_statuses(empty)) == []
