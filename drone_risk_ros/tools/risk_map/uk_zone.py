"""
The UK Flight Restriction Zone of the scenario's runway, drawn beside the map for comparison.

After the Air Navigation Order 2016, art. 5 (as amended by SI 2019/261), as the CAA
describes it: the aerodrome traffic zone, a circle of 2 NM around the midpoint of the
longest runway (2.5 NM where that runway is longer than 1,850 m), and a runway protection
zone from each threshold, 5 km out along the extended centreline and 500 m either side;
all up to 2,000 ft.  The zone's "bumps" 1 km beyond the aerodrome boundary are left out:
the scenario has no aerodrome boundary.
"""

from __future__ import annotations

import numpy as np

NAUTICAL_MILE = 1852.0
LONG_RUNWAY = 1850.0          # m: above it, the 2.5 NM radius
PROTECTION_LENGTH = 5000.0
PROTECTION_HALF_WIDTH = 500.0
UPPER_LIMIT = 2000 * 0.3048   # m


def _frame(runway: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    a, b = (np.asarray(end, dtype=float) for end in runway)
    length = float(np.hypot(*(b - a)))
    along = (b - a) / length
    return a, b, along, length


def radius(runway: tuple) -> float:
    """Return the aerodrome traffic zone's radius for the runway, in m."""
    return (2.5 if _frame(runway)[3] > LONG_RUNWAY else 2.0) * NAUTICAL_MILE


def outlines(runway: tuple) -> list[np.ndarray]:
    """Return the zone's parts as closed outlines, (n, 2) each: a circle, two rectangles."""
    a, b, along, _ = _frame(runway)
    centre = 0.5 * (a + b)
    angle = np.linspace(0.0, 2.0 * np.pi, 257)
    parts = [centre + radius(runway) * np.column_stack((np.cos(angle), np.sin(angle)))]
    side = np.array([-along[1], along[0]]) * PROTECTION_HALF_WIDTH
    for end, out in ((a, -along), (b, along)):
        far = end + PROTECTION_LENGTH * out
        parts.append(np.array([end - side, far - side, far + side, end + side, end - side]))
    return parts


def inside(runway: tuple, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Return where the points (x, y) lie in the zone (its horizontal extent)."""
    a, b, along, length = _frame(runway)
    centre = 0.5 * (a + b)
    out = np.hypot(x - centre[0], y - centre[1]) <= radius(runway)
    u = (x - a[0]) * along[0] + (y - a[1]) * along[1]        # along the centreline from a
    v = np.abs(-(x - a[0]) * along[1] + (y - a[1]) * along[0])
    out |= (v <= PROTECTION_HALF_WIDTH) & (((u <= 0) & (u >= -PROTECTION_LENGTH))
                                           | ((u >= length) & (u <= length + PROTECTION_LENGTH)))
    return out
