"""
Hold advice against a sweep of separate assessments, one per delay, the liftoff shifted.

The reference builds, for each delay and track, a scenario of that one sighting (through
``load_scenario``, as a scenario file would give it) at its time since the shifted liftoff
(``liftoff + d``, in integer ns), assesses it with ``drone_risk_ros.assess`` and combines the
tracks' series as 1 - prod(1 - P) on their common samples.
"""

from drone_risk_ros import assess
from drone_risk_ros import load_scenario
from drone_risk_ros.core import Assessor
from drone_risk_ros.tracking.hold_advice import advise_hold
from drone_risk_ros.tracking.hold_advice import check_hold
from drone_risk_ros.tracking.hold_advice import DEFAULT_MAX_DELAY
from drone_risk_ros.tracking.hold_advice import DEFAULT_PERIOD
from drone_risk_ros.tracking.hold_advice import DEFAULT_STEP
from drone_risk_ros.tracking.hold_advice import hold_delays
from drone_risk_ros.tracking.hold_advice import MAX_HOLD_DELAY
from drone_risk_ros.tracking.hold_advice import MAX_HOLD_STEPS
from drone_risk_ros.tracking.track_table import Fix
from failing_assessor import FailsAt
import numpy as np
import pytest

NS = 1_000_000_000
LIFTOFF_NS = 1_767_225_600 * NS
#: A small collision zone and a fast-spreading drone: its risk falls as its course lengthens.
SPREADING = {'collision_zone': {'radius': 50.0, 'height': 30.0},
             'drone': {'uncertainty': {'model': 'brownian', 'diffusion': [100.0, 100.0, 25.0]}}}


def fix(before_liftoff_s: float, position, covariance=None) -> Fix:
    """Return a fix stamped that long before liftoff (negative: after it)."""
    cov = None if covariance is None else np.array(covariance, dtype=float)
    return Fix(LIFTOFF_NS - int(round(before_liftoff_s * NS)), np.array(position, dtype=float),
               cov)


def reference_peak(overrides, fixes, delay: float) -> float:
    """Return the combined peak of separate assessments for a liftoff ``delay`` later."""
    liftoff = LIFTOFF_NS + int(round(delay * NS))
    series = []
    for _, f in fixes:
        sighting = {'t': (f.stamp_ns - liftoff) / NS, 'position': f.position.tolist()}
        if f.covariance is not None:
            sighting['covariance'] = f.covariance.tolist()
        scenario = load_scenario({**overrides, 'drone': {**overrides.get('drone', {}),
                                                         'sightings': [sighting]}})
        a = assess(scenario)
        series.append(dict(zip(np.round(a.t / scenario.time_step).astype(int), a.probability)))
    common = sorted(set.intersection(*(set(s) for s in series)))
    return max(1.0 - np.prod([1.0 - s[k] for s in series]) for k in common)


