"""
Sightings whose whole series is exactly 0, proved from the drone's reach without planning.

Every planned course flies straight from the sighting at a horizontal speed of at most V
(``drone.speed``) and a vertical speed within the climb and descent limits (collision
course, envelope and closest approach alike), so after ``tau`` seconds its mean lies within
``V tau`` horizontally of the sighting and in ``[z - descent tau, z + climb tau]``.  The
relative covariance is the CA's, the sighting's and the drone's noise along the course;
the largest horizontal sigma is at most the square root of its horizontal trace, which for
either diffusion model grows with the distance flown, at most ``hypot(V, max rate) tau``.

The probability evaluates to exactly 0 at an output time when either
- the disc's pruning applies (:mod:`..probability.disc`): the mean more than 9 sigmas
  outside the zone's radius, i.e. ``|X_CA - X_D|_h - V tau - r > 9 sqrt(trace_h)``; or
- the vertical factor is below ``NEGLIGIBLE`` (:mod:`..probability.cylinder`): the mean
  more than 8.49 sigmas outside the zone's half height (``Phi(-8.49) = NEGLIGIBLE / 10``).
The test here is that, with a margin for rounding, at every airborne output time of the
update; then the series, any weighted mean of its courses' series, is 0 to the last bit.
A known drone trajectory is never proved so (it is not a straight course).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.special import ndtri

from .encounter import AircraftGrid
from ..probability.cylinder import NEGLIGIBLE
from ..probability.disc import _PRUNE
from ..scenario.model import Scenario, Sighting
from ..scenario.time_grid import sample_range

HORIZONTAL_SIGMAS = _PRUNE   # the disc's pruning: 9 sigmas
# Phi(-8.49) = 1e-17, a tenth of the vertical factor below which the core sets P to 0.
VERTICAL_SIGMAS = float(-ndtri(0.1 * NEGLIGIBLE))
_RELATIVE_MARGIN = 1e-9      # rounding of the core's sums and square roots, with room
_ABSOLUTE_MARGIN = 1e-6      # m


def out_of_reach(scenario: Scenario, aircraft: AircraftGrid,
                 sightings: Sequence[Sighting]) -> np.ndarray:
    """Return, per sighting, whether its series is provably 0 at every output time."""
    out = np.zeros(len(sightings), dtype=bool)
    if scenario.drone.trajectory is not None or not sightings:
        return out
    times = np.array([s.t for s in sightings])
    for t in np.unique(times):
        group = np.flatnonzero(times == t)
        out[group] = _group(scenario, aircraft, float(t), [sightings[i] for i in group])
    return out


def _group(scenario: Scenario, aircraft: AircraftGrid, t_s: float,
           sightings: list[Sighting]) -> np.ndarray:
    """Return :func:`out_of_reach` of sightings at one time."""
    first, last = sample_range(t_s, scenario.time_step, scenario.horizon)
    rows = slice(max(first, 0), last + 1)
    ca, ca_cov = aircraft.mean_planes[:, rows], aircraft.cov_planes[:, rows]
    if ca.shape[1] == 0:
        return np.ones(len(sightings), dtype=bool)   # never airborne: P = 0 throughout
    drone = scenario.drone
    tau = np.maximum(aircraft.times[rows] - t_s, 0.0)
    flown = np.hypot(drone.speed, max(drone.max_climb_rate, drone.max_descent_rate)) * tau
    noise = drone.uncertainty.body_variance_planes(tau, flown)       # (3, K), grows with s
    positions = np.array([s.position for s in sightings])            # (n, 3)
    sighting_var = np.array([[s.covariance[0, 0] + s.covariance[1, 1], s.covariance[2, 2]]
                             for s in sightings])                    # (n, 2)
    var_h = (ca_cov[0] + ca_cov[3] + noise[0] + noise[1])[None, :] + sighting_var[:, :1]
    var_z = (ca_cov[4] + noise[2])[None, :] + sighting_var[:, 1:]
    zone = scenario.collision_zone
    horizontal = np.hypot(ca[0][None, :] - positions[:, :1], ca[1][None, :] - positions[:, 1:2])
    horizontal -= drone.speed * tau + zone.radius
    # The distance from the CA's height to the heights the drone can be at.
    low = positions[:, 2:3] - drone.max_descent_rate * tau
    high = positions[:, 2:3] + drone.max_climb_rate * tau
    vertical = np.maximum(low - ca[2][None, :], ca[2][None, :] - high) - 0.5 * zone.height
    zero = _beyond(horizontal, HORIZONTAL_SIGMAS * np.sqrt(var_h), ca[:2])
    zero |= _beyond(vertical, VERTICAL_SIGMAS * np.sqrt(var_z), ca[2:])
    return np.all(zero, axis=1)


def _beyond(excess: np.ndarray, sigmas: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Return where ``excess`` exceeds ``sigmas`` by more than the rounding margin."""
    size = np.max(np.abs(scale), axis=0)[None, :] + np.abs(excess)
    return excess > sigmas * (1.0 + _RELATIVE_MARGIN) + _ABSOLUTE_MARGIN * (1.0 + size)
