"""
The numerical core of drone_risk_ros: pure numpy/scipy, no ROS.

The node, the command line and the tests all go through these functions; the limits are
exported so that other modules use them rather than copies.
"""

from .planning.planner import CLOSEST_APPROACH, Courses, ENVELOPE, GIVEN
from .scenario.building import build_scenario, load_scenario, read_scenario_dict, Source
from .scenario.checks import covariance
from .scenario.checks import ScenarioError
from .scenario.limits import (
    Bounds, CHOICES, MAGNITUDE_LIMIT, MAX_COURSE_SAMPLES, MAX_LIST_ITEMS, MAX_SAMPLES, MAX_SPEED,
    MAX_TIME, MAX_TOTAL_COURSE_SAMPLES, MAX_TOTAL_COURSES, MAX_TOTAL_SAMPLES, MAX_TRAJECTORIES,
    MODEL_KEYS, NUMBER_BOUNDS, PAPER, PLANNING_METHODS, QUADRATURE,
)
from .scenario.model import CollisionZone, KnownTrajectory, Planning, Scenario, Sighting
from .scenario.work import check_work, sample_count
from .series.assessment import assess, assess_sighting, Assessment, Assessor, output_times, Update
from .series.combined_risk import combine, CombinedRisk
from .series.monte_carlo import monte_carlo, MonteCarloResult
from .vehicles.flight_plan import FlightPlan, Phase
from .vehicles.trajectory import constant_velocity, PiecewiseTrajectory

__all__ = [
    'assess', 'assess_sighting', 'Assessment', 'Assessor', 'Bounds', 'build_scenario',
    'check_work', 'CHOICES', 'CLOSEST_APPROACH', 'CollisionZone', 'combine', 'CombinedRisk',
    'constant_velocity', 'Courses', 'covariance', 'ENVELOPE', 'FlightPlan', 'GIVEN',
    'KnownTrajectory', 'load_scenario', 'MAGNITUDE_LIMIT', 'MAX_COURSE_SAMPLES', 'MAX_LIST_ITEMS',
    'MAX_SAMPLES', 'MAX_SPEED', 'MAX_TIME', 'MAX_TOTAL_COURSE_SAMPLES', 'MAX_TOTAL_COURSES',
    'MAX_TOTAL_SAMPLES', 'MAX_TRAJECTORIES', 'MODEL_KEYS', 'monte_carlo', 'MonteCarloResult',
    'NUMBER_BOUNDS', 'output_times', 'PAPER', 'Phase', 'PiecewiseTrajectory', 'Planning',
    'PLANNING_METHODS', 'QUADRATURE', 'read_scenario_dict', 'sample_count', 'Scenario',
    'ScenarioError', 'Sighting', 'Source', 'Update',
]
