"""drone_risk_ros: collision probability of an intruding drone against a commercial aircraft."""

from . import paths
from .core import register_default_scenario

__version__ = '0.1.0'

# The core lays every scenario over config/default_scenario.yaml, found when first needed.
register_default_scenario(paths.default_scenario_path)
