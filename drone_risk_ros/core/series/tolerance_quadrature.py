"""
The M -> infinity limit of paper Eq. 19: the mean of P(t; L) over L in [0, r_min].

The plain mean of Eq. 19 over an even grid of tolerances converges to the integral
``(1 / r_min) * integral of P(t; L) dL`` only as 1/M: it weighs its two end courses as
much as the inner ones (the trapezoidal rule plus an O(1/M) term), and where the course
changes regime inside [0, r_min] even the trapezoidal part is first order.  Here the
integral is computed directly: [0, r_min] is split where the course changes regime
(:mod:`.tolerance_pieces`); a piece on which the course does not depend on L costs one
course; every other piece is integrated with the nested pair (G1, G3), then (G3, K7)
(:mod:`.gauss_kronrod`; the finer rule reuses the coarser one's courses), then halved,
until the error bounds of all pieces together (the difference of each pair, the finer
rule's value being kept) stay below ``planning.epsilon`` times the series' peak at every
output time, or the number of courses would pass ``planning.max_trajectories``.  Every
course carries its weight; the series is the weighted sum and the weights sum to 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import itertools
from typing import Generator

import numpy as np

from .encounter import Encounter, straight_probabilities
from .families import course_planner, Family
from .gauss_kronrod import LEVELS
from ..planning.planner import COLLISION_COURSE, CoursePlanner, Courses
from ..planning.tolerance_pieces import mode_changes, tolerance_pieces
from ..scenario.model import Scenario, Sighting


@dataclass(eq=False)
class _Piece:
    """A piece of [0, r_min] under integration, with the courses of its current rule."""

    lo: float
    hi: float
    constant: bool                  # one course: it does not depend on L here
    mode: str                       # the mode of every course of the piece
    level: int = 0                  # index into LEVELS
    # Rule nodes x in [-1, 1] with a planned course, and those with their P(t) evaluated.
    course_x: np.ndarray = field(default_factory=lambda: np.empty(0))
    courses: Courses | None = None
    series_x: np.ndarray = field(default_factory=lambda: np.empty(0))
    series: np.ndarray | None = None

    @property
    def x(self) -> np.ndarray:
        """Return the nodes of its current rule, in [-1, 1], increasing."""
        return np.zeros(1) if self.constant else LEVELS[self.level][0].nodes

    def tolerances(self, x: np.ndarray) -> np.ndarray:
        """Map rule nodes to tolerances."""
        return 0.5 * (self.lo + self.hi) + 0.5 * (self.hi - self.lo) * x

    def _share(self, r_min: float) -> float:
        """Return its length as a fraction of [0, r_min]."""
        return (self.hi - self.lo) / r_min

    def weights(self, r_min: float) -> np.ndarray:
        """Return the weights of its courses in the mean over [0, r_min]."""
        share = self._share(r_min)
        return np.array([share]) if self.constant else 0.5 * share * LEVELS[self.level][0].weights

    def estimate(self, r_min: float) -> tuple[np.ndarray, np.ndarray]:
        """Return its share of the mean (N,) and the error bound of that share (N,)."""
        # einsum, not @: a BLAS product may wake idle threads that spin on the CPU.
        value = np.einsum('i,ij->j', self.weights(r_min), self.series)
        if self.constant:
            return value, np.zeros_like(value)
        fine, coarse = LEVELS[self.level]
        within = np.searchsorted(fine.nodes, coarse.nodes)   # the coarse nodes among them
        rough = np.einsum('i,ij->j', 0.5 * self._share(r_min) * coarse.weights,
                          self.series[within])
        return value, np.abs(value - rough)

    def refined(self) -> list['_Piece']:
        """Return the piece one step finer: the next rule (what is known kept), or halves."""
        if self.level + 1 < len(LEVELS):
            return [_Piece(self.lo, self.hi, False, self.mode, self.level + 1, self.course_x,
                           self.courses, self.series_x, self.series)]
        mid = 0.5 * (self.lo + self.hi)
        return [_Piece(self.lo, mid, False, self.mode), _Piece(mid, self.hi, False, self.mode)]

    def missing(self) -> int:
        """Return how many courses its current rule still has to evaluate."""
        return int(np.count_nonzero(~_among(self.x, self.series_x)))


#: What an integration yields: the velocities (K, 3) of the straight courses whose P(t) it
#: needs next; it is sent their series (K, N) back, and it returns the family at the end.
Steps = Generator[np.ndarray, np.ndarray, Family]


#: The most integrations under way at once in :func:`run_together`.  Each holds its
#: planner's passage grids (some 300 KB) besides its series, so that however many sightings
#: come, their state is held for at most this many at a time; the batches stay large.
TOGETHER = 64


def run_together(steps: list[Steps], encounters: list[Encounter]) -> list[Family]:
    """
    Drive several integrations in step, each round's requests evaluated in one batch.

    ``encounters[i]`` is where the series of ``steps[i]`` are evaluated.  One batch per
    round instead of one call per sighting saves P's fixed cost per call.  At most
    TOGETHER are under way: the next one starts as one ends.  The results do not depend
    on which run together (nor does P on its batch).
    """
    families: list[Family | None] = [None] * len(steps)
    waiting = iter(range(len(steps)))
    asked: dict[int, np.ndarray] = {}
    while True:
        for i in itertools.islice(waiting, TOGETHER - len(asked)):
            asked[i] = next(steps[i])                      # each asks at least once
        if not asked:
            return families
        series = straight_probabilities([(encounters[i], v) for i, v in asked.items()])
        for i, p in zip(list(asked), series):
            try:
                asked[i] = steps[i].send(p)
            except StopIteration as done:
                families[i] = done.value
                del asked[i]


def quadrature_steps(scenario: Scenario, sighting: Sighting) -> Steps:
    """
    Integrate P(t; L) over the tolerance, asking for the series it needs as it goes.

    The probabilities are left to the caller, so that it can evaluate several sightings'
    requests in one batch (see :data:`Steps`).
    """
    planner = course_planner(scenario, sighting)
    r_min = scenario.min_collision_radius
    cap = scenario.planning.max_trajectories
    if r_min == 0 or cap == 1:
        courses = planner.plan_courses(np.zeros(1))
        series = yield courses.velocities
        return Family(courses, np.ones(1), series[0], True, courses.subset(np.array([0, 0])))
    # The pieces come with the courses of the first rule planned.
    split = tolerance_pieces(planner, r_min, LEVELS[0][0].nodes)
    pieces = [_Piece(p.lo, p.hi, p.constant, p.mode, course_x=p.x,
                     courses=p.courses) for p in split.pieces]
    todo, used = pieces, 0
    while True:
        new = _plan_missing(todo, planner)
        series = yield np.concatenate([p.courses.velocities[n] for p, n in zip(todo, new)])
        used += _take_series(todo, new, series)
        values, errors = zip(*(p.estimate(r_min) for p in pieces))
        total, error = np.sum(values, axis=0), np.sum(errors, axis=0)
        allowed = scenario.planning.epsilon * float(np.max(total, initial=0.0))
        if np.max(error, initial=0.0) <= allowed:
            converged = True
            break
        chosen = _worst(pieces, errors, allowed)
        todo = [q for p in chosen for q in p.refined()]
        if used + sum(p.missing() for p in todo) > cap:
            converged = False
            break
        pieces = [p for p in pieces if all(p is not c for c in chosen)] + todo
    return _family(pieces, r_min, total, converged, split.ends, mode_changes(split.pieces))


def _plan_missing(pieces: list[_Piece], planner: CoursePlanner) -> list[np.ndarray]:
    """Plan what the pieces' rules lack; return, per piece, the mask of its unevaluated nodes."""
    for cc in (True, False):
        _plan([p for p in pieces if (p.mode == COLLISION_COURSE) == cc], planner, cc)
    return [~_among(p.x, p.series_x) for p in pieces]


