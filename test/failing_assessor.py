"""An Assessor that fails on one sighting time: a stand-in for a fault in the core."""

from drone_risk_ros.core import Assessor


class FailsAt(Assessor):
    """An Assessor that raises on one sighting time (a stand-in for a fault in the core)."""

    def __init__(self, scenario, poison: float):
        """Assess as the core does, but raise for a batch holding a sighting at ``poison``."""
        super().__init__(scenario)
        self.poison = poison

    def updates(self, sightings):
        """Raise FloatingPointError if a sighting is at ``poison``, else the core's updates."""
        if any(s.t == self.poison for s in sightings):
            raise FloatingPointError('injected fault')
        return super().updates(sightings)
