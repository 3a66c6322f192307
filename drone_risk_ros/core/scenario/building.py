"""
Building a scenario: read from YAML or a mapping, laid over the defaults, checked.

``load_scenario(source, defaults)`` lays ``source`` over ``defaults`` (each a YAML path or a
mapping; the package's own are config/default_scenario.yaml, which
:func:`drone_risk_ros.load_scenario` passes in) and builds the frozen dataclasses of
:mod:`.model` (the keys: README, "Offline assessment").  Every problem raises
:class:`ScenarioError` naming the key, e.g. ``collision_zone.radius: must be > 0``; the
bounds come from :mod:`.limits`, the checks of a file's text from :mod:`.yaml_file`.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import Any, Mapping, Union

import numpy as np

from .checks import covariance, ScenarioError, Section, shown
from .limits import DIFFUSION_MODELS, MAX_SPEED, MAX_TIME, MODEL_KEYS
from .map_spec import build_airport, build_map
from .model import Aircraft, CollisionZone, Drone, KnownTrajectory, Planning, Scenario
from .model import Sighting
from .number_text import number_text
from .work import check_total_work, check_work
from .yaml_file import read_scenario_file
from ..vehicles.diffusion import Diffusion
from ..vehicles.flight_plan import FlightPlan, Phase

__all__ = ['build_scenario', 'check_uncertainty_values', 'load_scenario', 'merge_scenario',
           'read_scenario_dict', 'Source']


# --- reading -------------------------------------------------------------------------

Source = Union[str, PathLike, Mapping[str, Any]]


def _as_dict(source: Source) -> dict[str, Any]:
    if isinstance(source, Mapping):
        return dict(source)
    if isinstance(source, (str, PathLike)):
        return read_scenario_file(Path(source))
    raise ScenarioError(f'scenario: must be a YAML file path or a mapping (got '
                        f'{shown(source)})')


def read_scenario_dict(source: Source, defaults: Source) -> dict[str, Any]:
    """Return the scenario as a plain dict laid over ``defaults``, not yet checked."""
    return merge_scenario(_as_dict(defaults), _as_dict(source))


def load_scenario(source: Source, defaults: Source) -> Scenario:
    """Load, merge onto ``defaults`` and check a scenario."""
    return build_scenario(read_scenario_dict(source, defaults))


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
        sub = path + (key,) if isinstance(key, str) else None
        if (sub is not None and isinstance(value, Mapping)
                and isinstance(out.get(key), Mapping) and sub not in _REPLACED):
            out[key] = merge_scenario(out[key], value, sub)
        else:
            out[key] = value
    return out


# --- checking ------------------------------------------------------------------------

def build_scenario(data: Mapping[str, Any]) -> Scenario:
    """Check a merged scenario dict and build the dataclasses."""
    top = Section(data, '', '', {'time_step', 'horizon', 'collision_zone', 'aircraft',
                                 'drone', 'planning', 'map', 'airport'})
    zone = top.child('collision_zone', {'radius', 'height'})
    collision_zone = CollisionZone(zone.number('radius'), zone.number('height'))
    aircraft = _aircraft(top.child('aircraft', {'start', 'phases', 'waypoints',
                                                'initial_covariance', 'uncertainty',
                                                'dimensions'}))
    time_step, horizon = _time_axis(top, aircraft.flight_plan)
    drone = _drone(top.child('drone', {'speed', 'max_climb_rate', 'max_descent_rate',
                                       'dimensions', 'uncertainty', 'sighting_covariance',
                                       'sightings', 'trajectory'}), horizon)
    p = top.child('planning', {'method', 'epsilon', 'max_trajectories'})
    planning = Planning(p.number('epsilon'), p.integer('max_trajectories'), p.choice('method'))
    scenario = Scenario(time_step, horizon, collision_zone, aircraft, drone, planning,
                        build_map(top) if top.has('map') else None,
                        build_airport(top) if top.has('airport') else None)
    check_work(scenario, drone.sightings[0].t if drone.sightings else 0.0)
    check_total_work(scenario)
    return scenario


def _time_axis(top: Section, plan: FlightPlan) -> tuple[float, float]:
    """Return the checked time step and horizon (null: the end of the flight plan)."""
    time_step = top.number('time_step')
    if top.has('horizon'):
        horizon = top.number('horizon')
    elif plan.end_time > MAX_TIME:
        raise ScenarioError(f'horizon: null means the end of the flight plan, '
                            f'{number_text(plan.end_time)} s, above the limit of '
                            f'{number_text(MAX_TIME)} s: '
                            'give a horizon')
    else:
        horizon = plan.end_time
    if time_step > horizon:
        raise ScenarioError(f'time_step: must not exceed the horizon '
                            f'({number_text(horizon)} s; got {number_text(time_step)} s)')
    return time_step, horizon


def _aircraft(a: Section) -> Aircraft:
    return Aircraft(flight_plan=_flight_plan(a),
                    initial_covariance=covariance(a.raw('initial_covariance'),
                                                  a.key('initial_covariance')),
                    uncertainty=_uncertainty(a.child('uncertainty', _UNCERTAINTY_KEYS)),
                    dimensions=_dimensions(a, ('length', 'wingspan', 'height')))


def _drone(d: Section, horizon: float) -> Drone:
    default_cov = covariance(d.raw('sighting_covariance'), d.key('sighting_covariance'))
    return Drone(speed=d.number('speed'),
                 max_climb_rate=d.number('max_climb_rate'),
                 max_descent_rate=d.number('max_descent_rate'),
                 dimensions=_dimensions(d, ('length', 'width', 'height')),
                 uncertainty=_uncertainty(d.child('uncertainty', _UNCERTAINTY_KEYS)),
                 sighting_covariance=default_cov,
                 sightings=_sightings(d, default_cov, horizon),
                 trajectory=_trajectory(d) if d.has('trajectory') else None)


_UNCERTAINTY_KEYS = {'model'}.union(*MODEL_KEYS.values())


def _uncertainty(u: Section) -> Diffusion:
    model = u.choice('model')
    u = Section(u.data, u.path, u.rule_path, {'model', *MODEL_KEYS[model]})
    return DIFFUSION_MODELS[model](**_model_values(u, MODEL_KEYS[model]))


def _model_values(u: Section, keys: tuple[str, ...]) -> dict[str, Any]:
    """Return the checked values of a diffusion model's ``keys`` in the block ``u``."""
    # Each key is a number but the vector of diffusion coefficients.
    return {k: tuple(u.vector(k)) if k == 'diffusion' else u.number(k) for k in keys}


