"""
Every random valid scenario near the edges that is assessed can be drawn by ``--plot``.

The scenarios are those of test_properties.py (Hypothesis, derandomized); an update with no
collision angle, a closest approach at the sighting itself, once crashed 14 of 39 of them.
"""

from __future__ import annotations

from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess, ScenarioError
from drone_risk_ros.tools import plotting
from hypothesis import given, HealthCheck, settings
import numpy as np
from scenario_strategies import scenarios


@settings(max_examples=20, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(scenarios())
def test_every_assessed_scenario_is_drawn(data: dict) -> None:
    try:
        scenario = load_scenario(data)
    except ScenarioError:
        return
    result = assess(scenario)
    fig = plotting.assessment_figure(scenario, result)
    fig.canvas.draw()
    width, height = fig.canvas.get_width_height()
    assert width > 0 and height > 0
    # What is drawn: the peak's probability in the title, a line for every drawn sighting.
    title = fig.texts[0].get_text() if fig.texts else ''
    peak = result.peak
    if peak.t is not None:
        assert f'peak P = {peak.probability:.3g}' in title
    drawn = plotting.drawn_updates(result.updates)
    plan_view = next(ax for ax in fig.axes if ax.get_title() == 'plan view')
    named = sorted(int(t.get_text()[1:]) - 1 for t in plan_view.texts
                   if t.get_text()[:1] == 'S' and t.get_text()[1:].isdigit())
    assert named == drawn
    assert np.all(np.isfinite(plan_view.get_xlim())) and np.all(np.isfinite(plan_view.get_ylim()))
