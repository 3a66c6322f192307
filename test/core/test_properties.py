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
import math
from pathlib import Path
import tempfile
from typing import Any

from cli_harness import run_drone_risk
from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, ScenarioError
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import yaml

PLAN_END = 69.9    # the default flight plan's end, the default horizon

#: Scale-free sizes: tiny, ordinary, huge (all within the scenario bounds).
SIZES = [1e-9, 1e-3, 0.5, 20.0, 500.0, 1e5, 1e9]


def _near(values: list[float]) -> st.SearchStrategy[float]:
    """One of ``values``, or a value near one of them (within the bounds of any size)."""
    return st.one_of(st.sampled_from(values),
                     st.builds(lambda v, f: min(v * f, 1e9), st.sampled_from(values),
                               st.floats(0.5, 2.0)))


@st.composite
def covariances(draw: Any) -> list[list[float]] | None:
    """Draw a 3x3 covariance: none, zero, diagonal, singular, or negative about at rounding."""
    kind = draw(st.sampled_from(['none', 'zero', 'diagonal', 'singular', 'below-zero']))
    if kind == 'none':
        return None
    if kind == 'zero':
        return [[0.0] * 3 for _ in range(3)]
    scale = draw(st.sampled_from([1e-12, 1e-3, 1.0, 25.0, 1e6, 1e9]))
    z = draw(st.sampled_from([0.0, scale, 1.0, 9.0]))
    if kind == 'diagonal':
        return [[scale, 0.0, 0.0], [0.0, draw(_near([scale, 1.0])), 0.0], [0.0, 0.0, z]]
    angle = draw(st.floats(0.0, math.pi))
    u = (math.cos(angle), math.sin(angle))
    # The check allows eigenvalues down to -1e-9 of max(largest entry, 1): try either side.
    shift = draw(st.sampled_from([0.0, -0.5e-9, -0.99e-9, -1.01e-9, 1e-12])) * max(scale, 1.0)
    if kind == 'below-zero':
        return [[scale, 0.0, 0.0], [0.0, shift, 0.0], [0.0, 0.0, z + shift]]
    h = [[scale * u[i] * u[j] + (shift if i == j else 0.0) for j in range(2)]
         for i in range(2)]
    return [h[0] + [0.0], h[1] + [0.0], [0.0, 0.0, z]]


@st.composite
def sighting_times(draw: Any, time_step: float, horizon: float) -> list[float]:
    """1-3 increasing sighting times: before liftoff, anywhere, after the last sample."""
    last = math.floor(horizon / time_step + 1e-9) * time_step
    kinds = st.sampled_from(['pre-liftoff', 'far-before', 'liftoff', 'any', 'after-last'])
    times = set()
    for kind in draw(st.lists(kinds, min_size=1, max_size=3)):
        if kind == 'pre-liftoff':
            times.add(-draw(st.floats(1e-300, 30.0)))
        elif kind == 'far-before':
            times.add(-draw(st.floats(100.0, 1e3)))
        elif kind == 'liftoff':
            times.add(0.0)
        elif kind == 'any':
            times.add(draw(st.floats(0.0, horizon, exclude_max=True)))
        else:   # between the last output sample and the horizon (none there if equal)
            times.add(last + draw(st.floats(0.0, 1.0, exclude_max=True)) * (horizon - last))
    return sorted(times)


@st.composite
def scenarios(draw: Any) -> dict:
    """Draw a scenario dict near the edges, to lay over the default scenario."""
    horizon = draw(st.one_of(st.just(PLAN_END), st.floats(0.5, 120.0)))
    time_step = draw(st.sampled_from([0.2, 0.25, 0.3, 0.7, 1.0, 2.5]))
    time_step = min(time_step, horizon)
    diffusion = draw(st.sampled_from([[0.0, 0.0, 0.0], [4.0, 4.0, 1.0], [1e-12, 0.0, 1e-12],
                                      [1e6, 1e6, 1e6]]))
    sightings = []
    for t in draw(sighting_times(time_step, horizon)):
        position = [draw(st.floats(-3000.0, 6000.0)), draw(st.floats(-3000.0, 6000.0)),
                    draw(st.floats(-200.0, 1500.0))]
        sighting = {'t': t, 'position': position}
        cov = draw(covariances())
        if cov is not None:
            sighting['covariance'] = cov
        sightings.append(sighting)
    drone: dict[str, Any] = {
        'speed': draw(_near([1e-3, 20.0, 1000.0])) if draw(st.booleans()) else 20.0,
        'max_climb_rate': draw(st.sampled_from([0.0, 5.0, 1000.0])),
        'uncertainty': {'model': 'brownian', 'diffusion': diffusion},
        'sightings': sightings}
    drone['speed'] = min(drone['speed'], 1000.0)
    if draw(st.integers(0, 4)) == 0:
        velocity = [draw(st.floats(-30.0, 30.0)), draw(st.floats(-30.0, 30.0)), 0.0]
        drone['trajectory'] = [{'t': -1e3, 'velocity': velocity}]
    aircraft: dict[str, Any] = {}
    if draw(st.booleans()):
        aircraft['uncertainty'] = {'model': 'paielli_erzberger', 'along_rate': 0.0,
                                   'cross_rate': 0.0, 'cross_max': 0.0, 'vertical_rate': 0.0}
    aircraft_cov = draw(covariances())
    if aircraft_cov is not None:
        aircraft['initial_covariance'] = aircraft_cov
    return {'time_step': time_step, 'horizon': horizon,
            'collision_zone': {'radius': draw(_near(SIZES)), 'height': draw(_near(SIZES))},
            'aircraft': aircraft, 'drone': drone,
            'planning': {'method': draw(st.sampled_from(['quadrature', 'paper'])),
                         'max_trajectories': draw(st.sampled_from([1, 2, 5, 17])),
                         'epsilon': draw(st.sampled_from([1e-12, 1e-3, 1.0]))}}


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
        assessed = _assessed_or_refused(yaml.safe_load(path.read_text(encoding='utf-8')))
        done = run_drone_risk(['assess', '--json', str(path)], cwd=Path(tmp))
    assert 'Traceback' not in done.stderr
    assert done.returncode == (0 if assessed else 2), done.stderr[:2000]
    if assessed:
        json.loads(done.stdout)
    else:
        assert len(done.stderr.splitlines()) == 1
        assert done.stderr.startswith('drone-risk: error: ')