def check_uncertainty_values(key: str, values: Mapping[str, Any]) -> None:
    """
    Check the values of every diffusion model in ``values``, the selected one or not.

    ``key`` is the block's dotted key (``drone.uncertainty``), ``values`` its keys of any
    model (``model`` too, not checked here) and their values: what the node holds for
    each model, to switch to at run time.  Raises ScenarioError naming the first bad one,
    with the bounds of a scenario file.
    """
    u = Section(values, key, key, _UNCERTAINTY_KEYS)
    for keys in MODEL_KEYS.values():
        _model_values(u, tuple(k for k in keys if k in values))


def _dimensions(node: Section, keys: tuple[str, str, str]) -> tuple[float, float, float]:
    d = node.child('dimensions', set(keys))
    return tuple(d.number(k) for k in keys)


def _flight_plan(a: Section) -> FlightPlan:
    if a.has('phases') and a.has('waypoints'):
        raise ScenarioError(f'{a.key("waypoints")}: give either phases or waypoints, not both')
    if a.has('waypoints'):
        return _waypoints(a)
    start = a.vector('start')
    keys = ('duration', 'speed', 'acceleration', 'heading', 'climb')
    phases = []
    for pn in a.items('phases', set(keys), 'phases'):
        phase = Phase(*(pn.number(k) for k in keys))
        end_speed = phase.speed + phase.acceleration * phase.duration
        if end_speed < 0.0:
            raise ScenarioError(f'{pn.key("acceleration")}: the speed would fall below 0 '
                                'within the phase')
        if end_speed > MAX_SPEED:
            raise ScenarioError(f'{pn.key("acceleration")}: the speed would reach '
                                f'{number_text(end_speed)} m/s within the phase, above '
                                f'the limit of {number_text(MAX_SPEED)} m/s')
        phases.append(phase)
    return FlightPlan.from_phases(start, phases)


def _waypoints(a: Section) -> FlightPlan:
    times: list[float] = []
    positions: list[np.ndarray] = []
    for i, wn in enumerate(a.items('waypoints', {'t', 'position'}, 'waypoints', least=2)):
        times.append(wn.number('t'))
        positions.append(wn.vector('position'))
        if i == 0 and times[0] != 0.0:
            raise ScenarioError(f'{wn.key("t")}: the first waypoint is liftoff and must be at '
                                f't = 0 (got {number_text(times[0])})')
        if i:
            _check_leg(wn.key('t'), times[-2:], positions[-2:])
    return FlightPlan.from_waypoints(times, positions)


def _check_leg(key: str, times: list[float], positions: list[np.ndarray]) -> None:
    """Refuse a waypoint not after the previous one, or reached faster than MAX_SPEED."""
    duration = times[1] - times[0]
    if duration <= 0.0:
        raise ScenarioError(f'{key}: waypoint times must increase strictly')
    # hypot, not the norm: the square of a tiny distance would underflow to 0. Compared as
    # a product: the quotient by a tiny duration could overflow.
    distance = math.hypot(*(positions[1] - positions[0]))
    if distance > MAX_SPEED * duration:
        raise ScenarioError(f'{key}: {number_text(distance)} m from the previous waypoint in '
                            f'{number_text(duration)} s is faster than the limit of '
                            f'{number_text(MAX_SPEED)} m/s')


def _sightings(d: Section, default_cov: np.ndarray, horizon: float) -> tuple[Sighting, ...]:
    if not d.has('sightings'):
        return ()
    out: list[Sighting] = []
    for sn in d.items('sightings', {'t', 'position', 'covariance'}, 'sightings', least=0):
        t = sn.number('t')
        if t >= horizon:
            raise ScenarioError(f'{sn.key("t")}: must be before the horizon '
                                f'({number_text(horizon)} s; got {number_text(t)} s)')
        if out and t <= out[-1].t:
            raise ScenarioError(f'{sn.key("t")}: sightings must be in increasing time order')
        cov = (covariance(sn.raw('covariance'), sn.key('covariance'))
               if sn.has('covariance') else default_cov)
        out.append(Sighting(t, sn.vector('position'), cov))
    return tuple(out)


def _trajectory(d: Section) -> KnownTrajectory:
    times: list[float] = []
    velocities: list[np.ndarray] = []
    for ln in d.items('trajectory', {'t', 'velocity'}, '{t, velocity}'):
        times.append(ln.number('t'))
        velocities.append(ln.vector('velocity'))
        if len(times) > 1 and times[-1] <= times[-2]:
            raise ScenarioError(f'{ln.key("t")}: times must increase strictly')
        speed = math.hypot(*velocities[-1])
        if speed > MAX_SPEED:
            raise ScenarioError(f'{ln.key("velocity")}: a speed of {number_text(speed)} m/s, '
                                f'above the limit of {number_text(MAX_SPEED)} m/s')
    return KnownTrajectory(np.array(times), np.array(velocities))
