"""
The planner's two passage functions, sampled in time and refined at their minima (kernels).

Passage 0 is the CA's signed distance to the cylinder the drone can reach (the envelope),
passage 1 ``|X_CA - X_D| - V tau`` (the collision-course equation's left side), both at
the CA's nominal position ``tau`` after the sighting.  The kernels take the CA as ``ca =
(start_times, coefficient_rows, x_d, t_s)`` (see ``trajectory.state_at``) and the drone as
``drone = (speed, climb, descent)``.

:func:`sample_passages` samples both on a coarse grid, then on the fine grid in the cells
where a value may matter; :func:`refine_minima` zooms in on one passage's local minima and
inserts them, so that a dip between two samples is seen at its true depth.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import kernel
from ..vehicles.reach import reach_distance_rate
from ..vehicles.trajectory import state_at

ZOOM_ROUNDS = 4
ZOOM_POINTS = 129
#: Each zoom bracket's points, as fractions of it.
ZOOM_STEPS = np.linspace(0.0, 1.0, ZOOM_POINTS)


@kernel
def passage_value(k, rx, ry, rz, tau, drone):
    """Return passage ``k`` (0: envelope, 1: collision course) at CA offset (rx, ry, rz)."""
    speed, climb, descent = drone
    if k == 0:
        return reach_distance_rate(rx, ry, rz, 0.0, 0.0, 0.0, tau, speed, climb, descent)[0]
    return math.sqrt((rx * rx + ry * ry) + rz * rz) - speed * tau


@kernel
def ca_offset(t, ca):
    """Return the CA's nominal position at ``t`` less X_D (three doubles)."""
    starts, rows, x_d, _ = ca
    px, py, pz, _, _, _ = state_at(t, starts, rows)
    return px - x_d[0], py - x_d[1], pz - x_d[2]


@kernel
def passage_rows(passages, rel, tau, drone):
    """Return the ``passages`` (one row each) at CA offsets ``rel`` (N, 3), ``tau`` (N,)."""
    out = np.empty((passages.size, tau.size))
    for i in range(tau.size):
        for j in range(passages.size):
            out[j, i] = passage_value(passages[j], rel[i, 0], rel[i, 1], rel[i, 2], tau[i],
                                      drone)
    return out


@kernel
def _sample_at(t, ca, drone, rel, values, i):
    """Set row ``i`` of ``rel`` and column ``i`` of both passages' ``values`` at ``t``."""
    rx, ry, rz = ca_offset(t, ca)
    rel[i, 0], rel[i, 1], rel[i, 2] = rx, ry, rz
    tau = t - ca[3]
    for k in range(2):              # (a loop: a literal k would compile a kernel of its own)
        values[k, i] = passage_value(k, rx, ry, rz, tau, drone)


@kernel
def merge_order(old, new):
    """
    Return the order of ``concatenate((old, new))`` that sorts it, stably (old first).

    ``old`` is sorted; ``new`` need not be (sorted stably first).  What a stable argsort
    of the concatenation gives, by one merge; with ``old`` empty, the stable argsort of
    ``new``.
    """
    own = np.empty(new.size, np.int64)     # insertion sort, stable: new is short, near sorted
    for i in range(new.size):
        own[i] = i
    for i in range(1, new.size):
        j, moving = i, own[i]
        while j > 0 and new[own[j - 1]] > new[moving]:
            own[j] = own[j - 1]
            j -= 1
        own[j] = moving
    order = np.empty(old.size + new.size, np.int64)
    i = j = 0
    for p in range(order.size):
        if j >= new.size or (i < old.size and old[i] <= new[own[j]]):
            order[p] = i
            i += 1
        else:
            order[p] = old.size + own[j]
            j += 1
    return order


