"""Groups of sightings batched: each group's combined peak, as combining each alone gives."""

from drone_risk_ros import load_scenario
from drone_risk_ros.core import Assessor
from drone_risk_ros.core import combine
from drone_risk_ros.core import combined_peaks
from drone_risk_ros.core import out_of_reach
from drone_risk_ros.core import Peak
from drone_risk_ros.core import Sighting
import numpy as np
import pytest

COV = np.diag([25.0, 25.0, 9.0])


def sighting(t, position):
    return Sighting(t, np.array(position, dtype=float), COV)


def alone(scenario, group):
    """Return the group's combined peak from updates each of an Assessor of its own."""
    return combine([Assessor(scenario).update(s) for s in group]).peak


@pytest.fixture(scope='module')
def scenario():
    return load_scenario({})


def test_groups_batched_equal_each_combined_alone(scenario):
    far = (-30000.0, -30000.0, 50.0)
    groups = [[sighting(-60.0, far)],
              [sighting(-20.0, (1800.0, 1500.0, 500.0)),
               sighting(-15.5, (3000.0, 3000.0, 100.0))],
              [sighting(2.0, (1800.0, 1500.0, 500.0)), sighting(-40.0, far)],
              [sighting(5.0, (500.0, 500.0, 30.0)), sighting(7.3, (2100.0, 2180.0, 110.0)),
               sighting(-3.0, (4000.0, 0.0, 60.0))]]
    flat = [s for g in groups for s in g]
    far_flags = out_of_reach(scenario, Assessor(scenario).aircraft, flat)
    assert far_flags.tolist() == [True, False, False, False, True, False, False, True]
    want = [alone(scenario, g) for g in groups]
    assert want[0] == Peak(-60.0, 0.0) and want[1].probability > 0.1
    for batch in (1, 3, 64):    # groups stay whole: a batch smaller than a group is one group
        assert combined_peaks(Assessor(scenario), groups, batch=batch) == want
    assert combined_peaks(Assessor(scenario), groups, batch_samples=1000) == want


def test_a_group_without_samples_has_no_peak(scenario):
    short = load_scenario({'horizon': 69.85})       # last sample 69.8 s
    group = [sighting(10.0, (1800.0, 1500.0, 500.0)), sighting(69.83, (3000.0, 3000.0, 100.0))]
    assert combined_peaks(Assessor(short), [group]) == [Peak(None, None)]


def test_an_empty_group_is_refused(scenario):
    with pytest.raises(ValueError, match='without sightings'):
        combined_peaks(Assessor(scenario), [[sighting(0.0, (0.0, 0.0, 0.0))], []])
