"""The alert's hysteresis state machine and which tracks raise it (pure Python)."""

import math

from alert_reference import alert_sequence
from drone_risk_ros.tracking.alerting import alert_tracks
from drone_risk_ros.tracking.alerting import AlertState
from drone_risk_ros.tracking.alerting import check_thresholds
import pytest


def test_starts_inactive():
    assert AlertState(0.01, 0.005).active is False


def test_switches_on_at_threshold_and_off_below_off_threshold():
    state = AlertState(0.01, 0.005)
    assert state.update(0.0099) .active is False
    update = state.update(0.01)           # at the on threshold: on
    assert update.active and update.changed
    update = state.update(0.007)          # in the band: stays on
    assert update.active and not update.changed
    update = state.update(0.005)          # at the off threshold: still on (off is "below")
    assert update.active and not update.changed
    update = state.update(0.0049)
    assert not update.active and update.changed
    update = state.update(0.007)          # in the band from below: stays off
    assert not update.active and not update.changed


def test_no_chatter_around_one_threshold():
    peaks = [0.0101, 0.0099, 0.0102, 0.0098, 0.0100]
    assert alert_sequence(peaks, 0.01, 0.005) == [True] * 5
    # Without hysteresis (off == on) the same peaks flip every time.
    assert alert_sequence(peaks, 0.01, 0.01) == [True, False, True, False, True]


def test_threshold_change_keeps_state_until_next_update():
    state = AlertState(0.01, 0.005)
    state.update(0.02)
    state.set_thresholds(0.5, 0.1)
    assert state.active
    assert state.update(0.2).active          # in the new band: stays on
    assert not state.update(0.05).active


@pytest.mark.parametrize('on, off, fragment', [
    (0.01, 0.02, 'must not exceed alert.on_threshold'),
    (1.5, 0.1, 'alert.on_threshold: must be a probability'),
    (0.5, -0.1, 'alert.off_threshold: must be a probability'),
    (math.nan, 0.1, 'alert.on_threshold'),
])
def test_bad_thresholds(on, off, fragment):
    assert fragment in check_thresholds(on, off)
    with pytest.raises(ValueError, match=fragment.split(':')[0]):
        AlertState(on, off)


def test_bad_thresholds_leave_state_unchanged():
    state = AlertState(0.01, 0.005)
    with pytest.raises(ValueError):
        state.set_thresholds(0.01, 0.5)
    assert (state.on_threshold, state.off_threshold) == (0.01, 0.005)


def test_non_finite_peak_is_an_error():
    state = AlertState(0.01, 0.005)
    with pytest.raises(ValueError):
        state.update(math.nan)
    assert state.active is False


def test_reset():
    state = AlertState(0.01, 0.005)
    state.update(1.0)
    state.reset()
    assert state.active is False


def test_zero_on_threshold_always_on():
    assert alert_sequence([0.0, 0.0], 0.0, 0.0) == [True, True]


def test_alert_tracks_name_the_tracks_whose_own_alert_is_on():
    tracks = [('a', False, 0.004), ('b', True, 0.02), ('c', True, 0.5)]
    assert alert_tracks(True, tracks) == ['c', 'b']      # riskiest first
    assert alert_tracks(False, tracks) == []


def test_alert_tracks_when_only_the_combination_raises_it():
    # Each below the threshold, together above it: every track with some risk is named.
    tracks = [('a', False, 0.006), ('b', False, 0.0), ('c', False, 0.007)]
    assert alert_tracks(True, tracks) == ['c', 'a']
