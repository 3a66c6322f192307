"""
The node's parameters: declarations, descriptors, and the mapping to scenario keys.

Model parameters carry the dotted name of the scenario key they override
(``collision_zone.radius`` is ``collision_zone: {radius: ...}`` of a scenario file, README
"Offline assessment"), so a parameters file reads like a scenario file. Their defaults are
the values of the scenario file named by the ``scenario`` parameter (itself laid over
config/default_scenario.yaml), so ``ros2 param get`` shows what the node really uses;
values given with ``-p`` or ``--params-file`` override them. Only scalar and fixed-size keys
are parameters (3x3 matrices as 9 numbers, row-major); lists of phases, waypoints and
sightings are not. Nor are the ``map:`` and ``airport:`` sections: the node draws no map (they
are ``drone-risk map``'s), so they reach the node's scenario unchanged from its file and are
checked with it. Their ranges and names come from the core's own validation
(``core.NUMBER_BOUNDS``, ``core.CHOICES``), which also checks every change.

The descriptors state the ranges in words and give rclpy none to check: every number is
checked here or by the core, so that a refusal gives the rule's own reason. A value the
scenario in force does not read (``aircraft.start`` while a flight plan message is in
force, the values of a diffusion model not selected) is checked all the same: a parameter
is never in a state that would be refused once it is read.

Uncertainty parameters belong to one diffusion model (``core.MODEL_KEYS``): ``diffusion``
to ``brownian``, ``along_rate``/``cross_rate``/``cross_max``/``vertical_rate`` to
``paielli_erzberger``. Only the ones of the model selected by ``<vehicle>.uncertainty.model``
reach the scenario; the others default to the packaged default scenario's values for that
model.

The functions that build scenario dicts are pure (no rclpy call) and unit-tested; only
:func:`declare` and :func:`descriptor` touch rclpy, and the descriptors' rcl_interfaces types.
"""

import copy
import dataclasses
from dataclasses import dataclass
import math
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter

from ..core import ALERT_THRESHOLD, CHOICES, MODEL_KEYS, NUMBER_BOUNDS
from ..core import check_uncertainty_values
from ..core import check_work
from ..core import number_text
from ..core import Scenario
from ..core import vector
from ..share import load_scenario, read_scenario_dict
from ..tracking.alerting import check_thresholds
from ..tracking.compute_threads import DEFAULT_COMPUTE_THREADS
from ..tracking.compute_threads import MAX_COMPUTE_THREADS
from ..tracking.compute_threads import MIN_COMPUTE_THREADS
from ..tracking.fleet import MAX_AIRCRAFT_LIMIT
from ..tracking.geodetic import check_origin
from ..tracking.geodetic import DEFAULT_MAX_DISTANCE
from ..tracking.geodetic import geodetic_input
from ..tracking.geodetic import GeodeticInput
from ..tracking.hold_advice import check_hold
from ..tracking.hold_advice import DEFAULT_MAX_DELAY
from ..tracking.hold_advice import DEFAULT_PERIOD
from ..tracking.hold_advice import DEFAULT_STEP
from ..tracking.hold_advice import MAX_HOLD_DELAY
from ..tracking.hold_advice import MAX_HOLD_PERIOD
from ..tracking.hold_advice import MAX_HOLD_STEPS
from ..tracking.hold_advice import MIN_HOLD_PERIOD
from ..tracking.input_guard import GuardLimits
from ..tracking.stamps import seconds_to_ns

DOUBLE, INTEGER, STRING, BOOL = 'double', 'integer', 'string', 'bool'
VECTOR3, MATRIX3 = 'vector3', 'matrix3'   # double arrays of 3 and 9 (row-major 3x3)

#: The latest time a parameter may give as a stamp: builtin_interfaces/Time carries its
#: seconds as int32 (2^31 s would go out as -2^31).
MAX_STAMP_SECONDS = 2 ** 31 - 1

_ROS_TYPES = {DOUBLE: ParameterType.PARAMETER_DOUBLE,
              INTEGER: ParameterType.PARAMETER_INTEGER,
              STRING: ParameterType.PARAMETER_STRING,
              BOOL: ParameterType.PARAMETER_BOOL,
              VECTOR3: ParameterType.PARAMETER_DOUBLE_ARRAY,
              MATRIX3: ParameterType.PARAMETER_DOUBLE_ARRAY}


