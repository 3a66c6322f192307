"""What /diagnostics and track_status say: health levels, not the collision alarm."""

import dataclasses
import math

from drone_risk_ros import load_scenario
from drone_risk_ros.core import Assessor
from drone_risk_ros.tracking.diagnostics import combined_status
from drone_risk_ros.tracking.diagnostics import Counts
from drone_risk_ros.tracking.diagnostics import ERROR
from drone_risk_ros.tracking.diagnostics import node_status
from drone_risk_ros.tracking.diagnostics import NodeReport
from drone_risk_ros.tracking.diagnostics import OK
from drone_risk_ros.tracking.diagnostics import same_but_age
from drone_risk_ros.tracking.diagnostics import track_report
from drone_risk_ros.tracking.diagnostics import track_status
from drone_risk_ros.tracking.diagnostics import TrackReport
from drone_risk_ros.tracking.diagnostics import TrackReports
from drone_risk_ros.tracking.diagnostics import WARN
from drone_risk_ros.tracking.fix_assessment import make_sighting
from drone_risk_ros.tracking.geodetic import geodetic_input
from drone_risk_ros.tracking.input_guard import REASONS
from drone_risk_ros.tracking.track_table import FAILED
from drone_risk_ros.tracking.track_table import Fix
from drone_risk_ros.tracking.track_table import TrackTable
import numpy as np
import pytest

NS = 1_000_000_000
LIFTOFF = 1_767_225_600 * NS


def track(track_id='a', state='assessed', age=0.5, **kw):
    values = {'answers_stamp_ns': LIFTOFF + 10 * NS, 'fix_time': 10.0, 'series_start': 10.0,
              'peak': 0.2, 'peak_time': 40.0, 'mode': 'collision_course', 'trajectories': 9}
    values.update(kw)
    return TrackReport(track_id, state, '', LIFTOFF + 10 * NS, age, **values)


def report(**kw):
    values = {'departure': 'flight_plan topic', 'liftoff_ns': LIFTOFF, 'horizon': 69.9,
              'alert': False, 'alert_tracks': (), 'peak': 0.001, 'peak_time': 40.0,
              'tracks': (track(peak=0.001),), 'max_tracks': 32, 'tracks_dropped': 0,
              'counts': Counts(received=1, accepted=1, by_reason=dict.fromkeys(REASONS, 0)),
              'stale_after': 5.0, 'max_trajectories': 256}
    values.update(kw)
    return NodeReport(**values)


def test_healthy_node_is_ok():
    level, message, values = node_status(report(), None)
    assert level == OK and '1 track(s)' in message
    assert values['flight_plan'] == 'flight_plan topic'
    assert values['liftoff_time'] == 1767225600.0
    assert values['refused'] == 0 and values['received'] == 1


def test_alert_on_a_healthy_node_is_not_an_error():
    level, message, values = node_status(report(alert=True, alert_tracks=('a',), peak=0.8), None)
    assert level == OK
    assert 'collision alert (track(s) a)' in message
    assert values['alert'] is True and values['alert_tracks'] == ['a']


def test_no_departure_warns_with_its_reason():
    level, message, values = node_status(report(departure='none', liftoff_ns=None,
                                                tracks=(track(state='waiting_for_departure'),)),
                                         None)
    assert level == WARN
    assert 'no departure' in message and 'liftoff_time' in message and '1 track(s) kept' \
        in message
    assert values['flight_plan'] == 'none' and math.isnan(values['liftoff_time'])


def test_no_default_departure_beside_other_aircraft_is_no_warning():
    level, message, values = node_status(report(departure='none', liftoff_ns=None,
                                                tracks=(track(state='waiting_for_departure'),),
                                                aircraft=('ARR1', 'DEP1')), None)
    assert level == OK and 'no departure' not in message
    assert values['aircraft'] == ['ARR1', 'DEP1'] and values['flight_plan'] == 'none'


def test_refusals_since_the_last_report_warn():
    before = Counts(received=5, accepted=4, by_reason=dict(dict.fromkeys(REASONS, 0), stale=1))
    now = dataclasses.replace(before, received=8, accepted=5,
                              by_reason=dict(before.by_reason, stale=2, wrong_frame=1))
    level, message, values = node_status(report(counts=now), before)
    assert level == WARN and 'refused 2 input(s)' in message
    assert 'stale: 1' in message and 'wrong_frame: 1' in message
    assert values['refused'] == 3 and values['refused.stale'] == 2
    # Nothing new since: OK again.
    assert node_status(report(counts=now), now)[0] == OK


