"""
One-dimensional numerics of the planner, vectorised over many problems at once.

First passages below levels on a sampled function, its local minima refined by zooming in,
and roots in brackets by Illinois regula falsi or, for the envelope's first crossings, by
safeguarded Newton steps in a numba kernel.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..jit import kernel
from ..vehicles.reach import reach_distance_rate
from ..vehicles.trajectory import state_at

ZOOM_ROUNDS = 4
ZOOM_POINTS = 129
MAX_ITERATIONS = 48   # root-finding steps; they stop far earlier, at 1e-12 s or 1e-9 m


def first_passage(running: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """
    Index of the first grid value <= each level (len(running): none).

    ``running`` is the grid values' running minimum (``np.minimum.accumulate``).
    """
    return np.searchsorted(-running, -np.asarray(levels, dtype=float), side='left')


def records(values: np.ndarray, running: np.ndarray | None = None) -> np.ndarray:
    """Mask of the samples on the first passage: at or below every earlier one."""
    if running is None:
        running = np.minimum.accumulate(values)
    return values <= np.concatenate(([np.inf], running[:-1]))


def local_minima(values: np.ndarray) -> np.ndarray:
    """Interior indices where the grid values have a (discrete) local minimum."""
    v = values
    inner = (v[1:-1] <= v[:-2]) & (v[1:-1] <= v[2:]) & ((v[1:-1] < v[:-2]) | (v[1:-1] < v[2:]))
    return inner.nonzero()[0] + 1


def regula_falsi(f: Callable[[np.ndarray], np.ndarray], lo: np.ndarray, hi: np.ndarray,
                 f_lo: np.ndarray | None = None, f_hi: np.ndarray | None = None
                 ) -> np.ndarray:
    """
    Root of ``f`` in each bracket [lo, hi] with f(lo) > 0 >= f(hi); returns the inside end.

    Illinois-type regula falsi, vectorised over the brackets: superlinear where ``f`` is
    smooth, never leaving the bracket where it has a kink; it stops once every bracket is
    narrower than 1e-12 s or ``f`` is within 1e-9 of 0 at its inside end.  ``f_lo`` and
    ``f_hi``, when the caller has them, are ``f`` at the ends (not evaluated again).
    """
    a, b = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    fa = f(a) if f_lo is None else np.asarray(f_lo, dtype=float)
    fb = f(b) if f_hi is None else np.asarray(f_hi, dtype=float)
    # The ends and their values as rows (0: a, outside; 1: b, inside), each moved by one
    # where; ``moved`` holds the rows that moved in the last step that moved any.
    ends, values = np.stack((a, b)), np.stack((fa, fb))
    true_fb = fb
    moved = np.zeros(ends.shape, dtype=bool)
    move = np.empty(ends.shape, dtype=bool)
    for _ in range(MAX_ITERATIONS):
        a, b = ends
        fa, fb = values
        width = b - a
        done = (width <= 1e-12) | (np.abs(true_fb) <= 1e-9)
        if np.count_nonzero(done) == done.size:
            break
        # minimum(maximum()) is what np.clip computes, without its Python-level overhead.
        c = np.minimum(np.maximum(b - fb * width / np.where(done, -1.0, fb - fa), a), b)
        fc = f(c)
        np.greater(fc, 0, out=move[0])
        np.less_equal(fc, 0, out=move[1])
        move &= ~done
        # Illinois: when the same end is kept twice, halve its value.
        values = np.where((move & moved)[::-1], 0.5 * values, values)
        ends, values = np.where(move, c, ends), np.where(move, fc, values)
        true_fb = np.where(move[1], fc, true_fb)
        moved = np.where(move[0] | move[1], move, moved)
    return ends[1]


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
    found = np.zeros(n, np.bool_)
    value_at, slope = np.empty(n), np.empty(n)
    for i in range(n):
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


def zoom_minima(f: Callable[[np.ndarray], np.ndarray], grid: np.ndarray, index: np.ndarray,
                start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Refine local minima at grid points ``index`` (values ``start`` there), all at once.

    Each round evaluates 129 points across every bracket and keeps the two sub-steps beside
    its best point: the brackets shrink 64-fold per round, from two grid steps to 1e-7 of
    one in four rounds.
    """
    last = len(grid) - 1
    a, b = grid[np.maximum(index - 1, 0)], grid[np.minimum(index + 1, last)]
    best_t, best_v = grid[index].astype(float), start.astype(float)
    # Each round's points in one (brackets, ZOOM_POINTS) array: the flat index of row i's
    # first point, and of the points beside the best (take: quicker than fancy indexing).
    first = np.arange(len(index)) * ZOOM_POINTS
    final = first + (ZOOM_POINTS - 1)
    for _ in range(ZOOM_ROUNDS if len(index) else 0):
        t = a[:, None] + (b - a)[:, None] * _ZOOM_STEPS
        v = f(t)
        k = v.argmin(axis=1) + first
        t_k, v_k = t.take(k), v.take(k)
        better = v_k <= best_v
        best_t = np.where(better, t_k, best_t)
        best_v = np.where(better, v_k, best_v)
        # The points beside the best, both in one take: rows a and b of the next bracket.
        a, b = t.take(np.minimum(np.maximum(k + _BESIDE, first), final))
    return best_t, best_v


_ZOOM_STEPS = np.linspace(0.0, 1.0, ZOOM_POINTS)     # each bracket's points, as fractions
_BESIDE = np.array([[-1], [1]])                       # the offsets of the points beside one
