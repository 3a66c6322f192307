"""
Flight plans waiting to be read: the newest raw message of each plan topic and aircraft.

Reading a plan (deserializing up to 10,000 poses, checking it, building its scenario) takes
up to a second; the node does it on a thread of its own, so that the callback thread goes on
taking fixes. A plan that arrives while an older one of its topic and aircraft still waits
replaces it: only the newest plan of an aircraft can come into force, and the older one is
counted as refused (``plan_superseded``), so that the counts still add up. Plans of other
aircraft wait side by side (one aircraft's plan must never drop another's), at most
``capacity`` of them: a flood of new aircraft ids is refused (``too_many_aircraft``).
"""

import threading
from typing import Dict, NamedTuple, Optional, Tuple

from .input_guard import Refusal


class Letter(NamedTuple):
    """A plan to read: its topic, its aircraft, its bytes, and whether it is counted."""

    topic: str
    aircraft_id: str
    data: bytes
    counted: bool = True       # False: a plan in force read again (new parameters)


class PlanMailbox:
    """The newest unread plan of each topic and aircraft, for one reader thread."""

    def __init__(self, capacity: int) -> None:
        """Start empty and open, holding at most ``capacity`` plans."""
        self._pending: Dict[Tuple[str, str], Letter] = {}
        self._ready = threading.Condition()
        self._closed = False
        self.capacity = capacity

    def put(self, topic: str, aircraft_id: str, data: bytes) -> Optional[Refusal]:
        """Leave a plan for the reader; return the refusal of it or of the one it replaces."""
        key = (topic, aircraft_id)
        with self._ready:
            replaced = self._pending.pop(key, None)
            if replaced is None and len(self._pending) >= self.capacity:
                return Refusal('too_many_aircraft', f'{len(self._pending)} plans wait to be '
                                                    f'read (at most {self.capacity}): the '
                                                    f'plan of {aircraft_id!r} is refused')
            # Re-inserted: the longest waiting is read first.
            self._pending[key] = Letter(topic, aircraft_id, data)
            self._ready.notify()
        if replaced is None or not replaced.counted:
            return None
        return Refusal('plan_superseded', f'a newer plan of {aircraft_id!r} on {topic} came '
                                          'before it was read')

    def reread(self, topic: str, aircraft_id: str, data: bytes) -> None:
        """Leave a plan in force to be read again, uncounted, unless a newer one waits."""
        with self._ready:
            self._pending.setdefault((topic, aircraft_id),
                                     Letter(topic, aircraft_id, data, counted=False))
            self._ready.notify()

    def take(self) -> Optional[Letter]:
        """Wait for a plan and return it, the longest waiting first; None: closed."""
        with self._ready:
            while not self._pending and not self._closed:
                self._ready.wait()
            if self._closed:
                return None
            return self._pending.pop(next(iter(self._pending)))

    def close(self) -> None:
        """Wake the reader for good (:meth:`take` returns None)."""
        with self._ready:
            self._closed = True
            self._ready.notify_all()
