"""Queued fixes assessed together: each as alone, failures kept to their fix."""

from drone_risk_ros import load_scenario
from drone_risk_ros.core import Assessor
from drone_risk_ros.core import Sighting
from drone_risk_ros.tracking.fix_assessment import assess_fixes
from drone_risk_ros.tracking.fix_assessment import make_sighting
from drone_risk_ros.tracking.track_table import ASSESSED
from drone_risk_ros.tracking.track_table import BEYOND_HORIZON
from drone_risk_ros.tracking.track_table import FAILED
from drone_risk_ros.tracking.track_table import Fix
from failing_assessor import FailsAt
import numpy as np
import pytest

NS = 1_000_000_000
LIFTOFF_NS = 1_767_225_600 * NS


@pytest.fixture(scope='module')
def scenario():
    return load_scenario({})


def fix(t: float, position=(1800.0, 1500.0, 500.0)) -> Fix:
    return Fix(LIFTOFF_NS + int(round(t * NS)), np.array(position), None)


def alone(assessor: Assessor, f: Fix):
    t = (f.stamp_ns - LIFTOFF_NS) / NS
    scenario = assessor.scenario
    return assessor.update(make_sighting(t, f.position, f.covariance,
                                         scenario.drone.sighting_covariance))


def assert_same_update(got, want):
    assert np.array_equal(got.probability, want.probability)
    assert np.array_equal(got.weights, want.weights)
    assert np.array_equal(got.courses.velocities, want.courses.velocities)
    assert got.sighting.t == want.sighting.t


def test_fixes_assessed_together_equal_each_alone(scenario):
    fixes = [fix(0.0), fix(10.3, (2100.0, 2180.0, 110.0)), fix(22.5, (2120.0, 2188.0, 105.7))]
    errors = []
    outcomes = assess_fixes(Assessor(scenario), LIFTOFF_NS, fixes,
                            lambda k, t, e: errors.append(t))
    assert [o.state for o in outcomes] == [ASSESSED] * 3 and errors == []
    reference = Assessor(scenario)
    for outcome, f in zip(outcomes, fixes):
        assert_same_update(outcome.result, alone(reference, f))


def test_a_fix_beyond_the_horizon_is_not_assessed_the_others_are(scenario):
    fixes = [fix(5.0), fix(scenario.horizon + 1.0), fix(6.0)]
    outcomes = assess_fixes(Assessor(scenario), LIFTOFF_NS, fixes, lambda k, t, e: None)
    assert [o.state for o in outcomes] == [ASSESSED, BEYOND_HORIZON, ASSESSED]
    assert outcomes[1].result is None and 'horizon' in outcomes[1].detail
    reference = Assessor(scenario)
    assert_same_update(outcomes[2].result, alone(reference, fixes[2]))


def test_a_failure_stays_with_its_fix(scenario):
    fixes = [fix(1.0), fix(2.0), fix(3.0)]
    errors = []
    outcomes = assess_fixes(FailsAt(scenario, 2.0), LIFTOFF_NS, fixes,
                            lambda k, t, e: errors.append((k, t, repr(e))))
    assert [o.state for o in outcomes] == [ASSESSED, FAILED, ASSESSED]
    assert outcomes[1].result is None and 'injected fault' in outcomes[1].detail
    assert errors == [(1, 2.0, "FloatingPointError('injected fault')")]
    reference = Assessor(scenario)
    for k in (0, 2):
        assert_same_update(outcomes[k].result, alone(reference, fixes[k]))


def test_make_sighting_uses_default_covariance_when_none():
    default = load_scenario({}).drone.sighting_covariance
    s = make_sighting(2.5, [1.0, 2.0, 3.0], None, default)
    assert isinstance(s, Sighting) and s.t == 2.5
    np.testing.assert_array_equal(s.covariance, default)
    own = np.diag([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(
        make_sighting(2.5, [1.0, 2.0, 3.0], own, default).covariance, own)
