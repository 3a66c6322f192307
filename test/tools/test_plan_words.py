"""
Words that fit every plan: t = 0 is "liftoff" for a departure, "the plan's start" otherwise.

The rule is FlightPlan.kind (a plan that starts at rest or climbs is a departure); the CLI
summary and the pictures both name the time axis from it.
"""

from __future__ import annotations

from pathlib import Path

from drone_risk_ros import load_scenario
from drone_risk_ros.core import AIRBORNE, assess, DEPARTURE, FlightPlan, Phase
from drone_risk_ros.tools import cli
from drone_risk_ros.tools import plotting
import pytest

# A departure from the gate's hold: a ground roll from rest, then the default climb.
DEPARTURE_YAML = """\
time_step: 0.5
aircraft:
  phases:
    - {duration: 30.0, speed: 0.0, acceleration: 2.0, heading: 45.0, climb: 0.0}
    - {duration: 20.0, speed: 60.0, acceleration: 0.0, heading: 45.0, climb: 10.0}
drone:
  sightings:
    - {t: -20.0, position: [1500.0, 1200.0, 100.0]}
"""
# An arrival on final: descending at 3 degrees, decelerating, airborne at the plan's start.
ARRIVAL_YAML = """\
time_step: 0.5
aircraft:
  start: [-4000.0, -4000.0, 296.0]
  phases:
    - {duration: 60.0, speed: 75.0, acceleration: -0.1, heading: 45.0, climb: -3.0}
drone:
  sightings:
    - {t: 0.0, position: [-2500.0, -2300.0, 250.0]}
"""


def _file(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


@pytest.mark.parametrize('phases, kind', [
    ([Phase(30.0, 0.0, 2.0, 45.0, 0.0)], DEPARTURE),
    ([Phase(30.0, 1e-9, 2.0, 45.0, 0.0)], AIRBORNE),          # exact: a crawl is not rest
    ([Phase(3.3, 61.03, 1.471, 45.0, 10.0)], DEPARTURE),      # the paper's take-off climbs
    ([Phase(60.0, 75.0, -0.1, 45.0, -3.0)], AIRBORNE),        # an arrival
    ([Phase(60.0, 75.0, 0.0, 45.0, 0.0)], AIRBORNE),          # a level pass
])
def test_kind_of_a_plan_of_phases(phases: list[Phase], kind: str) -> None:
    assert FlightPlan.from_phases([0.0, 0.0, 0.0], phases).kind == kind


def test_kind_of_a_plan_of_waypoints() -> None:
    held = FlightPlan.from_waypoints([0.0, 5.0, 10.0], [[0, 0, 0], [0, 0, 0], [100, 0, 0]])
    rolling = FlightPlan.from_waypoints([0.0, 5.0], [[0, 0, 0], [100, 0, 0]])
    climbing = FlightPlan.from_waypoints([0.0, 5.0], [[0, 0, 0], [100, 0, 10]])
    assert climbing.kind == DEPARTURE
    assert (held.kind, rolling.kind) == (DEPARTURE, AIRBORNE)
    assert (held.start_name, rolling.start_name) == ('liftoff', "the plan's start")


@pytest.mark.parametrize('text, words', [(DEPARTURE_YAML, 'since liftoff'),
                                         (ARRIVAL_YAML, "since the plan's start")])
def test_summary_names_the_plans_start(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                       text: str, words: str) -> None:
    path = _file(tmp_path, 'plan.yaml', text)
    assert cli.main(['assess', str(path)]) == 0
    out = capsys.readouterr().out
    t = assess(load_scenario(path)).t
    assert f't = {t[0]:.2f} .. {t[-1]:.2f} s {words} (step 0.5 s)' in out
    assert 'after liftoff' not in out


@pytest.mark.parametrize('text, start', [(DEPARTURE_YAML, 'liftoff'),
                                         (ARRIVAL_YAML, "the plan's start")])
def test_pictures_name_the_plans_start(tmp_path: Path, text: str, start: str) -> None:
    scenario = load_scenario(_file(tmp_path, 'plan.yaml', text))
    result = assess(scenario)
    fig = plotting.assessment_figure(scenario, result)
    labels = {ax.get_xlabel() for ax in fig.axes} | {ax.get_title() for ax in fig.axes}
    assert f't (s since {start})' in labels
    assert f'side view (CA marks: s since {start})' in labels
    assert not any('since CA liftoff' in text or 'since liftoff' in text
                   for text in labels if start != 'liftoff')


def test_series_picture_names_the_plans_start(tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    scenario = load_scenario(_file(tmp_path, 'plan.yaml', ARRIVAL_YAML))
    saved = []
    monkeypatch.setattr(plotting, '_save', lambda fig, path: saved.append(fig))
    plotting.plot_series({'arrival': assess(scenario)}, tmp_path / 's.png', 'arrival',
                         plan=scenario.aircraft.flight_plan)
    assert [ax.get_xlabel() for ax in saved[0].axes] == ["t (s since the plan's start)"] * 2
