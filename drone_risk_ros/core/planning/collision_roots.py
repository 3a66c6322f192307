"""
The collision-course equation solved exactly: one quartic per CA segment and tolerance.

``|X_CA(t) - X_D| = V (t - t_s) + L``: on a segment of constant acceleration ``X_CA`` is
quadratic in time, so squaring gives a quartic in the segment's local time.  Its real roots
are bracketed between the real roots of its derivative (recursively) and bisected to the
last bit, then polished by Newton steps, in a numba kernel over all segments and
tolerances.  The quartics' terms that do not depend on L are computed once per sighting,
for batches of at most QUARTIC_BLOCK segments (:class:`CollisionQuartics`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..jit import kernel
from ..vehicles.flight_plan import FlightPlan

QUARTIC_BLOCK = 65536  # segments whose L-free terms are held per batch: bounds memory


class SegmentQuartics(NamedTuple):
    """The L-independent part of a batch of segments' quartics, one row per segment."""

    lo: np.ndarray          # (K,) the window searched on the segment: (lo, hi]
    hi: np.ndarray          # (K,)
    start: np.ndarray       # (K,) the segment's start time
    reach: np.ndarray       # (K,) speed * (start - t_s): the reach at the segment's start
    fixed: np.ndarray       # (K, 3) the coefficients of t^4, t^3, t^2
    linear: np.ndarray      # (K,) the L-free part of the coefficient of t
    constant: np.ndarray    # (K,) the L-free part of the constant coefficient


class CollisionQuartics:
    """The collision-course quartics of one sighting, over the CA segments that matter."""

    def __init__(self, plan: FlightPlan, t_s: float, t0: float, x_d: np.ndarray,
                 speed: float, horizon: float):
        traj = plan.trajectory
        ends = np.append(traj.start_times[1:], np.inf)
        self._lo = np.maximum(t0, traj.start_times)
        self._hi = np.minimum(ends, horizon)
        self._live = np.flatnonzero(self._hi > self._lo)
        self._traj, self._t_s, self._x_d, self._speed = traj, t_s, x_d, float(speed)
        self._batches: list[SegmentQuartics] | None = None

    def first_roots(self, tol: np.ndarray) -> np.ndarray:
        """
        Earliest root of |X_CA(t) - x_d| = speed (t - t_s) + L in (t0, horizon], or nan.

        One quartic per (CA segment, tolerance), solved in one kernel call per batch of
        segments: a waypoint plan has one segment per waypoint.
        """
        tol = np.ascontiguousarray(tol, dtype=float)
        first = np.full(tol.shape, np.inf)
        for part in self._batched():
            _first_roots(tol, part, self._speed, first)
        return np.where(np.isfinite(first), first, np.nan)

    def _batched(self) -> list[SegmentQuartics]:
        """Return the batches of QUARTIC_BLOCK segments, their L-free terms (cached)."""
        if self._batches is None:
            live, size = self._live, QUARTIC_BLOCK
            self._batches = [self._quartics(live[b:b + size])
                             for b in range(0, len(live), size)]
        return self._batches

    def _quartics(self, k: np.ndarray) -> SegmentQuartics:
        """Return the L-independent terms of segments ``k``'s quartics."""
        traj, speed = self._traj, self._speed
        start = traj.start_times[k]
        d0 = traj.positions[k] - self._x_d                          # (K, 3)
        v0, a = traj.velocities[k], traj.accelerations[k]
        fixed = np.empty((len(k), 3))
        fixed[:, 0] = np.einsum('ki,ki->k', a, a) / 4.0
        fixed[:, 1] = np.einsum('ki,ki->k', v0, a)
        fixed[:, 2] = (np.einsum('ki,ki->k', v0, v0) + np.einsum('ki,ki->k', d0, a)
                       - speed ** 2)
        return SegmentQuartics(
            self._lo[k], self._hi[k], start, speed * (start - self._t_s), fixed,
            2.0 * np.einsum('ki,ki->k', d0, v0), np.einsum('ki,ki->k', d0, d0))


@kernel
def _first_roots(tol, quartics, speed, first):
    """
    Lower ``first[m]`` to the earliest root in its window of any segment's quartic for L_m.

    ``quartics`` as :class:`SegmentQuartics` holds them (one row per segment).
    """
    lo, hi, start, reach, fixed, linear, constant = quartics
    coeffs, monic, roots = np.empty(5), np.empty(5), np.empty(4)
    for k in range(start.size):
        for m in range(tol.size):
            c = reach[k] + tol[m]
            for j in range(3):          # (loops, not slice assignments: see _monic_roots)
                coeffs[j] = fixed[k, j]
            coeffs[3] = linear[k] - 2.0 * speed * c
            coeffs[4] = constant[k] - c * c
            for j in range(real_roots(coeffs, monic, roots)):
                t = roots[j] + start[k]
                if lo[k] < t <= hi[k] and t < first[m]:
                    first[m] = t


