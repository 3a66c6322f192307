"""
Collision-course planning of the intruding drone (paper Sec. 2.2, Eq. 1-2).

For a sighting ``X_D`` at ``t_s`` the collision time for tolerance ``L`` is the earliest
``t >= t0 = max(t_s, 0)`` at which the CA is within reach:
``|X_CA(t) - X_D| <= V (t - t_s) + L``.  After ``t0`` that is the first root of the
equality: on a CA segment of constant acceleration ``X_CA`` is quadratic in time, so
squaring gives a quartic in the segment's local time, whose real roots are found per
segment for all tolerances at once (batched companion-matrix eigenvalues, polished by
Newton steps), no time grid involved.  A drone sighted before liftoff may already have
the CA's first position within reach at ``t0``: then it intercepts at ``t0`` itself (it
could wait on the departure path); the course flies straight at ``X_CA(t0)`` and arrives
there at ``t0``, slower than ``V`` if it has time to spare.

Where that course needs more climb or descent than the drone has, the *envelope*
intercept is planned instead: the set the drone can reach in ``tau`` seconds with
horizontal speed up to ``V`` and vertical speed within its limits is a vertical cylinder,
and the earliest time at which the CA comes within ``L`` of it is the first passage of the
CA's signed distance to that cylinder (negative inside) below ``L``: bracketed on a fine
time grid (with its local minima refined and added to it) and refined by regula falsi
(Illinois) to 1e-12 s.  A dip of the distance below ``L`` that lasts less than one grid
step and shows no local minimum on the grid can be missed only if it is shallower than
``lipschitz * step / 2`` (about a metre with the defaults); the course is then classed
``closest_approach`` with a miss distance below that.  Where no intercept exists before
the horizon, the course of closest approach is planned: the point of the reachable
cylinder nearest the CA at the time where that distance is least (exact over all drone
paths, since the cylinder is what any path within the envelope can reach).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import numpy as np

from .flight_plan import FlightPlan
from .trajectory import PiecewiseTrajectory, unit_rows

COLLISION_COURSE = 'collision_course'
ENVELOPE = 'envelope'
CLOSEST_APPROACH = 'closest_approach'
GIVEN = 'given'

_GRID_POINTS = 4097     # the finest passage grid: this many points over [t0, horizon]
_COARSE = 4             # first sampled every _COARSE points, refined where it matters
_ZOOM_ROUNDS = 4
_ZOOM_POINTS = 129
_MAX_ITERATIONS = 48   # regula falsi steps; it stops far earlier, at 1e-12 s or 1e-9 m
_QUARTIC_BLOCK = 65536  # (segment, tolerance) quartics solved per batch: bounds memory


@dataclass(frozen=True)
class DronePerformance:
    """What the intruder can do: speed (m/s), climb and descent rates (m/s, positive)."""

    speed: float
    max_climb_rate: float
    max_descent_rate: float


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
        return Courses(self.start_time, self.start, self.tolerances[index],
                       self.velocities[index], self.collision_times[index],
                       self.target_times[index], self.miss_distances[index],
                       self.angles_deg[index], tuple(self.modes[i] for i in index))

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
        self._samples: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._grids: list[PassageGrid | None] = [None, None]
        self._closest: float | None = None

    # --- the two L-independent passage functions -----------------------------------------

    def passage_values(self, rel: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """
        Both passage functions at CA offsets ``rel`` from X_D, ``tau`` after the sighting.

        Row 0: the signed distance to the reachable cylinder (envelope); row 1:
        ``|X_CA - X_D| - V tau``, the collision-course equation's left side.
        """
        tau = np.asarray(tau, dtype=float)
        return np.stack((signed_reach_distance(rel, tau, self.drone),
                         _norm(rel) - self.drone.speed * tau))

    def reach_distance(self, t: np.ndarray) -> np.ndarray:
        """Signed distance from the CA to the set the drone can reach by ``t`` (< 0: inside)."""
        rel = self.plan.position(t) - self.x_d
        return signed_reach_distance(rel, np.asarray(t) - self.t_s, self.drone)

    def sphere_distance(self, t: np.ndarray) -> np.ndarray:
        """``|X_CA(t) - X_D| - V (t - t_s)``: the collision-course equation's left side."""
        rel = self.plan.position(t) - self.x_d
        return _norm(rel) - self.drone.speed * (np.asarray(t) - self.t_s)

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
            t = fine[::_COARSE]
            rel = self.plan.position(t) - self.x_d
            values = self.passage_values(rel, t - self.t_s)
            low = np.minimum(values[:, :-1], values[:, 1:]) - self._lipschitz() * (
                0.5 * _COARSE * self.fine_step())
            wanted = np.array([[max(self.max_tolerance, float(np.min(values[0])))],
                               [self.max_tolerance]])
            cells = np.flatnonzero((low <= wanted).any(axis=0))
            extra = fine[(_COARSE * cells[:, None] + np.arange(1, _COARSE)).ravel()]
            if len(extra):
                rel_x = self.plan.position(extra) - self.x_d
                order = np.argsort(np.concatenate((t, extra)), kind='stable')
                t = np.concatenate((t, extra))[order]
                rel = np.concatenate((rel, rel_x))[order]
                values = np.concatenate(
                    (values, self.passage_values(rel_x, extra - self.t_s)), axis=1)[:, order]
            self._samples = t, rel, values
        return self._samples

    def fine_step(self) -> float:
        """Return the spacing of the finest passage grid (s)."""
        return (self.horizon - self.t0) / (_GRID_POINTS - 1)

    def _lipschitz(self) -> float:
        """Bound |d/dt| of both passages: the CA's largest speed + the drone's reach rates."""
        traj = self.plan.trajectory
        ends = np.append(np.diff(traj.start_times), 0.0)
        end_speeds = _norm(traj.velocities + traj.accelerations * ends[:, None])
        ca = max(float(np.max(_norm(traj.velocities))), float(np.max(end_speeds)))
        d = self.drone
        return ca + d.speed + max(d.max_climb_rate, d.max_descent_rate)

    def reach_grid(self) -> PassageGrid:
        """Return the envelope's passage function on the passage grid (cached)."""
        if self._grids[0] is None:
            self._grids[0] = self._refined(0, self.reach_distance)
        return self._grids[0]

    def sphere_grid(self) -> PassageGrid:
        """Return the collision course's passage function on the passage grid (cached)."""
        if self._grids[1] is None:
            self._grids[1] = self._refined(1, self.sphere_distance)
        return self._grids[1]

    def _refined(self, k: int, f: Callable[[np.ndarray], np.ndarray]) -> PassageGrid:
        """
        Passage ``k`` on the even grid with the refined points of its local minima inserted.

        So a dip between two grid points is seen at its true depth.
        """
        t, rel, values = self.passage_samples()
        index = local_minima(values[k])
        zt, zv = zoom_minima(f, t, values[k], index)
        if not len(zt):
            return PassageGrid(t, values[k], rel)
        order = np.argsort(np.concatenate((t, zt)), kind='stable')
        rel_extra = self.plan.position(zt) - self.x_d
        return PassageGrid(np.concatenate((t, zt))[order],
                           np.concatenate((values[k], zv))[order],
                           np.concatenate((rel, rel_extra))[order])

    def collision_margin(self) -> float:
        """
        How far below the sampled values a passage can dip between samples, where it matters.

        ``lipschitz * step / 2`` on the finest grid: elsewhere the samples are coarser, but
        there no value can reach ``max_tolerance`` (see :meth:`passage_samples`).
        """
        return 0.5 * self._lipschitz() * self.fine_step()

    def _may_collide(self, tol: np.ndarray) -> np.ndarray:
        """Whether a collision course may exist for each tolerance (False: certainly none)."""
        least = float(np.min(self.passage_samples()[2][1]))
        return (tol >= least - self.collision_margin()) | (tol > self.max_tolerance)

    # --- courses ---------------------------------------------------------------------------

    def plan_courses(self, tolerances: np.ndarray, collision_course: bool = True) -> Courses:
        """
        One straight course per tolerance.

        ``collision_course=False`` skips the collision course where the caller knows that
        none is feasible for these tolerances (they get the envelope planning directly).
        """
        plan, drone, x_d, t_s = self.plan, self.drone, self.x_d, self.t_s
        tol = np.asarray(tolerances, dtype=float)
        t_c = self.collision_times(tol) if collision_course else np.full(tol.shape, np.nan)
        found = np.isfinite(t_c)
        offset = plan.position(np.where(found, t_c, self.t0)) - x_d
        vel = course_velocity(offset, np.where(found, t_c, self.t0) - t_s, drone.speed)
        vz = vel[:, 2]
        ok = found & (vz <= drone.max_climb_rate) & (vz >= -drone.max_descent_rate)
        modes = np.where(ok, COLLISION_COURSE, ENVELOPE).astype(object)
        target_t = np.where(ok, t_c, np.nan)
        if not np.all(ok):
            env_t, env_v, closest = self._envelope_courses(tol[~ok])
            vel[~ok] = env_v
            target_t[~ok] = env_t
            t_c[~ok] = np.where(closest, np.nan, env_t)
            sub = modes[~ok]
            sub[closest] = CLOSEST_APPROACH
            modes[~ok] = sub
        drone_at = x_d + vel * (target_t - t_s)[:, None]
        miss = np.linalg.norm(plan.position(target_t) - drone_at, axis=1)
        angles = collision_angles(plan, x_d, vel, target_t)
        return Courses(t_s, x_d, tol, vel, t_c, target_t, miss, angles, tuple(modes))

    def collision_times(self, tol: np.ndarray) -> np.ndarray:
        """Earliest t >= t0 with |X_CA(t) - X_D| <= V (t - t_s) + L, or nan (exact)."""
        t_c = np.full(np.shape(tol), np.nan)
        may = self._may_collide(tol)
        if np.any(may):
            t_c[may] = _first_roots(self.plan, self.t_s, self.t0, self.x_d, self.drone.speed,
                                    tol[may], self.horizon)
        # Within reach at t0 already (a sighting before liftoff): intercept at t0.
        at_start = self.sphere_distance(np.array([self.t0]))[0] <= tol
        return np.where(at_start, self.t0, t_c)

    def _envelope_courses(self, tol: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Earliest envelope intercepts (or closest approach): times, velocities, flags."""
        grid, dist, _ = self.reach_grid()
        first = first_passage(dist, tol)
        hit = first < len(grid)
        times = np.full(tol.shape, self.t0)
        inner = hit & (first > 0)
        if np.any(inner):
            k = first[inner]
            times[inner] = self._first_crossing(tol[inner], grid[k - 1], grid[k],
                                                dist[k - 1] - tol[inner], dist[k] - tol[inner])
        if not hit.all():
            times[~hit] = self.closest_time()
        tau = times - self.t_s
        rel = self.plan.position(times) - self.x_d
        offset = _reach_offset(rel, tau, self.drone)
        safe = np.where(tau > 0, tau, 1.0)
        return times, np.where(tau[:, None] > 0, offset / safe[:, None], 0.0), ~hit

    def _first_crossing(self, tol: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                        f_lo: np.ndarray, f_hi: np.ndarray) -> np.ndarray:
        """Root of reach_distance(t) = tol in [lo, hi] (outside at lo, inside at hi)."""
        def f(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            rel = self.plan.position(t) - self.x_d
            value, rate = reach_distance_rate(rel, self.plan.velocity(t), t - self.t_s,
                                              self.drone)
            return value - tol, rate
        return safe_newton(f, lo, hi, f_lo, f_hi)

    def closest_time(self) -> float:
        """Time of least envelope distance (cached)."""
        if self._closest is None:
            grid, dist, _ = self.reach_grid()
            self._closest = float(grid[int(np.argmin(dist))])
        return self._closest


def signed_reach_distance(rel: np.ndarray, tau: np.ndarray, drone: DronePerformance
                          ) -> np.ndarray:
    """
    Signed distance from ``rel`` to the cylinder reachable after ``tau`` (< 0: inside).

    With the radial excess ``e_r = |rel_xy| - V tau`` and the vertical excess ``e_z``
    (above the climb or below the descent limit): outside it is the Euclidean distance
    ``hypot(max(e_r, 0), max(e_z, 0))`` to the nearest reachable point; inside, minus the
    depth ``max(e_r, e_z)`` (the distance to the nearest face).  It is continuous, so the
    first passage below a level L >= 0 (L = 0 included) has a sign change to refine.
    """
    tau = np.maximum(np.asarray(tau, dtype=float), 0.0)
    radial = np.hypot(rel[..., 0], rel[..., 1])
    radial -= drone.speed * tau
    z = rel[..., 2]
    vertical = np.maximum(z - drone.max_climb_rate * tau, -z - drone.max_descent_rate * tau)
    outside = np.hypot(np.maximum(radial, 0.0), np.maximum(vertical, 0.0))
    return np.where(outside > 0, outside, np.maximum(radial, vertical))


def _norm(rows: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis (quicker than np.linalg.norm for 3-vectors)."""
    return np.sqrt((rows * rows).sum(axis=-1))


def reach_distance_rate(rel: np.ndarray, velocity: np.ndarray, tau: np.ndarray,
                        drone: DronePerformance) -> tuple[np.ndarray, np.ndarray]:
    """Return the signed reach distance and its rate of change (the CA at ``velocity``)."""
    tau = np.maximum(np.asarray(tau, dtype=float), 0.0)
    hn = np.hypot(rel[..., 0], rel[..., 1])
    radial = hn - drone.speed * tau
    radial_rate = (np.einsum('...i,...i->...', rel[..., :2], velocity[..., :2])
                   / np.where(hn > 0, hn, 1.0) - drone.speed)
    z, vz = rel[..., 2], velocity[..., 2]
    above = z - drone.max_climb_rate * tau
    below = -z - drone.max_descent_rate * tau
    up = above >= below
    vertical = np.where(up, above, below)
    vertical_rate = np.where(up, vz - drone.max_climb_rate, -vz - drone.max_descent_rate)
    r_out, v_out = np.maximum(radial, 0.0), np.maximum(vertical, 0.0)
    outside = np.hypot(r_out, v_out)
    out_rate = (r_out * radial_rate + v_out * vertical_rate) / np.where(outside > 0, outside,
                                                                        1.0)
    deeper = radial >= vertical
    value = np.where(outside > 0, outside, np.where(deeper, radial, vertical))
    rate = np.where(outside > 0, out_rate, np.where(deeper, radial_rate, vertical_rate))
    return value, rate


def course_velocity(offset: np.ndarray, tau: np.ndarray, speed: float) -> np.ndarray:
    """
    Velocity of the straight course from the sighting towards ``offset`` reached at ``tau``.

    Speed ``speed`` along ``offset``; slower when the offset is nearer than ``speed * tau``
    (an intercept at t0 with time to spare: the drone arrives exactly at t0).
    """
    norm = np.linalg.norm(offset, axis=1, keepdims=True)
    tau = np.asarray(tau, dtype=float)[:, None]
    reach = speed * tau
    wanted = np.where(norm <= reach, norm / np.where(tau > 0, tau, 1.0), speed)
    unit = np.divide(offset, norm, out=np.zeros_like(offset), where=norm > 0)
    return unit * np.where(tau > 0, wanted, speed)


def first_passage(values: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """Index of the first grid value <= each level (len(values): none)."""
    running = np.minimum.accumulate(values)
    return np.searchsorted(-running, -np.asarray(levels, dtype=float), side='left')


def local_minima(values: np.ndarray) -> np.ndarray:
    """Interior indices where the grid values have a (discrete) local minimum."""
    v = values
    inner = (v[1:-1] <= v[:-2]) & (v[1:-1] <= v[2:]) & ((v[1:-1] < v[:-2]) | (v[1:-1] < v[2:]))
    return np.flatnonzero(inner) + 1


def regula_falsi(f: Callable[[np.ndarray], np.ndarray], lo: np.ndarray, hi: np.ndarray
                 ) -> np.ndarray:
    """
    Root of ``f`` in each bracket [lo, hi] with f(lo) > 0 >= f(hi); returns the inside end.

    Illinois-type regula falsi, vectorised over the brackets: superlinear where ``f`` is
    smooth, never leaving the bracket where it has a kink; it stops once every bracket is
    narrower than 1e-12 s or ``f`` is within 1e-9 of 0 at its inside end.
    """
    a, b = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    fa, fb = f(a), f(b)
    true_fb = fb
    last = np.zeros(a.shape, dtype=int)   # +1: b moved last, -1: a moved last
    for _ in range(_MAX_ITERATIONS):
        done = (b - a <= 1e-12) | (np.abs(true_fb) <= 1e-9)
        if np.all(done):
            break
        c = np.clip(b - fb * (b - a) / np.where(done, -1.0, fb - fa), a, b)
        fc = f(c)
        inside = (fc <= 0) & ~done
        outside = (fc > 0) & ~done
        # Illinois: when the same end is kept twice, halve its value.
        fa = np.where(inside & (last == 1), 0.5 * fa, fa)
        fb = np.where(outside & (last == -1), 0.5 * fb, fb)
        b, fb, true_fb = (np.where(inside, c, b), np.where(inside, fc, fb),
                          np.where(inside, fc, true_fb))
        a, fa = np.where(outside, c, a), np.where(outside, fc, fa)
        last = np.where(inside, 1, np.where(outside, -1, last))
    return b


def safe_newton(f: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], lo: np.ndarray,
                hi: np.ndarray, f_lo: np.ndarray, f_hi: np.ndarray) -> np.ndarray:
    """
    Root of ``f`` in each bracket [lo, hi] with f(lo) > 0 >= f(hi), from values and slopes.

    ``f(t)`` returns the values and the derivatives.  Newton steps (quadratic where ``f``
    is smooth) from a secant start; a step that would leave the bracket, which shrinks with
    every evaluation, is replaced by its midpoint, so a kink cannot stall it.  It stops once
    ``f`` is within 1e-9 of 0 (that point is returned) or the bracket is narrower than
    1e-12 s (its inside end is returned).
    """
    a, b = np.asarray(lo, dtype=float).copy(), np.asarray(hi, dtype=float).copy()
    fa, fb = np.asarray(f_lo, dtype=float), np.asarray(f_hi, dtype=float)
    x = np.clip(b - fb * (b - a) / np.where(fb - fa < 0, fb - fa, -1.0), a, b)
    found = np.zeros(a.shape, dtype=bool)
    for _ in range(_MAX_ITERATIONS):
        fx, dfx = f(x)
        outside = fx > 0
        a, fa = np.where(outside, x, a), np.where(outside, fx, fa)
        b, fb = np.where(outside, b, x), np.where(outside, fb, fx)
        found = np.abs(fx) <= 1e-9
        if np.all(found | (b - a <= 1e-12)):
            break
        with np.errstate(divide='ignore', invalid='ignore'):
            step = x - fx / dfx
        inside = (step > a) & (step < b)
        x = np.where(found, x, np.where(inside, step, 0.5 * (a + b)))
    return np.where(found, x, b)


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
    for _ in range(_ZOOM_ROUNDS):
        t = np.linspace(a, b, 65)
        v = f(t)
        k = int(np.argmin(v))
        if v[k] <= best_v:
            best_t, best_v = float(t[k]), float(v[k])
        a, b = t[max(k - 1, 0)], t[min(k + 1, len(t) - 1)]
    return best_t, best_v


def zoom_minima(f: Callable[[np.ndarray], np.ndarray], grid: np.ndarray, values: np.ndarray,
                index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Refine the local minima of ``values`` at grid points ``index``, all at once.

    Each round evaluates 129 points across every bracket and keeps the two sub-steps beside
    its best point: the brackets shrink 64-fold per round, from two grid steps to 1e-7 of
    one in four rounds.
    """
    last = len(grid) - 1
    a, b = grid[np.maximum(index - 1, 0)], grid[np.minimum(index + 1, last)]
    best_t, best_v = grid[index].astype(float), values[index].astype(float)
    rows = np.arange(len(index))
    u = np.linspace(0.0, 1.0, _ZOOM_POINTS)
    for _ in range(_ZOOM_ROUNDS if len(index) else 0):
        t = a[:, None] + (b - a)[:, None] * u
        v = f(t)
        k = np.argmin(v, axis=1)
        better = v[rows, k] <= best_v
        best_t = np.where(better, t[rows, k], best_t)
        best_v = np.where(better, v[rows, k], best_v)
        a, b = t[rows, np.maximum(k - 1, 0)], t[rows, np.minimum(k + 1, _ZOOM_POINTS - 1)]
    return best_t, best_v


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


def plan_courses(plan: FlightPlan, t_s: float, x_d: np.ndarray, drone: DronePerformance,
                 tolerances: np.ndarray, horizon: float) -> Courses:
    """Plan one straight course per tolerance from the sighting ``(t_s, x_d)``."""
    return CoursePlanner(plan, t_s, x_d, drone, horizon).plan_courses(tolerances)


def collision_angles(plan: FlightPlan, x_d: np.ndarray, velocities: np.ndarray,
                     times: np.ndarray) -> np.ndarray:
    """
    Collision angle gamma (deg) of each course, paper Eq. 1.

    The angle between the course and the perpendicular from ``x_d`` to the CA's phase
    line that holds ``X_CA(times)``; positive when the course leans in the CA's
    direction of travel.
    """
    traj = plan.trajectory
    k = np.maximum(traj.segment_index(times), 0)
    u = unit_rows(traj.velocities[k], traj.accelerations[k])
    foot = traj.positions[k] + u * np.einsum('mi,mi->m', x_d - traj.positions[k], u)[:, None]
    perp = foot - x_d
    pn = np.linalg.norm(perp, axis=1, keepdims=True)
    perp = np.divide(perp, pn, out=np.zeros_like(perp), where=pn > 0)
    vn = np.linalg.norm(velocities, axis=1, keepdims=True)
    c = np.divide(velocities, vn, out=np.zeros_like(velocities), where=vn > 0)
    cos_g = np.clip(np.einsum('mi,mi->m', c, perp), -1.0, 1.0)
    sign = np.where(np.einsum('mi,mi->m', c, u) < 0, -1.0, 1.0)
    # A course of zero speed (the drone sighted on the CA's path) has no angle.
    return np.where(vn[:, 0] > 0, np.degrees(sign * np.arccos(cos_g)), np.nan)


def _first_roots(plan: FlightPlan, t_s: float, t0: float, x_d: np.ndarray, speed: float,
                 tol: np.ndarray, horizon: float) -> np.ndarray:
    """
    Earliest root of |X_CA(t) - x_d| = speed (t - t_s) + L in (t0, horizon], or nan.

    One quartic per (CA segment, tolerance), solved in batches of bounded size: a waypoint
    plan has one segment per waypoint, and no Python loop runs over single segments.
    """
    traj = plan.trajectory
    ends = np.append(traj.start_times[1:], np.inf)
    lo = np.maximum(t0, traj.start_times)
    hi = np.minimum(ends, horizon)
    live = np.flatnonzero(hi > lo)
    first = np.full(tol.shape, np.inf)
    per_batch = max(_QUARTIC_BLOCK // max(len(tol), 1), 1)
    for b in range(0, len(live), per_batch):
        k = live[b:b + per_batch]
        roots = _segment_roots(traj, k, t_s, x_d, speed, tol)        # (K, M, 4)
        inside = (roots > lo[k][:, None, None]) & (roots <= hi[k][:, None, None])
        first = np.minimum(first, np.min(np.where(inside, roots, np.inf), axis=(0, 2)))
    return np.where(np.isfinite(first), first, np.nan)


def _segment_roots(traj: PiecewiseTrajectory, k: np.ndarray, t_s: float, x_d: np.ndarray,
                   speed: float, tol: np.ndarray) -> np.ndarray:
    """Real roots (absolute times, nan-padded) of the quartics of segments ``k``: (K, M, 4)."""
    start = traj.start_times[k]
    d0 = traj.positions[k] - x_d                                # (K, 3)
    v0, a = traj.velocities[k], traj.accelerations[k]
    c = speed * (start - t_s)[:, None] + tol[None, :]           # (K, M)
    coeffs = np.empty(c.shape + (5,))
    coeffs[..., 0] = (np.einsum('ki,ki->k', a, a) / 4.0)[:, None]
    coeffs[..., 1] = np.einsum('ki,ki->k', v0, a)[:, None]
    coeffs[..., 2] = (np.einsum('ki,ki->k', v0, v0) + np.einsum('ki,ki->k', d0, a)
                      - speed ** 2)[:, None]
    coeffs[..., 3] = 2.0 * np.einsum('ki,ki->k', d0, v0)[:, None] - 2.0 * speed * c
    coeffs[..., 4] = np.einsum('ki,ki->k', d0, d0)[:, None] - c ** 2
    return _real_roots(coeffs.reshape(-1, 5)).reshape(c.shape + (4,)) + start[:, None, None]


def _real_roots(coeffs: np.ndarray) -> np.ndarray:
    """
    Real roots of the polynomials ``coeffs[m]`` (degree <= 4, highest first), nan-padded.

    Leading zero coefficients are allowed (constant-velocity segments give quadratics).
    Roots come from batched companion-matrix eigenvalues and are then polished with
    Newton steps on the original polynomial, to full double precision.
    """
    m = coeffs.shape[0]
    out = np.full((m, 4), np.nan)
    scale = np.max(np.abs(coeffs), axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    c = coeffs / scale
    eps = 1e-14
    for degree in (4, 3, 2, 1):
        lead = 4 - degree
        rows = (np.abs(c[:, lead]) > eps) & np.all(np.abs(c[:, :lead]) <= eps, axis=1)
        if not np.any(rows):
            continue
        p = c[rows, lead:]
        p = p / p[:, :1]
        comp = np.zeros((p.shape[0], degree, degree))
        comp[:, 0, :] = -p[:, 1:]
        if degree > 1:
            comp[:, np.arange(1, degree), np.arange(degree - 1)] = 1.0
        z = np.linalg.eigvals(comp)
        real = np.abs(z.imag) <= 1e-6 * (1.0 + np.abs(z.real))
        r = z.real
        for _ in range(3):
            val = np.zeros_like(r)
            der = np.zeros_like(r)
            for j in range(degree + 1):
                der = der * r + val
                val = val * r + p[:, j:j + 1]
            step = np.divide(val, der, out=np.zeros_like(val), where=der != 0)
            r = r - step
        out[rows, :degree] = np.where(real, r, np.nan)
    return out


def _reach_offset(rel: np.ndarray, tau: np.ndarray, drone: DronePerformance) -> np.ndarray:
    """Offset from the sighting of the reachable point nearest to ``rel`` after ``tau``."""
    tau = np.maximum(np.asarray(tau, dtype=float), 0.0)
    h = rel[..., :2]
    hn = np.linalg.norm(h, axis=-1, keepdims=True)
    reach = np.minimum(hn, drone.speed * tau[..., None])
    hor = np.divide(h * reach, hn, out=np.zeros_like(h), where=hn > 0)
    vert = np.clip(rel[..., 2], -drone.max_descent_rate * tau, drone.max_climb_rate * tau)
    return np.concatenate((hor, vert[..., None]), axis=-1)
