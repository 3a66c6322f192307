"""
The output time grid: multiples of the time step since liftoff.

Every series (the command line's and the node's) is sampled at ``k * time_step`` seconds
since liftoff, from the first multiple at or after its start (a sighting) to the horizon.
Series of different sightings and drones therefore line up exactly, and what depends only
on the flight plan can be computed once per plan on this grid.
"""

from __future__ import annotations

import math

import numpy as np

# A multiple within this fraction of a step of the start or the horizon counts as on it.
SNAP = 1e-9


def sample_range(start: float, time_step: float, horizon: float) -> tuple[int, int]:
    """Return ``(first, last)``: indices k of the first and last sample (none: last < first)."""
    first = math.ceil(start / time_step - SNAP)
    last = math.floor(horizon / time_step + SNAP)
    return first, last


def sample_times(first: int, last: int, time_step: float) -> np.ndarray:
    """Return the sample times ``k * time_step`` for k = first .. last (none if last < first)."""
    return time_step * np.arange(first, max(last + 1, first), dtype=float)


def output_times(start: float, time_step: float, horizon: float) -> np.ndarray:
    """Return the sample times ``k * time_step`` from ``start`` to the horizon."""
    return sample_times(*sample_range(start, time_step, horizon), time_step)
