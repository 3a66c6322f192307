"""
The numerical core of drone_risk_ros: pure numpy/scipy, no ROS.

The node, the command line and the tests all go through these functions.
"""

from .assessment import assess, assess_sighting, Assessment, Assessor, output_times, Update
from .flight_plan import FlightPlan, Phase
from .monte_carlo import monte_carlo, MonteCarloResult
from .scenario import (
    build_scenario, CollisionZone, KnownTrajectory, load_scenario, read_scenario_dict,
    Scenario, ScenarioError, Sighting,
)

__all__ = [
    'assess', 'assess_sighting', 'Assessment', 'Assessor', 'build_scenario', 'CollisionZone',
    'FlightPlan', 'KnownTrajectory', 'load_scenario', 'monte_carlo', 'MonteCarloResult',
    'output_times', 'Phase', 'read_scenario_dict', 'Scenario', 'ScenarioError', 'Sighting',
    'Update',
]
