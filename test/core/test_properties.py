"""
Random valid scenarios near the edges: each gives probabilities in [0, 1] or a clear refusal.

The scenarios (Hypothesis, derandomized: the same ones on every run) go where the hostile
rounds found crashes: sightings between the last output sample and the horizon, before
liftoff and far before it, covariances that are singular or negative within rounding (and
some beyond it, which must be refused), zero diffusion, tiny and huge collision zones, known
trajectories, both planning methods.  A scenario is either refused by ``load_scenario`` with
a ScenarioError (``drone-risk`` exit status 2, one line) or assessed: every series finite,
in [0, 1], on its grid; never any other exception.
"""

from __future__ import annotations

import json
from pathlib import Path
import tempfile

from cli_harness import finish, start_drone_risk
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, ScenarioError
from hypothesis import given, HealthCheck, settings
import numpy as np
from scenario_strategies import scenarios
import yaml


def _check_series(t: np.ndarray, p: np.ndarray) -> None:
    assert t.shape == p.shape
    assert np.all(np.isfinite(p)) and np.all((p >= 0.0) & (p <= 1.0))


def _assessed_or_refused(data: dict) -> bool:
    """Assess the scenario; return False if it was refused (ScenarioError), True if assessed."""
    try:
        scenario = load_scenario(data)
    except ScenarioError as exc:
        assert str(exc) and '\n' not in str(exc)
        return False
    result = assess(scenario)
    _check_series(result.t, result.probability)
    for update in result.updates:
        _check_series(update.t, update.probability)
        assert np.all(update.t >= update.sighting.t - 1e-9 * scenario.time_step)
        assert np.all(update.t <= scenario.horizon + 1e-9 * scenario.time_step)
    json.dumps(result.to_dict(), allow_nan=False)      # what --json prints: no NaN or Inf
    return True


@settings(max_examples=150, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(scenarios())
def test_every_valid_scenario_is_assessed_or_refused_clearly(data: dict) -> None:
    _assessed_or_refused(data)


@settings(max_examples=12, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(scenarios())
def test_the_command_line_exits_0_or_2(data: dict) -> None:
    """``drone-risk assess`` on the scenario as a file: 0, or 2 with one line when refused."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'scenario.yaml'
        path.write_text(yaml.safe_dump(data), encoding='utf-8')
        child = start_drone_risk(['assess', '--json', str(path)], cwd=Path(tmp))
        # In this process meanwhile, on another core.
        assessed = _assessed_or_refused(yaml.safe_load(path.read_text(encoding='utf-8')))
        done = finish(child)
    assert 'Traceback' not in done.stderr
    assert done.returncode == (0 if assessed else 2), done.stderr[:2000]
    if assessed:
        json.loads(done.stdout)
    else:
        assert len(done.stderr.splitlines()) == 1
        assert done.stderr.startswith('drone-risk: error: ')
