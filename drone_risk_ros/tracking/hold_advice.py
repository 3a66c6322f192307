"""
Departure hold advice: the combined peak risk of the drones as a function of a liftoff delay.

A departure held ``d`` s lifts off ``d`` s later, so a fix stamped ``s`` is the same fix seen
at ``t = (s - liftoff_ns) / 1e9 - d`` s relative to the plan (earlier in the plan, the later
the liftoff). For each delay, each fix is the sighting of that time, assessed as
``drone-risk assess`` would assess it alone, and the delay's peak is the peak of the
tracks' combination (``core.combine``): exactly what the node would publish as its combined
peak, had the plan's liftoff been ``d`` s later. All tracks x delays go to the core in one
batched call (``core.combined_peaks``) against the one flight plan, sharing its
precomputation. The advised delay is the earliest whose peak is below ``off_threshold``.

What the advice assumes: the drones' latest fixes, each drone flying its worst-case courses
from its fix (the core's planning), and no further sighting. A new fix, plan or parameter
changes it; it is only as good as its fixes are recent. Under these assumptions a hold gives
a drone more time to reach the climb-out, so the peak often grows with the delay; it falls
only where the drone's position error spreads faster than its reach closes in (a small
collision zone, a large diffusion), and it need not fall steadily: a later delay than the
advised one may be above the threshold again (``peaks`` shows it).

A delay at which some fix cannot be assessed has no peak (NaN) and is never advised: the
shifted fix is at or after the horizon (a fix stamped after the plan's end at a small
delay), its series from there has no sample before the horizon, its work exceeds the core's
limits (a long delay with a fine time step: the samples before liftoff count), or the core
raised on it. "Could not assess" is not "no risk". ``reasons`` says why per delay. With no
fixes at all there is no drone to fear: every peak is 0 and the advice is no delay.
"""

from dataclasses import dataclass
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .fix_assessment import make_sighting
from .input_guard import check_horizon
from .input_guard import check_work
from .stamps import seconds_since
from .track_table import Fix
from ..core import Assessor
from ..core import combined_peaks
from ..core import Scenario
from ..core import Sighting

#: The longest hold advised on (s): Frankfurt's default suspension after a sighting is 30 min.
MAX_HOLD_DELAY = 3600.0
#: The most steps of one advice (delays: one more, 0 included): the core's work is tracks x
#: delays updates per advice (an hour in 10 s steps, 6 min in 1 s steps).
MAX_HOLD_STEPS = 360
#: The bounds of ``hold.period`` (s): how often the advice may be recomputed at most.
MIN_HOLD_PERIOD = 0.1
MAX_HOLD_PERIOD = 3600.0
DEFAULT_MAX_DELAY = 300.0
DEFAULT_STEP = 10.0
DEFAULT_PERIOD = 1.0
#: A multiple of the step within this fraction of a step above max_delay counts as at it.
_SNAP = 1e-9


def _steps(max_delay: float, step: float) -> float:
    """Return how many steps of ``step`` fit from 0 to ``max_delay`` (a float: may be inf)."""
    return math.floor(max_delay / step + _SNAP)


def check_hold(max_delay: float, step: float, period: float) -> Optional[str]:
    """Return why the hold parameters are unusable (one line), or None when they are fine."""
    for name, value, low, high, low_open in (
            ('hold.max_delay', max_delay, 0.0, MAX_HOLD_DELAY, False),
            ('hold.step', step, 0.0, MAX_HOLD_DELAY, True),
            ('hold.period', period, MIN_HOLD_PERIOD, MAX_HOLD_PERIOD, False)):
        try:
            x = float(value)
        except (TypeError, ValueError):
            return f'{name}: must be a number of seconds (got {value!r})'
        above_low = x > low if low_open else x >= low
        if not (math.isfinite(x) and above_low and x <= high):
            return (f'{name}: must be {">" if low_open else ">="} {low:g} and <= {high:g} s '
                    f'(got {value!r})')
    if _steps(float(max_delay), float(step)) > MAX_HOLD_STEPS:
        return (f'hold.step: {float(max_delay):g} s in steps of {float(step):g} s is more than '
                f'{MAX_HOLD_STEPS} steps: raise hold.step or lower hold.max_delay')
    return None


