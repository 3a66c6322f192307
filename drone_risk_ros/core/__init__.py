"""
The numerical core of drone_risk_ros: pure numpy/scipy, no ROS.

Its public face: the node, the command line and the tools use the core only through these
names (test/test_layout.py checks it). The limits are exported so that other modules use them
rather than copies. The subpackages follow the method's stages: :mod:`.scenario` (the model
and its checks), :mod:`.vehicles`, :mod:`.planning` (collision courses), :mod:`.probability`
(one case) and :mod:`.series` (the time series, assessments, Monte-Carlo); :mod:`.jit` is
the kernels' JIT policy, :mod:`.startup` compiles them before a process takes input.
"""

from .planning.planner import CLOSEST_APPROACH, COLLISION_COURSE, Courses, ENVELOPE, GIVEN
from .planning.planner import MIXED
from .scenario.building import (build_scenario, check_uncertainty_values, load_scenario,
                                read_scenario_dict, Source)
from .scenario.checks import covariance, vector
from .scenario.checks import ScenarioError
from .scenario.limits import (
    ALERT_THRESHOLD, Bounds, CHOICES, MAGNITUDE_LIMIT, MAX_COURSE_SAMPLES, MAX_LIST_ITEMS,
    MAX_MAP_ASSESSMENTS, MAX_MAP_CELLS, MAX_MC_SAMPLES, MAX_SAMPLES, MAX_SPEED, MAX_TIME,
    MAX_TOTAL_COURSE_SAMPLES, MAX_TOTAL_COURSES, MAX_TOTAL_SAMPLES, MAX_TRAJECTORIES,
    MODEL_KEYS, NUMBER_BOUNDS, PAPER, PLANNING_METHODS, QUADRATURE,
)
from .scenario.map_spec import Airport, check_map_work, MapGrid
from .scenario.model import CollisionZone, KnownTrajectory, Planning, Scenario, Sighting
from .scenario.number_text import number_text
from .scenario.work import check_work, sample_count
from .series.assessment import assess, assess_sighting, Assessment, Assessor, output_times, Update
from .series.combined_risk import combine, CombinedRisk
from .series.monte_carlo import monte_carlo, MonteCarloResult
from .series.out_of_reach import out_of_reach
from .series.peak import Peak
from .series.peaks import combined_peaks, OUT_OF_REACH, Peaks, sighting_peaks
from .startup import warm_up
from .vehicles.flight_plan import AIRBORNE, DEPARTURE, FlightPlan, Phase
from .vehicles.trajectory import constant_velocity, PiecewiseTrajectory

__all__ = [
    'Airport', 'ALERT_THRESHOLD', 'assess', 'assess_sighting', 'Assessment', 'Assessor', 'Bounds',
    'build_scenario', 'check_map_work', 'check_uncertainty_values', 'check_work', 'CHOICES',
    'CLOSEST_APPROACH', 'COLLISION_COURSE', 'CollisionZone', 'combine', 'combined_peaks',
    'CombinedRisk',
    'constant_velocity', 'Courses', 'covariance', 'ENVELOPE', 'FlightPlan', 'GIVEN',
    'KnownTrajectory', 'load_scenario', 'MAGNITUDE_LIMIT', 'MapGrid', 'MAX_COURSE_SAMPLES',
    'MAX_LIST_ITEMS', 'MAX_MAP_ASSESSMENTS', 'MAX_MAP_CELLS', 'MAX_MC_SAMPLES', 'MAX_SAMPLES',
    'MAX_SPEED', 'MAX_TIME', 'MAX_TOTAL_COURSE_SAMPLES', 'MAX_TOTAL_COURSES', 'MAX_TOTAL_SAMPLES',
    'MAX_TRAJECTORIES', 'MIXED', 'MODEL_KEYS', 'monte_carlo', 'MonteCarloResult', 'NUMBER_BOUNDS',
    'number_text', 'OUT_OF_REACH', 'out_of_reach', 'output_times', 'PAPER', 'Peak', 'Peaks',
    'Phase', 'PiecewiseTrajectory', 'Planning', 'PLANNING_METHODS', 'QUADRATURE',
    'read_scenario_dict', 'sample_count', 'Scenario', 'ScenarioError', 'Sighting',
    'sighting_peaks', 'Source', 'Update', 'vector', 'warm_up',
    'AIRBORNE', 'DEPARTURE',
]
