"""
What the intruding drone can reach: its performance, the reachable cylinder and distances.

In ``tau`` seconds the drone can reach a vertical cylinder around its sighting: horizontal
speed up to ``speed``, vertical speed within its climb and descent limits.  The CA's signed
distance to it (negative inside) and that distance's rate of change drive the envelope
intercept; the nearest reachable point gives its course.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from ..jit import kernel


@dataclass(frozen=True)
class DronePerformance:
    """What the intruder can do: speed (m/s), climb and descent rates (m/s, positive)."""

    speed: float
    max_climb_rate: float
    max_descent_rate: float


@kernel
def reach_distance_rate(rx, ry, rz, vx, vy, vz, tau, speed, climb, descent):
    """
    Return the signed reach distance at ``rel`` (rx, ry, rz) and its rate of change.

    The CA moving at (vx, vy, vz), ``tau`` after the sighting; ``climb`` and ``descent``
    are the drone's rates.  With the radial excess ``e_r = |rel_xy| - V tau`` and the
    vertical excess ``e_z`` (above the climb or below the descent limit): outside the
    reachable cylinder it is the Euclidean distance ``hypot(max(e_r, 0), max(e_z, 0))`` to
    the nearest reachable point; inside, minus the depth ``max(e_r, e_z)`` (the distance
    to the nearest face).  It is continuous, so the first passage below a level L >= 0
    (L = 0 included) has a sign change to refine.
    """
    tau = max(tau, 0.0)
    hn = math.hypot(rx, ry)
    radial = hn - speed * tau
    radial_rate = (rx * vx + ry * vy) / (hn if hn > 0.0 else 1.0) - speed
    above = rz - climb * tau
    below = -rz - descent * tau
    up = above >= below
    vertical = above if up else below
    vertical_rate = vz - climb if up else -vz - descent
    r_out, v_out = max(radial, 0.0), max(vertical, 0.0)
    outside = math.hypot(r_out, v_out)
    if outside > 0.0:
        return outside, (r_out * radial_rate + v_out * vertical_rate) / outside
    if radial >= vertical:
        return radial, radial_rate
    return vertical, vertical_rate


@kernel
def reach_offset(rx, ry, rz, tau, drone):
    """
    Return the offset from the sighting of the reachable point nearest to (rx, ry, rz).

    ``tau`` after the sighting; ``drone`` is (speed, climb, descent).
    """
    speed, climb, descent = drone
    tau = max(tau, 0.0)
    hn = math.sqrt(rx * rx + ry * ry)
    reach = min(hn, speed * tau)
    hx, hy = ((rx * reach) / hn, (ry * reach) / hn) if hn > 0.0 else (0.0, 0.0)
    return hx, hy, min(max(rz, -descent * tau), climb * tau)
