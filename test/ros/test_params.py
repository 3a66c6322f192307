"""Parameter declarations and the mapping ROS parameters <-> scenario keys (no node)."""

import math

from builtin_interfaces.msg import Time
from drone_risk_ros import load_scenario
from drone_risk_ros import read_scenario_dict
from drone_risk_ros.core import CHOICES
from drone_risk_ros.core import MAX_TIME
from drone_risk_ros.core import MAX_TRAJECTORIES
from drone_risk_ros.core import NUMBER_BOUNDS
from drone_risk_ros.core import ScenarioError
from drone_risk_ros.ros import convert as ros_convert
from drone_risk_ros.ros import params as node_params
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.serialization import deserialize_message
from rclpy.serialization import serialize_message


@pytest.fixture(scope='module')
def merged():
    return read_scenario_dict({})


def test_every_spec_has_a_description_and_a_type():
    names = [s.name for s in node_params.ALL_SPECS]
    assert len(names) == len(set(names))
    for spec in node_params.ALL_SPECS:
        d = node_params.descriptor(spec)
        assert d.description and d.name == spec.name
        assert d.type != ParameterType.PARAMETER_NOT_SET


def test_ranges_in_descriptors():
    d = node_params.descriptor(node_params.SPECS_BY_NAME['collision_zone.radius'])
    assert d.additional_constraints.startswith('in [0, 1e+09]')
    assert '> 0' in d.additional_constraints          # strict: the core's check refuses 0
    d = node_params.descriptor(node_params.SPECS_BY_NAME['planning.max_trajectories'])
    assert d.additional_constraints == f'in [1, {MAX_TRAJECTORIES}]'
    d = node_params.descriptor(node_params.SPECS_BY_NAME['horizon'])
    assert d.additional_constraints.startswith(f'in [0, {MAX_TIME:g}]')
    assert node_params.descriptor(node_params.SPECS_BY_NAME['scenario']).read_only


@pytest.mark.parametrize('spec', node_params.ALL_SPECS, ids=lambda s: s.name)
def test_rclpy_checks_no_range(spec):
    """Each range is checked by the rule that owns it, so a refusal gives its reason."""
    d = node_params.descriptor(spec)
    assert not d.floating_point_range and not d.integer_range


def _range(spec):
    """Return the descriptor and the inclusive range (low, high) it states."""
    d = node_params.descriptor(spec)
    stated = d.additional_constraints.split(';')[0]
    if spec.low is None:
        return d, None
    assert stated == f'in [{spec.low:g}, {spec.high:g}]', stated
    return d, (spec.low, spec.high)


RANGED = [s for s in node_params.SCENARIO_SPECS
          if s.kind in (node_params.DOUBLE, node_params.INTEGER, node_params.VECTOR3)]
# What else a value at the top of a range needs to make a valid scenario.
HIGH_CONTEXT = {'time_step': {'horizon': MAX_TIME}, 'horizon': {'time_step': 100.0}}


def _core_refusal(merged, spec, value, context=None):
    """Build the node's scenario with ``spec`` at ``value``: None, or the core's reason."""
    values = node_params.parameter_defaults(merged)
    values.update(context or {})
    if spec.model is not None:                      # make its model the one in use
        values[spec.name.rsplit('.', 1)[0] + '.model'] = spec.model
    values[spec.name] = value
    try:
        load_scenario(node_params.scenario_dict(node_params.without_sightings(merged), values))
    except ScenarioError as exc:
        return str(exc)
    return None


@pytest.mark.parametrize('spec', RANGED, ids=lambda s: s.name)
def test_descriptor_ranges_are_what_the_core_accepts(merged, spec):
    """At each end of a parameter's range the core accepts; just beyond, it refuses."""
    d, r = _range(spec)
    if spec.kind == node_params.VECTOR3:
        bounds = NUMBER_BOUNDS[spec.name]
        assert bounds.describe() in d.additional_constraints
        low, high = bounds.low, bounds.high
    else:
        low, high = r
    strict = f'> {low:g}' in d.additional_constraints

    def value(x):
        if spec.kind == node_params.VECTOR3:
            return [x, 0.0, 0.0] if x < 0 else [x] * 3
        return x if spec.kind == node_params.DOUBLE else int(x)

    beyond_high = high + 1 if spec.kind == node_params.INTEGER else math.nextafter(high, math.inf)
    below_low = low - 1 if spec.kind == node_params.INTEGER else math.nextafter(low, -math.inf)
    context = HIGH_CONTEXT.get(spec.name)
    assert _core_refusal(merged, spec, value(high), context) is None
    assert spec.name in _core_refusal(merged, spec, value(beyond_high), context)
    assert spec.name in _core_refusal(merged, spec, value(below_low))
    refusal = _core_refusal(merged, spec, value(low))
    if strict:
        assert spec.name in refusal
    else:
        assert refusal is None


