"""
Where the planned course changes regime as the collision tolerance L varies.

For every L the planner intercepts at the first time a function of time alone falls to L
or below: the collision course at the first passage of ``|X_CA(t) - X_D| - V (t - t_s)``,
the envelope intercept at the first passage of the CA's signed distance to the drone's
reachable cylinder (see :mod:`.planner`).  So the course for L is a function of its
intercept time, and L changes the regime of the course (mode, CA segment of the
intercept, binding limit) exactly at the *levels* these functions have at the times where
the regime changes along their first passage:

- the level at t0 (above it the CA is within reach at t0 already: one constant course),
- the running minimum's records that are local minima followed by a later, lower record
  (the first passage jumps there to a later descent),
- the least value (below it there is no intercept of that kind),
- the values at the times, on the first passage, where the CA segment changes, where the
  collision course's climb or descent rate reaches the drone's limit, or where the
  envelope's binding limit changes (horizontal reach, top or bottom of the cylinder).

Between consecutive levels the course depends smoothly on L, or not at all.  Switch times
are found on the planner's passage grid and refined by regula falsi to 1e-12 s, so the
levels are exact to the precision of the functions themselves (the planner's grid caveat
for dips shorter than a grid step applies here too).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .passage_grid import merge_order
from .planner import (
    CLOSEST_APPROACH, COLLISION_COURSE, CoursePlanner, Courses, DronePerformance,
)
from .switches import grid_levels, may_meet_limits, SWITCH_ROWS, switch_rows
from ..jit import kernel


@dataclass(frozen=True, eq=False)
class Piece:
    """An interval of tolerances [lo, hi] on which the course's regime does not change."""

    lo: float
    hi: float
    constant: bool     # the course does not depend on L here (closest approach, t0)
    x: np.ndarray      # nodes in [-1, 1] (the middle, 0, among them) ...
    courses: Courses   # ... and the courses planned there

    @property
    def middle(self) -> Courses:
        """Return the course at the middle of the piece."""
        return self.courses.subset((self.x == 0.0).nonzero()[0])

    @property
    def mode(self) -> str:
        """Return the mode of the course at the middle of the piece (that of all of them)."""
        return self.courses.modes[int((self.x == 0.0).nonzero()[0][0])]


class Split(NamedTuple):
    """The pieces of [0, r_min], and the courses at its ends (L = 0 and r_min)."""

    pieces: list[Piece]
    ends: Courses


def tolerance_pieces(planner: CoursePlanner, r_min: float,
                     nodes: np.ndarray = np.zeros(1)) -> Split:
    """
    Split [0, r_min] at every level where the course changes regime.

    Each piece gets its courses planned at ``nodes`` (in [-1, 1], 0 among them; a piece
    whose course does not depend on L keeps only the middle one), all in one call.
    """
    use_cc = collision_courses_matter(planner, r_min)
    levels = _levels(planner, r_min, use_cc)
    half = 0.5 * np.diff(levels)[:, None]
    wanted = (0.5 * (levels[:-1] + levels[1:]))[:, None] + half * nodes
    planned = planner.plan_courses(np.concatenate((wanted.ravel(), [0.0, r_min])), use_cc)
    n, middle = len(nodes), int((nodes == 0.0).nonzero()[0][0])
    pieces: list[Piece] = []
    for i in range(len(levels) - 1):
        courses = planned.rows(i * n, (i + 1) * n)
        constant = (courses.modes[middle] == CLOSEST_APPROACH
                    or bool(courses.target_times[middle] == planner.t0))
        last = pieces[-1] if pieces else None
        if (constant and last is not None and last.constant
                and np.array_equal(last.courses.velocities[0], courses.velocities[middle])):
            # The same course on both sides (closest approach below and at a jump level).
            pieces[-1] = Piece(last.lo, float(levels[i + 1]), True, last.x, last.courses)
            continue
        if constant:
            courses = courses.rows(middle, middle + 1)
        pieces.append(Piece(float(levels[i]), float(levels[i + 1]), constant,
                            np.zeros(1) if constant else np.asarray(nodes, dtype=float),
                            courses))
    total = len(planned.tolerances)
    return Split(pieces, planned.rows(total - 2, total))


#: Where the mode changes along the tolerance: (L in m, mode below it, mode from it on).
ModeChange = tuple[float, str, str]


def mode_changes(pieces: list[Piece]) -> tuple[ModeChange, ...]:
    """Return the levels between pieces whose modes differ (exact: they are the split's)."""
    modes = [p.mode for p in pieces]
    return tuple((pieces[k + 1].lo, modes[k], modes[k + 1]) for k in range(len(pieces) - 1)
                 if modes[k] != modes[k + 1])


def _levels(planner: CoursePlanner, r_min: float, use_cc: bool) -> np.ndarray:
    """
    Return the levels that split [0, r_min], from 0 to r_min.

    A level of one passage does not matter where the other passage plans on both sides:
    the envelope's where both sides are collision courses, and the reverse; with both
    passages, the modes of the pieces' middles decide which levels stay.
    """
    if not use_cc and float(planner.reach_grid().running[-1]) > r_min:
        return np.array([0.0, r_min])       # no intercept at all: closest approach for all L
    levels, source = _candidate_levels(planner, r_min, use_cc)
    if not use_cc:
        return levels
    courses = planner.plan_courses(0.5 * (levels[:-1] + levels[1:]), use_cc)
    cc = np.array([m == COLLISION_COURSE for m in courses.modes])
    both_cc, any_cc = cc[:-1] & cc[1:], cc[:-1] | cc[1:]
    inner = ((source[1:-1] & _REACH).astype(bool) & ~both_cc
             | (source[1:-1] & _SPHERE).astype(bool) & any_cc
             | (source[1:-1] & _END).astype(bool))
    return levels[np.concatenate(([True], inner, [True]))]


