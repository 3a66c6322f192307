"""
Collision alert with hysteresis: pure Python, no rclpy.

The alert switches on when the peak collision probability of the latest re-plan reaches
``on_threshold`` and off again only when it falls below ``off_threshold``; between the two it
keeps its state, so a peak that hovers around one threshold does not make the flag chatter.
"""

from dataclasses import dataclass
import math
from typing import Iterable, List, Optional, Tuple


def check_thresholds(on_threshold: float, off_threshold: float) -> Optional[str]:
    """Return why a pair of thresholds is unusable, or None when it is fine."""
    for name, value in (('alert.on_threshold', on_threshold),
                        ('alert.off_threshold', off_threshold)):
        if not math.isfinite(value) or not 0.0 <= value <= 1.0:
            return f'{name}: must be a probability in [0, 1] (got {value!r})'
    if off_threshold > on_threshold:
        return (f'alert.off_threshold: must not exceed alert.on_threshold '
                f'(got {off_threshold!r} > {on_threshold!r})')
    return None


@dataclass(frozen=True)
class AlertUpdate:
    """What one peak did to the alert."""

    active: bool
    changed: bool


class AlertState:
    """Hysteresis state machine: on at ``peak >= on``, off at ``peak < off``."""

    def __init__(self, on_threshold: float, off_threshold: float) -> None:
        """Start inactive with the given thresholds (see :meth:`set_thresholds`)."""
        self._on = 0.0
        self._off = 0.0
        self.set_thresholds(on_threshold, off_threshold)
        self.active = False

    @property
    def on_threshold(self) -> float:
        """Peak probability at or above which the alert switches on."""
        return self._on

    @property
    def off_threshold(self) -> float:
        """Peak probability below which an active alert switches off."""
        return self._off

    def set_thresholds(self, on_threshold: float, off_threshold: float) -> None:
        """Change the thresholds; the current state is kept until the next update."""
        reason = check_thresholds(on_threshold, off_threshold)
        if reason is not None:
            raise ValueError(reason)
        self._on = float(on_threshold)
        self._off = float(off_threshold)

    def update(self, peak: float) -> AlertUpdate:
        """Feed the peak probability of a new series; return the resulting state."""
        if not math.isfinite(peak):
            raise ValueError(f'peak probability must be finite (got {peak!r})')
        before = self.active
        if peak >= self._on:
            self.active = True
        elif peak < self._off:
            self.active = False
        return AlertUpdate(self.active, self.active != before)

    def reset(self) -> None:
        """Forget the state (inactive)."""
        self.active = False


def alert_sequence(peaks: Iterable[float], on_threshold: float,
                   off_threshold: float) -> List[bool]:
    """Alert state after each peak of ``peaks``, starting inactive (a test and replay helper)."""
    state = AlertState(on_threshold, off_threshold)
    return [state.update(float(p)).active for p in peaks]


#: Diagnostic levels (the values of diagnostic_msgs/DiagnosticStatus).
OK, WARN, ERROR = 0, 1, 2


def status(alert_active: bool, peak: Optional[float], off_threshold: float,
           staleness: float, stale_after: float, have_plan: bool) -> Tuple[int, str]:
    """
    Diagnostic level and message of the node's state.

    ERROR while the alert is on; WARN when the peak is in the hysteresis band (at or above
    the off threshold, alert off), when the latest sighting is older than ``stale_after``,
    or when there is no flight plan; OK otherwise.
    """
    if alert_active:
        return ERROR, f'ALERT: peak collision probability {peak:.3g}'
    if not have_plan:
        return WARN, 'no flight plan: waiting for one on flight_plan'
    if peak is None:
        return OK, 'waiting for sightings'
    if math.isfinite(staleness) and staleness > stale_after:
        return WARN, f'latest sighting is {staleness:.1f} s old'
    if peak >= off_threshold:
        return WARN, f'peak collision probability {peak:.3g} near the alert threshold'
    return OK, f'no alert (peak {peak:.3g})'
