"""
Malformed scenario files: one clear message naming the key, exit status 2.

Every case is written as a YAML file and run through ``drone-risk assess`` in-process
(``cli.main``) and through ``load_scenario``, which must raise ``ScenarioError`` (a
ValueError) whose message names the dotted key.  A few cases also go through the installed
console script, to show that no traceback reaches the terminal (their children started ahead
of the tests, two at a time: cli_harness.Pool).  Files built to exhaust
time or memory are in test_hostile_files.py.
"""

from __future__ import annotations

import functools
from pathlib import Path
import re
import subprocess
import sys
from typing import NamedTuple

from cli_harness import ahead, check_one_line_error, Pool, run_drone_risk
from drone_risk_ros import load_scenario
from drone_risk_ros.core import ScenarioError
from drone_risk_ros.tools import cli
import pytest

PHASE = '{duration: 3.3, speed: 61.03, acceleration: 1.471, heading: 45.0, climb: 10.0}'
SIGHTING = '{t: 0.0, position: [1800.0, 1500.0, 500.0]}'
WAYPOINTS = '[{t: 0.0, position: [0, 0, 0]}, {t: 10.0, position: [600, 600, 100]}]'
PATH = '<path>'     # stands for the scenario file's own path in the expected message


class Case(NamedTuple):
    """A malformed scenario: file content (None: no file) and what the message names."""

    text: str | bytes | None
    key: str


