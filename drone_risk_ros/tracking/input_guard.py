"""
Acceptance rules for fixes and flight plans: pure Python, no rclpy.

Every input the node gets is checked here before it can touch the model state: covariances
by the scenario file's own rule, work and size by the core's limits, so the node refuses
what a scenario file could not give. A refused input yields a :class:`Refusal` with a short
machine-readable ``reason`` (the key under which the node counts it in its diagnostics) and a
human-readable ``detail`` (for the throttled warning). Times are integer nanoseconds of ROS
time, so the checks are exact and do not depend on the wall clock: the caller passes the
node clock's ``now``.
"""

from dataclasses import dataclass
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np

from .stamps import NS_PER_S
from .stamps import seconds
from ..core import check_work as core_check_work
from ..core import covariance as core_covariance
from ..core import MAX_LIST_ITEMS
from ..core import ScenarioError


#: Why a fix can be refused, in the order the checks run.
SIGHTING_REASONS: Tuple[str, ...] = (
    'no_origin',          # a WGS84 fix (NavSatFix) while the origin parameter is unset
    'no_fix',             # a WGS84 fix whose status says it has none (see tracking.geodetic)
    'too_far',            # a WGS84 fix beyond input.max_origin_distance from the origin
    'wrong_frame',        # header.frame_id is not the node's frame_id
    'non_finite',         # NaN or Inf in the position (or a WGS84 fix's latitude, ...)
    'absurd_coordinate',  # |coordinate| above input.max_abs_coordinate (or a latitude > 90)
    'bad_covariance',     # not what a scenario file may give (finite, bounded, symmetric, PSD)
    'no_clock',           # the node clock reads 0 (use_sim_time before the first /clock)
    'out_of_order',       # stamp not newer than the track's last accepted fix
    'future',             # stamp more than input.max_future ahead of the node clock
    'stale',              # stamp more than input.stale_after behind the node clock
    'beyond_horizon',     # at or after the end of the assessment of the departure in force
    'bad_track_id',       # empty, too long, or the reserved anonymous id on the tracks topic
    'too_many_tracks',    # a new track id while max_tracks tracks are live
    'internal_error',     # the node failed on it (a bug; logged)
)

#: Why a flight plan (nav_msgs/Path or trajectory_msgs/MultiDOFJointTrajectory) can be refused.
PLAN_REASONS: Tuple[str, ...] = (
    'plan_too_large',           # more poses or points than a scenario file may list
    'plan_malformed',           # the message bytes could not be read
    'plan_wrong_frame',         # header.frame_id (or a pose's) is not the node's frame_id
    'plan_inconsistent',        # phases: a point lacks data, the first is not at liftoff, or
                                # an acceleration is not along its velocity
    'plan_empty',               # fewer than two poses or points
    'plan_non_finite',          # NaN or Inf in a position, velocity or acceleration
    'plan_absurd_coordinate',   # |coordinate| above input.max_abs_coordinate
    'plan_non_monotonic',       # stamps or times do not increase strictly
    'plan_discontinuous',       # phases: a phase does not end where the next point starts
    'plan_rejected',            # the core refused the plan with the parameters (reason logged)
    'plan_superseded',          # a newer plan of its topic and aircraft came before it was read
    'plan_bad_aircraft_id',     # phases: the first joint name is empty, too long or not UTF-8
    'too_many_aircraft',        # a new aircraft id while max_aircraft aircraft are live
    'plan_internal_error',      # the node failed on it (a bug; logged)
)

REASONS: Tuple[str, ...] = SIGHTING_REASONS + PLAN_REASONS

#: Phases: the largest distance (m) between a phase's end, flown from its start point, and
#: the next point.
PHASE_POSITION_TOLERANCE = 0.01
#: Phases: the largest sine of the angle between a phase's acceleration and its velocity.
PHASE_ALIGNMENT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class GuardLimits:
    """The node's acceptance limits (parameters ``frame_id`` and ``input.*``)."""

    frame_id: str
    max_future: float           # s
    stale_after: float          # s
    max_abs_coordinate: float   # m


@dataclass(frozen=True)
class Refusal:
    """Why an input was refused."""

    reason: str
    detail: str


def _shown(text: str, limit: int = 64) -> str:
    """Quote a string from a message for a log line, cut to ``limit`` characters."""
    return repr(text[:limit]) + (f'... ({len(text)} characters)' if len(text) > limit else '')


def _check_frame(frame_id: str, limits: GuardLimits, reason: str) -> Optional[Refusal]:
    if frame_id != limits.frame_id:
        return Refusal(reason, f'frame {_shown(frame_id)} is not {limits.frame_id!r}')
    return None