@pytest.mark.parametrize('name', sorted(CHOICES))
def test_names_are_the_cores_choices(merged, name):
    spec = node_params.SPECS_BY_NAME[name]
    d = node_params.descriptor(spec)
    assert spec.kind == node_params.STRING
    assert d.additional_constraints.startswith(' or '.join(repr(c) for c in CHOICES[name]))
    for choice in CHOICES[name]:
        assert _core_refusal(merged, spec, choice) is None
    assert name in _core_refusal(merged, spec, 'none of them')


def test_planning_method_reaches_the_scenario(merged):
    values = node_params.parameter_defaults(merged)
    assert values['planning.method'] == 'quadrature'     # config/default_scenario.yaml
    values['planning.method'] = 'paper'
    data = node_params.scenario_dict(node_params.without_sightings(merged), values)
    assert load_scenario(data).planning.method == 'paper'


def test_model_parameters_mirror_scenario_keys(merged):
    """Every model parameter names a scalar or fixed-size key of the default scenario."""
    for spec in node_params.SCENARIO_SPECS:
        node = merged
        for part in spec.name.split('.')[:-1]:
            node = node[part]
        leaf = spec.name.split('.')[-1]
        if spec.model is None and spec.name != 'horizon':
            assert leaf in node, spec.name


def test_defaults_are_the_scenario_values(merged):
    values = node_params.parameter_defaults(merged)
    assert values['collision_zone.radius'] == 500.0
    assert values['drone.speed'] == 20.0
    assert values['horizon'] == 0.0                         # null: end of the flight plan
    assert values['planning.max_trajectories'] == 256
    assert values['drone.sighting_covariance'] == [25.0, 0.0, 0.0, 0.0, 25.0, 0.0, 0.0, 0.0,
                                                   9.0]
    assert values['aircraft.uncertainty.model'] == 'paielli_erzberger'
    assert values['aircraft.uncertainty.along_rate'] == 2.78
    assert values['drone.uncertainty.diffusion'] == [4.0, 4.0, 1.0]
    assert values['frame_id'] == 'map'
    for spec in node_params.ALL_SPECS:   # the declared types
        value = values[spec.name]
        kind = {node_params.DOUBLE: float, node_params.INTEGER: int, node_params.STRING: str,
                node_params.BOOL: bool, node_params.VECTOR3: list,
                node_params.MATRIX3: list}[spec.kind]
        assert type(value) is kind or (value is None and spec.default is None), spec.name
    assert values['origin'] is None     # unset: declared by its type alone


def test_unchanged_parameters_give_the_scenario(merged):
    base = node_params.without_sightings(merged)
    data = node_params.scenario_dict(base, node_params.parameter_defaults(merged))
    got, want = load_scenario(data), load_scenario(base)
    assert got.horizon == want.horizon == 69.9
    np.testing.assert_array_equal(got.drone.sighting_covariance, want.drone.sighting_covariance)
    assert got.drone.sightings == ()