CASES = {
    'missing-file': Case(None, PATH),
    'yaml-syntax-error': Case('collision_zone: {radius: 500.0\ntime_step: [0.1\n', PATH),
    'yaml-tab-indent': Case('time_step:\t0.1\n\tfoo: 1\n', PATH),
    'top-level-list': Case('- time_step: 0.1\n- horizon: 70\n', PATH),
    'top-level-scalar': Case('42\n', PATH),
    'unknown-top-key': Case('colision_zone: {radius: 500.0}\n', 'colision_zone'),
    'unknown-nested-key': Case('collision_zone: {radius: 500.0, hieght: 300.0}\n',
                               'collision_zone.hieght'),
    'section-not-mapping': Case('collision_zone: 500.0\n', 'collision_zone'),
    'mistyped-value': Case('collision_zone: {radius: five hundred}\n',
                           'collision_zone.radius'),
    'bool-for-number': Case('drone: {speed: true}\n', 'drone.speed'),
    'yaml11-yes-for-number': Case('collision_zone: {height: yes}\n', 'collision_zone.height'),
    'list-for-number': Case('time_step: [0.1]\n', 'time_step'),
    'nan': Case('time_step: .nan\n', 'time_step'),
    'nan-nested': Case('drone: {sightings: [{t: 0.0, position: [1800.0, .NaN, 500.0]}]}\n',
                       'drone.sightings[0].position[1]'),
    'inf': Case('horizon: .inf\n', 'horizon'),
    'minus-inf': Case(f'aircraft: {{phases: [{PHASE.replace("45.0", "-.inf")}]}}\n',
                      'aircraft.phases[0].heading'),
    'negative-duration': Case(
        f'aircraft: {{phases: [{PHASE.replace("3.3", "-3.3")}]}}\n',
        'aircraft.phases[0].duration'),
    'zero-duration': Case(f'aircraft: {{phases: [{PHASE}, {PHASE.replace("3.3", "0.0")}]}}\n',
                          'aircraft.phases[1].duration'),
    'negative-horizon': Case('horizon: -70.0\n', 'horizon'),
    'negative-radius': Case('collision_zone: {radius: -5.0}\n', 'collision_zone.radius'),
    'zero-height': Case('collision_zone: {height: 0}\n', 'collision_zone.height'),
    'zero-time-step': Case('time_step: 0\n', 'time_step'),
    'negative-time-step': Case('time_step: -0.1\n', 'time_step'),
    'time-step-over-horizon': Case('time_step: 10.0\nhorizon: 5.0\n', 'time_step'),
    'non-symmetric-covariance': Case(
        'drone: {sighting_covariance: [[25, 1, 0], [0, 25, 0], [0, 0, 9]]}\n',
        'drone.sighting_covariance'),
    'non-psd-covariance': Case(
        'aircraft: {initial_covariance: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]}\n',
        'aircraft.initial_covariance'),
    'negative-variance': Case(
        'drone: {sighting_covariance: [[25, 0, 0], [0, 25, 0], [0, 0, -9]]}\n',
        'drone.sighting_covariance'),
    'covariance-xz-terms': Case(
        'drone: {sightings: [{t: 0.0, position: [1800.0, 1500.0, 500.0], '
        'covariance: [[25, 0, 1], [0, 25, 0], [1, 0, 9]]}]}\n',
        'drone.sightings[0].covariance'),
    'covariance-2x2': Case('drone: {sighting_covariance: [[25, 0], [0, 25]]}\n',
                           'drone.sighting_covariance'),
    'covariance-short-row': Case(
        'aircraft: {initial_covariance: [[0, 0, 0], [0, 0], [0, 0, 0]]}\n',
        'aircraft.initial_covariance[1]'),
    'start-2-vector': Case('aircraft: {start: [0.0, 0.0]}\n', 'aircraft.start'),
    'position-4-vector': Case('drone: {sightings: [{t: 0.0, position: [1, 2, 3, 4]}]}\n',
                              'drone.sightings[0].position'),
    'diffusion-2-vector': Case('drone: {uncertainty: {model: brownian, diffusion: [4, 4]}}\n',
                               'drone.uncertainty.diffusion'),
    'negative-diffusion': Case(
        'drone: {uncertainty: {model: brownian, diffusion: [4, -4, 1]}}\n',
        'drone.uncertainty.diffusion[1]'),
    'velocity-2-vector': Case('drone: {trajectory: [{t: 0.0, velocity: [-10.0, -5.0]}]}\n',
                              'drone.trajectory[0].velocity'),
    'unknown-uncertainty-model': Case(
        'drone: {uncertainty: {model: wiener, diffusion: [4, 4, 1]}}\n',
        'drone.uncertainty.model'),
    'uncertainty-without-model': Case('aircraft: {uncertainty: {diffusion: [40, 40, 10]}}\n',
                                      'aircraft.uncertainty.model'),
    'brownian-with-pe-keys': Case(
        'drone: {uncertainty: {model: brownian, diffusion: [4, 4, 1], along_rate: 2.78}}\n',
        'drone.uncertainty.along_rate'),
    'pe-missing-key': Case(
        'aircraft: {uncertainty: {model: paielli_erzberger, along_rate: 2.78, '
        'cross_rate: 0.0037, vertical_rate: 2.99}}\n',
        'aircraft.uncertainty.cross_max'),
    'phases-and-waypoints': Case(f'aircraft: {{phases: [{PHASE}], waypoints: {WAYPOINTS}}}\n',
                                 'aircraft.waypoints'),
    'empty-phases': Case('aircraft: {phases: []}\n', 'aircraft.phases'),
    'phase-not-mapping': Case('aircraft: {phases: [3.3]}\n', 'aircraft.phases[0]'),
    'phase-missing-key': Case(
        'aircraft: {phases: [{duration: 3.3, speed: 61.03, heading: 45.0, climb: 10.0}]}\n',
        'aircraft.phases[0].acceleration'),
    'single-waypoint': Case('aircraft: {waypoints: [{t: 0.0, position: [0, 0, 0]}]}\n',
                            'aircraft.waypoints'),
    'non-increasing-waypoint-times': Case(
        'aircraft: {waypoints: [{t: 0.0, position: [0, 0, 0]}, {t: 10.0, position: '
        '[600, 600, 100]}, {t: 10.0, position: [900, 900, 150]}]}\n',
        'aircraft.waypoints[2].t'),
    'first-waypoint-not-liftoff': Case(
        'aircraft: {waypoints: [{t: 1.0, position: [0, 0, 0]}, {t: 10.0, position: '
        '[600, 600, 100]}]}\n',
        'aircraft.waypoints[0].t'),
    'sightings-out-of-order': Case(
        'drone: {sightings: [{t: 10.0, position: [1800, 1500, 500]}, '
        '{t: 5.0, position: [1700, 1400, 500]}]}\n',
        'drone.sightings[1].t'),
    'sighting-after-horizon': Case(
        'horizon: 50.0\ndrone: {sightings: [{t: 60.0, position: [1800, 1500, 500]}]}\n',
        'drone.sightings[0].t'),
    'sighting-without-position': Case('drone: {sightings: [{t: 0.0}]}\n',
                                      'drone.sightings[0].position'),
    'sightings-not-list': Case('drone: {sightings: {t: 0.0}}\n', 'drone.sightings'),
    'trajectory-times-not-increasing': Case(
        'drone: {trajectory: [{t: 5.0, velocity: [1, 0, 0]}, {t: 5.0, velocity: [0, 1, 0]}]}\n',
        'drone.trajectory[1].t'),
    'max-trajectories-0': Case('planning: {max_trajectories: 0}\n', 'planning.max_trajectories'),
    'max-trajectories-2.5': Case('planning: {max_trajectories: 2.5}\n',
                                 'planning.max_trajectories'),
    'max-trajectories-string': Case('planning: {max_trajectories: many}\n',
                                    'planning.max_trajectories'),
    'epsilon-0': Case('planning: {epsilon: 0}\n', 'planning.epsilon'),
    'negative-epsilon': Case('planning: {epsilon: -0.001}\n', 'planning.epsilon'),
    'deceleration-below-zero-speed': Case(
        'aircraft: {phases: [{duration: 10.0, speed: 5.0, acceleration: -1.0, heading: 45.0, '
        'climb: 0.0}]}\n',
        'aircraft.phases[0].acceleration'),
    'climb-120-deg': Case(
        f'aircraft: {{phases: [{PHASE.replace("climb: 10.0", "climb: 120")}]}}\n',
        'aircraft.phases[0].climb'),
    'zero-drone-speed': Case('drone: {speed: 0}\n', 'drone.speed'),
    'negative-climb-rate': Case('drone: {max_climb_rate: -5.0}\n', 'drone.max_climb_rate'),
    'negative-dimension': Case('aircraft: {dimensions: {length: -37.57}}\n',
                               'aircraft.dimensions.length'),
    'unknown-dimension': Case('drone: {dimensions: {diameter: 0.3}}\n',
                              'drone.dimensions.diameter'),
}

