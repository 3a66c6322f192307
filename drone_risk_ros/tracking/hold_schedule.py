"""
When the node recomputes the departures' hold advice, and what its ``hold_advice`` says.

Pure Python, no rclpy. The advice (:mod:`.hold_advice`) of each departure not yet airborne
is recomputed on a thread of its own, after fixes, plans or parameters changed (or a
departure lifted off or came), at most once per ``hold.period``: :class:`HoldSchedule`
keeps that state under the node's lock. :func:`hold_status` is one departure's status.
"""

import math
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from .diagnostics import ERROR
from .diagnostics import OK
from .diagnostics import WARN
from .fleet import Aircraft
from .hold_advice import HoldAdvice
from .id_lists import stamped_list
from .stamps import stamp_text
from .track_table import Fix
from ..core import DEPARTURE

#: What ``advised_delay`` says when no delay up to ``hold.max_delay`` brings the peak below
#: the alert's off threshold (or none could be assessed).
NO_DELAY = 'none within max_delay'
#: What one advice is computed from: aircraft id, its model, its liftoff, the fixes.
HoldJob = Tuple[str, Any, int, List[Tuple[str, Fix]]]


def waiting_departures(aircraft: Sequence[Aircraft], now_ns: int) -> List[Aircraft]:
    """Return the live departures not yet airborne (node clock before liftoff)."""
    return [a for a in aircraft if a.live and a.kind == DEPARTURE and now_ns < a.start_ns]


#: The hold thread computes at most this share of the time: after an advice that took c s,
#: the next starts no earlier than c / HOLD_DUTY s after the last one started. Its Python
#: parts share the GIL with the worker's, and an advice costs tracks x delays: with many
#: tracks it is refreshed less often than hold.period (``computed_at`` says when), rather
#: than delay the answers to fixes.
HOLD_DUTY = 0.5


class HoldSchedule:
    """Whether the advice is due: something changed, and a period passed since the last."""

    def __init__(self, period: float) -> None:
        """Start due (nothing computed yet)."""
        self.period = period
        self.changed = True
        self._last = -math.inf          # time.monotonic() of the latest computation
        self._cost = 0.0                # s that it took
        self._departures: Optional[Tuple[str, ...]] = None   # of the latest computation

    def touch(self) -> None:
        """Note that fixes, plans or parameters changed."""
        self.changed = True

    def wait_time(self, departures: Sequence[str], now: Optional[float] = None) -> float:
        """
        Return how long to wait before computing (0: now; inf: until something changes).

        The set of departures changing (one lifted off, one came) is a change too.
        """
        now = time.monotonic() if now is None else now
        if not self.changed and tuple(departures) == self._departures:
            return math.inf
        return max(0.0, self._last + max(self.period, self._cost / HOLD_DUTY) - now)

    def start(self, departures: Sequence[str], now: Optional[float] = None) -> bool:
        """
        Note a computation that starts now, for these departures; return whether to make it.

        Without departures, now and at the latest computation, there is nothing new to say.
        """
        before, self._departures = self._departures, tuple(departures)
        self.changed = False
        if not departures and before == ():
            return False
        self._last = time.monotonic() if now is None else now
        return True

    def finish(self, now: Optional[float] = None) -> None:
        """Note that the computation started last has ended (its cost spaces the next)."""
        self._cost = (time.monotonic() if now is None else now) - self._last


def _list(values: Sequence[float]) -> str:
    return ','.join(repr(float(v)) for v in values)


def hold_status(advice: HoldAdvice, max_delay: float, step: float, off_threshold: float,
                computed_at_ns: int) -> Tuple[int, str, Dict[str, str]]:
    """Return (level, message, key-values) of one departure's advice (``hold_advice``)."""
    if advice.advised is None:
        level, advised = ERROR, NO_DELAY
        message = f'no delay up to {max_delay:g} s brings the peak below {off_threshold:g}'
    else:
        level, advised = (WARN if advice.advised > 0 else OK), repr(float(advice.advised))
        message = (f'hold {advice.advised:g} s: combined peak '
                   f'{advice.peaks[list(advice.delays).index(advice.advised)]:.3g} < '
                   f'{off_threshold:g}')
    unassessed = [r for r in advice.reasons if r]
    if unassessed:
        message += f'; {len(unassessed)} delay(s) not assessed ({unassessed[0]})'
    return level, message, {
        'advised_delay': advised,
        'max_delay': repr(float(max_delay)),
        'step': repr(float(step)),
        'off_threshold': repr(float(off_threshold)),
        'delays': _list(advice.delays),
        'peaks': _list(advice.peaks),
        'fixes': stamped_list(advice.fixes),
        'computed_at': stamp_text(computed_at_ns),
    }
