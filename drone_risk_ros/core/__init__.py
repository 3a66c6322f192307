"""
The numerical core of drone_risk_ros: pure numpy/scipy, no ROS.

The node, the command line and the tests all go through these functions; the limits are
exported so that other modules use them rather than copies.
"""

from .assessment import assess, assess_sighting, Assessment, Assessor, output_times, Update
from .flight_plan import FlightPlan, Phase
from .limits import (
    Bounds, CHOICES, MAGNITUDE_LIMIT, MAX_COURSE_SAMPLES, MAX_SAMPLES, MAX_SPEED, MAX_TIME,
    MAX_TOTAL_COURSE_SAMPLES, MAX_TOTAL_COURSES, MAX_TOTAL_SAMPLES, MAX_TRAJECTORIES,
    MODEL_KEYS, NUMBER_BOUNDS, PAPER, PLANNING_METHODS, QUADRATURE,
)
from .monte_carlo import monte_carlo, MonteCarloResult
from .scenario import (
    build_scenario, check_uncertainty_values, CollisionZone, KnownTrajectory, load_scenario,
    Planning,
    read_scenario_dict, register_default_scenario, Scenario, ScenarioError, Sighting,
)
from .work import check_work, sample_count

__all__ = [
    'assess', 'assess_sighting', 'Assessment', 'Assessor', 'Bounds', 'build_scenario',
    'check_uncertainty_values', 'check_work', 'CHOICES', 'CollisionZone', 'FlightPlan',
    'KnownTrajectory', 'load_scenario',
    'MAGNITUDE_LIMIT', 'MAX_COURSE_SAMPLES', 'MAX_SAMPLES', 'MAX_SPEED', 'MAX_TIME',
    'MAX_TOTAL_COURSE_SAMPLES', 'MAX_TOTAL_COURSES', 'MAX_TOTAL_SAMPLES', 'MAX_TRAJECTORIES',
    'MODEL_KEYS', 'monte_carlo', 'MonteCarloResult', 'NUMBER_BOUNDS', 'output_times', 'PAPER',
    'Phase', 'Planning', 'PLANNING_METHODS', 'QUADRATURE', 'read_scenario_dict',
    'register_default_scenario', 'sample_count', 'Scenario', 'ScenarioError', 'Sighting',
    'Update',
]