@kernel
def real_roots(coeffs, monic, roots):
    """
    Put the real roots of ``coeffs`` (degree <= 4, highest first) in ``roots``; their count.

    Leading coefficients below 1e-14 of the largest are dropped (constant-velocity
    segments give quadratics); the rest is made monic in ``monic``.  Each monotone piece
    between the derivative's real roots holds at most one root, bracketed and bisected to
    the last bit; a derivative root where the polynomial only touches 0 within the
    rounding of a double root (what eigenvalue solvers return as a complex pair with an
    imaginary part below 1e-6 of 1 + its real part) counts as a root.  Every bisected root
    then gets three Newton steps on the monic polynomial, kept where they stay on its piece
    (near a double root they may not).
    """
    scale = 0.0
    for j in range(5):
        scale = max(scale, abs(coeffs[j]))
    scale = scale if scale > 0.0 else 1.0
    lead = 4
    for j in range(5):
        if abs(coeffs[j] / scale) > 1e-14:
            lead = j
            break
    degree = 4 - lead
    if degree == 0:
        return 0
    top = coeffs[lead] / scale
    for j in range(degree + 1):
        monic[j] = (coeffs[lead + j] / scale) / top
    return _monic_roots(monic, degree, roots, True)


@kernel
def _value(p, degree, x):
    """Return the monic polynomial ``p`` of ``degree`` and its derivative at ``x`` (Horner)."""
    value, slope = p[0], 0.0
    for j in range(1, degree + 1):
        slope = slope * x + value
        value = value * x + p[j]
    return value, slope


@kernel
def _polished(p, degree, r):
    """Return ``r`` after three Newton steps on ``p`` (none where the slope is 0)."""
    for _ in range(3):
        value, slope = _value(p, degree, r)
        r = r - (value / slope if slope != 0.0 else 0.0)
    return r


@kernel
def _monic_roots(p, degree, roots, polish):
    """
    Put the real roots of the monic ``p`` in ``roots``, increasing; return their count.

    From the highest derivative down: the real roots of each (monic) derivative are the
    ends of the next one's monotone pieces.  ``polish``: the bisected roots of ``p`` get
    Newton steps (see :func:`real_roots`).  (A loop: numba's cache fails on recursion.)
    Loops, not slice assignments (numba's compile those with its error messages, seconds),
    np.empty, not np.zeros (entries 0 to j of row j are all that is read, all written),
    and n not a literal 1 at first (a second _pieces_roots compiled for it).
    """
    chain = np.empty((degree + 1, degree + 1))     # row j: the derivative of degree j
    for i in range(degree + 1):
        chain[degree, i] = p[i]
    for j in range(degree, 1, -1):
        for i in range(j):
            chain[j - 1, i] = chain[j, i] * (j - i) / j
    ends = np.empty(degree + 1)
    ends[1] = -chain[1, 1]
    n = np.int64(1)
    for j in range(2, degree + 1):
        n = _pieces_roots(chain[j], j, ends, n, roots, polish and j == degree)
        for i in range(n):
            ends[1 + i] = roots[i]
    if degree == 1:
        roots[0] = ends[1]
    return n


@kernel
def _pieces_roots(p, degree, ends, n, roots, polish):
    """
    Put the roots of ``p`` on its monotone pieces in ``roots``; return their count.

    The pieces run between ``ends[1:n + 1]``, the real roots of its derivative, from and
    to the Cauchy bound of its roots.
    """
    bound = 1.0
    for j in range(1, degree + 1):
        bound = max(bound, 1.0 + abs(p[j]))          # Cauchy: every root within it
    ends[0], ends[n + 1] = -bound, bound
    count = 0
    for i in range(n + 1):
        a, b = ends[i], ends[i + 1]
        fa, fb = _value(p, degree, a)[0], _value(p, degree, b)[0]
        if fa == 0.0 or (fa > 0.0) != (fb > 0.0) and fb != 0.0:
            root = _bisected(p, degree, a, b, fa)
            polished = _polished(p, degree, root) if polish else root
            roots[count] = polished if a <= polished <= b else root
            count += 1
        elif i < n and fb != 0.0 and _touches(p, degree, b):
            roots[count] = b
            count += 1
    return count


@kernel
def _touches(p, degree, x):
    """Whether ``p`` touches 0 at its derivative's root ``x`` within a double root's rounding."""
    value = _value(p, degree, x)[0]
    curvature = 0.0                                    # p''(x) / 2
    for j in range(degree - 1):
        curvature = curvature * x + p[j] * (degree - j) * (degree - j - 1) / 2.0
    # Near x, p = value + curvature z^2: a pair of roots x +- i sqrt(value / curvature).
    if curvature == 0.0 or (value > 0.0) != (curvature > 0.0):
        return False
    return math.sqrt(value / curvature) <= 1e-6 * (1.0 + abs(x))


@kernel
def _bisected(p, degree, a, b, fa):
    """Return the root of ``p`` in [a, b] (a sign change from ``fa`` at ``a``), to the bit."""
    if fa == 0.0:
        return a
    for _ in range(2100):
        m = 0.5 * (a + b)
        if not a < m < b:
            break
        fm = _value(p, degree, m)[0]
        if fm == 0.0:
            return m
        if (fm > 0.0) == (fa > 0.0):
            a, fa = m, fm
        else:
            b = m
    return a if abs(fa) <= abs(_value(p, degree, b)[0]) else b
