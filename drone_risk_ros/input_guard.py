"""
Acceptance rules for sightings and flight plans: pure Python, no rclpy.

Every input the node gets is checked here before it can touch the model state (covariances by
the core's own rules, so the node refuses what a scenario file could not give). A refused
input yields a :class:`Refusal` with a short machine-readable ``reason`` (the key under which the
node counts it in its diagnostics) and a human-readable ``detail`` (for the throttled warning).
Times are integer nanoseconds of ROS time, so the checks are exact and do not depend on the
wall clock: the caller passes the node clock's ``now``.
"""

from dataclasses import dataclass
import math
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from .core.scenario import check_covariance as core_check_covariance
from .core.scenario import ScenarioError

NS_PER_S = 1_000_000_000

#: Why a sighting can be refused, in the order the checks run.
SIGHTING_REASONS: Tuple[str, ...] = (
    'wrong_frame',        # header.frame_id is not the node's frame_id
    'non_finite',         # NaN or Inf in the position
    'absurd_coordinate',  # |coordinate| above input.max_abs_coordinate
    'bad_covariance',     # not what a scenario file may give (finite, symmetric, PSD, ...)
    'no_clock',           # the node clock reads 0 (use_sim_time before the first /clock)
    'out_of_order',       # stamp not newer than the last accepted sighting
    'future',             # stamp more than input.max_future ahead of the node clock
    'stale',              # stamp more than input.stale_after behind the node clock
    'no_flight_plan',     # no flight plan yet and no default flight plan
    'beyond_horizon',     # the sighting is at or after the end of the assessment horizon
)

#: Why a flight plan (nav_msgs/Path) can be refused.
PLAN_REASONS: Tuple[str, ...] = (
    'plan_wrong_frame',         # header.frame_id (or a pose's) is not the node's frame_id
    'plan_empty',               # fewer than two poses
    'plan_non_finite',          # NaN or Inf in a position
    'plan_absurd_coordinate',   # |coordinate| above input.max_abs_coordinate
    'plan_non_monotonic',       # pose stamps do not increase strictly
    'plan_rejected',            # the core refused the resulting scenario
)

REASONS: Tuple[str, ...] = SIGHTING_REASONS + PLAN_REASONS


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


def seconds(ns: int) -> float:
    """Nanoseconds to seconds."""
    return ns / NS_PER_S


def _check_frame(frame_id: str, limits: GuardLimits, reason: str) -> Optional[Refusal]:
    if frame_id != limits.frame_id:
        return Refusal(reason, f'frame {frame_id!r} is not {limits.frame_id!r}')
    return None


def _check_positions(positions: np.ndarray, limits: GuardLimits,
                     non_finite: str, absurd: str) -> Optional[Refusal]:
    if not np.all(np.isfinite(positions)):
        return Refusal(non_finite, f'position has NaN or Inf: {positions.tolist()}')
    biggest = float(np.max(np.abs(positions))) if positions.size else 0.0
    if biggest > limits.max_abs_coordinate:
        return Refusal(absurd, f'|coordinate| {biggest:g} m exceeds '
                               f'{limits.max_abs_coordinate:g} m')
    return None


def check_covariance(covariance: np.ndarray) -> Optional[str]:
    """Return why a 3x3 position covariance is unusable (the core's rules), or None."""
    try:
        core_check_covariance(np.asarray(covariance, dtype=float), 'covariance')
    except ScenarioError as exc:
        return str(exc)
    return None


def check_sighting(limits: GuardLimits, frame_id: str, stamp_ns: int, now_ns: int,
                   position: Sequence[float], covariance: Optional[np.ndarray] = None,
                   last_accepted_ns: Optional[int] = None, liftoff_ns: Optional[int] = None,
                   horizon: Optional[float] = None) -> Optional[Refusal]:
    """
    Check one sighting; return None when it is acceptable.

    ``liftoff_ns`` is the liftoff time of the flight plan in force (None: no plan at all);
    ``horizon`` the end of the assessment in s since liftoff (None: unbounded).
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
                                       f'last accepted {seconds(last_accepted_ns):.9f} s')
    ahead = seconds(stamp_ns - now_ns)
    if ahead > limits.max_future:
        return Refusal('future', f'stamp is {ahead:.3f} s ahead of the clock '
                                 f'(limit {limits.max_future:g} s)')
    if -ahead > limits.stale_after:
        return Refusal('stale', f'stamp is {-ahead:.3f} s old (limit {limits.stale_after:g} s)')
    if liftoff_ns is None:
        return Refusal('no_flight_plan', 'no flight plan received and no default flight plan')
    if horizon is not None:
        return check_horizon(seconds(stamp_ns - liftoff_ns), horizon)
    return None


def check_horizon(t: float, horizon: float) -> Optional[Refusal]:
    """Refuse a sighting at ``t`` s since liftoff that is not before the ``horizon``."""
    if not t < horizon:
        return Refusal('beyond_horizon', f'sighting at t = {t:.3f} s is not before the '
                                         f'horizon {horizon:g} s')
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
    steps = np.diff(np.asarray(stamps_ns, dtype=np.int64))
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        return Refusal('plan_non_monotonic', f'pose {k} stamp does not come after pose {k - 1}')
    return None


class InputGuard:
    """The checks above with the state they need: last accepted stamp and refusal counts."""

    def __init__(self, limits: GuardLimits) -> None:
        """Start with no accepted sighting and all counts at zero."""
        self.limits = limits
        self.last_accepted_ns: Optional[int] = None
        self.accepted = 0
        self.counts: Dict[str, int] = dict.fromkeys(REASONS, 0)

    def sighting(self, frame_id: str, stamp_ns: int, now_ns: int, position: Sequence[float],
                 covariance: Optional[np.ndarray] = None, liftoff_ns: Optional[int] = None,
                 horizon: Optional[float] = None) -> Optional[Refusal]:
        """Check a sighting; count a refusal, or remember the stamp of an accepted one."""
        refusal = check_sighting(self.limits, frame_id, stamp_ns, now_ns, position, covariance,
                                 self.last_accepted_ns, liftoff_ns, horizon)
        if refusal is None:
            self.last_accepted_ns = stamp_ns
            self.accepted += 1
        else:
            self.count(refusal.reason)
        return refusal

    def flight_plan(self, frame_id: str, pose_frame_ids: Sequence[str],
                    stamps_ns: Sequence[int], positions: np.ndarray) -> Optional[Refusal]:
        """Check a flight plan; count a refusal."""
        refusal = check_flight_plan(self.limits, frame_id, pose_frame_ids, stamps_ns, positions)
        if refusal is not None:
            self.count(refusal.reason)
        return refusal

    def count(self, reason: str) -> None:
        """Count one refusal (also for reasons decided elsewhere, e.g. 'plan_rejected')."""
        self.counts[reason] = self.counts.get(reason, 0) + 1

    @property
    def refused(self) -> int:
        """Total number of refused inputs."""
        return sum(self.counts.values())

    def staleness(self, now_ns: int) -> float:
        """Age in s of the latest accepted sighting on the node clock (NaN: none yet)."""
        if self.last_accepted_ns is None:
            return math.nan
        return seconds(now_ns - self.last_accepted_ns)
