"""A log throttle: at most one message per key and period."""

import math
import time
from typing import Dict


class Throttle:
    """At most one message per key and period (cheap, unlike a stack-inspecting throttle)."""

    def __init__(self, period: float) -> None:
        self._period = period
        self._last: Dict[str, float] = {}

    def ready(self, key: str) -> bool:
        """Return whether a message of ``key`` may go out now (and count it as gone)."""
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) < self._period:
            return False
        self._last[key] = now
        return True