# Ambiguous input that YAML or the loader once read silently; now refused by name.
CASES.update({
    'duplicate-top-key': Case('time_step: 0.1\nhorizon: 50.0\ntime_step: 0.5\n', 'time_step'),
    'duplicate-nested-key': Case('collision_zone:\n  radius: 500.0\n  radius: 250.0\n',
                                 'collision_zone.radius'),
    'duplicate-flow-key': Case(f'aircraft: {{phases: [{PHASE[:-1]}, speed: 70.0}}]}}\n',
                               'aircraft.phases[0].speed'),
    'sightings-zero': Case('drone: {sightings: 0}\n', 'drone.sightings'),
    'sightings-false': Case('drone: {sightings: false}\n', 'drone.sightings'),
    'sightings-empty-string': Case("drone: {sightings: ''}\n", 'drone.sightings'),
    'sightings-mapping': Case('drone: {sightings: {}}\n', 'drone.sightings'),
    'unknown-planning-method': Case('planning: {method: simpson}\n', 'planning.method'),
    'planning-method-not-string': Case('planning: {method: 1}\n', 'planning.method'),
    'waypoint-faster-than-max-speed': Case(
        'aircraft: {waypoints: [{t: 0.0, position: [0, 0, 0]}, '
        '{t: 1.0, position: [1500.0, 0, 0]}]}\n', 'aircraft.waypoints[1].t'),
    'waypoints-5e-324-s-apart': Case(
        'aircraft: {waypoints: [{t: 0.0, position: [0, 0, 0]}, '
        '{t: 5.0e-324, position: [1.0, 0, 0]}, {t: 10.0, position: [600, 600, 100]}]}\n',
        'aircraft.waypoints[1].t'),
    'phase-accelerating-beyond-max-speed': Case(
        f'aircraft: {{phases: [{PHASE.replace("3.3", "1000.0")}]}}\n',
        'aircraft.phases[0].acceleration'),
    'trajectory-faster-than-max-speed': Case(
        'drone: {trajectory: [{t: 0.0, velocity: [1000.0, 1000.0, 0.0]}]}\n',
        'drone.trajectory[0].velocity'),
    'phases-beyond-max-time-without-horizon': Case(
        'aircraft: {phases: [' + ', '.join([PHASE.replace('3.3', '60000.0')
                                            .replace('1.471', '0.0')] * 2) + ']}\n',
        'horizon'),
    'int-tag-on-text': Case('time_step: !!int abc\n', 'time_step'),
    'bool-tag-on-text': Case('drone: {speed: !!bool maybe}\n', 'drone.speed'),
    'recursive-alias': Case('collision_zone: &zone {radius: 500.0, height: *zone}\n',
                            'collision_zone.height'),
})