@dataclass(frozen=True)
class Spec:
    """One parameter: name (= dotted scenario key for model parameters), type, limits."""

    name: str
    kind: str
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    default: Any = None            # node parameters only
    model: Optional[str] = None    # uncertainty parameters: the model they belong to
    read_only: bool = False
    constraints: str = ''
    why: str = ''                  # node parameters: why the range is what it is


def _model_spec(name: str, kind: str, description: str, model: Optional[str] = None,
                constraints: str = '') -> Spec:
    """Return a model parameter's Spec with its range and names from the core's tables."""
    rules = [constraints] if constraints else []
    low = high = None
    bounds = NUMBER_BOUNDS.get(name)
    if name in CHOICES:
        rules.insert(0, ' or '.join(repr(c) for c in CHOICES[name]))
    elif bounds is not None and kind in (DOUBLE, INTEGER):
        low, high = bounds.low, bounds.high     # the range is inclusive: strict low below
        if bounds.low_open and not constraints:
            rules.insert(0, f'> {bounds.low:g}')
    elif bounds is not None and kind == VECTOR3:
        rules.insert(0, f'3 numbers {bounds.describe()}')
    return Spec(name, kind, description, low, high, model=model, constraints='; '.join(rules))


_UNCERTAINTY_TEXT = {
    'diffusion': (VECTOR3, 'diffusion q_a, q_c, q_v (m^2/s) along track, cross track, '
                           'vertical'),
    'along_rate': (DOUBLE, 'g_a, along-track sigma growth (m/s)'),
    'cross_rate': (DOUBLE, 'g_c, cross-track sigma growth (m per m flown)'),
    'cross_max': (DOUBLE, 'cap of the cross-track sigma (m)'),
    'vertical_rate': (DOUBLE, 'g_v, vertical sigma growth (m/s)'),
}


def _uncertainty_specs(vehicle: str, what: str) -> List[Spec]:
    p = f'{vehicle}.uncertainty'
    specs = [_model_spec(f'{p}.model', STRING, f'diffusion model of the {what} position error')]
    for model, keys in MODEL_KEYS.items():
        for key in keys:
            kind, text = _UNCERTAINTY_TEXT[key]
            specs.append(_model_spec(f'{p}.{key}', kind, f'{model}: {text}', model=model))
    return specs


#: Model parameters, overriding the scenario file's keys of the same dotted name.
SCENARIO_SPECS: Tuple[Spec, ...] = (
    _model_spec('time_step', DOUBLE, 'time between output samples (s)'),
    _model_spec('horizon', DOUBLE, 'end of the assessment (s after liftoff); 0: end of the '
                'flight plan', constraints='0, or >= time_step'),
    _model_spec('collision_zone.radius', DOUBLE, 'radius r of the collision cylinder (m)'),
    _model_spec('collision_zone.height', DOUBLE, 'height h of the collision cylinder (m)'),
    _model_spec('aircraft.start', VECTOR3, 'CA position at liftoff (m) for the phases of the '
                'default flight plan'),
    _model_spec('aircraft.initial_covariance', MATRIX3, 'CA position covariance at liftoff '
                '(m^2), 9 numbers row-major', constraints='symmetric, positive semi-definite'),
    *_uncertainty_specs('aircraft', 'CA'),
    _model_spec('aircraft.dimensions.length', DOUBLE, 'CA length (m)'),
    _model_spec('aircraft.dimensions.wingspan', DOUBLE, 'CA wingspan (m)'),
    _model_spec('aircraft.dimensions.height', DOUBLE, 'CA height (m)'),
    _model_spec('drone.speed', DOUBLE, 'assumed intruder speed V, its maximum (m/s)'),
    _model_spec('drone.max_climb_rate', DOUBLE, 'drone climb limit (m/s)'),
    _model_spec('drone.max_descent_rate', DOUBLE, 'drone descent limit (m/s)'),
    _model_spec('drone.dimensions.length', DOUBLE, 'drone length (m)'),
    _model_spec('drone.dimensions.width', DOUBLE, 'drone width (m)'),
    _model_spec('drone.dimensions.height', DOUBLE, 'drone height (m)'),
    *_uncertainty_specs('drone', 'drone'),
    _model_spec('drone.sighting_covariance', MATRIX3, 'covariance (m^2) of sightings that '
                'carry none (PointStamped), 9 numbers row-major',
                constraints='symmetric, positive semi-definite'),
    _model_spec('planning.method', STRING, 'how P(t) is computed from the course family: '
                'quadrature over the collision tolerance, or paper: the plain mean (Eq. 19)'),
    _model_spec('planning.epsilon', DOUBLE, 'convergence of the trajectory family: relative '
                'change of P(t) to its peak (paper Eq. 20)'),
    _model_spec('planning.max_trajectories', INTEGER, 'largest number M of planned '
                'trajectories'),
)

