"""
drone_risk_ros: collision probability of an intruding drone against a commercial aircraft.

The layers, each importing only those below it: :mod:`.tools` (command line, plotting,
replay, monitor, demo) -> :mod:`.ros` (the node) -> :mod:`.tracking` (the node's plain-Python
logic) -> :mod:`.core` (the numerical method, no ROS). :mod:`.share` finds the installed data.
``load_scenario`` here lays a scenario over the packaged defaults; the core's takes them as
an argument.
"""

from .core import assess, Assessor
from .share import load_scenario, read_scenario_dict

__all__ = ['assess', 'Assessor', 'load_scenario', 'read_scenario_dict']

__version__ = '0.1.0'