# Inputs that once escaped the loader as another exception; now refused by name.
CASES.update({
    'int-too-large-for-float': Case('time_step: 1' + '0' * 400 + '\n', 'time_step'),
    'not-utf8': Case(b'time_step: 0.1  # \xff\xfe\n', PATH),
    'covariance-1e308': Case(
        'aircraft: {initial_covariance: [[1.0e+308, 0, 0], [0, 1.0e+308, 0], [0, 0, 1]]}\n',
        'aircraft.initial_covariance'),
    'drone-speed-1e300': Case('drone: {speed: 1.0e+300}\n', 'drone.speed'),
})

# Sizes that would exhaust memory if accepted: run only in a child process whose address
# space is capped, so that a regression cannot hurt a shared machine.
HUGE = {
    # assessment.output_times(): 7e13 output samples.
    'time-step-1e-12': Case('time_step: 1.0e-12\n', 'time_step'),
    # 1e13 output samples from a sighting long before liftoff.
    'sighting-1e12-s-before-liftoff': Case(
        'drone: {sightings: [{t: -1.0e+12, position: [1800.0, 1500.0, 500.0]}]}\n',
        'drone.sightings[0].t'),
    # assessment.tolerance_levels() builds every grid up to 1e12 points before planning.
    'max-trajectories-1e12': Case('planning: {max_trajectories: 1000000000000}\n',
                                  'planning.max_trajectories'),
}


def _write(tmp_path: Path, name: str, case: Case) -> tuple[Path, str]:
    """Write the case's file; return its path and the text the message must contain."""
    path = tmp_path / f'{name}.yaml'
    if isinstance(case.text, bytes):
        path.write_bytes(case.text)
    elif case.text is not None:
        path.write_text(case.text, encoding='utf-8')
    return path, (path.name if case.key == PATH else case.key)


CLEAN = [pytest.param(name, case, id=name) for name, case in CASES.items()]


@pytest.mark.parametrize(('name', 'case'), CLEAN)
def test_cli_rejects_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                   name: str, case: Case) -> None:
    path, key = _write(tmp_path, name, case)
    status = cli.main(['assess', str(path)])
    out, err = capsys.readouterr()
    check_one_line_error(status, out, err, key)


@pytest.mark.parametrize(('name', 'case'), CLEAN)
def test_load_scenario_raises_scenario_error(tmp_path: Path, name: str, case: Case) -> None:
    path, key = _write(tmp_path, name, case)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert isinstance(info.value, ValueError)
    assert key in str(info.value)
    assert '\n' not in str(info.value)


@pytest.mark.parametrize('name', ['unknown-top-key', 'nan', 'non-psd-covariance',
                                  'sightings-out-of-order'])
def test_validate_rejects_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                        name: str) -> None:
    path, key = _write(tmp_path, name, CASES[name])
    status = cli.main(['validate', str(path), '--samples', '10'])
    out, err = capsys.readouterr()
    check_one_line_error(status, out, err, key)


def _assess(where: Path, cases: dict[str, Case], cap_memory: bool, name: str
            ) -> tuple[str, subprocess.CompletedProcess[str]]:
    """Write the case in a directory of its own; return its key and ``drone-risk`` of it."""
    cwd = where / name
    cwd.mkdir()
    path, key = _write(cwd, name, cases[name])
    return key, run_drone_risk(['assess', str(path), '--json'], cwd, cap_memory=cap_memory)