def _among(x: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Return whether each node of ``x`` is among ``known`` (np.isin of a few nodes, quicker)."""
    return (x[:, None] == known[None, :]).any(axis=1)


def _take_series(pieces: list[_Piece], new: list[np.ndarray], series: np.ndarray) -> int:
    """Give each piece its new nodes' series (in the order asked for); return their count."""
    start = 0
    for p, n in zip(pieces, new):
        out = np.empty((len(p.x), series.shape[1]))
        out[n] = series[start:start + np.count_nonzero(n)]
        start += np.count_nonzero(n)
        if not n.all():
            out[~n] = p.series
        p.series_x, p.series = p.x, out
    return len(series)


def _plan(pieces: list[_Piece], planner: CoursePlanner, collision_course: bool) -> None:
    """
    Plan in one call the courses the pieces' rules lack; keep each piece's in node order.

    The rules are nested, so only nodes not planned before are planned.  Only
    collision-course pieces need the collision-course solver.
    """
    new = [p.x[~_among(p.x, p.course_x)] for p in pieces]
    if not sum(map(len, new)):
        return
    planned = planner.plan_courses(
        np.concatenate([p.tolerances(x) for p, x in zip(pieces, new)]), collision_course)
    start = 0
    for p, x in zip(pieces, new):
        if not len(x):
            continue
        part = planned.rows(start, start + len(x))
        start += len(x)
        xs = np.concatenate((x, p.course_x))
        joined = part if p.courses is None else Courses.concatenate([part, p.courses])
        order = np.argsort(xs)
        p.course_x, p.courses = xs[order], joined.subset(order)


def _worst(pieces: list[_Piece], errors: tuple[np.ndarray, ...], allowed: float
           ) -> list[_Piece]:
    """Choose the pieces to refine: the largest error bounds until the rest fits."""
    worst = np.array([float(np.max(e, initial=0.0)) for e in errors])
    chosen, left = [], float(np.sum(worst))
    for i in np.argsort(worst)[::-1]:
        if left <= allowed or worst[i] == 0.0:
            break
        chosen.append(pieces[i])
        left -= worst[i]
    return chosen


def _family(pieces: list[_Piece], r_min: float, total: np.ndarray, converged: bool,
            ends: Courses, changes: tuple) -> Family:
    """Gather the pieces' courses and weights, in order of tolerance."""
    pieces = sorted(pieces, key=lambda p: p.lo)
    weights = np.concatenate([p.weights(r_min) for p in pieces])
    courses = Courses.concatenate([p.courses for p in pieces])
    return Family(courses, weights, total, converged, ends, changes)