#: Node parameters (not in the scenario file).
NODE_SPECS: Tuple[Spec, ...] = (
    Spec('scenario', STRING, 'scenario YAML file for every model setting (its sightings are '
         "not replayed); '': config/default_scenario.yaml", default='', read_only=True),
    Spec('frame_id', STRING, 'the frame of fixes, flight plans and outputs', default='map',
         constraints='not empty'),
    Spec('liftoff_time', DOUBLE, "ROS time (s) at which the scenario's flight plan lifts off; "
         'the latest of it and a flight plan message is in force; negative: none', -1.0,
         float(MAX_STAMP_SECONDS), default=-1.0,
         why='outputs carry liftoff as their stamp, whose seconds builtin_interfaces/Time '
             'holds as int32'),
    Spec('track_timeout', DOUBLE, 'drop a track and its risk when no fix of it was accepted for '
         'this long (s, node clock)', 0.1, 86400.0, default=30.0),
    Spec('max_tracks', INTEGER, 'most live tracks; fixes of new track ids are refused while '
         'this many are live', 1, 1000, default=32),
    Spec('max_aircraft', INTEGER, 'most live aircraft (flight plans of distinct ids); plans '
         'of new aircraft ids are refused while this many are live', 1, MAX_AIRCRAFT_LIMIT,
         default=8, why='the plan subscription keeps one plan per aircraft for a node that '
                        f'starts late, {MAX_AIRCRAFT_LIMIT} at most'),
    Spec('alert.on_threshold', DOUBLE, 'an alert (of the combined risk, and of each track) '
         'switches on when its peak probability reaches this', 0.0, 1.0,
         default=ALERT_THRESHOLD),
    Spec('alert.off_threshold', DOUBLE, 'an active alert switches off when its peak falls '
         'below this', 0.0, 1.0, default=0.005, constraints='<= alert.on_threshold'),
    Spec('input.max_future', DOUBLE, 'refuse fixes stamped more than this ahead of the node '
         'clock (s)', 0.0, 1e6, default=1.0),
    Spec('input.stale_after', DOUBLE, 'refuse fixes older than this on arrival; diagnostics '
         'warn about tracks whose latest fix is older (s)', 1e-3, 1e9, default=5.0),
    Spec('input.max_abs_coordinate', DOUBLE, 'refuse positions with a coordinate larger in '
         'magnitude (m)', 1.0, 1e9, default=1.0e5),
    Spec('origin', VECTOR3, 'latitude, longitude (deg) and altitude above the WGS84 ellipsoid '
         "(m) of the frame's origin, its x east, y north, z up; unset: no WGS84 input",
         default=None, read_only=True, constraints='unset, or 3 numbers'),
    Spec('input.max_origin_distance', DOUBLE, 'refuse WGS84 fixes farther than this from the '
         'origin, horizontally (m)', 1.0, 1e7, default=DEFAULT_MAX_DISTANCE),
    Spec('hold.max_delay', DOUBLE, 'hold advice: the longest liftoff delay assessed (s)', 0.0,
         MAX_HOLD_DELAY, default=DEFAULT_MAX_DELAY),
    Spec('hold.step', DOUBLE, 'hold advice: the step of the liftoff delays 0, step, ... '
         '<= hold.max_delay (s)', default=DEFAULT_STEP,
         constraints=f'> 0 and <= {MAX_HOLD_DELAY:g}; at most {MAX_HOLD_STEPS} steps up to '
                     'hold.max_delay'),
    Spec('hold.period', DOUBLE, 'hold advice: recomputed after fixes, plans or parameters '
         'changed, at most this often (s)', MIN_HOLD_PERIOD, MAX_HOLD_PERIOD,
         default=DEFAULT_PERIOD),
    Spec('diagnostics_period', DOUBLE, 'period of /diagnostics and of the track timeout check '
         '(s, node clock)', 0.05, 3600.0, default=1.0, read_only=True),
    Spec('compute_threads', INTEGER, 'threads that compute fixes at once (a track and '
         'aircraft in one at a time; the outputs are the same with any number)',
         MIN_COMPUTE_THREADS, MAX_COMPUTE_THREADS, default=DEFAULT_COMPUTE_THREADS,
         read_only=True),
)