def test_overrides_reach_the_scenario(merged):
    base = node_params.without_sightings(merged)
    values = node_params.parameter_defaults(merged)
    values.update({'collision_zone.radius': 250.0, 'horizon': 40.0,
                   'aircraft.initial_covariance': [4.0, 0, 0, 0, 4.0, 0, 0, 0, 1.0],
                   'drone.uncertainty.model': 'paielli_erzberger',
                   'planning.max_trajectories': 9})
    data = node_params.scenario_dict(base, values)
    assert data['drone']['uncertainty'] == {'model': 'paielli_erzberger', 'along_rate': 2.78,
                                            'cross_rate': 0.003685, 'cross_max': 100.0,
                                            'vertical_rate': 2.99}
    assert data['aircraft']['initial_covariance'] == [[4.0, 0, 0], [0, 4.0, 0], [0, 0, 1.0]]
    s = load_scenario(data)
    assert (s.collision_zone.radius, s.horizon, s.planning.max_trajectories) == (250.0, 40.0, 9)
    # The inactive model's parameters do not reach the scenario; those of a model the
    # scenario does not select start from the packaged default scenario's (here the drone's).
    values['aircraft.uncertainty.model'] = 'brownian'
    assert node_params.scenario_dict(base, values)['aircraft']['uncertainty'] == {
        'model': 'brownian', 'diffusion': merged['drone']['uncertainty']['diffusion']}


def test_waypoints_replace_phases(merged):
    base = node_params.without_sightings(merged)
    wps = [{'t': 0.0, 'position': [0.0, 0.0, 0.0]}, {'t': 10.0, 'position': [600.0, 0, 50.0]}]
    data = node_params.scenario_dict(base, node_params.parameter_defaults(merged), wps)
    assert 'phases' not in data['aircraft']
    s = load_scenario(data)
    assert s.horizon == 10.0
    np.testing.assert_array_equal(s.aircraft.flight_plan.position(5.0), [300.0, 0.0, 25.0])


@pytest.mark.parametrize('name, value, fragment', [
    ('collision_zone.radius', -1.0, 'collision_zone.radius'),
    ('aircraft.initial_covariance', [1.0, 0, 0, 0, -1.0, 0, 0, 0, 1.0],
     'aircraft.initial_covariance'),
    ('aircraft.initial_covariance', [1.0, 2.0], 'aircraft.initial_covariance'),
    ('drone.uncertainty.model', 'nope', 'drone.uncertainty.model'),
    ('horizon', 0.05, 'time_step'),
])
def test_bad_values_are_named_by_the_core(merged, name, value, fragment):
    values = node_params.parameter_defaults(merged)
    values[name] = value
    with pytest.raises(ScenarioError, match=fragment.replace('.', r'\.')):
        load_scenario(node_params.scenario_dict(node_params.without_sightings(merged), values))


def test_node_settings(merged):
    values = node_params.parameter_defaults(merged)
    settings, reason = node_params.node_settings(values)
    assert reason is None and settings.frame_id == 'map'
    assert settings.limits.max_abs_coordinate == 1e5 and settings.liftoff_ns is None
    assert (settings.max_tracks, settings.track_timeout_ns) == (32, 30 * 10 ** 9)
    values.update({'liftoff_time': 1767225600.0, 'frame_id': 'airport'})
    settings, _ = node_params.node_settings(values)
    assert settings.liftoff_ns == 1767225600 * 10 ** 9 and settings.limits.frame_id == 'airport'
    values.update({'liftoff_time': 0.0})      # 0 is a time (a simulation's start)
    assert node_params.node_settings(values)[0].liftoff_ns == 0
    for change, fragment in [({'frame_id': ''}, 'frame_id'),
                             ({'alert.off_threshold': 0.5}, 'alert.off_threshold')]:
        bad = dict(values, **change)
        settings, reason = node_params.node_settings(bad)
        assert settings is None and fragment in reason


def test_liftoff_time_is_bounded_by_what_a_stamp_carries(merged):
    """A liftoff past 2^31 - 1 s went out as a negative header.stamp.sec; it is refused."""
    values = node_params.parameter_defaults(merged)
    top = node_params.MAX_STAMP_SECONDS
    for seconds in (float(top), top - 0.5):
        settings, reason = node_params.node_settings(dict(values, liftoff_time=seconds))
        assert reason is None
        sent = deserialize_message(serialize_message(ros_convert.ns_to_stamp(
            settings.liftoff_ns)), Time)
        assert ros_convert.stamp_to_ns(sent) == settings.liftoff_ns
    for seconds in (top + 1.0, 3e9):
        settings, reason = node_params.node_settings(dict(values, liftoff_time=seconds))
        assert settings is None
        assert reason.startswith(f'liftoff_time: must be in [-1, {top}] (got ')
        assert 'int32' in reason
    # What the bound protects against: one second more does not survive the wire.
    wrapped = deserialize_message(serialize_message(Time(sec=top + 1)), Time)
    assert wrapped.sec != top + 1


