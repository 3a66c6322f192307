"""The alert state a sequence of peaks should give, for the tests that check the node's."""

from typing import Iterable, List

from drone_risk_ros.tracking.alerting import AlertState


def alert_sequence(peaks: Iterable[float], on_threshold: float,
                   off_threshold: float) -> List[bool]:
    """Alert state after each peak of ``peaks``, starting inactive."""
    state = AlertState(on_threshold, off_threshold)
    return [state.update(float(p)).active for p in peaks]
