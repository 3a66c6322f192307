"""
Where a course's regime switches along a passage: the switching functions and the levels.

Kernels of :mod:`.tolerance_pieces`, with the CA and the drone as :mod:`.passage_grid`
takes them.  The switching functions (rows 0-4, > 0 meaning): beyond the horizontal reach,
above the reachable top, below its bottom (the envelope's, passage 0); the collision
course climbs, descends faster than the drone can (passage 1).  :func:`grid_levels` reads
a passage's levels off its grid, refining each switch between two grid points by Illinois
regula falsi to 1e-12 s (or the switching function to 1e-9).
"""

from __future__ import annotations

import math

import numpy as np

from .passage_grid import ca_offset, passage_value
from .root_finding import MAX_ITERATIONS
from ..jit import kernel

#: Rows of the switching functions that belong to each passage (0: envelope, 1: collision).
SWITCH_ROWS = ((0, 1, 2), (3, 4))


@kernel
def switch_value(row, rx, ry, rz, tau, drone):
    """Return switching function ``row`` at CA offset (rx, ry, rz), ``tau`` after sighting."""
    speed, climb, descent = drone
    if row == 0:
        return math.hypot(rx, ry) - speed * tau
    if row == 1:
        return rz - climb * tau
    if row == 2:
        return -rz - descent * tau
    norm = math.sqrt((rx * rx + ry * ry) + rz * rz)
    rate = speed * rz / (norm if norm > 0.0 else 1.0)
    return rate - climb if row == 3 else -rate - descent


@kernel
def switch_rows(rows, rel, tau, drone):
    """Return the switching functions ``rows`` (one row each) at ``rel`` (N, 3), ``tau``."""
    out = np.empty((rows.size, tau.size))
    for i in range(tau.size):
        for j in range(rows.size):
            out[j, i] = switch_value(rows[j], rel[i, 0], rel[i, 1], rel[i, 2], tau[i], drone)
    return out


@kernel
def _switch_root(row, sign, lo, hi, f_lo, f_hi, ca, drone):
    """
    Return where ``sign`` times switching function ``row`` falls to 0 in [lo, hi].

    It is > 0 at ``lo`` (``f_lo``) and <= 0 at ``hi`` (``f_hi``); Illinois regula falsi,
    never leaving the bracket; the inside end once it is narrower than 1e-12 s or the
    function is within 1e-9 of 0 there.
    """
    a, b, fa, fb = lo, hi, f_lo, f_hi
    true_fb = fb
    moved_a = moved_b = False
    for _ in range(MAX_ITERATIONS):
        width = b - a
        if width <= 1e-12 or abs(true_fb) <= 1e-9:
            break
        d = fb - fa
        c = min(max(b - fb * width / d, a), b) if d != 0.0 else math.nan
        rx, ry, rz = ca_offset(c, ca)
        fc = sign * switch_value(row, rx, ry, rz, c - ca[3], drone)
        move_a, move_b = fc > 0.0, fc <= 0.0
        # Illinois: when the same end is kept twice, halve the other end's value.
        if move_b and moved_b:
            fa = 0.5 * fa
        if move_a and moved_a:
            fb = 0.5 * fb
        if move_a:
            a, fa = c, fc
        if move_b:
            b, fb, true_fb = c, fc, fc
        if move_a or move_b:
            moved_a, moved_b = move_a, move_b
    return b


@kernel
def _state_changes(k, t, rel, pair, ca, drone, out, found):
    """
    Add passage ``k``'s level at each switch of a limit state between grid pairs to ``out``.

    ``pair`` holds the first indices of the pairs of consecutive grid points on the first
    passage; ``found`` levels are in ``out`` already.  Return their new number.
    """
    first, rows = (0, 3) if k == 0 else (3, 2)
    for row in range(first, first + rows):
        for p in range(pair.size):
            i = pair[p]
            f_lo = switch_value(row, rel[i, 0], rel[i, 1], rel[i, 2], t[i] - ca[3], drone)
            f_hi = switch_value(row, rel[i + 1, 0], rel[i + 1, 1], rel[i + 1, 2],
                                t[i + 1] - ca[3], drone)
            if (f_lo > 0.0) == (f_hi > 0.0):
                continue
            sign = 1.0 if f_lo > 0.0 else -1.0
            root = _switch_root(row, sign, t[i], t[i + 1], sign * f_lo, sign * f_hi, ca, drone)
            rx, ry, rz = ca_offset(root, ca)
            out[found] = passage_value(k, rx, ry, rz, root - ca[3], drone)
            found += 1
    return found


@kernel
def grid_levels(k, t, values, rel, running, ca, drone):
    """
    Return the levels read off passage ``k``'s grid (see :mod:`.tolerance_pieces`).

    Its value at t0; at the last record (the least value); at each record followed by a
    rise then a lower record (a jump); and, between consecutive grid points on the first
    passage, at the CA's segment changes and at each switch of a limit state.
    """
    n = t.size
    starts = ca[0]
    out = np.empty(2 + 6 * n)
    record = np.empty(n, np.bool_)
    for i in range(n):
        record[i] = values[i] <= (running[i - 1] if i else math.inf)
    out[0] = values[0]
    found, last = 1, -1
    for i in range(n):
        if record[i]:
            if last >= 0 and i - last > 1:
                out[found] = values[last]
                found += 1
            last = i
    if last >= 0:
        out[found] = values[last]
        found += 1
    pair, count = np.empty(n, np.int64), 0
    segment = np.empty(n, np.int64)            # np.searchsorted(starts, t, side='right')
    s = 0
    for i in range(n):                          # (t increases)
        while s < starts.size and starts[s] <= t[i]:
            s += 1
        segment[i] = s
    for i in range(n - 1):
        if record[i] and record[i + 1]:
            pair[count] = i
            count += 1
            if segment[i + 1] != segment[i]:
                b = starts[segment[i + 1] - 1]
                rx, ry, rz = ca_offset(b, ca)
                out[found] = passage_value(k, rx, ry, rz, b - ca[3], drone)
                found += 1
    # (pair[:count], not count: a count that may be a literal 0 compiled a second kernel)
    found = _state_changes(k, t, rel, pair[:count], ca, drone, out, found)
    return out[:found].copy()


@kernel
def may_meet_limits(g, t, rel, level, ca, drone):
    """
    Whether a collision course within the drone's climb and descent limits may exist.

    At some record of the collision-course passage ``g`` at or below ``level``, neither
    its climb nor its descent exceeds the drone's (switching rows 3 and 4 not > 0).
    """
    low = math.inf
    for i in range(g.size):
        if g[i] <= low:
            if g[i] <= level:
                tau = t[i] - ca[3]
                within = True
                for row in range(3, 5):     # (a loop: a literal row compiles a kernel anew)
                    within = within and not switch_value(row, rel[i, 0], rel[i, 1], rel[i, 2],
                                                         tau, drone) > 0.0
                if within:
                    return True
        low = g[i] if g[i] < low else low
    return False
