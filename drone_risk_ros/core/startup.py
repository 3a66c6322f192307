"""
Start-up: compile the kernels an assessment can need, or load them from numba's cache.

Kernels compile on their first call (:mod:`.jit`), so a run compiles only what it needs.
A process that must answer its first input as fast as its hundredth (the node) calls
:func:`warm_up` before it takes input: one assessment of a sighting near the scenario's
flight plan (planning, P_H by Gauss-Hermite, P_V) and, through the same kernels as an
assessment, one case whose P_H needs the Gauss-Legendre panels, the one path that
assessment may not take.
"""

from __future__ import annotations

import time

import numpy as np

from .probability.cylinder import collision_probability_of_planes
from .scenario.model import Scenario, Sighting
from .series.assessment import Assessor

#: A case that takes the panels: a round Gaussian of sigma r/2 centred on the disc's edge
#: (planes: mean x, y, z; covariance xx, xy, yx, yy, zz; radius, height).
_PANEL_CASE = (np.array([[1.0], [0.0], [0.0]]), np.array([[0.25], [0.0], [0.0], [0.25], [1.0]]),
               1.0, 1.0)


def warm_up(scenario: Scenario) -> float:
    """Run the kernels once on ``scenario``'s flight plan; return the seconds it took."""
    start = time.perf_counter()
    zone = scenario.collision_zone
    at_liftoff = scenario.aircraft.flight_plan.position(0.0)
    position = at_liftoff + np.array([4.0 * zone.radius, 0.0, 0.5 * zone.height])
    Assessor(scenario).update(Sighting(0.0, position, scenario.drone.sighting_covariance))
    collision_probability_of_planes(*_PANEL_CASE)
    return time.perf_counter() - start
