"""
The node's computation: queued fixes (of one track or several) assessed together, no ROS node.

All fixes are assessed against one flight plan, whatever their track. Those that can be
assessed (before the horizon, within the core's work limits) go to the core in one
``Assessor.updates`` call, whose probabilities are evaluated in shared batches: cheaper than
one call per fix, with the same results bit for bit. Should that call raise, each fix is
assessed alone, so that only the one at fault fails.
"""

from typing import Any, Callable, Dict, List, NamedTuple, Optional, Sequence

import numpy as np

from .input_guard import check_horizon
from .input_guard import check_work
from .stamps import seconds_since
from .track_table import ASSESSED
from .track_table import BEYOND_HORIZON
from .track_table import FAILED
from .track_table import Fix
from .track_table import TOO_MUCH_WORK
from ..core import Assessor
from ..core import Sighting


class Outcome(NamedTuple):
    """What assessing one fix gave: the core's Update (or None), its track state, why."""

    result: Any
    state: str
    detail: str


#: Called for each fix that failed with its index in the fixes, its time since liftoff and
#: the exception.
OnError = Callable[[int, float, BaseException], None]


def assess_fixes(assessor: Assessor, liftoff_ns: int, fixes: Sequence[Fix],
                 on_error: OnError) -> List[Outcome]:
    """Assess the fixes against the assessor's flight plan; one Outcome per fix, in order."""
    scenario = assessor.scenario
    outcomes: List[Outcome] = []
    sightings: Dict[int, Sighting] = {}
    for k, fix in enumerate(fixes):
        t = seconds_since(fix.stamp_ns, liftoff_ns)
        refusal = check_horizon(t, scenario.horizon)
        why = check_work(scenario, t) if refusal is None else None
        if refusal is not None:
            outcomes.append(Outcome(None, BEYOND_HORIZON, refusal.detail))
        elif why is not None:
            outcomes.append(Outcome(None, TOO_MUCH_WORK, why))
        else:
            outcomes.append(Outcome(None, ASSESSED, ''))
            sightings[k] = make_sighting(t, fix.position, fix.covariance,
                                         scenario.drone.sighting_covariance)
    for k, outcome in zip(sightings, _updates(assessor, sightings, on_error)):
        outcomes[k] = outcome
    return outcomes


def make_sighting(t: float, position: Sequence[float], covariance: Optional[np.ndarray],
                  default_covariance: np.ndarray) -> Sighting:
    """Build a core ``Sighting``; without a covariance, the given default one."""
    cov = default_covariance if covariance is None else covariance
    return Sighting(t=float(t), position=np.array(position, dtype=float),
                    covariance=np.array(cov, dtype=float).reshape(3, 3))


def _updates(assessor: Assessor, sightings: Dict[int, Sighting], on_error: OnError
             ) -> List[Outcome]:
    """Return the outcome of each sighting: together, or one by one if that raises."""
    try:
        return [Outcome(u, ASSESSED, '') for u in assessor.updates(list(sightings.values()))]
    except Exception:  # noqa: B902 - found again below, sighting by sighting
        pass
    outcomes = []
    for k, sighting in sightings.items():
        try:
            outcomes.append(Outcome(assessor.update(sighting), ASSESSED, ''))
        except Exception as exc:  # noqa: B902 - the node must survive any input
            on_error(k, sighting.t, exc)
            outcomes.append(Outcome(None, FAILED, repr(exc)))
    return outcomes
