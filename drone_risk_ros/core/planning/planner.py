"""
Collision-course planning of the intruding drone (paper Sec. 2.2, Eq. 1-2).

For a sighting ``X_D`` at ``t_s`` the collision time for tolerance ``L`` is the earliest
``t >= t0 = max(t_s, 0)`` at which the CA is within reach:
``|X_CA(t) - X_D| <= V (t - t_s) + L``.  After ``t0`` that is the first root of the
equality, solved exactly per CA segment (:mod:`.collision_roots`).  A drone sighted before
liftoff may already have the CA's first position within reach at ``t0``: then it
intercepts at ``t0`` itself (it could wait on the departure path); the course flies
straight at ``X_CA(t0)`` and arrives there at ``t0``, slower than ``V`` if it has time to
spare.

Where that course needs more climb or descent than the drone has, the *envelope*
intercept is planned instead: the earliest time at which the CA comes within ``L`` of the
cylinder the drone can reach (:mod:`.reach`), the first passage of the CA's signed
distance to it below ``L``.  That distance is sampled on a grid of 4097 points over
[t0, horizon] wherever, by its Lipschitz bound, it could come down to r_min (every 4th
point elsewhere), with its local minima refined and added; the crossing is refined by
safeguarded Newton steps to 1e-9 m (:mod:`.root_finding`).  A dip below ``L`` that lasts
less than one grid step and shows no local minimum on the grid can be missed only if it is
shallower than ``lipschitz * step / 2`` (about a metre with the defaults); the course is
then classed ``closest_approach`` with a miss distance below that.  Where no intercept
exists before the horizon, the course of closest approach is planned: the point of the
reachable cylinder nearest the CA at the time where that distance is least (exact over all
drone paths, since the cylinder is what any path within the envelope can reach).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import NamedTuple

import numpy as np

from .collision_roots import CollisionQuartics
from .passage_grid import passage_rows, refine_minima, sample_passages
from .root_finding import first_crossings, first_passage, least_on_grid
from ..jit import kernel
from ..vehicles.flight_plan import FlightPlan
from ..vehicles.reach import DronePerformance, reach_offset
from ..vehicles.trajectory import PiecewiseTrajectory, segment_at, state_at

COLLISION_COURSE = 'collision_course'
ENVELOPE = 'envelope'
CLOSEST_APPROACH = 'closest_approach'
GIVEN = 'given'
#: The mode of an update whose courses have more than one mode (see Update.mode_changes).
MIXED = 'mixed'

_GRID_POINTS = 4097     # the finest passage grid: this many points over [t0, horizon]
_COARSE = 4             # first sampled every _COARSE points, refined where it matters


@dataclass(frozen=True, eq=False)
class Courses:
    """Planned straight courses from one sighting, one row per tolerance."""

    start_time: float
    start: np.ndarray              # (3,) the sighting position
    tolerances: np.ndarray         # (M,)
    velocities: np.ndarray         # (M, 3)
    collision_times: np.ndarray    # (M,) nan for closest approach
    target_times: np.ndarray       # (M,) collision time, or time of closest approach
    miss_distances: np.ndarray     # (M,) distance to the CA at target_times
    angles_deg: np.ndarray         # (M,) collision angle gamma
    modes: tuple[str, ...]         # (M,)

    def subset(self, index: np.ndarray) -> 'Courses':
        """Return the courses at ``index``."""
        # take: several times quicker than fancy indexing on these short arrays.
        return Courses(self.start_time, self.start, self.tolerances.take(index),
                       self.velocities.take(index, axis=0), self.collision_times.take(index),
                       self.target_times.take(index), self.miss_distances.take(index),
                       self.angles_deg.take(index), tuple(self.modes[i] for i in index))

    def rows(self, start: int, stop: int) -> 'Courses':
        """Return the courses from ``start`` up to ``stop``, as views (no copies)."""
        part = slice(start, stop)
        return Courses(self.start_time, self.start, self.tolerances[part],
                       self.velocities[part], self.collision_times[part],
                       self.target_times[part], self.miss_distances[part],
                       self.angles_deg[part], self.modes[part])

    @staticmethod
    def concatenate(parts: list['Courses']) -> 'Courses':
        """Join course sets planned from the same sighting."""
        first = parts[0]
        return Courses(first.start_time, first.start,
                       *(np.concatenate([getattr(p, name) for p in parts]) for name in (
                           'tolerances', 'velocities', 'collision_times', 'target_times',
                           'miss_distances', 'angles_deg')),
                       tuple(m for p in parts for m in p.modes))

    @property
    def mode(self) -> str:
        """Return the most constrained mode among the courses (the update's mode)."""
        for mode in (CLOSEST_APPROACH, ENVELOPE, COLLISION_COURSE):
            if mode in self.modes:
                return mode
        return GIVEN


class PassageGrid(NamedTuple):
    """A passage function sampled in time: times, values, CA position relative to X_D."""

    t: np.ndarray
    values: np.ndarray
    rel: np.ndarray
    running: np.ndarray     # the values' running minimum, for first passages and records


class CoursePlanner:
    """Plans courses from one sighting; what does not depend on L is computed once."""

    def __init__(self, plan: FlightPlan, t_s: float, x_d: np.ndarray,
                 drone: DronePerformance, horizon: float, max_tolerance: float = np.inf):
        self.plan = plan
        self.max_tolerance = float(max_tolerance)   # no tolerance asked for is larger
        self.t_s = float(t_s)
        self.t0 = max(self.t_s, 0.0)
        self.x_d = np.asarray(x_d, dtype=float)
        self.drone = drone
        self.horizon = max(float(horizon), self.t0)
        self._rate_bound = _rate_bound(plan, drone)
        traj = plan.trajectory
        # What the kernels take: the CA seen from X_D, the drone (see passage_grid).
        self.ca = (traj.start_times, traj.coefficient_rows, self.x_d, self.t_s)
        self.performance = (float(drone.speed), float(drone.max_climb_rate),
                            float(drone.max_descent_rate))
        self._samples: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._grids: list[PassageGrid | None] = [None, None]
        self._closest: float | None = None
        self._quartics: CollisionQuartics | None = None

    # --- the two L-independent passage functions -----------------------------------------

    def passage_values(self, rel: np.ndarray, tau: np.ndarray,
                       passages: tuple[int, ...] = (0, 1)) -> np.ndarray:
        """
        Return passage functions at CA offsets ``rel`` from X_D, ``tau`` after the sighting.

        Passage 0: the signed distance to the reachable cylinder (envelope); 1:
        ``|X_CA - X_D| - V tau``, the collision-course equation's left side.  One row
        for each of ``passages`` (by default both).
        """
        rel = np.asarray(rel, dtype=float)
        tau = np.broadcast_to(np.asarray(tau, dtype=float), rel.shape[:-1])
        out = passage_rows(np.asarray(passages, dtype=np.int64),
                           np.ascontiguousarray(rel).reshape(-1, 3),
                           np.ascontiguousarray(tau).reshape(-1), self.performance)
        return out.reshape((len(passages),) + tau.shape)

    def passage_samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Return the times, CA offsets and both passages where they are sampled (cached).

        Every _COARSE-th point of the finest grid first; then the finest grid in the cells
        where, by the Lipschitz bound of the passages, a value at most ``max_tolerance``
        could lie (or, for the envelope, a value at most its least one, for the closest
        approach).  Elsewhere no passage can matter, so the rest is left out.
        """
        if self._samples is None:
            fine = np.linspace(self.t0, self.horizon, _GRID_POINTS)
            margin = self._rate_bound * (0.5 * _COARSE * self.fine_step())
            self._samples = sample_passages(fine, _COARSE, margin, self.max_tolerance,
                                            self.ca, self.performance)
        return self._samples

    def fine_step(self) -> float:
        """Return the spacing of the finest passage grid (s)."""
        return (self.horizon - self.t0) / (_GRID_POINTS - 1)

    def reach_grid(self) -> PassageGrid:
        """Return the envelope's passage function on the passage grid (cached)."""
        return self.passage_grids(False)[0]

    def passage_grids(self, collision_course: bool = True) -> list[PassageGrid]:
        """Return the envelope's passage grid, and the collision course's if asked (cached)."""
        wanted = (0, 1) if collision_course else (0,)
        self._refine(wanted)
        return [self._grids[k] for k in wanted]

    def _refine(self, passages: tuple[int, ...]) -> None:
        """
        Cache each passage's samples with the refined points of its local minima inserted.

        So a dip between two samples is seen at its true depth.
        """
        t, rel, values = self.passage_samples()
        for k in passages:
            if self._grids[k] is None:
                self._grids[k] = PassageGrid(*refine_minima(k, t, rel, values[k], self.ca,
                                                            self.performance))

    def collision_margin(self) -> float:
        """
        How far below the sampled values a passage can dip between samples, where it matters.

        ``lipschitz * step / 2`` on the finest grid: elsewhere the samples are coarser, but
        there no value can reach ``max_tolerance`` (see :meth:`passage_samples`).
        """
        return 0.5 * self._rate_bound * self.fine_step()

    def _may_collide(self, tol: np.ndarray) -> np.ndarray:
        """Whether a collision course may exist for each tolerance (False: certainly none)."""
        least = float(self.passage_samples()[2][1].min())
        return (tol >= least - self.collision_margin()) | (tol > self.max_tolerance)

    # --- courses ---------------------------------------------------------------------------

    def plan_courses(self, tolerances: np.ndarray, collision_course: bool = True) -> Courses:
        """
        One straight course per tolerance.

        ``collision_course=False`` skips the collision course where the caller knows that
        none is feasible for these tolerances (they get the envelope planning directly).
        """
        tol = np.ascontiguousarray(tolerances, dtype=float)
        if collision_course:
            t_c = self.collision_times(tol)
            found = np.isfinite(t_c)
            course = self._courses_at(np.where(found, t_c, self.t0), _COLLISION)
            ok = found & course[-1]
            modes = np.where(ok, COLLISION_COURSE, ENVELOPE).astype(object)
            if np.count_nonzero(ok) < ok.size:
                times, closest = self._envelope_times(tol[~ok])
                for full, part in zip(course, self._courses_at(times, _ENVELOPE)):
                    full[~ok] = part
                t_c[~ok] = np.where(closest, np.nan, times)
                sub = modes[~ok]
                sub[closest] = CLOSEST_APPROACH
                modes[~ok] = sub
            modes = tuple(modes)
        else:
            times, closest = self._envelope_times(tol)
            course = self._courses_at(times, _ENVELOPE)
            t_c = np.where(closest, np.nan, times)
            modes = tuple(CLOSEST_APPROACH if c else ENVELOPE for c in closest)
        target_t, vel, miss, angles, _ = course
        return Courses(self.t_s, self.x_d, tol, vel, t_c, target_t, miss, angles, modes)

    def _courses_at(self, times: np.ndarray, kind: int) -> tuple[np.ndarray, ...]:
        """
        Return the courses to the CA's positions at ``times`` (see :func:`course_rows`).

        The times, velocities, miss distances, angles and whether the climb or descent is
        within the drone's limits.
        """
        traj = self.plan.trajectory
        times = np.ascontiguousarray(times, dtype=float)
        return (times, *course_rows(times, kind, self.x_d, self.t_s, self.performance,
                                    traj.start_times, traj.coefficient_rows, traj.positions,
                                    traj.directions))

    def collision_times(self, tol: np.ndarray) -> np.ndarray:
        """Earliest t >= t0 with |X_CA(t) - X_D| <= V (t - t_s) + L, or nan (exact)."""
        t_c = np.full(np.shape(tol), np.nan)
        may = self._may_collide(tol)
        if np.count_nonzero(may):
            if self._quartics is None:
                self._quartics = CollisionQuartics(self.plan, self.t_s, self.t0, self.x_d,
                                                   self.drone.speed, self.horizon)
            t_c[may] = self._quartics.first_roots(tol[may])
        # Within reach at t0 already (a sighting before liftoff): intercept at t0.  The
        # first passage sample is at t0.
        at_start = self.passage_samples()[2][1][0] <= tol
        return np.where(at_start, self.t0, t_c)

    def _envelope_times(self, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the times of the earliest envelope intercepts, and where there is none.

        Where there is none, the time is that of the closest approach.
        """
        grid, dist, _, running = self.reach_grid()
        first = first_passage(running, tol)
        hit = first < len(grid)
        times = np.full(tol.shape, self.t0)
        inner = hit & (first > 0)
        if np.count_nonzero(inner):
            k = first[inner]
            times[inner] = self._first_crossing(tol[inner], grid[k - 1], grid[k],
                                                dist[k - 1] - tol[inner], dist[k] - tol[inner])
        if np.count_nonzero(hit) < hit.size:
            times[~hit] = self.closest_time()
        return times, ~hit

    def _first_crossing(self, tol: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                        f_lo: np.ndarray, f_hi: np.ndarray) -> np.ndarray:
        """Root of reach_distance(t) = tol in [lo, hi] (outside at lo, inside at hi)."""
        traj, drone = self.plan.trajectory, self.drone
        tol, lo, hi, f_lo, f_hi = (np.ascontiguousarray(v, dtype=float)
                                   for v in (tol, lo, hi, f_lo, f_hi))
        return first_crossings(tol, lo, hi, f_lo, f_hi, traj.start_times,
                               traj.coefficient_rows, self.x_d, self.t_s, float(drone.speed),
                               float(drone.max_climb_rate), float(drone.max_descent_rate))

    def closest_time(self) -> float:
        """Time of least envelope distance (cached)."""
        if self._closest is None:
            grid, dist = self.reach_grid()[:2]
            self._closest = float(grid[int(np.argmin(dist))])
        return self._closest


def _rate_bound(plan: FlightPlan, drone: DronePerformance) -> float:
    """Bound |d/dt| of both passages: the CA's largest speed + the drone's reach rates."""
    return (plan.trajectory.max_speed + drone.speed
            + max(drone.max_climb_rate, drone.max_descent_rate))


_COLLISION, _ENVELOPE = 0, 1   # the kinds of course of course_rows


@kernel
def course_rows(times, kind, x_d, t_s, drone, starts, rows, positions, directions):
    """
    Return the straight courses from the sighting to the CA at ``times`` (M,).

    Their velocities (M, 3), miss distances and collision angles, and whether each climbs
    or descends within the drone's limits.  ``kind`` _COLLISION: the collision course,
    at the drone's speed towards the CA's position (slower where it is nearer than speed
    times tau: an intercept at t0 with time to spare); _ENVELOPE: to the reachable point
    nearest it.  ``positions`` and ``directions`` are the CA segments' starts and unit
    directions (their phase lines).
    """
    speed, climb, descent = drone
    m = times.size
    velocities = np.empty((m, 3))
    miss, angles = np.empty(m), np.empty(m)
    within = np.empty(m, np.bool_)
    for i in range(m):
        k = segment_at(times[i], starts)
        px, py, pz, _, _, _ = state_at(times[i], starts, rows)
        ox, oy, oz = px - x_d[0], py - x_d[1], pz - x_d[2]
        tau = times[i] - t_s
        if kind == _COLLISION:
            vx, vy, vz = _course_velocity(ox, oy, oz, tau, speed)
        else:
            vx, vy, vz = _envelope_velocity(ox, oy, oz, tau, drone)
        velocities[i, 0], velocities[i, 1], velocities[i, 2] = vx, vy, vz
        within[i] = -descent <= vz <= climb
        dx = px - (x_d[0] + vx * tau)
        dy = py - (x_d[1] + vy * tau)
        dz = pz - (x_d[2] + vz * tau)
        miss[i] = math.sqrt((dx * dx + dy * dy) + dz * dz)
        angles[i] = _angle(vx, vy, vz, directions[k], _perpendicular(x_d, positions[k],
                                                                     directions[k]))
    return velocities, miss, angles, within


@kernel
def _course_velocity(ox, oy, oz, tau, speed):
    """
    Velocity of the straight course towards the offset (ox, oy, oz) reached at ``tau``.

    Speed ``speed`` along it; slower when it is nearer than ``speed * tau``.
    """
    length = math.sqrt((ox * ox + oy * oy) + oz * oz)
    wanted = length / tau if length <= speed * tau and tau > 0.0 else speed
    scale = wanted if tau > 0.0 else speed
    if not length > 0.0:
        return 0.0, 0.0, 0.0
    return ox / length * scale, oy / length * scale, oz / length * scale


@kernel
def _envelope_velocity(ox, oy, oz, tau, drone):
    """Velocity of the course to the point nearest the offset reachable at ``tau`` (0 at 0)."""
    if not tau > 0.0:
        return 0.0, 0.0, 0.0
    hx, hy, vz = reach_offset(ox, oy, oz, tau, drone)
    return hx / tau, hy / tau, vz / tau


@kernel
def _perpendicular(x_d, position, u):
    """
    Return the unit perpendicular from ``x_d`` to the phase line through ``position`` along ``u``.

    (0 if ``x_d`` is on it.)
    """
    dx, dy, dz = x_d[0] - position[0], x_d[1] - position[1], x_d[2] - position[2]
    along = (dx * u[0] + dy * u[1]) + dz * u[2]
    px = (position[0] + u[0] * along) - x_d[0]
    py = (position[1] + u[1] * along) - x_d[1]
    pz = (position[2] + u[2] * along) - x_d[2]
    pn = math.sqrt((px * px + py * py) + pz * pz)
    return (px / pn, py / pn, pz / pn) if pn > 0.0 else (0.0, 0.0, 0.0)


@kernel
def _angle(vx, vy, vz, u, perp):
    """
    Collision angle gamma (deg) of a course, paper Eq. 1 (nan for a course of zero speed).

    The angle between the course and the perpendicular ``perp`` from X_D to the CA's phase
    line (direction ``u``) that holds the target point (:func:`_perpendicular`); positive
    when the course leans in the CA's direction of travel.
    """
    vn = math.sqrt((vx * vx + vy * vy) + vz * vz)
    if not vn > 0.0:
        return math.nan          # the drone sighted on the CA's path has no angle
    cx, cy, cz = vx / vn, vy / vn, vz / vn
    cos_g = min(max((cx * perp[0] + cy * perp[1]) + cz * perp[2], -1.0), 1.0)
    sign = -1.0 if (cx * u[0] + cy * u[1]) + cz * u[2] < 0.0 else 1.0
    return (sign * math.acos(cos_g)) * (180.0 / math.pi)


def given_courses(plan: FlightPlan, path: PiecewiseTrajectory, horizon: float) -> Courses:
    """
    Describe a known drone path as a one-course family: first velocity and closest approach.

    The path is not planned, so it has no tolerance and no collision time; its target time
    and miss distance are those of its closest approach to the CA's nominal path.
    """
    t_s = float(path.start_times[0])
    grid = np.linspace(max(t_s, 0.0), max(horizon, t_s, 0.0), _GRID_POINTS)

    def distance(t: np.ndarray) -> np.ndarray:
        return np.linalg.norm(plan.position(t) - path.position(t), axis=-1)

    t_best, miss = least_on_grid(distance, grid, distance(grid))
    nan = np.array([np.nan])
    return Courses(t_s, path.positions[0].copy(), nan, path.velocities[:1].copy(), nan,
                   np.array([t_best]), np.array([miss]), nan, (GIVEN,))