ALL_SPECS: Tuple[Spec, ...] = SCENARIO_SPECS + NODE_SPECS
SPECS_BY_NAME: Dict[str, Spec] = {s.name: s for s in ALL_SPECS}


# --- pure mapping ----------------------------------------------------------------------------

def _get(tree: Mapping[str, Any], dotted: str) -> Any:
    node: Any = tree
    for part in dotted.split('.'):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _set(tree: Dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split('.')
    node = tree
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


def _to_param(spec: Spec, value: Any) -> Any:
    """Convert a scenario value to the parameter's (flat matrices, floats for doubles)."""
    if value is None:
        if spec.name == 'horizon':
            return 0.0
        return copy.deepcopy(spec.default)
    if spec.kind == MATRIX3:
        return [float(x) for row in value for x in row]
    if spec.kind == VECTOR3:
        return [float(x) for x in value]
    if spec.kind == DOUBLE:
        return float(value)
    if spec.kind == INTEGER:
        return int(value)
    return value


def _to_scenario(spec: Spec, value: Any) -> Any:
    """Convert a parameter value to the scenario file's."""
    if spec.kind == MATRIX3:
        flat = [float(x) for x in value]
        if len(flat) != 9:
            return flat   # build_scenario names the key and says what is wrong
        return [flat[0:3], flat[3:6], flat[6:9]]
    if spec.kind == VECTOR3:
        return [float(x) for x in value]
    if spec.name == 'horizon' and value == 0.0:
        return None
    return value


def parameter_defaults(scenario: Mapping[str, Any]) -> Dict[str, Any]:
    """Return every parameter's default; the model ones from a merged scenario dict."""
    values, packaged = {}, None
    for spec in SCENARIO_SPECS:
        value = _get(scenario, spec.name)
        if value is None and spec.model is not None:
            packaged = packaged or read_scenario_dict({})
            value = _model_fallback(spec, packaged)
        values[spec.name] = _to_param(spec, value)
    values.update({s.name: copy.deepcopy(s.default) for s in NODE_SPECS})
    return values


def _model_fallback(spec: Spec, packaged: Mapping[str, Any]) -> Any:
    """
    Return the packaged default scenario's value of a parameter of an unselected model.

    Taken from the same vehicle where the default scenario gives it that model, else from
    the other vehicle: a value to start from when the model is switched at run time.
    """
    vehicle, _, key = spec.name.split('.')
    for source in sorted(('aircraft', 'drone'), key=lambda v: v != vehicle):
        block = _get(packaged, f'{source}.uncertainty')
        if isinstance(block, Mapping) and block.get('model') == spec.model and key in block:
            return block[key]
    raise ValueError(f'{spec.name}: the default scenario gives no {spec.model!r} model to '
                     'take a default from')


def scenario_dict(base: Mapping[str, Any], values: Mapping[str, Any],
                  waypoints: Optional[Sequence[Mapping[str, Any]]] = None,
                  phases: Optional[Tuple[Sequence[float], Sequence[Mapping[str, Any]]]] = None
                  ) -> Dict[str, Any]:
    """
    Build the scenario dict the node evaluates: ``base`` with the parameters over it.

    ``base`` is the merged scenario file (with its sightings removed); ``waypoints`` or
    ``phases`` (start, phases), when a flight plan arrived, replace the aircraft's plan.
    Nothing here is checked: pass the result to ``core.load_scenario``, which names the key
    of any problem.
    """
    out = copy.deepcopy(dict(base))
    for spec in SCENARIO_SPECS:
        if spec.name not in values or spec.model is not None:
            continue
        if spec.name.endswith('.uncertainty.model'):
            vehicle = spec.name.split('.')[0]
            model = values[spec.name]
            block: Dict[str, Any] = {'model': model}
            for sub in SCENARIO_SPECS:
                if sub.model == model and sub.name.startswith(vehicle + '.uncertainty.'):
                    block[sub.name.rsplit('.', 1)[1]] = _to_scenario(sub, values[sub.name])
            _set(out, f'{vehicle}.uncertainty', block)
            continue
        _set(out, spec.name, _to_scenario(spec, values[spec.name]))
    aircraft = out.setdefault('aircraft', {})
    if waypoints is not None:
        aircraft.pop('phases', None)
        aircraft['waypoints'] = [copy.deepcopy(dict(w)) for w in waypoints]
    elif phases is not None:
        aircraft.pop('waypoints', None)
        aircraft['start'] = [float(x) for x in phases[0]]
        aircraft['phases'] = [copy.deepcopy(dict(p)) for p in phases[1]]
    return out


def evaluated_scenario(base: Mapping[str, Any], values: Mapping[str, Any],
                       waypoints: Optional[Sequence[Mapping[str, Any]]] = None,
                       phase_plan: Any = None) -> Scenario:
    """
    Build and check the scenario of the parameters and the flight plan in force.

    The core checks it as it checks a scenario file (``core.load_scenario``) and checks the
    work of a series from liftoff. A plan of phases (``ros_convert.PhasePlan``) is checked
    as its scenario phases and then flown exactly as its points give it. Raises
    ScenarioError with the reason.
    """
    phases = (phase_plan.start, phase_plan.phases) if phase_plan is not None else None
    _check_unread(values, waypoints is not None or phase_plan is not None)
    for vehicle in ('aircraft', 'drone'):       # the unselected model's values too
        block = f'{vehicle}.uncertainty'
        check_uncertainty_values(block, {s.name.rsplit('.', 1)[1]: _to_scenario(s, values[s.name])
                                         for s in SCENARIO_SPECS if s.model is not None
                                         and s.name.startswith(block) and s.name in values})
    scenario = load_scenario(scenario_dict(base, values, waypoints, phases))
    if phase_plan is not None:
        plan = phase_plan.flight_plan
        horizon = plan.end_time if _to_scenario(SPECS_BY_NAME['horizon'],
                                                values['horizon']) is None else scenario.horizon
        scenario = dataclasses.replace(
            scenario, horizon=horizon,
            aircraft=dataclasses.replace(scenario.aircraft, flight_plan=plan))
    check_work(scenario, 0.0)
    return scenario


def without_sightings(scenario: Mapping[str, Any]) -> Dict[str, Any]:
    """Return a scenario dict without its sightings (the node plans from live ones)."""
    out = copy.deepcopy(dict(scenario))
    drone = out.get('drone')
    if isinstance(drone, dict):
        drone['sightings'] = []
    return out


@dataclass(frozen=True)
class NodeSettings:
    """The node parameters in a checked, typed form."""

    frame_id: str
    liftoff_ns: Optional[int]        # None: no liftoff time, wait for a flight plan message
    track_timeout_ns: int
    max_tracks: int
    max_aircraft: int
    on_threshold: float
    off_threshold: float
    limits: GuardLimits
    diagnostics_period: float
    geodetic: GeodeticInput
    hold_max_delay: float = DEFAULT_MAX_DELAY
    hold_step: float = DEFAULT_STEP
    hold_period: float = DEFAULT_PERIOD
    compute_threads: int = DEFAULT_COMPUTE_THREADS


def node_settings(values: Mapping[str, Any]) -> Tuple[Optional[NodeSettings], Optional[str]]:
    """Check the node parameters together: (settings, None) or (None, reason)."""
    frame_id = str(values['frame_id'])
    if not frame_id:
        return None, 'frame_id: must not be empty'
    on, off = float(values['alert.on_threshold']), float(values['alert.off_threshold'])
    reason = check_thresholds(on, off)
    if reason is not None:
        return None, reason
    reason = check_origin(values['origin'])
    if reason is not None:
        return None, reason
    hold = [float(values[f'hold.{k}']) for k in ('max_delay', 'step', 'period')]
    reason = check_hold(*hold)       # its reason first: the rule is the hold advice's
    if reason is not None:
        return None, reason
    for spec in NODE_SPECS:
        reason = _range_reason(spec, values.get(spec.name, spec.default))
        if reason is not None:
            return None, reason
    liftoff = float(values['liftoff_time'])
    limits = GuardLimits(frame_id=frame_id, max_future=float(values['input.max_future']),
                         stale_after=float(values['input.stale_after']),
                         max_abs_coordinate=float(values['input.max_abs_coordinate']))
    return NodeSettings(frame_id=frame_id,
                        liftoff_ns=seconds_to_ns(liftoff) if liftoff >= 0.0 else None,
                        track_timeout_ns=seconds_to_ns(float(values['track_timeout'])),
                        max_tracks=int(values['max_tracks']),
                        max_aircraft=int(values['max_aircraft']),
                        on_threshold=on, off_threshold=off, limits=limits,
                        diagnostics_period=float(values['diagnostics_period']),
                        geodetic=geodetic_input(frame_id, values['origin'],
                                                values['input.max_origin_distance']),
                        hold_max_delay=hold[0], hold_step=hold[1], hold_period=hold[2],
                        compute_threads=int(values['compute_threads'])), None


def _range_reason(spec: Spec, value: Any) -> Optional[str]:
    """Return why the number ``value`` of a node parameter is refused, or None."""
    if spec.low is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    x = float(value)
    if not math.isfinite(x):
        return f'{spec.name}: must be finite (got {value!r})'
    if spec.low <= x <= spec.high:
        return None
    why = f': {spec.why}' if spec.why else ''
    return f'{spec.name}: must be {_range_text(spec)} (got {number_text(x)}){why}'


def _range_text(spec: Spec) -> str:
    """Return a number parameter's inclusive range [low, high] as its descriptor states it."""
    return f'in [{number_text(spec.low)}, {number_text(spec.high)}]'


def _check_unread(values: Mapping[str, Any], plan_in_force: bool) -> None:
    """Check ``aircraft.start`` with the core's rule while a plan message replaces it."""
    name = 'aircraft.start'
    if plan_in_force and name in values:
        vector(_to_scenario(SPECS_BY_NAME[name], values[name]), name, NUMBER_BOUNDS[name])


# --- rclpy ---------------------------------------------------------------------------------

def descriptor(spec: Spec) -> ParameterDescriptor:
    """
    Build the ParameterDescriptor of a parameter: type, description, constraints, read-only.

    The range is stated in ``additional_constraints`` only: rclpy checks no range, so that
    a value out of range is refused by the check that owns the rule, with its reason.
    """
    d = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.kind],
                            description=spec.description, read_only=spec.read_only)
    constraints = []
    if spec.low is not None and spec.kind in (DOUBLE, INTEGER):
        constraints.append(_range_text(spec))
    if spec.kind == MATRIX3:
        constraints.append('9 numbers')
    if spec.constraints:
        constraints.append(spec.constraints)
    if spec.model is not None:
        constraints.append(f'used when the model is {spec.model!r}')
    d.additional_constraints = '; '.join(constraints)
    return d


def declare(node: Any, scenario: Mapping[str, Any]) -> Dict[str, Any]:
    """
    Declare every parameter but ``scenario`` (declared first, to find the file).

    Defaults come from the merged scenario dict; overrides from the command line or a
    parameters file win. Returns the resulting values by name.
    """
    defaults = parameter_defaults(scenario)
    values = {}
    for spec in ALL_SPECS:
        if spec.name == 'scenario':
            continue
        default = defaults[spec.name]
        if default is None:     # unset unless given: declared by its type alone
            default = Parameter.Type(_ROS_TYPES[spec.kind])
        param = node.declare_parameter(spec.name, default, descriptor(spec))
        values[spec.name] = param.value
    return values