def test_fixes_dropped_since_the_last_report_warn():
    before = Counts(received=40, accepted=40, computed=10, coalesced=25,
                    by_reason=dict.fromkeys(REASONS, 0))
    now = dataclasses.replace(before, received=50, accepted=50, computed=12, coalesced=33)
    level, message, values = node_status(report(counts=now), before)
    assert level == WARN and 'fell behind: 8 fix(es) dropped unassessed' in message
    assert values['coalesced'] == 33
    assert node_status(report(counts=now), now)[0] == OK
    assert node_status(report(counts=now), None)[0] == WARN     # since start


def test_failures_since_the_last_report_are_errors():
    before = Counts(by_reason=dict.fromkeys(REASONS, 0))
    now = dataclasses.replace(before, assess_failed=1)
    level, message, _ = node_status(report(counts=now), before)
    assert level == ERROR and '1 failure(s)' in message
    assert node_status(report(counts=now), now)[0] == OK
    level, message, _ = node_status(report(tracks=(track(state='failed'),)), None)
    assert level == ERROR and 'assessment failed for track(s) a' in message


def test_stale_and_unassessed_tracks_warn():
    level, message, _ = node_status(report(tracks=(track(age=7.25),)), None)
    assert level == WARN and 'stale track(s): a (7.2 s)' in message
    level, message, _ = node_status(report(tracks=(track(state='beyond_horizon'),)), None)
    assert level == WARN and 'a (beyond_horizon)' in message


def test_long_lists_are_cut():
    many = tuple(track(f't{i}', age=9.0) for i in range(5))
    _, message, _ = node_status(report(tracks=many), None)
    assert 't0 (9.0 s), t1 (9.0 s), t2 (9.0 s) and 2 more' in message


@pytest.mark.parametrize('state, age, level', [
    ('assessed', 1.0, OK), ('pending', 1.0, OK), ('assessed', 6.0, WARN),
    ('waiting_for_departure', 1.0, WARN), ('beyond_horizon', 1.0, WARN),
    ('too_much_work', 1.0, WARN), ('failed', 1.0, ERROR)])
def test_track_levels(state, age, level):
    assert track_status(track(state=state, age=age), 5.0)[0] == level


def test_track_values_tie_the_series_to_its_fix():
    level, message, values = track_status(track(alert=True), 5.0)
    assert level == OK and 'ALERT' in message and 'peak 0.2 at t = 40.0 s' in message
    assert values['answers_stamp'] == '1767225610.000000000'
    assert values['fix_stamp'] == '1767225610.000000000'
    assert values['alert'] is True and values['planning_mode'] == 'collision_course'
    none = track_status(track(answers_stamp_ns=None, state='waiting_for_departure'), 5.0)[2]
    assert none['answers_stamp'] == ''


def test_combined_status():
    r = report(tracks=(track('a'), track('b', state='pending', answers_stamp_ns=None)),
               alert=True, alert_tracks=('a',))
    level, message, values = combined_status(r, ['a'], 10.0, LIFTOFF + 10 * NS)
    assert level == WARN and 'left out: b' in message and 'collision alert (a)' in message
    assert values['tracks'] == ['a'] and values['left_out'] == ['b']
    assert values['liftoff_stamp'] == '1767225600.000000000'
    assert values['newest_fix_stamp'] == '1767225610.000000000'
    assert combined_status(report(), ['a'], 10.0, LIFTOFF)[0] == OK


def test_a_missing_clock_warns():
    """use_sim_time without /clock: fixes are refused as no_clock, and health says why."""
    level, message, _ = node_status(report(clock_missing=True), None)
    assert level == WARN and 'no clock' in message and '/clock' in message
    assert node_status(report(), None)[0] == OK


def test_no_tracks_report_the_peak_that_is_published():
    """With nothing combined the peak topic carries 0: the key-values say the same."""
    level, message, values = node_status(report(tracks=(), peak=0.0, peak_time=math.nan),
                                         None)
    assert values['peak_probability'] == 0.0 and math.isnan(values['peak_time'])
    assert message == 'no tracks'
    # Tracks, none combined yet: no peak time to name.
    _, message, _ = node_status(report(peak=0.0, peak_time=math.nan), None)
    assert message == '1 track(s)'


def test_superseded_results_are_named():
    r = report(tracks=(track('a', state='pending', superseded=True), track('b')))
    level, message, values = combined_status(r, ['a', 'b'], 10.0, LIFTOFF + 10 * NS)
    assert level == OK and '1 superseded, re-planning' in message
    assert values['superseded'] == ['a'] and values['left_out'] == []
    level, message, values = track_status(r.tracks[0], 5.0)
    assert level == OK and 'superseded' in message and values['superseded'] is True
    assert track_status(r.tracks[1], 5.0)[2]['superseded'] is False


