"""
The node's flight plans: each aircraft's plan read, checked and taken on the plan thread.

Part of :class:`.node.DroneRiskNode` (a mixin: it uses the node's lock, fleet, settings and
counters). The plan callback sizes a plan and reads its aircraft id from the raw bytes and
leaves it in the mailbox (:mod:`..tracking.plan_intake`, the newest per topic and aircraft);
the plan thread deserializes, checks and builds its model, and puts it in force for its
aircraft (a new aircraft, a replaced plan, or, without points, the aircraft leaving).
"""

import dataclasses
from typing import Callable, Optional

from rclpy.serialization import deserialize_message

from .model import build_model
from .model import Model
from .model import model_key
from .plans import aircraft_of
from .plans import PHASES_TOPIC
from .plans import Plan
from .plans import PLAN_TOPICS
from .plans import size_refusal
from ..core import ScenarioError
from ..tracking.fleet import Aircraft
from ..tracking.fleet import check_aircraft_id
from ..tracking.fleet import DEFAULT_AIRCRAFT
from ..tracking.input_guard import Refusal
from ..tracking.plan_intake import Letter


class PlanReading:
    """The plan callbacks and the plan thread of the node (mixed into DroneRiskNode)."""

    def _plan_callback(self, topic: str) -> Callable[[bytes], None]:
        """Check a plan's size from its bytes and leave it to the plan thread (cheap)."""
        def callback(data: bytes) -> None:
            refusal = size_refusal(topic, data)
            if refusal is None:     # or that of a plan it replaces, unread
                refusal = self._plans.put(topic, aircraft_of(topic, data), data)
            if refusal is not None:
                self._count_plan(refusal)
        return self._guarded('flight plan', callback)

    def _count_plan(self, refusal: Optional[Refusal]) -> None:
        with self._lock:
            self._guard.plan(refusal)
        if refusal is not None:
            self._refused('flight plan', refusal)

    def _read_plans(self) -> None:
        """Run the plan thread: read, check and take the plans, the newest of each aircraft."""
        while True:
            letter = self._plans.take()
            if letter is None:
                return
            try:
                refusal = self._read_plan(letter)
            except Exception as exc:  # noqa: B902 - counted as refused: the counts add up
                if self._stopping:
                    return
                refusal = Refusal('plan_internal_error', repr(exc))
                self.report_failure('flight plan', exc)
            if letter.counted:
                self._count_plan(refusal)
            elif refusal is not None:
                self._refused(f'the plan in force of {letter.aircraft_id!r} (it leaves)',
                              refusal)
                self._take_plan(letter.aircraft_id, None, '')

    def _read_plan(self, letter: Letter) -> Optional[Refusal]:
        """Deserialize, convert, check and take a plan; return its refusal or None."""
        topic, aircraft_id, data = letter.topic, letter.aircraft_id, letter.data
        refusal = check_aircraft_id(aircraft_id)
        with self._lock:
            aircraft = self._fleet.get(aircraft_id)
            values, settings = self._values, self._settings
            refusal = refusal or self._fleet.admit(aircraft_id)
        in_force = aircraft.plan if aircraft is not None else None
        if (in_force is not None and in_force.raw == data
                and aircraft.model.key == model_key(values, settings, in_force)):
            return None        # the plan in force, again: nothing changes, nothing to do
        try:
            msg = deserialize_message(data, PLAN_TOPICS[topic].msg_type)
        except Exception as exc:  # noqa: B902 - rclpy raises several types for bad bytes
            return Refusal('plan_malformed', repr(exc))
        if PLAN_TOPICS[topic].empty(msg):
            return self._take_plan(aircraft_id, None, settings.frame_id)   # it leaves
        if refusal is not None:
            return refusal
        refusal, plan = PLAN_TOPICS[topic].convert(msg, settings.limits)
        if plan is None:
            return refusal
        return self._take_plan(aircraft_id, dataclasses.replace(plan, raw=data),
                               settings.frame_id)

    def _take_plan(self, aircraft_id: str, plan: Optional[Plan], frame_id: str
                   ) -> Optional[Refusal]:
        """
        Put a checked plan of an aircraft in force, unless the core refuses it.

        No plan: the aircraft leaves (the default one falls back on the parameters').
        """
        while True:
            with self._lock:
                values, settings, version = self._values, self._settings, self._version
                aircraft = self._fleet.get(aircraft_id)
            if plan is not None and settings.frame_id != frame_id:
                return Refusal('plan_wrong_frame', f'frame_id changed to '
                                                   f'{settings.frame_id!r} while it was read')
            if plan is None and aircraft_id != DEFAULT_AIRCRAFT:
                with self._lock:
                    self._version += 1
                    self._depart(aircraft_id)
                return None
            key = model_key(values, settings, plan)
            try:
                model = (aircraft.model if aircraft is not None and key == aircraft.model.key
                         else build_model(self._base, values, settings, plan, key))
            except ScenarioError as exc:
                return Refusal('plan_rejected', str(exc))
            with self._lock:
                if version != self._version:
                    continue       # the parameters changed meanwhile: build it again
                refusal = self._fleet.admit(aircraft_id) if plan is not None else None
                if refusal is not None:
                    return refusal
                self._version += 1
                aircraft = self._fleet.get(aircraft_id)
                if aircraft is None:
                    aircraft = self._fleet.add(aircraft_id, model, plan)
                    aircraft.recombine = True       # its status goes out, tracks or none
                    self._notify()
                    changed = True
                else:
                    aircraft.plan = plan
                    changed = self._new_generation(aircraft, model)
            if changed:
                self._log_departure(aircraft)
            return None

    def _depart(self, aircraft_id: str) -> None:
        """Remove an aircraft but the default one, and its risk. Call with the lock held."""
        if self._fleet.remove(aircraft_id) is not None:
            self._departed.append(aircraft_id)
            self._notify()

    def _new_generation(self, aircraft: Aircraft, model: Model) -> bool:
        """
        Give an aircraft a new model: every track is assessed again. Call with the lock held.

        A model built from what the one in force was built from changes nothing (False).
        Each track keeps its result, superseded, until its new one exists (see track_table);
        without a departure there is nothing to compute them on: they go, and the outputs
        are published again, empty.
        """
        if model.key == aircraft.model.key:
            return False
        published = bool(aircraft.table.assessed())
        aircraft.model = model
        aircraft.table.invalidate(model.grid, keep=model.liftoff_ns is not None)
        if model.liftoff_ns is None:
            aircraft.table.mark_waiting()
            aircraft.recombine = published
        self._notify()
        return True

    def _replan_others(self, new_frame: bool) -> None:
        """
        After a parameter change, the aircraft but the default one. Call with the lock held.

        In a new frame they leave; else their plans are read again, on the plan thread,
        with the new parameters (an identical model changes nothing), and the outputs are
        published again (alerts under new thresholds).
        """
        for aircraft in list(self._fleet)[1:]:
            if new_frame:
                self._depart(aircraft.aircraft_id)
                continue
            self._plans.reread(PHASES_TOPIC, aircraft.aircraft_id, aircraft.plan.raw)
            aircraft.recombine = aircraft.recombine or bool(aircraft.table.assessed())
        self._notify()
