"""
Monte-Carlo estimate of the collision probability (paper Section 4.1, Table 3).

An independent check of :func:`.assessment.assess`: instead of the closed-form Gaussian
relative position, whole noisy paths of both vehicles are sampled from the stochastic
model of the paper's Sec. 3.1-3.2 (each vehicle's error: an initial covariance plus
Brownian motion in its own axes), and the hits in the collision cylinder (``|dxy| <= r``
and ``|dz| <= h/2``, ``d = CA - drone``) are counted at each output time of ``assess``.

Model as sampled.  Each vehicle's error is ``e0 + sum of increments``.  ``e0 ~ N(0, C0)``
is drawn when its noise starts: the CA's at liftoff (``aircraft.initial_covariance``),
the drone's at each sighting (the sighting's covariance); a new sighting starts a fresh
drone error, as the analytic series re-plans from it.  Increments are drawn on the union
of the output times and the trajectory segment boundaries: over ``[t_a, t_b]`` on one
segment (constant heading ``theta``) the increment is
``R(theta) diag(sqrt(S(t_b) - S(t_a))) z``, ``z ~ N(0, I)``, with ``S`` the model's
body-axis variance.  That is exact, not an Euler step: ``S`` is the integral of the
diffusion.  Each sample draws its drone course uniformly among the planned ones (per
sighting) with the probability of its weight, which estimates the weighted mean over the
courses that the analytic series is (paper Eq. 19 for equal weights).  P = 0
before liftoff, as in the analytic series.

Independence.  Shared with the analytic path, on purpose, because they *define* the model:
the planning (the courses in ``assess(scenario).updates``), the nominal trajectories
(:mod:`.trajectory`: positions, ``distance_flown``, ``headings``, ``piecewise_velocity``),
``body_variance`` and ``rotations`` (:mod:`.diffusion`).  Not shared: the covariance sums
and their rotations (``noise_covariance``, ``straight_leg_covariance``), the sum of the two
vehicles' covariances, ``P_V`` and ``P_H``.  The increments are summed path by path and the
two vehicles are sampled separately, so "both terms add" (paper Eq. 16; the minus of Eq. 18
is a typo) is checked, not assumed.

Cost: six standard normals per sample and grid time (the bulk of the time); memory is a
few dozen vectors of ``chunk`` samples, whatever the number of output times.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable

import numpy as np

from .assessment import assess, Assessment
from ..scenario.limits import MAX_MC_SAMPLES
from ..scenario.model import Scenario
from ..vehicles.diffusion import Diffusion, rotations
from ..vehicles.trajectory import constant_velocity, PiecewiseTrajectory

DEFAULT_CHUNK = 16384

# Called at output time index k with the sampled relative positions CA - drone, (3, n).
Sink = Callable[[int, np.ndarray], None]


@dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """MC estimate on the output times of ``assess``, with its binomial standard error."""

    t: np.ndarray
    probability: np.ndarray
    standard_error: np.ndarray     # sqrt(p (1 - p) / samples) of the estimate p
    samples: int
    seconds: float                 # wall time of the call


def monte_carlo(scenario: Scenario, samples: int, seed: int = 0, chunk: int = DEFAULT_CHUNK,
                assessment: Assessment | None = None) -> MonteCarloResult:
    """
    Estimate P(t) from ``samples`` sampled paths of both vehicles.

    The planned courses come from ``assessment`` (``assess(scenario)``, computed here when
    not given).  numpy PCG64 seeded with ``seed``; the samples depend on ``seed`` and on
    ``chunk``, the number of samples per vectorised pass.
    """
    begin = time.perf_counter()
    if not 1 <= samples <= MAX_MC_SAMPLES:
        raise ValueError(f'samples: must be from 1 to {MAX_MC_SAMPLES} (got {samples})')
    if assessment is None:
        assessment = assess(scenario)
    sim = _Simulation(scenario, assessment)
    hits = np.zeros(len(sim.t), dtype=np.int64)
    r2 = scenario.collision_zone.radius ** 2
    half = 0.5 * scenario.collision_zone.height

    def count(k: int, rel: np.ndarray) -> None:
        horizontal = rel[0] * rel[0]
        horizontal += rel[1] * rel[1]
        inside = horizontal <= r2
        inside &= np.abs(rel[2]) <= half
        hits[k] += np.count_nonzero(inside)

    rng = np.random.Generator(np.random.PCG64(seed))
    for n in _chunks(samples, chunk):
        sim.run(n, rng, count, sim.t >= 0.0)
    p = hits / samples
    return MonteCarloResult(sim.t, p, np.sqrt(p * (1.0 - p) / samples), int(samples),
                            time.perf_counter() - begin)


def relative_positions(scenario: Scenario, samples: int, indices: np.ndarray, seed: int = 0,
                       chunk: int = DEFAULT_CHUNK, assessment: Assessment | None = None
                       ) -> np.ndarray:
    """
    Sample relative positions CA - drone at output times ``t[indices]``: (samples, K, 3).

    The same paths as :func:`monte_carlo` with the same seed and chunk; for checking the
    sampled moments against the analytic mean and covariance.  Before liftoff the CA's
    error is 0 (its noise and ``e0`` start at liftoff).
    """
    if assessment is None:
        assessment = assess(scenario)
    sim = _Simulation(scenario, assessment)
    indices = np.asarray(indices, dtype=int)
    slot = np.full(len(sim.t), -1)
    slot[indices] = np.arange(len(indices))
    out = np.empty((len(indices), 3, samples))
    done = 0

    def keep(k: int, rel: np.ndarray) -> None:
        out[slot[k], :, done:done + rel.shape[1]] = rel

    rng = np.random.Generator(np.random.PCG64(seed))
    for n in _chunks(samples, chunk):
        sim.run(n, rng, keep, slot >= 0)
        done += n
    return out.transpose(2, 0, 1)


def _chunks(samples: int, chunk: int) -> list[int]:
    chunk = max(int(chunk), 1)
    full, rest = divmod(int(samples), chunk)
    return [chunk] * full + ([rest] if rest else [])


# --- one vehicle's error ---------------------------------------------------------------

def _factor(cov: np.ndarray) -> np.ndarray:
    """F with F F^T = cov, by eigen-decomposition (singular allowed, rounding clipped)."""
    w, v = np.linalg.eigh(0.5 * (cov + cov.T))
    return v * np.sqrt(np.clip(w, 0.0, None))


def _increment_std(path: PiecewiseTrajectory, model: Diffusion, noise_start: float,
                   grid: np.ndarray) -> np.ndarray:
    """Body-axis std of the increments between consecutive grid times, (G-1, 3)."""
    tau = np.maximum(grid - noise_start, 0.0)
    flown = path.distance_flown(grid) - path.distance_flown(noise_start)
    variance = model.body_variance(tau, flown)
    return np.sqrt(np.clip(np.diff(variance, axis=0), 0.0, None))


def _increment_headings(path: PiecewiseTrajectory, grid: np.ndarray) -> np.ndarray:
    """Heading of the segment that holds each interval between grid times, (G-1,)."""
    k = np.maximum(path.segment_index(0.5 * (grid[1:] + grid[:-1])), 0)
    return path.headings()[k]


class _Process:
    """
    One vehicle's error on grid rows ``first..last``, flying one of M courses.

    One course: the increment ending at a row is ``K @ z`` with ``K = R(theta) diag(std)``.
    Several (planned straight courses, one heading each, drawn per sample): the error is
    summed in body axes (``e0`` too, rotated there) and rotated by each sample's heading
    when it is read.
    """

    def __init__(self, paths: list[PiecewiseTrajectory], model: Diffusion, cov0: np.ndarray,
                 noise_start: float, grid: np.ndarray, first: int, last: int,
                 weights: np.ndarray | None = None):
        self.first, self.last = first, last
        self.weights = None if weights is None else np.asarray(weights, dtype=float)
        self.factor = _factor(np.asarray(cov0, dtype=float))
        rows = grid[first:last + 1]
        self.courses = len(paths)
        std = np.stack([_increment_std(p, model, noise_start, rows) for p in paths], axis=1)
        head = np.stack([_increment_headings(p, rows) for p in paths], axis=1)   # (G-1, M)
        if self.courses == 1:
            self.kernels = rotations(head[:, 0]) * std[:, 0, None, :]          # (G-1, 3, 3)
            return
        if any(p.segment_count != 1 for p in paths):
            raise ValueError('several courses must be straight (one segment each)')
        self.heading = np.array([p.headings()[0] for p in paths])
        self.shared = bool(np.all(np.abs(std - std[:, :1])
                                  <= 1e-12 * np.max(std, axis=1, keepdims=True)))
        self.std = std[:, 0, :, None] if self.shared else std.transpose(0, 2, 1).copy()

    def start(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Draw the courses (if several) and the initial error ``e0``: the state, (3, n)."""
        if self.courses == 1:
            return self.factor @ rng.standard_normal((3, n))
        self.m = rng.choice(self.courses, size=n, p=self.weights / np.sum(self.weights))
        self.cos = np.take(np.cos(self.heading), self.m)
        self.sin = np.take(np.sin(self.heading), self.m)
        self.std_n = np.empty((3, n))
        e0 = self.factor @ rng.standard_normal((3, n))
        # e0 is given in the world frame: keep it in each sample's body axes, R^T e0, so
        # that reading the state (R times it) gives e0 back.
        body = np.empty_like(e0)
        body[0] = self.cos * e0[0] + self.sin * e0[1]
        body[1] = self.cos * e0[1] - self.sin * e0[0]
        body[2] = e0[2]
        return body

    def step(self, state: np.ndarray, row: int, z: np.ndarray, buf: np.ndarray) -> None:
        """Add to ``state`` the increment ``z`` (standard normal) ending at ``first + row``."""
        i = row - self.first - 1
        if self.courses == 1:
            np.matmul(self.kernels[i], z, out=buf)
        elif self.shared:
            np.multiply(z, self.std[i], out=buf)
        else:
            np.take(self.std[i], self.m, axis=1, out=self.std_n)
            np.multiply(z, self.std_n, out=buf)
        state += buf

    def subtract(self, rel: np.ndarray, state: np.ndarray, means: np.ndarray,
                 buf: np.ndarray) -> None:
        """``rel -= nominal position + error``; ``means`` (3, M): the courses' positions."""
        if self.courses == 1:
            rel -= state
            rel -= means
            return
        np.multiply(self.cos, state[0], out=buf[0])
        buf[0] -= self.sin * state[1]
        np.multiply(self.sin, state[0], out=buf[1])
        buf[1] += self.cos * state[1]
        buf[2] = state[2]
        rel -= buf
        np.take(means, self.m, axis=1, out=buf)
        rel -= buf


