"""
What a scenario may ask for: the bounds of every number, the allowed names, the work.

The scenario's validation reads every bound from here and nothing keeps a copy: the node
builds its parameter ranges from :data:`NUMBER_BOUNDS` and :data:`CHOICES`, and a module that
needs a limit imports it.  The keys are dotted scenario keys; ``[]`` stands for every item
of a list (``aircraft.phases[].speed``) and a vector's bounds hold for each of its numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from .number_text import number_text
from ..vehicles.diffusion import BrownianDiffusion, PaielliErzbergerDiffusion

# No SI value of an airport encounter comes near this; larger ones are typos, and their
# squares and products would overflow downstream.
MAGNITUDE_LIMIT = 1e9
MAX_TIME = 1e5                # s: any time, duration or horizon (27.8 h)
MAX_SPEED = 1e3               # m/s: any speed of either vehicle (Mach 3)
MAX_ACCELERATION = 1e3        # m/s^2 along track (100 g)
MAX_TRAJECTORIES = 4097       # finest tolerance level 2^12 + 1 (paper Eq. 20)
MAX_LIST_ITEMS = 10_000       # phases, waypoints, legs of a known trajectory, sightings

# Work of one update (a sighting planned to the horizon), checked before computing:
MAX_SAMPLES = 1_000_000       # output samples, so 16 MB of series
MAX_COURSE_SAMPLES = 4_000_000    # airborne samples x planning.max_trajectories
# ... and of all the updates of a scenario file together (each from its sighting on):
MAX_TOTAL_SAMPLES = 10 * MAX_SAMPLES
MAX_TOTAL_COURSE_SAMPLES = 10 * MAX_COURSE_SAMPLES
MAX_TOTAL_COURSES = 100_000   # each one is a record of the result (~20 MB of JSON in all)
# Samples of one Monte-Carlo run: 50 times the paper's largest (Table 3), 1/sqrt(n) = 3e-4.
MAX_MC_SAMPLES = 10_000_000

# A restricted-area map (the ``map:`` section): every grid point at every level is a cell,
# assessed once per sighting time.  At about 1 ms an assessment the largest map is a day's
# work on one core; its results (a few tens of bytes a cell) stay within memory.
MAX_MAP_CELLS = 4_000_000     # grid points x altitude levels
MAX_MAP_ASSESSMENTS = 8_000_000   # cells x sighting times
MAX_MAP_LEVELS = 100
MAX_MAP_TIMES = 100
#: The alert threshold of the node (``alert.on_threshold``) and the map's default threshold.
ALERT_THRESHOLD = 0.01

# Reading a scenario file (core/scenario_file.py), each limit several times what the
# longest lists above need (10000 phases in block style: 1 MB, 110000 values):
MAX_FILE_BYTES = 4 * 2 ** 20  # read from any file, device or pipe: at most this + 1 byte
MAX_DEPTH = 32                # nesting of YAML values; a scenario needs 7
MAX_YAML_VALUES = 500_000     # values, counting a value as often as aliases repeat it
MAX_NUMBER_CHARS = 64         # characters of one number literal (17 digits suffice)

#: The diffusion models by name (the ``model`` of a block ``<vehicle>.uncertainty``) ...
DIFFUSION_MODELS = {m.name: m for m in (BrownianDiffusion, PaielliErzbergerDiffusion)}
#: ... and the other keys of such a block: the model's fields.
MODEL_KEYS: dict[str, tuple[str, ...]] = {
    name: tuple(f.name for f in fields(model)) for name, model in DIFFUSION_MODELS.items()}
#: ``quadrature``: integrate over the collision tolerance; ``paper``: the plain mean of
#: the paper's Eq. 19-20.
QUADRATURE, PAPER = 'quadrature', 'paper'
PLANNING_METHODS = (QUADRATURE, PAPER)

#: The allowed values of every key that is a name.
CHOICES: dict[str, tuple[str, ...]] = {
    'aircraft.uncertainty.model': tuple(MODEL_KEYS),
    'drone.uncertainty.model': tuple(MODEL_KEYS),
    'planning.method': PLANNING_METHODS,
}


@dataclass(frozen=True)
class Bounds:
    """The allowed range of a number: [low, high], or (low, high] when ``low_open``."""

    low: float
    high: float
    low_open: bool = False
    integer: bool = False

    def admits(self, x: float) -> bool:
        """Return whether ``x`` is within the bounds."""
        return (x > self.low if self.low_open else x >= self.low) and x <= self.high

    def describe(self) -> str:
        """Return the bounds in words, e.g. '> 0 and <= 1e+05' or 'from 1 to 4097'."""
        if self.integer:
            return f'an integer from {self.low:.0f} to {self.high:.0f}'
        low = f'{">" if self.low_open else ">="} {number_text(self.low)}'
        if self.high == MAGNITUDE_LIMIT:
            return (low if self.low > -MAGNITUDE_LIMIT
                    else f'within +-{number_text(MAGNITUDE_LIMIT)}')
        return f'{low} and <= {number_text(self.high)}'


ANY = Bounds(-MAGNITUDE_LIMIT, MAGNITUDE_LIMIT)
NON_NEGATIVE = Bounds(0.0, MAGNITUDE_LIMIT)
POSITIVE = Bounds(0.0, MAGNITUDE_LIMIT, low_open=True)
TIME = Bounds(-MAX_TIME, MAX_TIME)


def _vehicle_bounds(vehicle: str, size_keys: tuple[str, ...]) -> dict[str, Bounds]:
    uncertainty = {f'{vehicle}.uncertainty.{k}': NON_NEGATIVE
                   for keys in MODEL_KEYS.values() for k in keys}
    sizes = {f'{vehicle}.dimensions.{k}': NON_NEGATIVE for k in size_keys}
    return {**uncertainty, **sizes}


#: The bounds of every number of a scenario, by dotted key.
NUMBER_BOUNDS: dict[str, Bounds] = {
    'time_step': Bounds(0.0, MAX_TIME, low_open=True),
    'horizon': Bounds(0.0, MAX_TIME, low_open=True),
    'collision_zone.radius': POSITIVE,
    'collision_zone.height': POSITIVE,
    'aircraft.start': ANY,
    'aircraft.phases[].duration': Bounds(0.0, MAX_TIME, low_open=True),
    'aircraft.phases[].speed': Bounds(0.0, MAX_SPEED),
    'aircraft.phases[].acceleration': Bounds(-MAX_ACCELERATION, MAX_ACCELERATION),
    'aircraft.phases[].heading': ANY,
    'aircraft.phases[].climb': Bounds(-90.0, 90.0),
    'aircraft.waypoints[].t': Bounds(0.0, MAX_TIME),
    'aircraft.waypoints[].position': ANY,     # and legs flown at most at MAX_SPEED
    'aircraft.initial_covariance': ANY,
    **_vehicle_bounds('aircraft', ('length', 'wingspan', 'height')),
    'drone.speed': Bounds(0.0, MAX_SPEED, low_open=True),
    'drone.max_climb_rate': Bounds(0.0, MAX_SPEED),
    'drone.max_descent_rate': Bounds(0.0, MAX_SPEED),
    **_vehicle_bounds('drone', ('length', 'width', 'height')),
    'drone.sighting_covariance': ANY,
    'drone.sightings[].t': TIME,
    'drone.sightings[].position': ANY,
    'drone.sightings[].covariance': ANY,
    'drone.trajectory[].t': TIME,
    'drone.trajectory[].velocity': ANY,       # and a speed of at most MAX_SPEED
    'planning.epsilon': POSITIVE,
    'planning.max_trajectories': Bounds(1, MAX_TRAJECTORIES, integer=True),
    'map.x[]': ANY,
    'map.y[]': ANY,
    'map.step': POSITIVE,
    'map.levels[]': ANY,
    'map.sighting_times[]': TIME,
    'map.threshold': Bounds(0.0, 1.0, low_open=True),
    'airport.latitude': Bounds(-90.0, 90.0),
    'airport.longitude': Bounds(-180.0, 180.0),
    'airport.elevation': Bounds(-1e4, 1e5),
    'airport.runway[][]': ANY,
}