def hold_delays(max_delay: float, step: float) -> np.ndarray:
    """
    Return the delays (s) ``k * step`` from 0 up to ``max_delay``.

    A multiple within 1e-9 of a step above ``max_delay`` is taken as ``max_delay``. Raises
    ValueError with :func:`check_hold`'s reason for values it refuses.
    """
    why = check_hold(max_delay, step, DEFAULT_PERIOD)
    if why is not None:
        raise ValueError(why)
    delays = float(step) * np.arange(_steps(float(max_delay), float(step)) + 1, dtype=float)
    return np.minimum(delays, float(max_delay))


@dataclass(frozen=True)
class HoldAdvice:
    """The combined peak at each delay, the advised delay and the fixes it rests on."""

    delays: np.ndarray      # (N,) s
    peaks: np.ndarray       # (N,) combined peak probability; NaN: not assessed (see reasons)
    advised: Optional[float]    # earliest delay with peak < off_threshold; None: none
    fixes: Tuple[Tuple[str, int], ...]     # (track id, stamp_ns), in the order given
    reasons: Tuple[str, ...] = ()   # per delay: '' assessed, else why its peak is NaN


def advise_hold(assessor: Assessor, liftoff_ns: int, fixes: Sequence[Tuple[str, Fix]],
                delays: np.ndarray, off_threshold: float) -> HoldAdvice:
    """Return the hold advice of the fixes against the assessor's plan (see the module)."""
    delays = np.asarray(delays, dtype=float).reshape(-1)
    if not np.all(np.isfinite(delays) & (delays >= 0.0)):
        raise ValueError(f'delays must be finite and >= 0 (got {delays.tolist()})')
    rests_on = tuple((track_id, int(fix.stamp_ns)) for track_id, fix in fixes)
    if not fixes:
        peaks = np.zeros(len(delays))
        reasons = ('',) * len(delays)
    else:
        peaks, reasons = _peaks(assessor, liftoff_ns, [f for _, f in fixes], delays)
    below = np.flatnonzero(peaks < off_threshold)      # NaN is never below
    advised = float(delays[below[0]]) if below.size else None
    return HoldAdvice(delays, peaks, advised, rests_on, tuple(reasons))


def _peaks(assessor: Assessor, liftoff_ns: int, fixes: Sequence[Fix],
           delays: np.ndarray) -> Tuple[np.ndarray, List[str]]:
    """Return the combined peak at each delay (NaN: not assessed) and why not ('')."""
    scenario = assessor.scenario
    default_cov = scenario.drone.sighting_covariance
    since = [seconds_since(f.stamp_ns, liftoff_ns) for f in fixes]
    groups: List[List[Sighting]] = []
    reasons: List[str] = []
    for d in delays:
        times = [t - d for t in since]
        reasons.append(_refusal(scenario, times))
        groups.append([] if reasons[-1] else
                      [make_sighting(t, f.position, f.covariance, default_cov)
                       for t, f in zip(times, fixes)])
    chosen = [k for k, why in enumerate(reasons) if not why]
    peaks = np.full(len(delays), np.nan)
    for k, (value, why) in zip(chosen, _group_peaks(assessor, [groups[k] for k in chosen])):
        peaks[k], reasons[k] = value, why
    return peaks, [f'delay {d:g} s: {why}' if why else '' for d, why in zip(delays, reasons)]


def _refusal(scenario: Scenario, times: Sequence[float]) -> str:
    """Return why some of a delay's shifted fixes cannot be assessed ('' when all can)."""
    for t in times:
        refusal = check_horizon(t, scenario.horizon)
        why = refusal.detail if refusal is not None else check_work(scenario, t)
        if why:
            return why
    return ''


def _group_peaks(assessor: Assessor, groups: List[List[Sighting]]) -> List[Tuple[float, str]]:
    """Return each group's combined peak and '' (NaN and why where it has none)."""
    try:
        peaks = combined_peaks(assessor, groups)
    except Exception:  # noqa: B902 - found again below, delay by delay
        peaks = None
    out = []
    for k, group in enumerate(groups):
        try:
            peak = peaks[k] if peaks is not None else combined_peaks(assessor, [group])[0]
        except Exception as exc:  # noqa: B902 - the node must survive any input
            out.append((math.nan, f'the core failed on it: {exc!r}'))
            continue
        if peak.probability is None:
            out.append((math.nan, 'a shifted fix has no output sample before the horizon'))
        else:
            out.append((peak.probability, ''))
    return out
