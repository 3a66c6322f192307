"""
The scenario: one encounter described in full (DESIGN 3.1), loaded and checked.

``load_scenario`` takes a YAML path or a dict, lays it over the defaults of
``config/default_scenario.yaml`` and turns it into frozen dataclasses.  Every problem
raises :class:`ScenarioError` naming the key, e.g. ``collision_zone.radius: must be > 0``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
import re
from typing import Any, Mapping

import numpy as np
import yaml

from .diffusion import BrownianDiffusion, Diffusion, PaielliErzbergerDiffusion
from .flight_plan import FlightPlan, Phase
from .trajectory import piecewise_velocity, PiecewiseTrajectory


class ScenarioError(ValueError):
    """A scenario that cannot be evaluated; the message names the offending key."""


@dataclass(frozen=True)
class CollisionZone:
    """The cylinder around the CA that counts as a collision."""

    radius: float
    height: float


@dataclass(frozen=True, eq=False)
class Sighting:
    """A drone position fix at ``t`` (s since liftoff) with its covariance (m^2)."""

    t: float
    position: np.ndarray
    covariance: np.ndarray


@dataclass(frozen=True, eq=False)
class KnownTrajectory:
    """A known drone path: velocity ``velocities[i]`` from ``times[i]`` on."""

    times: np.ndarray
    velocities: np.ndarray

    def path_from(self, sighting: Sighting) -> PiecewiseTrajectory:
        """Return the path flown from the sighting's time and position on."""
        return piecewise_velocity(sighting.t, sighting.position, self.times, self.velocities)


@dataclass(frozen=True, eq=False)
class Aircraft:
    """The commercial aircraft: flight plan, error model and size."""

    flight_plan: FlightPlan
    initial_covariance: np.ndarray
    uncertainty: Diffusion
    dimensions: tuple[float, float, float]     # length, wingspan, height


@dataclass(frozen=True, eq=False)
class Drone:
    """The intruder: performance, error model, size, sightings and known path if any."""

    speed: float
    max_climb_rate: float
    max_descent_rate: float
    dimensions: tuple[float, float, float]     # length, width, height
    uncertainty: Diffusion
    sighting_covariance: np.ndarray
    sightings: tuple[Sighting, ...]
    trajectory: KnownTrajectory | None = None


@dataclass(frozen=True)
class Planning:
    """Convergence of the trajectory family (paper Eq. 20)."""

    epsilon: float
    max_trajectories: int
    method: str = 'quadrature'


@dataclass(frozen=True, eq=False)
class Scenario:
    """One whole assessment."""

    time_step: float
    horizon: float
    collision_zone: CollisionZone
    aircraft: Aircraft
    drone: Drone
    planning: Planning

    @property
    def min_collision_radius(self) -> float:
        """r_min of paper Fig. 4: half the largest horizontal extents of both, added."""
        length, wingspan, _ = self.aircraft.dimensions
        d_length, d_width, _ = self.drone.dimensions
        return 0.5 * (max(length, wingspan) + max(d_length, d_width))


# --- reading -------------------------------------------------------------------------

def read_scenario_dict(source: str | Path | Mapping[str, Any]) -> dict[str, Any]:
    """Return the scenario as a plain dict laid over the defaults, not yet checked."""
    user = _read_mapping(source) if not isinstance(source, Mapping) else dict(source)
    from ..paths import default_scenario_path   # the package's share lookup, no ROS
    defaults = _read_mapping(default_scenario_path())
    return merge_scenario(defaults, user)


def load_scenario(source: str | Path | Mapping[str, Any]) -> Scenario:
    """Load, merge onto the defaults and check a scenario (YAML path or dict)."""
    return build_scenario(read_scenario_dict(source))


def _read_mapping(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except FileNotFoundError:
        raise ScenarioError(f'{path}: no such file') from None
    except UnicodeDecodeError:
        raise ScenarioError(f'{path}: not UTF-8 text') from None
    except OSError as exc:
        raise ScenarioError(f'{path}: cannot read ({exc.strerror or exc})') from None
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        raise ScenarioError(f'{path}: not valid YAML{where}') from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ScenarioError(f'{path}: the top level must be a mapping of keys')
    return data


class _Loader(yaml.SafeLoader):
    """
    Safe YAML loader that reads floats the YAML 1.2 way.

    PyYAML follows YAML 1.1, where ``1e-3`` (no dot, no exponent sign) is a string.
    """


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list('-+0123456789.'))

