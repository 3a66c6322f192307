"""
The node's hold advice: each departure's, recomputed on a thread of its own.

Part of :class:`.node.DroneRiskNode` (a mixin: it uses the node's lock, fleet, settings and
outputs). When to compute is :class:`..tracking.hold_schedule.HoldSchedule`'s; what is
:func:`..tracking.hold_advice.advise_hold`'s. The core's kernels release the GIL (numba
``nogil=True``), so the advice runs on another core than the worker's computations.
"""

import os
import threading
from typing import List, Optional, Tuple

from . import params as node_params
from ..tracking.hold_advice import advise_hold
from ..tracking.hold_advice import hold_delays
from ..tracking.hold_schedule import hold_status
from ..tracking.hold_schedule import HoldJob
from ..tracking.hold_schedule import waiting_departures

#: The hold thread's niceness above the node's (Linux: per thread): the worker comes first.
HOLD_NICENESS = 10


class HoldAdvising:
    """The hold thread of the node (mixed into DroneRiskNode)."""

    def _advise_holds(self) -> None:
        """
        Run the hold thread: the departures' advice, recomputed as HoldSchedule says.

        Its own thread, at a lower priority than the worker: the core's kernels release the
        GIL, so the advice runs on another core and never delays the answer to a fix.
        """
        try:
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), HOLD_NICENESS)
        except (AttributeError, OSError):      # not Linux: the same priority then
            pass
        while True:
            with self._hold_wake:
                due = self._next_holds()
            if due is None:
                return
            try:
                self._publish_holds(*due)
            except Exception as exc:  # noqa: B902 - e.g. publishing while shutting down
                if self._stopping or not self.context.ok():
                    return
                self.report_failure('hold advice', exc)
            finally:
                with self._hold_wake:
                    self._hold.finish()

    def _next_holds(self) -> Optional[Tuple[int, List[HoldJob], node_params.NodeSettings]]:
        """Wait until the advice is due; return (now, what to compute, settings); None: stop."""
        while not self._stopping:
            now_ns = self.get_clock().now().nanoseconds
            departures = waiting_departures(self._fleet, now_ns) if now_ns > 0 else []
            ids = [a.aircraft_id for a in departures]
            wait = self._hold.wait_time(ids)
            if wait == 0.0 and self._hold.start(ids):
                return now_ns, [(a.aircraft_id, a.model, a.start_ns,
                                 [(t.track_id, t.fix) for t in a.table]) for a in departures], \
                    self._settings
            elif wait > 0.0:    # polled: a departure lifts off as the clock runs
                self._hold_wake.wait(min(wait, self._hold.period))
        return None

    def _publish_holds(self, now_ns: int, jobs: List[HoldJob],
                       settings: node_params.NodeSettings) -> None:
        """Compute each departure's advice and publish them all (none: an empty array)."""
        delays = hold_delays(settings.hold_max_delay, settings.hold_step)
        statuses = []
        for aircraft_id, model, liftoff_ns, fixes in jobs:
            advice = advise_hold(model.assessor, liftoff_ns, fixes, delays,
                                 settings.off_threshold)
            statuses.append((aircraft_id,) + hold_status(
                advice, settings.hold_max_delay, settings.hold_step, settings.off_threshold,
                now_ns))
        self._outputs.publish_holds(statuses, now_ns)
