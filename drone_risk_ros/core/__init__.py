"""
The numerical core of drone_risk_ros: pure numpy/scipy, no ROS.

Its public face: the node, the command line and the tools use the core only through these
names (test/test_layout.py checks it). The limits are exported so that other modules use them
rather than copies. The subpackages follow the method's stages: :mod:`.scenario` (the model
and its checks), :mod:`.vehicles`, :mod:`.planning` (collision courses), :mod:`.probability`
(one case) and :mod:`.series` (the time series, assessments, Monte-Carlo); :mod:`.jit` is
the kernels' JIT policy, :mod:`.startup` compiles them before a process takes input.
"""

from .planning.planner import CLOSEST_APPROACH, Courses, ENVELOPE, GIVEN, MIXED
from .scenario.building import (build_scenario, check_uncertainty_values, load_scenario,
                                read_scenario_dict, Source)
from .scenario.checks import covariance, vector
from .scenario.checks import ScenarioError
from .scenario.limits import (
    Bounds, CHOICES, MAGNITUDE_LIMIT, MAX_COURSE_SAMPLES, MAX_LIST_ITEMS, MAX_MC_SAMPLES,
    MAX_SAMPLES, MAX_SPEED, MAX_TIME, MAX_TOTAL_COURSE_SAMPLES, MAX_TOTAL_COURSES,
    MAX_TOTAL_SAMPLES, MAX_TRAJECTORIES, MODEL_KEYS, NUMBER_BOUNDS, PAPER, PLANNING_METHODS,
    QUADRATURE,
)
from .scenario.model import CollisionZone, KnownTrajectory, Planning, Scenario, Sighting
from .scenario.number_text import number_text
from .scenario.work import check_work, sample_count
from .series.assessment import assess, assess_sighting, Assessment, Assessor, output_times, Update
from .series.combined_risk import combine, CombinedRisk
from .series.monte_carlo import monte_carlo, MonteCarloResult
from .series.peak import Peak
from .startup import warm_up
from .vehicles.flight_plan import FlightPlan, Phase
from .vehicles.trajectory import constant_velocity, PiecewiseTrajectory

__all__ = [
    'assess', 'assess_sighting', 'Assessment', 'Assessor', 'Bounds', 'build_scenario',
    'check_uncertainty_values', 'check_work', 'CHOICES', 'CLOSEST_APPROACH', 'CollisionZone',
    'combine', 'CombinedRisk', 'constant_velocity', 'Courses', 'covariance', 'ENVELOPE',
    'FlightPlan', 'GIVEN', 'KnownTrajectory', 'load_scenario', 'MAGNITUDE_LIMIT',
    'MAX_COURSE_SAMPLES', 'MAX_LIST_ITEMS', 'MAX_MC_SAMPLES', 'MAX_SAMPLES', 'MAX_SPEED',
    'MAX_TIME', 'MAX_TOTAL_COURSE_SAMPLES', 'MAX_TOTAL_COURSES', 'MAX_TOTAL_SAMPLES',
    'MAX_TRAJECTORIES', 'MIXED', 'MODEL_KEYS', 'monte_carlo', 'MonteCarloResult', 'number_text',
    'NUMBER_BOUNDS', 'output_times', 'PAPER', 'Peak', 'Phase', 'PiecewiseTrajectory', 'Planning',
    'PLANNING_METHODS', 'QUADRATURE', 'read_scenario_dict', 'sample_count', 'Scenario',
    'ScenarioError', 'Sighting', 'Source', 'Update', 'vector', 'warm_up',
]