def check_against_sweep(overrides, fixes, delays, off_threshold):
    advice = advise_hold(Assessor(load_scenario(overrides)), LIFTOFF_NS, fixes, delays,
                         off_threshold)
    want = np.array([reference_peak(overrides, fixes, d) for d in delays])
    np.testing.assert_allclose(advice.peaks, want, rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(advice.delays, delays)
    assert advice.fixes == tuple((track, f.stamp_ns) for track, f in fixes)
    assert advice.reasons == ('',) * len(delays)
    return advice, want


def test_a_hold_within_max_delay_is_advised_where_the_sweep_falls_below():
    fixes = [('near', fix(2.0, (500.0, 500.0, 30.0))),
             ('high', fix(0.5, (1000.0, 1000.0, 150.0), [[16, 0, 0], [0, 16, 0], [0, 0, 4]]))]
    delays = hold_delays(150.0, 10.0)
    advice, want = check_against_sweep(SPREADING, fixes, delays, 0.05)
    below = np.flatnonzero(want < 0.05)
    assert 0 < below[0] < len(delays) - 1 and want[0] > 0.2     # a real hold, not the ends
    assert advice.advised == delays[below[0]]


def test_no_hold_when_the_risk_at_liftoff_is_below_the_threshold():
    fixes = [('west', fix(1.0, (-2000.0, -2000.0, 50.0))),
             ('south', fix(3.0, (1000.0, -3000.0, 50.0)))]
    delays = hold_delays(150.0, 13.0)
    advice, want = check_against_sweep({}, fixes, delays, 0.005)
    assert want[0] < 0.005 and want[-1] > 0.1     # holding would make it worse
    assert advice.advised == 0.0


def test_none_within_max_delay_when_every_delay_stays_above():
    fixes = [('ahead', fix(2.0, (1800.0, 1500.0, 500.0))),
             ('north', fix(1.0, (3000.0, 3000.0, 100.0)))]
    delays = hold_delays(40.0, 10.0)
    advice, want = check_against_sweep({}, fixes, delays, 0.005)
    assert np.all(want > 0.5)
    assert advice.advised is None


def test_a_delay_whose_fix_is_beyond_the_horizon_is_unknown_not_safe():
    scenario = load_scenario({})
    fixes = [('late', fix(-(scenario.horizon + 5.0), (-2000.0, -2000.0, 50.0))),
             ('west', fix(1.0, (-2000.0, -2000.0, 50.0)))]
    delays = np.array([0.0, 4.0, 5.0, 10.0])
    advice = advise_hold(Assessor(scenario), LIFTOFF_NS, fixes, delays, 0.005)
    assert np.isnan(advice.peaks[:3]).all()          # t = horizon + 5 - d >= horizon
    assert all('horizon' in why for why in advice.reasons[:3]) and advice.reasons[3] == ''
    assert advice.peaks[3] == pytest.approx(reference_peak({}, fixes, 10.0), abs=1e-12)
    assert advice.advised == (10.0 if advice.peaks[3] < 0.005 else None)


def test_a_delay_without_output_samples_is_unknown():
    short = {'horizon': 69.85}      # last sample 69.8 s: a fix at 69.83 s has none
    fixes = [('edge', fix(-69.83, (-2000.0, -2000.0, 50.0)))]
    advice = advise_hold(Assessor(load_scenario(short)), LIFTOFF_NS, fixes,
                         np.array([0.0, 0.1]), 0.5)
    assert np.isnan(advice.peaks[0]) and 'no output sample' in advice.reasons[0]
    assert advice.peaks[1] == pytest.approx(reference_peak(short, fixes, 0.1), abs=1e-12)
    assert advice.advised == 0.1


def test_a_delay_beyond_the_work_limits_is_unknown():
    fine = {'time_step': 0.001, 'planning': {'max_trajectories': 8}}
    fixes = [('west', fix(1.0, (-3000.0, -3000.0, 50.0)))]
    advice = advise_hold(Assessor(load_scenario(fine)), LIFTOFF_NS, fixes,
                         np.array([0.0, 1000.0]), 0.5)
    assert advice.peaks[0] == 0.0 and advice.reasons[0] == ''
    assert np.isnan(advice.peaks[1]) and 'output samples' in advice.reasons[1]
    assert advice.advised == 0.0


def test_a_core_failure_leaves_its_delay_unknown_and_the_others_assessed():
    fixes = [('ahead', fix(2.0, (1800.0, 1500.0, 500.0)))]
    delays = np.array([0.0, 10.0, 20.0])
    advice = advise_hold(FailsAt(load_scenario({}), -12.0), LIFTOFF_NS, fixes, delays, 0.99)
    assert np.isnan(advice.peaks[1]) and 'injected fault' in advice.reasons[1]
    for k in (0, 2):
        assert advice.peaks[k] == pytest.approx(reference_peak({}, fixes, delays[k]), abs=1e-12)


def test_no_fixes_no_risk_no_hold():
    advice = advise_hold(Assessor(load_scenario({})), LIFTOFF_NS, [], hold_delays(30.0, 10.0),
                         0.005)
    assert advice.peaks.tolist() == [0.0] * 4 and advice.advised == 0.0 and advice.fixes == ()


def test_defaults_are_accepted():
    assert check_hold(DEFAULT_MAX_DELAY, DEFAULT_STEP, DEFAULT_PERIOD) is None
    assert check_hold(MAX_HOLD_DELAY, MAX_HOLD_DELAY / MAX_HOLD_STEPS, DEFAULT_PERIOD) is None
    assert check_hold(0.0, 1.0, DEFAULT_PERIOD) is None


@pytest.mark.parametrize('max_delay, step, period, word', [
    (-1.0, 10.0, 1.0, 'hold.max_delay'),
    (MAX_HOLD_DELAY * 1.01, 10.0, 1.0, 'hold.max_delay'),
    (float('nan'), 10.0, 1.0, 'hold.max_delay'),
    (300.0, 0.0, 1.0, 'hold.step'),
    (300.0, -10.0, 1.0, 'hold.step'),
    (300.0, float('inf'), 1.0, 'hold.step'),
    (300.0, 1e-300, 1.0, 'more than'),
    (MAX_HOLD_DELAY, MAX_HOLD_DELAY / (MAX_HOLD_STEPS + 1), 1.0, 'more than'),
    (300.0, 10.0, 0.0, 'hold.period'),
    (300.0, 10.0, float('nan'), 'hold.period'),
    (300.0, 10.0, 'soon', 'hold.period'),
])
def test_check_hold_refuses_bad_values(max_delay, step, period, word):
    why = check_hold(max_delay, step, period)
    assert why is not None and word in why and '\n' not in why
    if word != 'hold.period':
        with pytest.raises(ValueError, match=word.replace('.', r'\.')):
            hold_delays(max_delay, step)


def test_hold_delays_edges():
    assert hold_delays(300.0, 70.0).tolist() == [0.0, 70.0, 140.0, 210.0, 280.0]
    assert hold_delays(0.0, 10.0).tolist() == [0.0]
    assert hold_delays(5.0, 10.0).tolist() == [0.0]
    assert hold_delays(0.3, 0.1).tolist() == [0.0, 0.1, 0.2, 0.3]     # 0.3 / 0.1 < 3
    assert len(hold_delays(DEFAULT_MAX_DELAY, DEFAULT_STEP)) == 31
    assert len(hold_delays(MAX_HOLD_DELAY, MAX_HOLD_DELAY / MAX_HOLD_STEPS)) == MAX_HOLD_STEPS + 1


def test_bad_delays_are_refused():
    with pytest.raises(ValueError, match='delays'):
        advise_hold(Assessor(load_scenario({})), LIFTOFF_NS, [], np.array([0.0, -1.0]), 0.005)
