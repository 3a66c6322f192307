"""
Collision alert with hysteresis: pure Python, no rclpy.

The alert switches on when a peak collision probability reaches ``on_threshold`` and off
again only when it falls below ``off_threshold``; between the two it keeps its state, so a
peak that hovers around one threshold does not make the flag chatter. The node keeps one
such state for the combined risk of all tracks (the ``alert`` topic) and one per track.
"""

from dataclasses import dataclass
import math
from typing import List, Optional, Sequence, Tuple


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


def alert_tracks(active: bool, tracks: Sequence[Tuple[str, bool, float]]) -> List[str]:
    """
    Name the tracks that raise the alert, the riskiest first; ``tracks`` = (id, alert, peak).

    While the alert is on these are the tracks whose own alert is on; when the combination
    alone raises it (several tracks, none above the threshold by itself), every track with
    a nonzero peak. While it is off, none.
    """
    if not active:
        return []
    raising = [t for t in tracks if t[1]] or [t for t in tracks if t[2] > 0.0]
    return [t[0] for t in sorted(raising, key=lambda t: (-t[2], t[0]))]