@pytest.fixture(scope='module')
def assessed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """Start the child ``drone-risk`` of each selected case ahead of its test (a Pool)."""
    where = tmp_path_factory.mktemp('console')
    pool = ahead(request, {
        test_console_script_rejects_with_one_line: functools.partial(_assess, where, CASES,
                                                                     False),
        test_unbounded_sizes_are_refused: functools.partial(_assess, where, HUGE, True)}, 'name')
    yield pool
    pool.close()


@pytest.mark.parametrize('name', ['missing-file', 'yaml-syntax-error', 'mistyped-value',
                                  'covariance-xz-terms'])
def test_console_script_rejects_with_one_line(assessed: Pool, name: str) -> None:
    key, proc = assessed.result(name)
    check_one_line_error(proc.returncode, proc.stdout, proc.stderr, key)


@pytest.mark.skipif(sys.platform != 'linux', reason='address-space cap needs Linux')
@pytest.mark.parametrize(('name', 'case'), [pytest.param(n, c, id=n) for n, c in HUGE.items()])
def test_unbounded_sizes_are_refused(assessed: Pool, name: str, case: Case) -> None:
    key, proc = assessed.result(name)
    check_one_line_error(proc.returncode, proc.stdout, proc.stderr, key)


@pytest.mark.parametrize('text', ['', '# nothing but a comment\n', '---\n', '\n\n', 'null\n'],
                         ids=['empty', 'comment-only', 'document-marker', 'blank-lines',
                              'null'])
def test_empty_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                               text: str) -> None:
    # A truncated file must not quietly become the default scenario.
    path = tmp_path / 'empty.yaml'
    path.write_text(text, encoding='utf-8')
    status = cli.main(['assess', str(path)])
    out, err = capsys.readouterr()
    line = check_one_line_error(status, out, err, path.name)
    assert 'write {} to ask for all the defaults' in line


def test_empty_mapping_means_all_defaults(tmp_path: Path) -> None:
    path = tmp_path / 'defaults.yaml'
    path.write_text('{}  # all the defaults\n', encoding='utf-8')
    scenario = load_scenario(path)
    default = load_scenario({})
    assert scenario.time_step == default.time_step
    assert scenario.horizon == default.horizon
    assert scenario.collision_zone == default.collision_zone
    assert scenario.planning == default.planning
    assert len(scenario.drone.sightings) == len(default.drone.sightings) == 1
    assert scenario.drone.sightings[0].position.tolist() == [1800.0, 1500.0, 500.0]


@pytest.mark.parametrize('text', ['drone: {sightings: []}\n', 'drone: {sightings: null}\n'],
                         ids=['empty-list', 'null'])
def test_no_sightings_is_said_explicitly(tmp_path: Path, text: str) -> None:
    path = tmp_path / 'none.yaml'
    path.write_text(text, encoding='utf-8')
    assert load_scenario(path).drone.sightings == ()


def test_merge_keys_may_override_but_not_repeat(tmp_path: Path) -> None:
    """A key merged in (<<) and then given is an override; the same key twice is not."""
    path = tmp_path / 'merge.yaml'
    path.write_text('drone:\n  sightings:\n'
                    '    - &first {t: 0.0, position: [1800.0, 1500.0, 500.0]}\n'
                    '    - {<<: *first, t: 20.0}\n', encoding='utf-8')
    sightings = load_scenario(path).drone.sightings
    assert [s.t for s in sightings] == [0.0, 20.0]
    assert sightings[1].position.tolist() == [1800.0, 1500.0, 500.0]
    path.write_text('drone:\n  sightings:\n'
                    '    - &first {t: 0.0, position: [1800.0, 1500.0, 500.0]}\n'
                    '    - {<<: *first, t: 20.0, t: 30.0}\n', encoding='utf-8')
    with pytest.raises(ScenarioError, match=r'drone\.sightings\[1\]\.t: duplicate key'):
        load_scenario(path)


