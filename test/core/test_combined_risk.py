"""The combined risk of independent drones, against an independent computation."""

from dataclasses import dataclass

from drone_risk_ros import load_scenario
from drone_risk_ros.core import Assessor
from drone_risk_ros.core import Sighting
from drone_risk_ros.core.series.combined_risk import combine
import numpy as np
import pytest

STEP = 0.1


@dataclass
class FakeSeries:
    """A series on the liftoff grid: samples first..last of STEP."""

    t: np.ndarray
    probability: np.ndarray
    first_sample: int


def fake(first: int, last: int, seed: int) -> FakeSeries:
    rng = np.random.default_rng(seed)
    k = np.arange(first, last + 1)
    return FakeSeries(STEP * k, rng.uniform(0.0, 0.9, k.size), first)


def independent(series, first):
    """P(at least one) at every common sample, as the complement of 'none of them'."""
    out = []
    for k in range(first, series[0].first_sample + len(series[0].t)):
        none = 1.0
        for s in series:
            none *= 1.0 - s.probability[k - s.first_sample]
        out.append(1.0 - none)
    return np.array(out)


def test_three_series_from_different_starts():
    series = [fake(3, 699, 1), fake(-40, 699, 2), fake(120, 699, 3)]
    combined = combine(series)
    assert combined.first_sample == 120
    np.testing.assert_array_equal(combined.t, series[2].t)
    np.testing.assert_allclose(combined.probability, independent(series, 120), rtol=0,
                               atol=1e-15)
    for row, s in zip(combined.each, series):
        np.testing.assert_array_equal(row, s.probability[120 - s.first_sample:])
    assert combined.peak.probability == combined.probability.max()
    assert combined.peak.t == combined.t[np.argmax(combined.probability)]


def test_one_series_is_itself_exactly():
    s = fake(0, 699, 4)
    s.probability[5] = 1e-300      # tiny values survive (no 1 - (1 - p) cancellation)
    combined = combine([s])
    np.testing.assert_array_equal(combined.probability, s.probability)
    np.testing.assert_array_equal(combined.t, s.t)


def test_certain_and_impossible():
    a, b = fake(0, 9, 5), fake(0, 9, 6)
    a.probability[:] = 0.0
    b.probability[:] = 1.0
    np.testing.assert_array_equal(combine([a, b]).probability, np.ones(10))
    np.testing.assert_array_equal(combine([a, a]).probability, np.zeros(10))


def test_small_probabilities_add():
    a, b = fake(0, 4, 7), fake(0, 4, 8)
    a.probability[:] = 1e-20
    b.probability[:] = 3e-20
    np.testing.assert_allclose(combine([a, b]).probability, 4e-20, rtol=1e-15)


def test_refuses_misaligned_or_no_series():
    with pytest.raises(ValueError, match='different samples'):
        combine([fake(0, 699, 1), fake(0, 698, 2)])
    with pytest.raises(ValueError, match='no series'):
        combine([])


def test_series_past_the_last_sample():
    # A fix within the last step before the horizon has no sample: nothing is combined.
    empty = FakeSeries(np.empty(0), np.empty(0), 700)
    combined = combine([fake(0, 699, 1), empty])
    assert combined.t.size == 0 and combined.each.shape == (2, 0)
    assert combined.peak.to_dict() == {'t': None, 'probability': None}


def test_core_updates_line_up():
    """Updates of the core's Assessor for drones seen at different times combine by index."""
    assessor = Assessor(load_scenario({}))
    cov = np.diag([25.0, 25.0, 9.0])
    updates = [assessor.update(Sighting(t, np.array(p), cov)) for t, p in [
        (0.0, [1800.0, 1500.0, 500.0]), (12.34, [900.0, 1400.0, 300.0]),
        (-3.0, [2500.0, 2000.0, 200.0])]]
    combined = combine(updates)
    assert combined.first_sample == updates[1].first_sample
    np.testing.assert_array_equal(combined.t, updates[1].t)
    np.testing.assert_allclose(combined.probability, independent(updates, combined.first_sample),
                               rtol=0, atol=1e-15)
    # At least one of them is at least as likely as any one of them.
    assert np.all(combined.probability >= combined.each.max(axis=0))