# Sub-trees that a user's file replaces whole instead of merging key by key: their keys
# depend on a choice (the model name, phases or waypoints).
_REPLACED = {('aircraft', 'uncertainty'), ('drone', 'uncertainty')}
_EXCLUSIVE = {('aircraft',): ('phases', 'waypoints')}


def merge_scenario(base: Mapping[str, Any], top: Mapping[str, Any],
                   path: tuple[str, ...] = ()) -> dict[str, Any]:
    """``top`` laid over ``base``: mappings merge, everything else is replaced."""
    out = dict(base)
    exclusive = _EXCLUSIVE.get(path)
    if exclusive and any(k in top for k in exclusive):
        for k in exclusive:
            out.pop(k, None)
    for key, value in top.items():
        sub = path + (str(key),)
        if (isinstance(value, Mapping) and isinstance(out.get(key), Mapping)
                and sub not in _REPLACED):
            out[key] = merge_scenario(out[key], value, sub)
        else:
            out[key] = value
    return out


# --- checking ------------------------------------------------------------------------

class _Node:
    """A mapping being checked, with its dotted path for the messages."""

    def __init__(self, data: Any, path: str, allowed: set[str]):
        if not isinstance(data, Mapping):
            raise ScenarioError(f'{path or "scenario"}: must be a mapping of keys')
        unknown = sorted(str(k) for k in data if k not in allowed)
        if unknown:
            where = f'{path}.' if path else ''
            raise ScenarioError(f'{where}{unknown[0]}: unknown key (expected one of '
                                f'{", ".join(sorted(allowed))})')
        self.data = data
        self.path = path

    def key(self, name: str) -> str:
        return f'{self.path}.{name}' if self.path else name

    def has(self, name: str) -> bool:
        return self.data.get(name) is not None

    def raw(self, name: str) -> Any:
        if name not in self.data:
            raise ScenarioError(f'{self.key(name)}: missing')
        return self.data[name]

    def number(self, name: str, low: float | None = None, strict: bool = False,
               high: float | None = None) -> float:
        return number(self.raw(name), self.key(name), low, strict, high)

    def child(self, name: str, allowed: set[str]) -> _Node:
        return _Node(self.raw(name), self.key(name), allowed)


# No value of an airport encounter in SI units comes near this; larger ones are typos (and
# would overflow squares and products downstream).
MAGNITUDE_LIMIT = 1e9
MAX_TIME = 1e5                # s: any time, duration or horizon
MAX_SPEED = 1e3               # m/s
MAX_SAMPLES = 1_000_000       # output samples of one assessment
MAX_TRAJECTORIES = 4097       # finest tolerance level 2^12 + 1


def number(value: Any, key: str, low: float | None = None, strict: bool = False,
           high: float | None = None) -> float:
    """Check and return a finite real number within the bounds (and +-MAGNITUDE_LIMIT)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f'{key}: must be a number (got {value!r})')
    try:
        x = float(value)
    except OverflowError:
        raise ScenarioError(f'{key}: too large (got {value!r:.40})') from None
    if not math.isfinite(x):
        raise ScenarioError(f'{key}: must be finite (got {value!r})')
    if abs(x) > MAGNITUDE_LIMIT:
        raise ScenarioError(f'{key}: absurdly large (got {x:g}; limit {MAGNITUDE_LIMIT:g})')
    if low is not None and (x <= low if strict else x < low):
        raise ScenarioError(f'{key}: must be {">" if strict else ">="} {low:g} (got {x:g})')
    if high is not None and x > high:
        raise ScenarioError(f'{key}: must be <= {high:g} (got {x:g})')
    return x


def vector(value: Any, key: str, low: float | None = None) -> np.ndarray:
    """Check and return a list of 3 finite numbers as an array."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ScenarioError(f'{key}: must be a list of 3 numbers (got {value!r})')
    return np.array([number(v, f'{key}[{i}]', low) for i, v in enumerate(value)])