def _check_positions(positions: np.ndarray, limits: GuardLimits,
                     non_finite: str, absurd: str) -> Optional[Refusal]:
    rows = positions.reshape(-1, 3) if positions.size % 3 == 0 else positions.reshape(1, -1)
    bad = np.flatnonzero(~np.all(np.isfinite(rows), axis=1))
    if bad.size:
        where = f' (point {bad[0]} of {len(rows)})' if len(rows) > 1 else ''
        return Refusal(non_finite, f'position has NaN or Inf{where}: {rows[bad[0]].tolist()}')
    biggest = float(np.max(np.abs(positions))) if positions.size else 0.0
    if biggest > limits.max_abs_coordinate:
        return Refusal(absurd, f'|coordinate| {biggest:g} m exceeds '
                               f'{limits.max_abs_coordinate:g} m')
    return None


def check_covariance(covariance: np.ndarray) -> Optional[str]:
    """Return why a 3x3 position covariance is unusable (the scenario file's rule), or None."""
    try:
        core_covariance(np.asarray(covariance, dtype=float).tolist(), 'covariance')
    except ScenarioError as exc:
        return str(exc)
    return None


def check_sighting(limits: GuardLimits, frame_id: str, stamp_ns: int, now_ns: int,
                   position: Sequence[float], covariance: Optional[np.ndarray] = None,
                   last_accepted_ns: Optional[int] = None, liftoff_ns: Optional[int] = None,
                   horizon: Optional[float] = None) -> Optional[Refusal]:
    """
    Check one fix of a track; return None when it is acceptable.

    ``last_accepted_ns`` is the stamp of the track's latest accepted fix; ``liftoff_ns`` the
    liftoff of the departure in force (None: none yet, the fix is kept for when one comes);
    ``horizon`` the end of its assessment in s since liftoff.
    """
    refusal = _check_frame(frame_id, limits, 'wrong_frame')
    if refusal is not None:
        return refusal
    pos = np.asarray(position, dtype=float).reshape(-1)
    refusal = _check_positions(pos, limits, 'non_finite', 'absurd_coordinate')
    if refusal is not None:
        return refusal
    if covariance is not None:
        why = check_covariance(covariance)
        if why is not None:
            return Refusal('bad_covariance', why)
    if now_ns <= 0:
        return Refusal('no_clock', 'the node clock is not running yet (waiting for /clock)')
    if last_accepted_ns is not None and stamp_ns <= last_accepted_ns:
        return Refusal('out_of_order', f'stamp {seconds(stamp_ns):.9f} s is not newer than the '
                                       f"track's last accepted {seconds(last_accepted_ns):.9f} s")
    ahead = seconds(stamp_ns - now_ns)
    if ahead > limits.max_future:
        return Refusal('future', f'stamp is {ahead:.3f} s ahead of the clock '
                                 f'(limit {limits.max_future:g} s)')
    if -ahead > limits.stale_after:
        return Refusal('stale', f'stamp is {-ahead:.3f} s old (limit {limits.stale_after:g} s)')
    if liftoff_ns is not None and horizon is not None:
        return check_horizon(seconds(stamp_ns - liftoff_ns), horizon)
    return None


def check_horizon(t: float, horizon: float) -> Optional[Refusal]:
    """Refuse a fix at ``t`` s since liftoff that is not before the ``horizon``."""
    if not t < horizon:
        return Refusal('beyond_horizon', f'fix at t = {t:.3f} s is not before the '
                                         f'horizon {horizon:g} s')
    return None


def check_plan_size(count: int, end_points: int = 0) -> Optional[Refusal]:
    """
    Refuse a plan of more poses or points than a scenario file may list, before reading it.

    ``end_points`` are the points that are no list item of a scenario file (a plan of
    phases has one point more than phases: its end).
    """
    limit = MAX_LIST_ITEMS + end_points
    if count > limit:
        return Refusal('plan_too_large', f'{count} poses or points (limit {limit})')
    return None


def check_work(scenario: Any, start: float) -> Optional[str]:
    """Return why the core refuses the work of a series from ``start`` (s since liftoff)."""
    try:
        core_check_work(scenario, start)
    except ScenarioError as exc:
        return str(exc)
    return None


def check_flight_plan(limits: GuardLimits, frame_id: str, pose_frame_ids: Sequence[str],
                      stamps_ns: Sequence[int], positions: np.ndarray) -> Optional[Refusal]:
    """
    Check a timed-waypoint flight plan (a Path); return None when it is acceptable.

    Empty pose frame ids mean "the Path's frame" (as in nav_msgs/Path in practice).
    """
    refusal = _check_frame(frame_id, limits, 'plan_wrong_frame')
    if refusal is not None:
        return refusal
    for pose_frame in pose_frame_ids:
        if pose_frame:
            refusal = _check_frame(pose_frame, limits, 'plan_wrong_frame')
            if refusal is not None:
                return refusal
    if len(stamps_ns) < 2:
        return Refusal('plan_empty', f'a flight plan needs at least two poses '
                                     f'(got {len(stamps_ns)})')
    pos = np.asarray(positions, dtype=float)
    refusal = _check_positions(pos, limits, 'plan_non_finite', 'plan_absurd_coordinate')
    if refusal is not None:
        return refusal
    return _check_increasing(stamps_ns, 'pose')


