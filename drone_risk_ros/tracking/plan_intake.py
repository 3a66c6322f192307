"""
Flight plans waiting to be read: the newest raw message of each plan topic (pure Python).

Reading a plan (deserializing up to 10,000 poses, checking it, building its scenario) takes
up to a second; the node does it on a thread of its own, so that the callback thread goes on
taking fixes. A plan that arrives while an older one of its topic still waits replaces it:
only the newest plan of a topic can come into force, and the older one is counted as
refused (``plan_superseded``), so that the counts still add up.
"""

import threading
from typing import Dict, Optional, Tuple

from .input_guard import Refusal


class PlanMailbox:
    """The newest unread plan of each topic, for one reader thread."""

    def __init__(self) -> None:
        """Start empty and open."""
        self._pending: Dict[str, bytes] = {}
        self._ready = threading.Condition()
        self._closed = False

    def put(self, topic: str, data: bytes) -> Optional[Refusal]:
        """Leave a plan for the reader; return the refusal of the one it replaces, if any."""
        with self._ready:
            replaced = topic in self._pending
            self._pending.pop(topic, None)
            self._pending[topic] = data          # re-inserted: the oldest topic is read first
            self._ready.notify()
        if not replaced:
            return None
        return Refusal('plan_superseded', f'a newer plan on {topic} came before it was read')

    def take(self) -> Optional[Tuple[str, bytes]]:
        """Wait for a plan and return (topic, bytes), the longest waiting first; None: closed."""
        with self._ready:
            while not self._pending and not self._closed:
                self._ready.wait()
            if self._closed:
                return None
            topic = next(iter(self._pending))
            return topic, self._pending.pop(topic)

    def close(self) -> None:
        """Wake the reader for good (:meth:`take` returns None)."""
        with self._ready:
            self._closed = True
            self._ready.notify_all()