def covariance(value: Any, key: str) -> np.ndarray:
    """Check and return a symmetric PSD 3x3 matrix with no horizontal-vertical terms."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ScenarioError(f'{key}: must be a 3x3 matrix (a list of 3 rows of 3 numbers)')
    c = np.array([vector(row, f'{key}[{i}]') for i, row in enumerate(value)])
    check_covariance(c, key)
    return c


def check_covariance(c: np.ndarray, key: str) -> None:
    """Raise ScenarioError unless ``c`` is a valid 3x3 covariance for this model."""
    if c.shape != (3, 3) or not np.all(np.isfinite(c)):
        raise ScenarioError(f'{key}: must be a finite 3x3 matrix')
    scale = max(float(np.max(np.abs(c))), 1.0)
    if not np.allclose(c, c.T, rtol=0.0, atol=1e-9 * scale):
        raise ScenarioError(f'{key}: must be symmetric')
    if np.min(np.linalg.eigvalsh(0.5 * (c + c.T))) < -1e-9 * scale:
        raise ScenarioError(f'{key}: must be positive semi-definite')
    if np.any(np.abs(c[:2, 2]) > 1e-9 * scale):
        raise ScenarioError(f'{key}: horizontal-vertical covariance terms must be 0 (the '
                            'model keeps horizontal and vertical errors independent, '
                            'paper Eq. 22)')


def _uncertainty(node: _Node, name: str) -> Diffusion:
    u = node.child(name, {'model', 'diffusion', 'along_rate', 'cross_rate', 'cross_max',
                          'vertical_rate'})
    model = u.raw('model')
    if model == BrownianDiffusion.name:
        _Node(u.data, u.path, {'model', 'diffusion'})
        return BrownianDiffusion(tuple(vector(u.raw('diffusion'), u.key('diffusion'), 0.0)))
    if model == PaielliErzbergerDiffusion.name:
        _Node(u.data, u.path, {'model', 'along_rate', 'cross_rate', 'cross_max',
                               'vertical_rate'})
        return PaielliErzbergerDiffusion(u.number('along_rate', 0.0),
                                         u.number('cross_rate', 0.0),
                                         u.number('cross_max', 0.0),
                                         u.number('vertical_rate', 0.0))
    raise ScenarioError(f'{u.key("model")}: unknown model {model!r} (expected '
                        f'{BrownianDiffusion.name!r} or {PaielliErzbergerDiffusion.name!r})')


def _dimensions(node: _Node, name: str, keys: tuple[str, str, str]
                ) -> tuple[float, float, float]:
    d = node.child(name, set(keys))
    return tuple(d.number(k, 0.0) for k in keys)


def _flight_plan(a: _Node) -> FlightPlan:
    if a.has('phases') and a.has('waypoints'):
        raise ScenarioError(f'{a.key("waypoints")}: give either phases or waypoints, not both')
    if a.has('waypoints'):
        wps = a.raw('waypoints')
        key = a.key('waypoints')
        if not isinstance(wps, list) or len(wps) < 2:
            raise ScenarioError(f'{key}: must be a list of at least 2 waypoints')
        times, positions = [], []
        for i, w in enumerate(wps):
            wn = _Node(w, f'{key}[{i}]', {'t', 'position'})
            times.append(wn.number('t', 0.0, high=MAX_TIME))
            positions.append(vector(wn.raw('position'), wn.key('position')))
            if i and times[-1] <= times[-2]:
                raise ScenarioError(f'{wn.key("t")}: waypoint times must increase strictly')
        if times[0] != 0.0:
            raise ScenarioError(f'{key}[0].t: the first waypoint is liftoff and must be at '
                                f't = 0 (got {times[0]:g})')
        return FlightPlan.from_waypoints(times, positions)
    start = vector(a.raw('start'), a.key('start'))
    phases_raw = a.raw('phases')
    key = a.key('phases')
    if not isinstance(phases_raw, list) or not phases_raw:
        raise ScenarioError(f'{key}: must be a non-empty list of phases')
    phases = []
    for i, p in enumerate(phases_raw):
        pn = _Node(p, f'{key}[{i}]', {'duration', 'speed', 'acceleration', 'heading', 'climb'})
        phase = Phase(duration=pn.number('duration', 0.0, strict=True, high=MAX_TIME),
                      speed=pn.number('speed', 0.0, high=MAX_SPEED),
                      acceleration=pn.number('acceleration', -MAX_SPEED, high=MAX_SPEED),
                      heading=pn.number('heading'),
                      climb=pn.number('climb', -90.0, high=90.0))
        if phase.speed + phase.acceleration * phase.duration < 0:
            raise ScenarioError(f'{pn.key("acceleration")}: the speed would fall below 0 '
                                'within the phase')
        phases.append(phase)
    return FlightPlan.from_phases(start, phases)


def build_scenario(data: Mapping[str, Any]) -> Scenario:
    """Check a merged scenario dict and build the dataclasses."""
    top = _Node(data, '', {'time_step', 'horizon', 'collision_zone', 'aircraft', 'drone',
                           'planning'})
    zone = top.child('collision_zone', {'radius', 'height'})
    collision_zone = CollisionZone(zone.number('radius', 0.0, strict=True),
                                   zone.number('height', 0.0, strict=True))
    a = top.child('aircraft', {'start', 'phases', 'waypoints', 'initial_covariance',
                               'uncertainty', 'dimensions'})
    aircraft = Aircraft(flight_plan=_flight_plan(a),
                        initial_covariance=covariance(a.raw('initial_covariance'),
                                                      a.key('initial_covariance')),
                        uncertainty=_uncertainty(a, 'uncertainty'),
                        dimensions=_dimensions(a, 'dimensions',
                                               ('length', 'wingspan', 'height')))
    d = top.child('drone', {'speed', 'max_climb_rate', 'max_descent_rate', 'dimensions',
                            'uncertainty', 'sighting_covariance', 'sightings', 'trajectory'})
    default_cov = covariance(d.raw('sighting_covariance'), d.key('sighting_covariance'))
    time_step = top.number('time_step', 0.0, strict=True, high=MAX_TIME)
    horizon = (top.number('horizon', 0.0, strict=True, high=MAX_TIME) if top.has('horizon')
               else aircraft.flight_plan.end_time)
    if time_step > horizon:
        raise ScenarioError(f'time_step: must not exceed the horizon ({horizon:g} s)')
    drone = Drone(speed=d.number('speed', 0.0, strict=True, high=MAX_SPEED),
                  max_climb_rate=d.number('max_climb_rate', 0.0, high=MAX_SPEED),
                  max_descent_rate=d.number('max_descent_rate', 0.0, high=MAX_SPEED),
                  dimensions=_dimensions(d, 'dimensions', ('length', 'width', 'height')),
                  uncertainty=_uncertainty(d, 'uncertainty'),
                  sighting_covariance=default_cov,
                  sightings=_sightings(d, default_cov, horizon),
                  trajectory=_trajectory(d) if d.has('trajectory') else None)
    p = top.child('planning', {'epsilon', 'max_trajectories'})
    max_traj = p.raw('max_trajectories')
    if (isinstance(max_traj, bool) or not isinstance(max_traj, int)
            or not 1 <= max_traj <= MAX_TRAJECTORIES):
        raise ScenarioError(f'{p.key("max_trajectories")}: must be an integer from 1 to '
                            f'{MAX_TRAJECTORIES} (got {max_traj!r})')
    planning = Planning(p.number('epsilon', 0.0, strict=True), max_traj)
    if drone.sightings:
        samples = (horizon - drone.sightings[0].t) / time_step
        if samples > MAX_SAMPLES:
            raise ScenarioError(f'time_step: {time_step:g} s from the first sighting to the '
                                f'horizon makes {samples:.3g} output samples (limit '
                                f'{MAX_SAMPLES:g})')
    return Scenario(time_step, horizon, collision_zone, aircraft, drone, planning)


def _sightings(d: _Node, default_cov: np.ndarray, horizon: float) -> tuple[Sighting, ...]:
    raw = d.data.get('sightings') or []
    key = d.key('sightings')
    if not isinstance(raw, list):
        raise ScenarioError(f'{key}: must be a list of sightings')
    out: list[Sighting] = []
    for i, s in enumerate(raw):
        sn = _Node(s, f'{key}[{i}]', {'t', 'position', 'covariance'})
        t = sn.number('t', -MAX_TIME, high=MAX_TIME)
        if t >= horizon:
            raise ScenarioError(f'{sn.key("t")}: must be before the horizon ({horizon:g} s)')
        if out and t <= out[-1].t:
            raise ScenarioError(f'{sn.key("t")}: sightings must be in increasing time order')
        cov = (covariance(sn.raw('covariance'), sn.key('covariance'))
               if sn.has('covariance') else default_cov)
        out.append(Sighting(t, vector(sn.raw('position'), sn.key('position')), cov))
    return tuple(out)


def _trajectory(d: _Node) -> KnownTrajectory:
    raw = d.raw('trajectory')
    key = d.key('trajectory')
    if not isinstance(raw, list) or not raw:
        raise ScenarioError(f'{key}: must be a non-empty list of {{t, velocity}}')
    times, vel = [], []
    for i, leg in enumerate(raw):
        ln = _Node(leg, f'{key}[{i}]', {'t', 'velocity'})
        times.append(ln.number('t', -MAX_TIME, high=MAX_TIME))
        vel.append(vector(ln.raw('velocity'), ln.key('velocity')))
        if i and times[-1] <= times[-2]:
            raise ScenarioError(f'{ln.key("t")}: times must increase strictly')
    return KnownTrajectory(np.array(times), np.array(vel))
