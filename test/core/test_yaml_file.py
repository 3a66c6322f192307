"""
Hostile and heavy scenario files, as a careless user or an attacker would write them.

Each file goes through the installed ``drone-risk assess --json`` in a child process whose
address space is capped (cli_harness.MEMORY_CAP), with a generous timeout as the bound on a
hostile input (the children run two at a time, started ahead of their tests: cli_harness.Pool).
A refused file must give exit status 2 and one short line naming the key or the file; no
file may give a traceback or an "internal error".  Heavy files within the limits must be
assessed in that memory.  The same texts also go through both YAML parsers
in-process (libyaml's and the pure-Python fallback), which must refuse them alike.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
import subprocess
import sys
from typing import Callable, NamedTuple

from cli_harness import ahead, check_one_line_error, Pool, run_drone_risk
from drone_risk_ros import load_scenario
from drone_risk_ros.core import sample_count, ScenarioError
from drone_risk_ros.core.scenario import yaml_file as scenario_file
from drone_risk_ros.core.scenario.limits import (MAX_DEPTH, MAX_FILE_BYTES, MAX_LIST_ITEMS,
                                                 MAX_NUMBER_CHARS, MAX_YAML_VALUES)
import pytest

pytestmark = pytest.mark.skipif(sys.platform != 'linux', reason='address-space cap needs Linux')

PATH = '<path>'           # the message names the file (the problem has no scenario key)
LONGEST_LINE = 400        # a message is one line of at most this many characters
PHASE = '{duration: 3.3, speed: 61.03, acceleration: 1.471, heading: 45.0, climb: 10.0}'
SIGHTING = '{t: 0.0, position: [1800.0, 1500.0, 500.0]}'


class Hostile(NamedTuple):
    """A file's content (or a function making it) and what the refusal must name."""

    text: str | bytes | Callable[[], str]
    key: str


def _alias_bomb(levels: int) -> str:
    """Return the classic: each level a list of 9 aliases of the one before, as time_step."""
    anchors = ['&l0 [' + ', '.join(['"lol"'] * 9) + ']']
    anchors += [f'&l{i} [' + ', '.join([f'*l{i - 1}'] * 9) + ']' for i in range(1, levels)]
    return 'time_step: [' + ', '.join(anchors) + ']\n'


def _merge_bomb() -> str:
    """Merge keys (<<) that double a mapping at every level: 2^40 keys if expanded."""
    lines = ['base: &m0 {a: 1, b: 2}']
    lines += [f'k{i}: &m{i} {{<<: [*m{i - 1}, *m{i - 1}], x{i}: {i}}}' for i in range(1, 40)]
    return '\n'.join(lines) + '\ncollision_zone: *m39\n'


def _alias_chain() -> str:
    """Anchors each one level deeper than the last: shallow to read, deep when expanded."""
    lines = ['a0: &a0 [1]'] + [f'a{i}: &a{i} [*a{i - 1}]' for i in range(1, 3 * MAX_DEPTH)]
    return '\n'.join(lines) + '\n'


def _long_list(key: str, item: str | Callable[[int], str], count: int) -> str:
    """Return a list of ``count`` items under ``key``; ``item`` formats item ``{i}``."""
    head = {'phases': 'aircraft:\n  phases:\n', 'waypoints': 'aircraft:\n  waypoints:\n',
            'sightings': 'drone:\n  sightings:\n', 'trajectory': 'drone:\n  trajectory:\n'}
    make = item if callable(item) else (lambda i: item.format(i=i))
    return head[key] + ''.join(f'    - {make(i)}\n' for i in range(count))


WAYPOINT = '{{t: {i}.0, position: [0.0, 0.0, 0.0]}}'
LEG = '{{t: {i}.0, velocity: [1.0, 0.0, 0.0]}}'
TIMED_SIGHTING = '{{t: {i}.0e-3, position: [1800.0, 1500.0, 500.0]}}'

