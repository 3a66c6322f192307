"""
The numerical core of drone_risk_ros: pure numpy/scipy, no ROS.

The node, the command line and the tests all go through these functions; the limits are
exported so that other modules use them rather than copies.
"""

from .planning.planner import CLOSEST_APPROACH, COLLISION_COURSE, Courses, ENVELOPE, GIVEN
from .scenario.building import build_scenario, load_scenario, read_scenario_dict, Source
from .scenario.checks import covariance
from .scenario.checks import ScenarioError
from .scenario.limits import (
    ALERT_THRESHOLD, Bounds, CHOICES, MAGNITUDE_LIMIT, MAX_COURSE_SAMPLES, MAX_LIST_ITEMS,
    MAX_MAP_ASSESSMENTS, MAX_MAP_CELLS, MAX_SAMPLES, MAX_SPEED, MAX_TIME,
    MAX_TOTAL_COURSE_SAMPLES, MAX_TOTAL_COURSES, MAX_TOTAL_SAMPLES, MAX_TRAJECTORIES,
    MODEL_KEYS, NUMBER_BOUNDS, PAPER, PLANNING_METHODS, QUADRATURE,
)
from .scenario.map_spec import Airport, check_map_work, MapGrid
from .scenario.model import CollisionZone, KnownTrajectory, Planning, Scenario, Sighting
from .scenario.work import check_work, sample_count
from .series.assessment import assess, assess_sighting, Assessment, Assessor, output_times, Update
from .series.combined_risk import combine, CombinedRisk
from .series.monte_carlo import monte_carlo, MonteCarloResult
from .series.out_of_reach import out_of_reach
from .series.peaks import OUT_OF_REACH, Peaks, sighting_peaks
from .vehicles.flight_plan import FlightPlan, Phase
from .vehicles.trajectory import constant_velocity, PiecewiseTrajectory

__all__ = [
    'Airport', 'ALERT_THRESHOLD', 'assess', 'assess_sighting', 'Assessment', 'Assessor', 'Bounds',
    'build_scenario', 'check_map_work', 'check_work', 'CHOICES', 'CLOSEST_APPROACH',
    'COLLISION_COURSE', 'CollisionZone', 'combine', 'CombinedRisk', 'constant_velocity', 'Courses',
    'covariance', 'ENVELOPE', 'FlightPlan', 'GIVEN', 'KnownTrajectory', 'load_scenario',
    'MAGNITUDE_LIMIT', 'MapGrid', 'MAX_COURSE_SAMPLES', 'MAX_LIST_ITEMS', 'MAX_MAP_ASSESSMENTS',
    'MAX_MAP_CELLS', 'MAX_SAMPLES', 'MAX_SPEED', 'MAX_TIME', 'MAX_TOTAL_COURSE_SAMPLES',
    'MAX_TOTAL_COURSES', 'MAX_TOTAL_SAMPLES', 'MAX_TRAJECTORIES', 'MODEL_KEYS', 'monte_carlo',
    'MonteCarloResult', 'NUMBER_BOUNDS', 'OUT_OF_REACH', 'out_of_reach', 'output_times', 'PAPER',
    'Peaks', 'Phase', 'PiecewiseTrajectory', 'Planning', 'PLANNING_METHODS', 'QUADRATURE',
    'read_scenario_dict', 'sample_count', 'Scenario', 'ScenarioError', 'Sighting',
    'sighting_peaks', 'Source', 'Update',
]