# Values just past a limit (issue 20): the message must not show them as the limit itself.
JUST_PAST = {
    'time-above-max': ({'horizon': 100000.00000000001}, 'horizon', '100000.00000000001'),
    'speed-above-max': ({'drone': {'speed': 1000.0000000001}}, 'drone.speed',
                        '1000.0000000001'),
    'known-speed-above-max': (
        {'drone': {'sightings': [{'t': 0.0, 'position': [1800.0, 1500.0, 500.0]}],
                   'trajectory': [{'t': 0.0, 'velocity': [1000.0000000001, 0.0, 0.0]}]}},
        'drone.trajectory[0].velocity', '1000.0000000001'),
    'waypoint-leg-too-fast': (
        {'aircraft': {'waypoints': [{'t': 0.0, 'position': [0.0, 0.0, 0.0]},
                                    {'t': 1.0, 'position': [1000.0000000001, 0.0, 0.0]}]}},
        'aircraft.waypoints[1].t', '1000.0000000001 m'),
    'phase-speeds-up-past-max': (
        {'aircraft': {'phases': [{'duration': 1.0, 'speed': 999.0, 'acceleration': 1.0000001,
                                  'heading': 0.0, 'climb': 0.0}]}},
        'aircraft.phases[0].acceleration', '1000.0000001'),
    'just-below-zero': ({'drone': {'max_climb_rate': -1e-300}}, 'drone.max_climb_rate',
                        '-1e-300'),
    'absurd': ({'aircraft': {'start': [1000000000.0000001, 0.0, 0.0]}}, 'aircraft.start[0]',
               '1000000000.0000001'),
    'sighting-at-horizon': ({'horizon': 69.9, 'drone': {'sightings': [
        {'t': 69.9000000001, 'position': [0.0, 0.0, 0.0]}]}}, 'drone.sightings[0].t',
        '69.9000000001'),
    'one-sample-more': (
        {'time_step': 0.1, 'horizon': 100000.0, 'drone': {'sightings': [
            {'t': 0.0, 'position': [1800.0, 1500.0, 500.0]}]}}, 'time_step', '1000001 output'),
}


@pytest.mark.parametrize(('data', 'key', 'shown_value'), JUST_PAST.values(), ids=JUST_PAST)
def test_a_value_just_past_a_limit_is_not_shown_as_the_limit(
        data: dict, key: str, shown_value: str) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(data)
    message = str(info.value)
    assert message.startswith(f'{key}:'), message
    assert shown_value in message, message
    # Every number of the message differs from every other one: none reads like its limit.
    numbers = re.findall(r'(?<![\w.\[])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w\]])', message)
    values = [float(n) for n in numbers]
    assert len(set(values)) == len(values), message


UNSELECTED = {   # a value of the model not selected, out of its bounds
    'along-rate-absurd': ('brownian', 'along_rate', 1e9 + 0.001, 'absurdly large'),
    'cross-max-negative': ('brownian', 'cross_max', -1.0, 'must be >= 0'),
    'diffusion-nan': ('paielli_erzberger', 'diffusion', [4.0, float('nan'), 1.0],
                      'must be finite'),
    'diffusion-short': ('paielli_erzberger', 'diffusion', [4.0, 4.0], 'list of 3 numbers'),
}


@pytest.mark.parametrize(('model', 'name', 'value', 'why'), UNSELECTED.values(), ids=UNSELECTED)
def test_the_values_of_a_model_not_selected_are_checked_too(model: str, name: str, value,
                                                            why: str) -> None:
    """What the node holds for both models is checked as a scenario file's would be."""
    from drone_risk_ros.ros import params as node_params
    from drone_risk_ros import read_scenario_dict
    from drone_risk_ros.core import check_uncertainty_values
    good = {'model': model, 'diffusion': [4.0, 4.0, 1.0], 'along_rate': 2.78,
            'cross_rate': 0.003685, 'cross_max': 100.0, 'vertical_rate': 2.99}
    check_uncertainty_values('drone.uncertainty', good)
    with pytest.raises(ScenarioError, match=rf'^drone\.uncertainty\.{name}[:\[].*{why}'):
        check_uncertainty_values('drone.uncertainty', dict(good, **{name: value}))
    # The node's parameters: refused although the model in force does not use the value.
    base = node_params.without_sightings(read_scenario_dict({}))
    values = node_params.parameter_defaults(base)
    values['drone.uncertainty.model'] = model
    node_params.evaluated_scenario(base, values)
    values[f'drone.uncertainty.{name}'] = value
    with pytest.raises(ScenarioError, match=rf'^drone\.uncertainty\.{name}[:\[].*{why}'):
        node_params.evaluated_scenario(base, values)
