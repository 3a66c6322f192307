"""
Collision-course planning of the intruding drone (DESIGN 2.2, paper Section 2.2).

For a sighting ``X_D`` at ``t_s`` the collision time for tolerance ``L`` is the earliest
``t > max(t_s, 0)`` with ``|X_CA(t) - X_D| = V (t - t_s) + L``.  On a CA segment of
constant acceleration ``X_CA`` is quadratic in time, so squaring gives a quartic in the
segment's local time: its real roots are found per segment for all tolerances at once
(batched companion-matrix eigenvalues, polished by Newton steps), no time grid involved.

Where that course needs more climb or descent than the drone has, the *envelope*
intercept is planned instead: the set the drone can reach in ``tau`` seconds with
horizontal speed up to ``V`` and vertical speed within its limits is a vertical cylinder,
and the earliest time at which the CA comes within ``L`` of it is bracketed on a fine grid
and refined by regula falsi (Illinois) to 1e-12 s.  A dip of the distance below ``L``
that lasts less than one grid step can be missed only if it is shallower than
``lipschitz * step / 2`` (about a metre with the defaults); the course is then classed
``closest_approach`` with a miss distance below that.  Where no intercept exists before
the horizon, the course of closest approach is planned: the point of the reachable
cylinder nearest the CA at the time where that distance is least (exact over all drone
paths, since the cylinder is what any path within the envelope can reach).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .flight_plan import FlightPlan
from .trajectory import PiecewiseTrajectory, unit_rows

COLLISION_COURSE = 'collision_course'
ENVELOPE = 'envelope'
CLOSEST_APPROACH = 'closest_approach'
GIVEN = 'given'

_GRID_POINTS = 4097
_ZOOM_ROUNDS = 5
_MAX_ITERATIONS = 48   # regula falsi steps; it stops far earlier, at 1e-12 s or 1e-9 m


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

    @property
    def mode(self) -> str:
        """Return the most constrained mode among the courses (the update's mode)."""
        for mode in (CLOSEST_APPROACH, ENVELOPE, COLLISION_COURSE):
            if mode in self.modes:
                return mode
        return GIVEN


class CoursePlanner:
    """Plans courses from one sighting; what does not depend on L is computed once."""

    def __init__(self, plan: FlightPlan, t_s: float, x_d: np.ndarray,
                 drone: DronePerformance, horizon: float):
        self.plan = plan
        self.t_s = float(t_s)
        self.t0 = max(self.t_s, 0.0)
        self.x_d = np.asarray(x_d, dtype=float)
        self.drone = drone
        self.horizon = float(horizon)
        self._grid: tuple[np.ndarray, np.ndarray] | None = None
        self._closest: float | None = None

    def plan_courses(self, tolerances: np.ndarray) -> Courses:
        """One straight course per tolerance."""
        plan, drone, x_d, t_s = self.plan, self.drone, self.x_d, self.t_s
        tol = np.asarray(tolerances, dtype=float)
        t_c = _collision_times(plan, t_s, self.t0, x_d, drone.speed, tol, self.horizon)
        found = np.isfinite(t_c)
        offset = plan.position(np.where(found, t_c, self.t0)) - x_d
        norm = np.linalg.norm(offset, axis=1, keepdims=True)
        vel = drone.speed * np.divide(offset, norm, out=np.zeros_like(offset), where=norm > 0)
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

    def _distance(self, t: np.ndarray) -> np.ndarray:
        """Distance from the CA to the set the drone can reach by ``t`` (L-independent)."""
        rel = self.plan.position(t) - self.x_d
        return np.linalg.norm(rel - _reach_offset(rel, t - self.t_s, self.drone), axis=-1)

    def _distance_grid(self) -> tuple[np.ndarray, np.ndarray]:
        if self._grid is None:
            grid = np.linspace(self.t0, max(self.horizon, self.t0), _GRID_POINTS)
            self._grid = grid, self._distance(grid)
        return self._grid

    def _envelope_courses(self, tol: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Earliest envelope intercepts (or closest approach): times, velocities, flags."""
        grid, dist = self._distance_grid()
        inside = dist[None, :] <= tol[:, None]
        hit = inside.any(axis=1)
        first = np.argmax(inside, axis=1)
        hi = self._first_crossing(tol, grid[np.maximum(first - 1, 0)], grid[first])
        times = np.where(hit, hi, 0.0)
        times[hit & (first == 0)] = self.t0
        if not hit.all():
            times[~hit] = self._closest_time()
        tau = np.maximum(times - self.t_s, 1e-9)
        rel = self.plan.position(times) - self.x_d
        return times, _reach_offset(rel, tau, self.drone) / tau[:, None], ~hit

    def _first_crossing(self, tol: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """
        Root of distance(t) = tol in [lo, hi] (outside at lo, inside at hi).

        Illinois-type regula falsi, vectorised over the tolerances: superlinear where the
        distance is smooth, never leaving the bracket where it has a kink; it stops once
        every bracket is narrower than 1e-12 s or the distance is within 1e-9 m of tol.
        """
        a, b = lo, hi
        fa = self._distance(a) - tol          # > 0: outside
        fb = self._distance(b) - tol          # <= 0: inside
        true_fb = fb
        last = np.zeros(tol.shape, dtype=int)   # +1: b moved last, -1: a moved last
        for _ in range(_MAX_ITERATIONS):
            done = (b - a <= 1e-12) | (np.abs(true_fb) <= 1e-9)
            if np.all(done):
                break
            c = np.clip(b - fb * (b - a) / np.where(done, -1.0, fb - fa), a, b)
            fc = self._distance(c) - tol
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

    def _closest_time(self) -> float:
        """Time of least envelope distance (cached)."""
        if self._closest is None:
            grid, dist = self._distance_grid()
            self._closest = least_on_grid(self._distance, grid, dist)[0]
        return self._closest


def least_on_grid(f: Callable[[np.ndarray], np.ndarray], grid: np.ndarray,
                  values: np.ndarray) -> tuple[float, float]:
    """
    Return ``(t, f(t))`` at the least value of ``f``: the grid minimum, refined by zooming in.

    Each round evaluates 65 points across the bracket around the best point so far and
    keeps the two sub-steps beside the new best: the bracket shrinks 32-fold per round, from
    two grid steps to 1e-7 of one in five vectorised calls of ``f``.
    """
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


def _collision_times(plan: FlightPlan, t_s: float, t0: float, x_d: np.ndarray, speed: float,
                     tol: np.ndarray, horizon: float) -> np.ndarray:
    """
    Earliest root of |X_CA(t) - x_d| = speed (t - t_s) + L in (t0, horizon], or nan.

    One quartic per (CA segment, tolerance), all solved in one batch: a waypoint plan has
    one segment per waypoint, so no Python loop over segments.
    """
    traj = plan.trajectory
    ends = np.append(traj.start_times[1:], np.inf)
    lo = np.maximum(t0, traj.start_times)
    hi = np.minimum(ends, horizon)
    live = hi > lo
    if not np.any(live):
        return np.full(tol.shape, np.nan)
    start = traj.start_times[live]
    d0 = traj.positions[live] - x_d                             # (K, 3)
    v0, a = traj.velocities[live], traj.accelerations[live]
    c = speed * (start - t_s)[:, None] + tol[None, :]           # (K, M)
    coeffs = np.empty(c.shape + (5,))
    coeffs[..., 0] = (np.einsum('ki,ki->k', a, a) / 4.0)[:, None]
    coeffs[..., 1] = np.einsum('ki,ki->k', v0, a)[:, None]
    coeffs[..., 2] = (np.einsum('ki,ki->k', v0, v0) + np.einsum('ki,ki->k', d0, a)
                      - speed ** 2)[:, None]
    coeffs[..., 3] = 2.0 * np.einsum('ki,ki->k', d0, v0)[:, None] - 2.0 * speed * c
    coeffs[..., 4] = np.einsum('ki,ki->k', d0, d0)[:, None] - c ** 2
    roots = _real_roots(coeffs.reshape(-1, 5)).reshape(c.shape + (4,)) + start[:, None, None]
    inside = (roots > lo[live][:, None, None]) & (roots <= hi[live][:, None, None])
    first = np.min(np.where(inside, roots, np.inf), axis=(0, 2))   # earliest over segments
    return np.where(np.isfinite(first), first, np.nan)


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
    h = rel[..., :2]
    hn = np.linalg.norm(h, axis=-1, keepdims=True)
    reach = np.minimum(hn, drone.speed * tau[..., None])
    hor = np.divide(h * reach, hn, out=np.zeros_like(h), where=hn > 0)
    vert = np.clip(rel[..., 2], -drone.max_descent_rate * tau, drone.max_climb_rate * tau)
    return np.concatenate((hor, vert[..., None]), axis=-1)