# Where a level comes from (bits): the envelope's passage, the collision course's, the ends.
_REACH, _SPHERE, _END = 1, 2, 4


def collision_courses_matter(planner: CoursePlanner, r_min: float) -> bool:
    """
    Whether some tolerance in [0, r_min] may get a straight collision course.

    No, when the collision-course passage stays above r_min (with the planner's margin for
    what lies between grid points), or when its climb or descent exceeds the drone's limits
    at every time it could intercept (its records at or below r_min; within the grid's
    resolution, as the levels themselves).  Then the collision-course solver is skipped.
    """
    t, rel, values = planner.passage_samples()
    g = values[1]
    margin = planner.collision_margin()
    if g.min() - margin > r_min:
        return False
    if g[0] <= r_min + margin:      # within reach at t0: slower than V, checked per course
        return True
    return may_meet_limits(g, t, rel, r_min + margin, planner.ca, planner.performance)


def _candidate_levels(planner: CoursePlanner, r_min: float, use_cc: bool
                      ) -> tuple[np.ndarray, np.ndarray]:
    """All levels in [0, r_min], increasing, with the bits of where each comes from."""
    return merge_levels(*passage_levels(planner, use_cc), float(r_min))


@kernel
def merge_levels(found, passage, r_min):
    """
    Return the levels ``found`` (of passage 0 or 1) in [0, r_min] with its ends, sorted.

    With the bits of where each comes from.  Levels that agree to rounding are one, with
    the sources of all; the last is r_min.
    """
    levels = np.empty(found.size + 2)
    source = np.empty(found.size + 2, np.int64)
    levels[0], levels[1], source[0], source[1] = 0.0, r_min, _END, _END
    count = 2
    for i in range(found.size):
        if 0.0 <= found[i] <= r_min:
            levels[count] = found[i]
            source[count] = _REACH if passage[i] == 0 else _SPHERE
            count += 1
    # A stable argsort (merged with nothing): numba's own mergesort compiled for ~1.5 s.
    order = merge_order(levels[:0], levels[:count])
    tie = 1e-12 * max(r_min, 1.0)
    out, bits = np.empty(count), np.empty(count, np.int64)
    merged = -1
    for j in range(count):
        level = levels[order[j]]
        if merged < 0 or level - levels[order[j - 1]] > tie:
            merged += 1
            out[merged], bits[merged] = level, 0
        bits[merged] |= source[order[j]]
    out[merged] = r_min
    bits[merged] |= _END
    return out[:merged + 1].copy(), bits[:merged + 1].copy()


# --- regime labels as functions of the intercept time ---------------------------------

def switch_values(drone: DronePerformance, rel: np.ndarray, tau: np.ndarray,
                  rows: tuple[int, ...] = (0, 1, 2, 3, 4)) -> np.ndarray:
    """
    Return the switching functions ``rows`` at CA offsets ``rel``, ``tau`` after the sighting.

    > 0 means (rows 0-4): beyond the horizontal reach, above the reachable top, below its
    bottom (envelope); the collision course climbs, descends faster than the drone can
    (:func:`.switches.switch_value`).  Shape ``(len(rows),) + tau.shape``.
    """
    rel = np.asarray(rel, dtype=float)
    tau = np.broadcast_to(np.asarray(tau, dtype=float), rel.shape[:-1])
    out = switch_rows(np.asarray(rows, dtype=np.int64), np.ascontiguousarray(rel).reshape(-1, 3),
                      np.ascontiguousarray(tau).reshape(-1),
                      (float(drone.speed), float(drone.max_climb_rate),
                       float(drone.max_descent_rate)))
    return out.reshape((len(rows),) + tau.shape)


def regime(planner: CoursePlanner, courses: Courses) -> list[tuple]:
    """Return each course's regime: mode, CA segment and limit state at its target time."""
    t = courses.target_times
    above = switch_values(planner.drone, planner.plan.position(t, planner.x_d),
                          t - planner.t_s) > 0
    seg = planner.plan.trajectory.segment_index(t)
    return [(mode, int(seg[i]), bool(t[i] == planner.t0))
            + tuple(bool(x) for x in above[list(SWITCH_ROWS[mode == COLLISION_COURSE]), i])
            for i, mode in enumerate(courses.modes)]


# --- levels ---------------------------------------------------------------------------------

def passage_levels(planner: CoursePlanner, collision_course: bool = True
                   ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the levels where either passage changes regime, and whose passage each is.

    Passage 0 is the envelope's, 1 the collision course's (left out when
    ``collision_course`` is False); see :func:`.switches.grid_levels`.
    """
    levels, passages = [], []
    for k, grid in enumerate(planner.passage_grids(collision_course)):
        found = grid_levels(k, grid.t, grid.values, grid.rel, grid.running, planner.ca,
                            planner.performance)
        levels.append(found)
        passages.append(np.full(len(found), k))
    return np.concatenate(levels), np.concatenate(passages)
