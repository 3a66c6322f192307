"""
One-dimensional numerics of the planner: first passages, first crossings, least values.

First passages below levels on a sampled function (by its running minimum), the envelope's
first crossings in their brackets by safeguarded Newton steps (a numba kernel), and the
least value of a function near a grid point by zooming in (for a given drone path).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .passage_grid import ZOOM_ROUNDS
from ..jit import kernel
from ..vehicles.reach import reach_distance_rate
from ..vehicles.trajectory import state_at

MAX_ITERATIONS = 48   # root-finding steps; they stop far earlier, at 1e-12 s or 1e-9 m


def first_passage(running: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """
    Index of the first grid value <= each level (len(running): none).

    ``running`` is the grid values' running minimum (``np.minimum.accumulate``).
    """
    return np.searchsorted(-running, -np.asarray(levels, dtype=float), side='left')


@kernel
def first_crossings(tol, lo, hi, f_lo, f_hi, starts, rows, x_d, t_s, speed, climb, descent):
    """
    Root of reach distance = tol in each bracket [lo, hi] (outside at lo, inside at hi).

    The CA on the trajectory of ``starts`` and ``rows`` (``state_at``) seen from ``x_d``,
    the drone sighted at ``t_s`` with its speed, climb and descent rates.  Newton steps
    (quadratic where the distance is smooth) from a secant start; a step that would leave
    the bracket, which shrinks with every evaluation, is replaced by its midpoint, so a
    kink cannot stall it.  It stops once every bracket has the distance within 1e-9 of tol
    (that point is returned) or is narrower than 1e-12 s (its inside end is returned);
    until then all take their steps, in lockstep.
    """
    n = tol.size
    a, b, x = lo.copy(), hi.copy(), np.empty(n)
    found = np.empty(n, np.bool_)                 # (np.zeros: three more kernels to compile)
    value_at, slope = np.empty(n), np.empty(n)
    for i in range(n):
        found[i] = False
        dv = f_hi[i] - f_lo[i]
        x[i] = min(max(b[i] - f_hi[i] * (b[i] - a[i]) / (dv if dv < 0.0 else -1.0), a[i]),
                   b[i])
    for _ in range(MAX_ITERATIONS):
        stopped = 0
        for i in range(n):
            px, py, pz, vx, vy, vz = state_at(x[i], starts, rows)
            value, slope[i] = reach_distance_rate(px - x_d[0], py - x_d[1], pz - x_d[2],
                                                  vx, vy, vz, x[i] - t_s, speed, climb,
                                                  descent)
            fx = value - tol[i]
            if fx > 0.0:
                a[i] = x[i]
            else:
                b[i] = x[i]
            found[i] = abs(fx) <= 1e-9
            stopped += found[i] or b[i] - a[i] <= 1e-12
            value_at[i] = fx
        if stopped == n:
            break
        for i in range(n):
            if found[i]:
                continue
            # A zero slope gives no step (an infinite one, outside the bracket): bisect there.
            step = x[i] - (value_at[i] / slope[i] if slope[i] != 0.0 else math.inf)
            x[i] = step if a[i] < step < b[i] else 0.5 * (a[i] + b[i])
    for i in range(n):
        if not found[i]:
            x[i] = b[i]
    return x


def least_on_grid(f: Callable[[np.ndarray], np.ndarray], grid: np.ndarray,
                  values: np.ndarray, i: int | None = None) -> tuple[float, float]:
    """
    Return ``(t, f(t))`` at the least value of ``f`` near grid point ``i`` (default: least).

    Each round evaluates 65 points across the bracket around the best point so far and
    keeps the two sub-steps beside the new best: the bracket shrinks 32-fold per round, from
    two grid steps to 1e-7 of one in five vectorised calls of ``f``.
    """
    if i is None:
        i = int(np.argmin(values))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best_t, best_v = float(grid[i]), float(values[i])
    for _ in range(ZOOM_ROUNDS):
        t = np.linspace(a, b, 65)
        v = f(t)
        k = int(np.argmin(v))
        if v[k] <= best_v:
            best_t, best_v = float(t[k]), float(v[k])
        a, b = t[max(k - 1, 0)], t[min(k + 1, len(t) - 1)]
    return best_t, best_v