def test_no_collision_angle_is_written_as_nothing():
    # A closest approach (or a given path) has no collision angle: '' rather than [nan, nan].
    ca = track(mode='closest_approach', angles=None)
    assert track_status(ca, 5.0)[2]['collision_angle_deg'] == ''
    assert node_status(report(tracks=(ca,), latest=ca), None)[2]['collision_angle_deg'] == ''
    assert node_status(report(), None)[2]['collision_angle_deg'] == ''    # no track computed
    hit = track(angles=(12.5, 30.0))
    assert track_status(hit, 5.0)[2]['collision_angle_deg'] == [12.5, 30.0]
    assert node_status(report(latest=hit), None)[2]['collision_angle_deg'] == [12.5, 30.0]


def test_a_mixed_mode_says_where_it_changes():
    mixed = track(mode='mixed', mode_changes=((11.287753946710671, 'closest_approach',
                                               'envelope'),))
    text = 'closest_approach for L < 11.2878 m, envelope from there'
    values = track_status(mixed, 5.0)[2]
    assert values['planning_mode'] == 'mixed' and values['mode_changes'] == text
    assert node_status(report(latest=mixed), None)[2]['mode_changes'] == text
    assert track_status(track(), 5.0)[2]['mode_changes'] == ''


def test_kept_track_reports_are_the_reports_built_anew():
    """A track's report is renewed when anything of it changes, only its age otherwise."""
    scenario = load_scenario({})
    assessor = Assessor(scenario)
    geodetic = geodetic_input('map', (47.0, 8.0, 400.0), 1e5)
    tracks = TrackTable(4, 100 * NS, 0.01, 0.005)       # each drone's alert on
    tracks.invalidate('grid 0')
    kept = TrackReports()

    def fix(track_id, t, xyz):
        tracks.accept(track_id, Fix(LIFTOFF + int(t * NS), np.array(xyz), None), LIFTOFF)

    def compute(t):
        for job in tracks.take():
            sighting = make_sighting((job.fix.stamp_ns - LIFTOFF) / NS, job.fix.position, None,
                                     scenario.drone.sighting_covariance)
            tracks.finish(job, assessor.update(sighting), compute_ms=1.0 + t)

    def reports(now_s, liftoff=LIFTOFF, frame=geodetic):
        now = LIFTOFF + int(now_s * NS)
        got = kept.reports(tracks, now, liftoff, frame)
        # repr: every field, exactly (NaN too)
        assert repr(got) == repr(tuple(track_report(t, now, liftoff, frame) for t in tracks))
        return got

    fix('a', 1.0, (1800.0, 1500.0, 500.0))
    first = reports(1.5)                        # pending, no series yet
    compute(1.5)
    second = reports(2.0)                       # its series
    again = reports(2.5)                        # nothing changed: the same but the age
    assert not same_but_age(first[0], second[0])
    assert same_but_age(second[0], again[0]) and again[0].age == second[0].age + 0.5
    fix('b', 2.6, (1200.0, 900.0, 300.0))       # a new track beside
    assert [r.track_id for r in reports(2.7)] == ['a', 'b']
    compute(2.7)
    assert all(r.alert for r in reports(2.8))
    # Each input that can change alone: the alert (the thresholds) ...
    tracks.set_thresholds(1.0, 1.0)
    assert not any(r.alert for r in reports(2.9))
    # ... the superseded mark (a re-plan of a pending track), the newest fix of a pending
    # track, the state (no departure), the departure, the frame ...
    fix('a', 3.0, (1790.0, 1490.0, 500.0))      # a newer fix: pending, the old series kept
    reports(3.0)
    tracks.invalidate('grid 1')
    assert [r.superseded for r in reports(3.1)] == [True, True]
    fix('a', 3.2, (1780.0, 1480.0, 500.0))
    reports(3.2)
    tracks.mark_waiting()
    reports(3.3)
    earlier = LIFTOFF - NS
    reports(3.3, earlier)
    reports(3.3, earlier, geodetic_input('map', (46.0, 7.0, 300.0), 1e5))
    # ... the series (of a fix that is not the newest: the state stays pending).
    jobs = tracks.take()
    tracks.finish(jobs[0], assessor.update(make_sighting(
        3.0, (1790.0, 1490.0, 500.0), None, scenario.drone.sighting_covariance)))
    reports(3.4)
    tracks.finish(jobs[1], None, FAILED, 'raised')      # a failure
    reports(3.5)
    tracks.clear()                              # gone, and a new track of the same id
    fix('a', 3.6, (1000.0, 1000.0, 200.0))
    assert reports(3.7)[0].answers_stamp_ns is None
