"""
The ``drone-risk`` command line: assess, --json, --plot, validate, exit status.

Run in-process through ``cli.main`` and, at least once, as a subprocess through the installed
console script (``python -m drone_risk_ros.tools.cli`` where there is none).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
import subprocess
import sys
from types import SimpleNamespace
from typing import Any

from cli_harness import drone_risk_command
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, MAX_MC_SAMPLES, monte_carlo
from drone_risk_ros.share import default_scenario_path
from drone_risk_ros.tools import cli
import numpy as np
import pytest

PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
MODES = {'collision_course', 'envelope', 'closest_approach', 'given', 'mixed'}
COURSE_FIELDS = {'tolerance', 'weight', 'velocity', 'collision_time', 'collision_angle_deg'}
UPDATE_FIELDS = {'t', 'mode', 'trajectories', 'collision_angle_deg', 'courses'}

# A cheaper variant of the default (0.5 s step) with two sightings, so two updates.
COARSE = """\
time_step: 0.5
drone:
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
    - {t: 20.0, position: [1500.0, 1200.0, 500.0]}
"""


@pytest.fixture(scope='module')
def default_path() -> Path:
    return default_scenario_path()


@pytest.fixture(scope='module')
def default_reference(default_path: Path) -> dict[str, Any]:
    """``assess(load_scenario(default)).to_dict()``, through JSON (tuples become lists)."""
    return json.loads(json.dumps(assess(load_scenario(default_path)).to_dict()))


@pytest.fixture()
def coarse_path(tmp_path: Path) -> Path:
    path = tmp_path / 'coarse.yaml'
    path.write_text(COARSE, encoding='utf-8')
    return path


def _strict_json(text: str) -> Any:
    """Parse JSON, refusing the non-standard NaN / Infinity tokens."""
    def refuse(token: str) -> None:
        raise ValueError(f'invalid JSON constant {token}')
    return json.loads(text, parse_constant=refuse)


def check_result(data: dict[str, Any], scenario_path: Path) -> None:
    """Check the fields of an ``assess --json`` result (Assessment.to_dict) and their sense."""
    scenario = load_scenario(scenario_path)
    assert {'t', 'probability', 'peak', 'updates'} <= set(data)
    t, p = np.array(data['t']), np.array(data['probability'])
    assert len(t) == len(p) > 0
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(np.diff(t), scenario.time_step, rtol=0, atol=1e-9)
    assert t[0] == pytest.approx(scenario.drone.sightings[0].t)
    assert t[-1] <= scenario.horizon + 1e-9
    assert np.all((p >= 0) & (p <= 1))
    assert set(data['peak']) == {'t', 'probability'}
    assert data['peak']['probability'] == max(data['probability'])
    assert data['peak']['t'] == data['t'][int(np.argmax(p))]
    assert len(data['updates']) == len(scenario.drone.sightings)
    for update, sighting in zip(data['updates'], scenario.drone.sightings):
        assert UPDATE_FIELDS <= set(update)
        assert update['t'] == sighting.t
        assert update['mode'] in MODES
        assert update['trajectories'] == len(update['courses']) >= 1
        angles = update['collision_angle_deg']
        if update['mode'] == 'given':
            assert angles is None
        elif angles is not None:        # None: no course has one (a drone on the CA)
            assert len(angles) == 2 and angles[0] <= angles[1]
        for course in update['courses']:
            assert COURSE_FIELDS <= set(course)
            assert len(course['velocity']) == 3


# --- assess ------------------------------------------------------------------------------

def test_assess_json_in_process(default_path: Path, default_reference: dict[str, Any],
                                capsys: pytest.CaptureFixture[str]) -> None:
    status = cli.main(['assess', str(default_path), '--json'])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert err == ''
    assert out.endswith('\n') and out.count('\n') == 1
    data = _strict_json(out)
    check_result(data, default_path)
    assert data == default_reference


def _run(command: list[str], args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(command + args, cwd=cwd, env=dict(os.environ, MPLBACKEND='Agg'),
                          capture_output=True, text=True, timeout=600)


def test_console_script_json_and_plot(default_path: Path, default_reference: dict[str, Any],
                                      tmp_path: Path) -> None:
    png = tmp_path / 'default.png'
    proc = _run(drone_risk_command(), ['assess', str(default_path), '--json', '--plot', str(png)],
                tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert 'Traceback' not in proc.stderr
    data = _strict_json(proc.stdout)
    check_result(data, default_path)
    assert data == default_reference
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert png.stat().st_size > 1000


def test_python_m_entry_point(tmp_path: Path) -> None:
    proc = _run([sys.executable, '-m', 'drone_risk_ros.tools.cli'],
                ['assess', str(tmp_path / 'missing.yaml')], tmp_path)
    assert proc.returncode == 2
    assert proc.stdout == ''
    assert proc.stderr.splitlines() == [
        f'drone-risk: error: {tmp_path / "missing.yaml"}: no such file']


def test_summary_and_plot(coarse_path: Path, tmp_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / 'plots' / 'coarse.png'
    png.parent.mkdir()
    status = cli.main(['assess', str(coarse_path), '--plot', str(png)])
    out, err = capsys.readouterr()
    assert status == 0, err
    result = assess(load_scenario(coarse_path))
    peak = result.peak
    assert f'peak P = {peak.probability:.4g} at t = {peak.t:.2f} s' in out
    rows = [line.split() for line in out.splitlines()
            if line.split() and line.split()[0] in ('0.00', '20.00')]
    assert len(rows) == len(result.updates) == 2
    for row, update in zip(rows, result.updates):
        assert row[1] == update.mode
        assert int(row[2]) == update.trajectories
        lo, hi = update.collision_angle_deg
        assert row[3:6] == [f'{lo:.2f}', '..', f'{hi:.2f}']
        times = update.courses.collision_times
        if np.any(np.isfinite(times)):
            first = np.min(times[np.isfinite(times)])
            hits = int(np.sum(np.isfinite(times)))
            assert ' '.join(row[6:]) == (f't = {first:.2f} s ({hits} of {update.trajectories} '
                                         'courses collide)')
        else:
            assert row[6] == 'none'
    assert f'plot written to {png}' in out
    assert png.read_bytes()[:8] == PNG_SIGNATURE


def test_plot_into_missing_directory(coarse_path: Path, tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    status = cli.main(['assess', str(coarse_path), '--plot', str(tmp_path / 'no' / 'p.png')])
    out, err = capsys.readouterr()
    assert status == 2 and out == ''
    assert err.splitlines() == [f'drone-risk: error: --plot: no such directory: '
                                f'{tmp_path / "no"}']


def test_plot_without_plotting_module(coarse_path: Path, tmp_path: Path,
                                      monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, 'drone_risk_ros.tools.plotting', None)   # import fails
    status = cli.main(['assess', str(coarse_path), '--plot', str(tmp_path / 'p.png')])
    out, err = capsys.readouterr()
    assert status == 2 and out == ''
    assert len(err.splitlines()) == 1
    assert 'drone_risk_ros.tools.plotting' in err and '--plot' in err


def test_no_sightings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / 'none.yaml'
    path.write_text('drone: {sightings: []}\n', encoding='utf-8')
    assert cli.main(['assess', str(path), '--json']) == 0
    data = _strict_json(capsys.readouterr().out)
    assert data == {'t': [], 'probability': [], 'peak': {'t': None, 'probability': None},
                    'updates': []}
    assert cli.main(['assess', str(path)]) == 0
    assert 'no sightings' in capsys.readouterr().out
    assert cli.main(['validate', str(path), '--samples', '10']) == 2
    out, err = capsys.readouterr()
    assert out == '' and len(err.splitlines()) == 1 and 'drone.sightings' in err


# A drone sighted exactly at the CA's liftoff point.
AT_LIFTOFF = """\
time_step: 0.5
drone: {sightings: [{t: 0.0, position: [0.0, 0.0, 0.0]}]}
"""


def test_json_is_strict_for_a_drone_sighted_at_liftoff(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    path = tmp_path / 'at_liftoff.yaml'
    path.write_text(AT_LIFTOFF, encoding='utf-8')
    assert cli.main(['assess', str(path), '--json']) == 0
    check_result(_strict_json(capsys.readouterr().out), path)


def test_finite_or_none() -> None:
    data = {'a': [1.0, math.nan, {'b': math.inf}], 'c': (2, -math.inf), 'd': 'x', 'e': None}
    assert cli.finite_or_none(data) == {'a': [1.0, None, {'b': None}], 'c': [2, None],
                                        'd': 'x', 'e': None}
    assert cli.to_json({'x': np.float64('nan')}) == '{"x": null}'


# --- validate ----------------------------------------------------------------------------

def _validate_rows(out: str) -> list[list[str]]:
    return [line.split() for line in out.splitlines()
            if line.startswith(('analytic', 'MC-'))]


def test_validate_table(coarse_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status = cli.main(['validate', str(coarse_path), '--samples', '2000,5000', '--seed', '1'])
    out, err = capsys.readouterr()
    assert status == 0, err
    header = next(line for line in out.splitlines() if line.startswith('method'))
    for column in ('mean |e|', 'max |e|', 'time [s]', 'max sigma', 'max |e|/sigma'):
        assert column in header
    rows = _validate_rows(out)
    assert [r[0] for r in rows] == ['analytic', 'MC-2,000', 'MC-5,000']
    assert rows[0][1:3] == ['-', '-'] and float(rows[0][3]) > 0
    for row in rows[1:]:
        mean_e, max_e, seconds, sigma, z = (float(x) for x in row[1:6])
        assert 0 <= mean_e <= max_e <= 1
        assert seconds > 0 and 0 <= sigma <= 0.5 and z >= 0


def test_validate_arithmetic(coarse_path: Path, monkeypatch: pytest.MonkeyPatch,
                             capsys: pytest.CaptureFixture[str]) -> None:
    analytic = assess(load_scenario(coarse_path))
    p = analytic.probability
    calls = []

    def fake_monte_carlo(scenario: Any, samples: int, seed: int = 0,
                         assessment: Any = None) -> SimpleNamespace:
        calls.append((samples, seed))
        # validate shares its planning with the MC: the same series is handed over.
        np.testing.assert_array_equal(assessment.probability, p)
        error = np.where(np.arange(len(p)) % 2, 1.0, -1.0) * 10.0 / samples
        mc = np.clip(p + error, 0.0, 1.0)
        return SimpleNamespace(t=analytic.t.copy(), probability=mc,
                               standard_error=np.sqrt(mc * (1 - mc) / samples),
                               samples=samples, seconds=0.25)

    monkeypatch.setattr(cli, 'monte_carlo', fake_monte_carlo)
    status = cli.main(['validate', str(coarse_path), '--samples', '100,1e3', '--seed', '7',
                       '--json'])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert calls == [(100, 7), (1000, 7)]
    report = _strict_json(out)
    assert report['seed'] == 7 and report['times'] == len(p)
    analytic_row, *mc_rows = report['rows']
    assert analytic_row['method'] == 'analytic' and analytic_row['seconds'] > 0
    assert [r['method'] for r in mc_rows] == ['MC-100', 'MC-1,000']
    for row, n in zip(mc_rows, (100, 1000)):
        mc = np.clip(p + np.where(np.arange(len(p)) % 2, 1.0, -1.0) * 10.0 / n, 0.0, 1.0)
        e = np.abs(mc - p)
        sigma = np.maximum(np.sqrt(p * (1 - p) / n), 1.0 / n)
        assert row['samples'] == n and row['seconds'] == 0.25
        assert row['mean_abs_error'] == pytest.approx(np.mean(e))
        assert row['max_abs_error'] == pytest.approx(np.max(e))
        assert row['max_sigma'] == pytest.approx(np.max(np.sqrt(mc * (1 - mc) / n)))
        assert row['max_z'] == pytest.approx(np.max(e / sigma))
    # --max-z: exit 1 when MC and analytic disagree by more than Z sigma.
    assert cli.main(['validate', str(coarse_path), '--samples', '100', '--max-z', '0.5']) == 1
    out, err = capsys.readouterr()
    assert 'MC-100' in out and err.startswith('drone-risk: error: ')


# --- command line ------------------------------------------------------------------------

@pytest.mark.parametrize(('args', 'needle'), [
    (['validate', '{scenario}', '--samples', 'abc'], '--samples'),
    (['validate', '{scenario}', '--samples', '0'], '--samples'),
    (['validate', '{scenario}', '--samples', '5000,-1'], '--samples'),
    (['validate', '{scenario}', '--samples', '5000,,10'], '--samples'),
    (['validate', '{scenario}', '--samples', '2.5'], '--samples'),
    (['validate', '{scenario}', '--samples', 'inf'], '--samples'),
    # Above the maximum, the message names it (once an OverflowError, out of memory, hours).
    (['validate', '{scenario}', '--samples', '1e30'], f'must be <= {MAX_MC_SAMPLES}'),
    (['validate', '{scenario}', '--samples', '1e19'], f'must be <= {MAX_MC_SAMPLES}'),
    (['validate', '{scenario}', '--samples', '5000,4294967296'], f'must be <= {MAX_MC_SAMPLES}'),
    (['validate', '{scenario}', '--seed', 'x'], '--seed'),
    (['validate', '{scenario}', '--seed', '-1'], '--seed'),
    (['validate', '{scenario}', '--max-z', '0'], '--max-z'),
    (['assess', '{scenario}', '--bogus'], '--bogus'),
    (['assess'], 'SCENARIO.yaml'),
    (['frobnicate', '{scenario}'], 'frobnicate'),
    ([], 'COMMAND'),
], ids=lambda v: ' '.join(v) if isinstance(v, list) else None)
def test_bad_command_line(args: list[str], needle: str, default_path: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    argv = [a.replace('{scenario}', str(default_path)) for a in args]
    assert cli.main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ''
    assert 'error' in err and needle in err
    assert 'Traceback' not in err


def test_out_of_memory_is_one_line(coarse_path: Path, monkeypatch: pytest.MonkeyPatch,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    def exhausted(scenario: Any) -> None:
        raise MemoryError

    monkeypatch.setattr(cli, 'assess', exhausted)
    assert cli.main(['assess', str(coarse_path)]) == 1
    out, err = capsys.readouterr()
    assert out == ''
    assert err.splitlines() == ['drone-risk: error: out of memory (rerun with --traceback for '
                                'details)']
    with pytest.raises(MemoryError):
        cli.main(['--traceback', 'assess', str(coarse_path)])


def test_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(['--help']) == 0
    assert 'assess' in capsys.readouterr().out
    assert cli.main(['validate', '--help']) == 0
    assert '--samples' in capsys.readouterr().out


def test_sample_counts() -> None:
    assert cli._sample_counts('5000,10000, 50000') == (5000, 10000, 50000)
    assert cli._sample_counts(f'{MAX_MC_SAMPLES:.0e}') == (MAX_MC_SAMPLES,)
    assert cli._sample_counts('1e5') == (100000,)
    assert cli._sample_counts('200_000') == (200000,)


def test_monte_carlo_refuses_what_the_command_line_refuses(coarse_path: Path) -> None:
    """One maximum: the core's; monte_carlo() refuses beyond it before any work."""
    scenario = load_scenario(coarse_path)
    for samples in (0, MAX_MC_SAMPLES + 1, 10 ** 19):
        with pytest.raises(ValueError, match=f'from 1 to {MAX_MC_SAMPLES}'):
            monte_carlo(scenario, samples, assessment=SimpleNamespace())