@kernel
def sample_passages(fine, coarse, margin, max_tolerance, ca, drone):
    """
    Return the times, CA offsets (N, 3) and both passages (2, N) where they are sampled.

    Every ``coarse``-th point of the ``fine`` grid; then the fine points of every cell
    whose passages, less ``margin`` (their Lipschitz bound times half the cell), may come
    down to ``max_tolerance`` (the envelope's: or to its least coarse value).
    """
    m = (fine.size - 1) // coarse + 1
    t = np.empty(m)
    rel, values = np.empty((m, 3)), np.empty((2, m))
    for i in range(m):
        t[i] = fine[coarse * i]
        _sample_at(t[i], ca, drone, rel, values, i)
    least = values[0, 0]
    for i in range(1, m):
        least = min(least, values[0, i])
    wanted = least if least > max_tolerance else max_tolerance
    cells = np.empty(m, np.int64)
    count = 0
    for c in range(m - 1):
        low0 = min(values[0, c], values[0, c + 1]) - margin
        low1 = min(values[1, c], values[1, c + 1]) - margin
        if low0 <= wanted or low1 <= max_tolerance:
            cells[count] = c
            count += 1
    if count == 0:
        return t, rel, values
    n = count * (coarse - 1)
    t_new, rel_new, values_new = np.empty(n), np.empty((n, 3)), np.empty((2, n))
    for c in range(count):
        for j in range(1, coarse):
            i = c * (coarse - 1) + j - 1
            t_new[i] = fine[coarse * cells[c] + j]
            _sample_at(t_new[i], ca, drone, rel_new, values_new, i)
    order = merge_order(t, t_new)
    out_t, out_rel, out_values = np.empty(m + n), np.empty((m + n, 3)), np.empty((2, m + n))
    for p in range(m + n):
        q = order[p]
        if q < m:
            _copy_sample(out_t, out_rel, out_values, p, t, rel, values, q)
        else:
            _copy_sample(out_t, out_rel, out_values, p, t_new, rel_new, values_new, q - m)
    return out_t, out_rel, out_values


@kernel
def _copy_sample(t, rel, values, p, from_t, from_rel, from_values, q):
    """Copy sample ``q`` of the times, CA offsets and passage rows ``from_*`` to ``p``."""
    t[p] = from_t[q]
    for e in range(3):
        rel[p, e] = from_rel[q, e]
    for e in range(values.shape[0]):
        values[e, p] = from_values[e, q]


@kernel
def _zoom(k, grid, i, start, ca, drone):
    """
    Refine the local minimum of passage ``k`` at grid point ``i`` (value ``start``).

    Each round evaluates ZOOM_POINTS across the bracket and keeps the two sub-steps beside
    its best point: the bracket shrinks 64-fold per round, from two grid steps to 1e-7 of
    one in four rounds.  Return the best time and value.
    """
    last = grid.size - 1
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, last)]
    best_t, best_v = grid[i], start
    t, v = np.empty(ZOOM_POINTS), np.empty(ZOOM_POINTS)
    for _ in range(ZOOM_ROUNDS):
        for j in range(ZOOM_POINTS):
            t[j] = a + (b - a) * ZOOM_STEPS[j]
            rx, ry, rz = ca_offset(t[j], ca)
            v[j] = passage_value(k, rx, ry, rz, t[j] - ca[3], drone)
        best = 0
        for j in range(1, ZOOM_POINTS):
            if v[j] < v[best]:
                best = j
        if v[best] <= best_v:
            best_t, best_v = t[best], v[best]
        a, b = t[max(best - 1, 0)], t[min(best + 1, ZOOM_POINTS - 1)]
    return best_t, best_v


@kernel
def refine_minima(k, t, rel, values, ca, drone):
    """
    Return passage ``k``'s samples with its refined local minima inserted, and running minimum.

    ``t``, ``rel`` and ``values`` are the samples (times, CA offsets, passage ``k``); the
    interior points where the values have a discrete local minimum are zoomed in on
    (:func:`_zoom`).  Returns times, values, CA offsets and the values' running minimum.
    """
    n = values.size
    minima = np.empty(n, np.int64)
    count = 0
    for i in range(1, n - 1):
        v, before, after = values[i], values[i - 1], values[i + 1]
        if v <= before and v <= after and (v < before or v < after):
            minima[count] = i
            count += 1
    t_new, v_new, rel_new = np.empty(count), np.empty(count), np.empty((count, 3))
    for j in range(count):
        t_new[j], v_new[j] = _zoom(k, t, minima[j], values[minima[j]], ca, drone)
        rel_new[j, 0], rel_new[j, 1], rel_new[j, 2] = ca_offset(t_new[j], ca)
    order = merge_order(t, t_new)
    out_t, out_v, out_rel = np.empty(n + count), np.empty(n + count), np.empty((n + count, 3))
    running = np.empty(n + count)
    # One passage's rows as views of shape (1, N), what _copy_sample takes.
    out_row, row, new_row = (out_v.reshape((1, n + count)), values.reshape((1, n)),
                             v_new.reshape((1, count)))
    for p in range(n + count):
        q = order[p]
        if q < n:
            _copy_sample(out_t, out_rel, out_row, p, t, rel, row, q)
        else:
            _copy_sample(out_t, out_rel, out_row, p, t_new, rel_new, new_row, q - n)
        low = running[p - 1] if p else out_v[p]
        running[p] = out_v[p] if out_v[p] < low else low
    return out_t, out_v, out_rel, running