REFUSED = {
    'alias-bomb-9^9-as-time-step': Hostile(lambda: _alias_bomb(9), 'time_step'),
    # Small enough to be read: the message must show a line of it, not its expansion.
    'alias-bomb-9^5-as-time-step': Hostile(lambda: _alias_bomb(5), 'time_step'),
    'merge-key-bomb': Hostile(_merge_bomb, PATH),
    'alias-chain-deeper-than-the-limit': Hostile(_alias_chain, PATH),
    'recursive-alias': Hostile('drone: &d {sightings: [*d]}\n', 'drone.sightings[0]'),
    'flow-nesting-5000': Hostile('time_step: ' + '[' * 5000 + ']' * 5000 + '\n', PATH),
    'mapping-nesting-5000': Hostile('time_step: ' + '{a: ' * 5000 + '1' + '}' * 5000 + '\n',
                                    PATH),
    'block-nesting-600': Hostile(lambda: ''.join('  ' * i + f'k{i}:\n' for i in range(600)),
                                 f'nested deeper than {MAX_DEPTH} levels'),
    'integer-of-5000-digits': Hostile('time_step: 1' + '0' * 5000 + '\n', 'time_step'),
    'float-of-5000-digits': Hostile('time_step: 0.' + '1' * 5000 + '\n', 'time_step'),
    'integer-of-5000-digits-as-key': Hostile('collision_zone: {1' + '0' * 5000 + ': 1}\n',
                                             'collision_zone'),
    'string-of-3-mib-as-time-step': Hostile(lambda: 'time_step: ' + 'x' * 3 * 2 ** 20 + '\n',
                                            'time_step'),
    'key-of-1-mib': Hostile(lambda: '? ' + 'k' * 2 ** 20 + '\n: 1\n', 'unknown key'),
    'more-values-than-the-limit': Hostile(
        lambda: 'x: [' + ', '.join(['0'] * (MAX_YAML_VALUES + 1)) + ']\n', 'x'),
    'file-over-4-mib': Hostile(lambda: '# padding\n' * (MAX_FILE_BYTES // 10 + 1), PATH),
    'dev-zero': Hostile('/dev/zero', '/dev/zero'),
    'a-directory': Hostile('.', PATH),
    'nul-byte': Hostile('time_step: 0.1\x00\n', PATH),
    'python-object-tag': Hostile('time_step: !!python/object/apply:os.system [echo hi]\n',
                                 PATH),
    'duplicate-keys': Hostile('time_step: 0.1\ntime_step: 0.5\n', 'time_step'),
    'empty-file': Hostile('', PATH),
    'comment-only-file': Hostile('# time_step: 0.1\n', PATH),
    'sightings-false': Hostile('drone: {sightings: false}\n', 'drone.sightings'),
    'more-phases-than-the-limit': Hostile(
        lambda: _long_list('phases', '{{duration: 0.01, speed: 65.0, acceleration: 0.0, '
                           'heading: 45.0, climb: 5.0}}', MAX_LIST_ITEMS + 1),
        'aircraft.phases'),
    'more-waypoints-than-the-limit': Hostile(
        lambda: _long_list('waypoints', WAYPOINT, MAX_LIST_ITEMS + 1), 'aircraft.waypoints'),
    'more-trajectory-legs-than-the-limit': Hostile(
        lambda: _long_list('trajectory', LEG, MAX_LIST_ITEMS + 1), 'drone.trajectory'),
    'more-sightings-than-the-limit': Hostile(
        lambda: 'horizon: 100000.0\ntime_step: 1000.0\n'
        + _long_list('sightings', TIMED_SIGHTING, MAX_LIST_ITEMS + 1), 'drone.sightings'),
    # 700 sightings at 10 Hz, each re-planned to the horizon with up to 256 courses.
    'sightings-every-sample': Hostile(
        lambda: _long_list('sightings', '{{t: {i}.0e-1, position: [1800.0, 1500.0, 500.0]}}',
                           700), 'drone.sightings'),
    'waypoints-5e-324-s-apart': Hostile(
        'aircraft: {waypoints: [{t: 0.0, position: [0, 0, 0]}, '
        '{t: 5.0e-324, position: [1.0e-300, 0, 0]}, {t: 10.0, position: [600, 600, 100]}]}\n',
        'aircraft.waypoints[1].t'),
    'time-step-1e-300': Hostile('time_step: 1.0e-300\n', 'time_step'),
    'horizon-1e5-at-0.1-s': Hostile('horizon: 100000.0\n', 'time_step'),
}

# Files that may be accepted or refused, but must never break the command.
EITHER = {
    'waypoints-5e-324-s-apart-standing-still': (
        'aircraft: {waypoints: [{t: 0.0, position: [0, 0, 0]}, {t: 5.0e-324, position: '
        '[0, 0, 0]}, {t: 10.0, position: [600, 600, 100]}]}\ntime_step: 0.5\n'),
    'phases-of-5e-324-s': 'aircraft: {phases: [' + PHASE.replace('3.3', '5.0e-324') + ', '
                          + PHASE.replace('3.3', '60.0') + ']}\ntime_step: 0.5\n',
    'byte-order-mark': '\ufefftime_step: 0.5\n',
    'binary-tag': 'time_step: !!binary aGVsbG8=\n',
    'set-tag': 'time_step: !!set {0.1: null}\n',
    'timestamp': 'time_step: 2001-12-14t21:59:43.10-05:00\n',
    'sightings-within-one-step': _long_list('sightings', '{{t: 69.8{i:03d}, position: '
                                                         '[1800.0, 1500.0, 500.0]}}', 300),
    'tiny-numbers': 'collision_zone: {radius: 5.0e-324, height: 5.0e-324}\ntime_step: 0.5\n',
    'huge-numbers': 'collision_zone: {radius: 1.0e+9, height: 1.0e+9}\ntime_step: 0.5\n'
                    'drone: {sightings: [{t: -99999.0, position: [1.0e+9, -1.0e+9, 1.0e+9]}]}\n'
                    'planning: {max_trajectories: 9}\n',
}


def _write(tmp_path: Path, name: str, text: str | bytes | Callable[[], str]) -> Path:
    if text in ('/dev/zero', '.'):
        return Path(text) if text == '/dev/zero' else tmp_path
    path = tmp_path / f'{name}.yaml'
    content = text() if callable(text) else text
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding='utf-8')
    return path


def _expected(path: Path, key: str) -> str:
    return str(path) if key == PATH else key


def _assess(where: Path, texts: dict, timeout: float, name: str
            ) -> tuple[Path, subprocess.CompletedProcess[str]]:
    """Write the file in a directory of its own; return it and ``drone-risk assess`` of it."""
    cwd = where / name
    cwd.mkdir()
    path = _write(cwd, name, texts[name])
    return path, run_drone_risk(['assess', str(path), '--json'], cwd, timeout=timeout,
                                cap_memory=True)


@pytest.fixture(scope='module')
def assessed(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """Start the child ``drone-risk`` of each selected file ahead of its test (a Pool)."""
    texts = {**{n: c.text for n, c in REFUSED.items()}, **EITHER, **HEAVY}
    timeouts = {test_hostile_file_is_refused_in_bounded_time_and_memory: 120.0,
                test_odd_file_is_assessed_or_refused_never_broken: 120.0,
                test_heavy_file_within_the_limits_is_assessed: 900.0}
    where = tmp_path_factory.mktemp('files')
    pool = ahead(request, {test: functools.partial(_assess, where, texts, timeout)
                           for test, timeout in timeouts.items()}, 'name')
    yield pool
    pool.close()


@pytest.mark.parametrize(('name', 'case'),
                         [pytest.param(n, c, id=n) for n, c in REFUSED.items()])
def test_hostile_file_is_refused_in_bounded_time_and_memory(assessed: Pool, name: str,
                                                            case: Hostile) -> None:
    path, proc = assessed.result(name)
    line = check_one_line_error(proc.returncode, proc.stdout, proc.stderr,
                                _expected(path, case.key))
    assert len(line) <= LONGEST_LINE, line


@pytest.mark.parametrize(('name', 'text'),
                         [pytest.param(n, t, id=n) for n, t in EITHER.items()])
def test_odd_file_is_assessed_or_refused_never_broken(assessed: Pool, name: str,
                                                      text: str) -> None:
    _, proc = assessed.result(name)
    assert proc.returncode in (0, 2), proc.stderr[:2000]
    assert 'Traceback' not in proc.stderr and 'internal error' not in proc.stderr
    if proc.returncode == 2:
        check_one_line_error(proc.returncode, proc.stdout, proc.stderr, 'drone-risk: error')
    else:
        json.loads(proc.stdout)


# --- the same texts in-process, through each parser ----------------------------------------

SMALL = [n for n, c in REFUSED.items()
         if isinstance(c.text, str) and c.text not in ('/dev/zero', '.')]


@pytest.mark.parametrize('loader', scenario_file.LOADERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize('name', SMALL + ['alias-bomb-9^9-as-time-step', 'merge-key-bomb',
                                          'alias-chain-deeper-than-the-limit',
                                          'block-nesting-600'])
def test_both_parsers_refuse_alike(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                   loader: type, name: str) -> None:
    case = REFUSED[name]
    path = _write(tmp_path, name, case.text)
    monkeypatch.setattr(scenario_file, 'LOADERS', [loader])
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert _expected(path, case.key) in message
    assert '\n' not in message and len(message) <= LONGEST_LINE


@pytest.mark.parametrize(('value', 'where'), [
    ({'time_step': 10 ** 5000}, 'time_step'),
    ({'planning': {'max_trajectories': 10 ** 5000}}, 'planning.max_trajectories'),
    ({'collision_zone': {10 ** 5000: 1.0}}, 'collision_zone.<an integer of 5001 digits>'),
    ({'drone': {'speed': 'x' * 10 ** 7}}, 'drone.speed'),
    ({'drone': {'sightings': [[[]] * 10 ** 7]}}, 'drone.sightings[0]'),
])
def test_hostile_values_from_python_are_shown_short(value: dict, where: str) -> None:
    """load_scenario(dict): a huge number, string or list is shown in one short line."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(value)
    message = str(info.value)
    assert message.startswith(where) and len(message) <= LONGEST_LINE, message[:1000]


def test_number_literal_limit_is_what_it_says(tmp_path: Path) -> None:
    path = tmp_path / 'long_numbers.yaml'
    fits = '0.1' + '0' * (MAX_NUMBER_CHARS - 3)
    path.write_text(f'time_step: {fits}\n', encoding='utf-8')
    assert load_scenario(path).time_step == 0.1
    path.write_text(f'time_step: {fits}0\n', encoding='utf-8')
    with pytest.raises(ScenarioError, match=f'time_step: a number of {MAX_NUMBER_CHARS + 1} '):
        load_scenario(path)


def test_nesting_limit_is_what_it_says(tmp_path: Path) -> None:
    path = tmp_path / 'deep.yaml'
    # The top-level mapping is level 1, time_step's value level 2.
    for depth, ok in ((MAX_DEPTH, True), (MAX_DEPTH + 1, False)):
        levels = depth - 2
        path.write_text('time_step: ' + '[' * levels + '0.1' + ']' * levels + '\n',
                        encoding='utf-8')
        with pytest.raises(ScenarioError) as info:
            load_scenario(path)
        assert ('nested deeper' in str(info.value)) != ok, str(info.value)


# --- heavy files within the limits -----------------------------------------------------------

def _long_phases() -> str:
    """Return ten phases of 9999.99 s: 1e6 samples at 0.1 s to a 99999.9 s horizon."""
    phase = '{{duration: 9999.99, speed: 100.0, acceleration: 0.0, heading: 45.0, climb: 0.0}}'
    return ('planning: {max_trajectories: 4}\n' + _long_list('phases', phase, 10)
            + 'drone:\n  sightings:\n    - ' + SIGHTING + '\n')


# At the course-sample limit: 976 airborne samples x 4097 courses, every level evaluated.
AT_THE_LIMIT = ('horizon: 97.5\n'
                'planning: {{method: {}, max_trajectories: 4097, epsilon: 1.0e-300}}\n')

HEAVY = {
    'phases-10000': lambda: _long_list(
        'phases', '{{duration: 0.007, speed: 65.0, acceleration: 0.0, heading: {i}.0, '
                  'climb: 5.0}}', MAX_LIST_ITEMS),
    'waypoints-10000': lambda: _long_list(
        'waypoints', '{{t: {i}.0e-3, position: [{i}.0e-1, {i}.0e-1, {i}.0e-2]}}',
        MAX_LIST_ITEMS),
    'horizon-1e5-from-long-phases': _long_phases,
    # 1e6 samples x 4 courses, each sample within one of 10000 phases or waypoint legs.
    'phases-10000-to-a-1e5-s-horizon': lambda: 'planning: {max_trajectories: 4}\n' + _long_list(
        'phases', '{{duration: 9.9999, speed: 100.0, acceleration: 0.0, heading: {i}.0, '
                  'climb: 0.0}}', MAX_LIST_ITEMS),
    'waypoints-10000-to-a-1e5-s-horizon': lambda: 'planning: {max_trajectories: 4}\n' + (
        _long_list('waypoints', lambda i: f'{{t: {i * 9.9999:.4f}, position: [{i * 700.0}, '
                                          f'{i % 2 * 50.0}, 100.0]}}', MAX_LIST_ITEMS)),
    # 1e6 output samples, all but 700 before liftoff (P = 0 there).
    'sighting-1e5-s-before-liftoff': lambda: (
        'drone: {sightings: [{t: -99930.0, position: [1800.0, 1500.0, 500.0]}]}\n'),
    'paper-method-at-the-course-sample-limit': lambda: AT_THE_LIMIT.format('paper'),
    'quadrature-at-the-course-sample-limit': lambda: AT_THE_LIMIT.format('quadrature'),
    'sightings-100': lambda: _long_list('sightings', '{{t: {i}.0e-1, position: [1800.0, '
                                                     '1500.0, 500.0]}}', 100),
}


@pytest.mark.parametrize(('name', 'text'),
                         [pytest.param(n, t, id=n) for n, t in HEAVY.items()])
def test_heavy_file_within_the_limits_is_assessed(assessed: Pool, name: str,
                                                  text: Callable[[], str]) -> None:
    path, proc = assessed.result(name)
    scenario = load_scenario(path)               # within every limit
    assert proc.returncode == 0, proc.stderr[:2000]
    data = json.loads(proc.stdout)
    first = scenario.drone.sightings[0].t
    assert len(data['t']) == sample_count(first, scenario.time_step, scenario.horizon)
    assert all(0.0 <= p <= 1.0 for p in data['probability'])
    assert len(data['updates']) == len(scenario.drone.sightings)
