"""
What the computations of one generation use: the scenario, its Assessor and the departure.

A generation is one flight plan and one set of parameters; a model built from what the one
in force was built from (equal :func:`model_key`) is the same model, so an identical plan or
setting changes nothing.
"""

import dataclasses
from typing import Any, Dict, Mapping, Optional, Tuple

from . import params as node_params
from .plans import FROM_PARAMETER
from .plans import NO_DEPARTURE
from .plans import Plan
from ..core import Assessor
from ..core import Scenario


@dataclasses.dataclass(frozen=True, eq=False)
class Model:
    """What the computations of one generation use: scenario, its Assessor, the departure."""

    scenario: Scenario
    assessor: Assessor
    liftoff_ns: Optional[int]      # None: no departure yet
    departure: str
    key: Tuple[Any, ...] = ()      # what it was built from (equal keys: the same model)

    @property
    def grid(self) -> Tuple[Any, ...]:
        """Return the samples of its series: results of equal grids can be combined."""
        return self.liftoff_ns, self.scenario.time_step, self.scenario.horizon


def model_key(values: Mapping[str, Any], settings: node_params.NodeSettings,
              plan: Optional[Plan]) -> Tuple[Any, ...]:
    """Return what a model is built from: the scenario parameters and the departure."""
    scenario_values = repr([(s.name, values[s.name]) for s in node_params.SCENARIO_SPECS])
    departure = ((plan.source, plan.liftoff_ns, plan.content) if plan is not None
                 else settings.liftoff_ns)
    return settings.frame_id, scenario_values, departure


def build_model(base: Dict[str, Any], values: Dict[str, Any],
                settings: node_params.NodeSettings, plan: Optional[Plan],
                key: Tuple[Any, ...] = ()) -> Model:
    """Build and check what the computations use; raise ScenarioError with the reason."""
    key = key or model_key(values, settings, plan)
    if plan is not None:
        scenario = node_params.evaluated_scenario(base, values, plan.waypoints,
                                                  plan.phase_plan)
        return Model(scenario, Assessor(scenario), plan.liftoff_ns, plan.source, key)
    scenario = node_params.evaluated_scenario(base, values)
    if settings.liftoff_ns is None:
        return Model(scenario, Assessor(scenario), None, NO_DEPARTURE, key)
    return Model(scenario, Assessor(scenario), settings.liftoff_ns, FROM_PARAMETER, key)