# --- both vehicles on one time grid ----------------------------------------------------

class _Simulation:
    """The time grid, the CA's and the drones' error processes and nominal positions."""

    def __init__(self, scenario: Scenario, assessment: Assessment):
        t = self.t = assessment.t
        aircraft, drone = scenario.aircraft, scenario.drone
        ca_path = aircraft.flight_plan.trajectory
        events = [t]
        stretches = []
        for update in assessment.updates:
            if len(update.t) == 0:
                continue
            s = update.sighting
            if drone.trajectory is not None:
                paths = [drone.trajectory.path_from(s)]
            else:
                paths = [constant_velocity(s.t, s.position, v)
                         for v in update.courses.velocities]
            # An output time may precede its sighting by rounding (assess allows 1e-9 dt).
            first, last = min(s.t, float(update.t[0])), float(update.t[-1])
            events.append([first])
            events.extend(p.start_times[(p.start_times > first) & (p.start_times < last)]
                          for p in paths)
            stretches.append((update, paths, first, last))
        airborne = len(t) > 0 and t[-1] >= 0.0
        if airborne:
            b = ca_path.start_times
            events.append([0.0])
            events.append(b[(b > 0.0) & (b < t[-1])])
        grid = np.unique(np.concatenate([np.asarray(e, dtype=float) for e in events]))
        self.rows = len(grid)
        self.ca = None
        if airborne:
            self.ca = _Process([ca_path], aircraft.uncertainty, aircraft.initial_covariance,
                               0.0, grid, int(np.searchsorted(grid, 0.0)), self.rows - 1)
        self.ca_mean = aircraft.flight_plan.position(t)[:, :, None]      # (T, 3, 1)
        self.drones = []
        self.drone_of_row = np.full(self.rows, -1)
        self.drone_mean = [np.empty((3, 1))] * len(t)                     # (3, M) each
        for j, (update, paths, first, last) in enumerate(stretches):
            i0, i1 = np.searchsorted(grid, [first, last])
            self.drones.append(_Process(paths, drone.uncertainty, update.sighting.covariance,
                                        update.sighting.t, grid, int(i0), int(i1),
                                        update.weights))
            self.drone_of_row[i0:i1 + 1] = j
            means = np.stack([p.position(update.t) for p in paths], axis=2)   # (T_j, 3, M)
            for k, m in zip(np.searchsorted(t, update.t), means):
                self.drone_mean[k] = m
        self.k_of_row = np.full(self.rows, -1)
        self.k_of_row[np.searchsorted(grid, t)] = np.arange(len(t))

    def run(self, n: int, rng: np.random.Generator, sink: Sink, wanted: np.ndarray) -> None:
        """Simulate ``n`` samples along the grid, calling ``sink`` at the wanted times."""
        ca, drones = self.ca, self.drones
        z = np.empty((3, n))
        buf = np.empty((3, n))
        rel = np.empty((3, n))
        ca_state = np.zeros((3, n))
        d_state = np.zeros((3, n))
        for row, (j, k) in enumerate(zip(self.drone_of_row.tolist(), self.k_of_row.tolist())):
            if ca is not None and row >= ca.first:
                if row == ca.first:
                    ca_state = ca.start(rng, n)
                else:
                    rng.standard_normal(out=z)
                    ca.step(ca_state, row, z, buf)
            if j >= 0:
                d = drones[j]
                if row == d.first:
                    d_state = d.start(rng, n)
                else:
                    rng.standard_normal(out=z)
                    d.step(d_state, row, z, buf)
            if k >= 0 and wanted[k]:
                np.add(ca_state, self.ca_mean[k], out=rel)
                drones[j].subtract(rel, d_state, self.drone_mean[k], buf)
                sink(k, rel)