def _check_increasing(stamps_ns: Sequence[int], what: str) -> Optional[Refusal]:
    steps = np.diff(np.asarray(stamps_ns, dtype=np.int64))
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        return Refusal('plan_non_monotonic', f'{what} {k} does not come after {what} {k - 1}')
    return None


def check_phases(limits: GuardLimits, frame_id: str, times_ns: Sequence[int],
                 positions: np.ndarray, velocities: np.ndarray, accelerations: np.ndarray,
                 missing: Sequence[str] = ()) -> Optional[Refusal]:
    """
    Check a flight plan of phases (one point per phase start, one at the end).

    ``times_ns`` are the points' times since liftoff; ``missing`` says which point lacks a
    transform, velocity or acceleration. Speeds may step at a boundary, positions may not:
    each phase, flown from its point with its velocity and constant acceleration, must end
    within PHASE_POSITION_TOLERANCE of the next point.
    """
    refusal = _check_frame(frame_id, limits, 'plan_wrong_frame')
    if refusal is not None:
        return refusal
    if missing:
        return Refusal('plan_inconsistent', missing[0])
    if len(times_ns) < 2:
        return Refusal('plan_empty', f'a plan of phases needs at least two points (a phase '
                                     f'and the end; got {len(times_ns)})')
    p, v, a = (np.asarray(x, dtype=float).reshape(-1, 3)
               for x in (positions, velocities, accelerations))
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
        return Refusal('plan_non_finite', 'a velocity or acceleration has NaN or Inf')
    refusal = _check_positions(p, limits, 'plan_non_finite', 'plan_absurd_coordinate')
    if refusal is None:
        refusal = _check_increasing(times_ns, 'point')
    if refusal is not None:
        return refusal
    if times_ns[0] != 0:
        return Refusal('plan_inconsistent', f'the first point is liftoff: its time_from_start '
                                            f'must be 0 (got {seconds(times_ns[0]):g} s)')
    return _check_phase_kinematics(np.asarray(times_ns, dtype=np.int64), p, v, a)


def _check_phase_kinematics(times_ns: np.ndarray, p: np.ndarray, v: np.ndarray,
                            a: np.ndarray) -> Optional[Refusal]:
    v, a = v[:-1], a[:-1]
    cross = np.linalg.norm(np.cross(a, v), axis=1)
    sizes = np.linalg.norm(a, axis=1) * np.linalg.norm(v, axis=1)
    off = np.flatnonzero(cross > PHASE_ALIGNMENT_TOLERANCE * sizes)
    if off.size:
        return Refusal('plan_inconsistent', f'phase {off[0]}: the acceleration is not along '
                                            'the velocity')
    d = (np.diff(times_ns) / NS_PER_S)[:, None]
    gap = np.linalg.norm(p[:-1] + v * d + 0.5 * a * d * d - p[1:], axis=1)
    bad = np.flatnonzero(~(gap <= PHASE_POSITION_TOLERANCE))
    if bad.size:
        k = int(bad[0])
        return Refusal('plan_discontinuous', f'phase {k} ends {gap[k]:.3g} m from point {k + 1} '
                                             f'(tolerance {PHASE_POSITION_TOLERANCE:g} m)')
    return None


class InputGuard:
    """The acceptance limits and the counts: received, accepted and refused per reason."""

    def __init__(self, limits: GuardLimits) -> None:
        """Start with all counts at zero."""
        self.limits = limits
        self.received = 0
        self.accepted = 0
        self.plans_received = 0
        self.plans_accepted = 0
        self.counts: Dict[str, int] = dict.fromkeys(REASONS, 0)

    def fix(self, refusal: Optional[Refusal]) -> None:
        """Count a received fix: accepted (None) or refused."""
        self.received += 1
        self.accepted += self._accepted(refusal)

    def plan(self, refusal: Optional[Refusal]) -> None:
        """Count a received flight plan: accepted (None) or refused."""
        self.plans_received += 1
        self.plans_accepted += self._accepted(refusal)

    def _accepted(self, refusal: Optional[Refusal]) -> int:
        """Count a refusal under its reason; return 1 for an accepted input, else 0."""
        if refusal is None:
            return 1
        self.counts[refusal.reason] += 1
        return 0