@pytest.mark.parametrize('name', [s.name for s in node_params.NODE_SPECS if s.low is not None])
def test_node_ranges_are_checked_with_the_reason(merged, name):
    """With no range in rclpy, node_settings refuses just beyond each end, naming it."""
    spec = node_params.SPECS_BY_NAME[name]
    values = node_params.parameter_defaults(merged)
    if spec.kind == node_params.INTEGER:
        inside, outside = (int(spec.low), int(spec.high)), (int(spec.low) - 1, int(spec.high) + 1)
    else:
        inside = (spec.low, spec.high)
        outside = (math.nextafter(spec.low, -math.inf), math.nextafter(spec.high, math.inf))
    context = {'alert.off_threshold': {'alert.on_threshold': 1.0},
               'alert.on_threshold': {'alert.off_threshold': 0.0}}.get(name, {})
    for value in inside:
        assert node_params.node_settings(dict(values, **context, **{name: value}))[1] is None
    for value in outside:
        settings, reason = node_params.node_settings(dict(values, **context, **{name: value}))
        assert settings is None and reason.startswith(f'{name}: must be '), reason


def _plan_values(merged, **changes):
    values = node_params.parameter_defaults(merged)
    values.update(changes)
    return values


@pytest.mark.parametrize(('start', 'fragment'), [
    ([], 'aircraft.start: must be a list of 3 numbers'),
    ([math.nan, 0.0, 0.0], 'aircraft.start[0]: must be finite'),
    ([0.0, 2e9, 0.0], 'aircraft.start[1]'),
])
def test_start_is_checked_while_a_plan_replaces_it(merged, start, fragment):
    """A plan message replaces aircraft.start: the parameter is checked all the same."""
    base = node_params.without_sightings(merged)
    waypoints = [{'t': 0.0, 'position': [0.0, 0.0, 0.0]},
                 {'t': 60.0, 'position': [3000.0, 3000.0, 300.0]}]
    good = node_params.evaluated_scenario(base, _plan_values(merged), waypoints)
    assert good.aircraft.flight_plan.end_time == 60.0
    with pytest.raises(ScenarioError) as refused:
        node_params.evaluated_scenario(base, _plan_values(merged, **{'aircraft.start': start}),
                                       waypoints)
    assert fragment in str(refused.value)


def test_packaged_params_file_declares_known_parameters():
    import yaml
    from drone_risk_ros import share
    data = yaml.safe_load(share.config_file('drone_risk_node.yaml').read_text())
    params = data['/**/drone_risk']['ros__parameters']

    def flatten(tree, prefix=''):
        for key, value in tree.items():
            if isinstance(value, dict):
                yield from flatten(value, f'{prefix}{key}.')
            else:
                yield f'{prefix}{key}', value
    defaults = node_params.parameter_defaults(read_scenario_dict({}))
    for name, value in flatten(params):
        assert name in node_params.SPECS_BY_NAME, name
        assert type(value) is type(defaults[name]), name   # strictly typed: 500.0, not 500
        assert value == defaults[name], name                # the file documents the defaults


def test_map_and_airport_sections_are_no_parameters_and_reach_the_node_unchanged(merged):
    """The node draws no map: its sections pass from the scenario file, checked with it."""
    assert not [s.name for s in node_params.ALL_SPECS
                if s.name.split('.')[0] in ('map', 'airport')]
    base = node_params.without_sightings(merged)
    base['map'] = dict(base['map'], step=250.0)
    scenario = load_scenario(node_params.scenario_dict(base, node_params.parameter_defaults(
        merged)))
    assert scenario.map_grid.step == 250.0
    assert scenario.airport.runway == tuple(tuple(end) for end in merged['airport']['runway'])
    base['map'] = dict(base['map'], step=-1.0)
    with pytest.raises(ScenarioError, match=r'map\.step'):
        load_scenario(node_params.scenario_dict(base, node_params.parameter_defaults(merged)))
    assert node_params.SPECS_BY_NAME['alert.on_threshold'].default == \
        load_scenario(merged).map_grid.threshold        # null: the alert threshold
