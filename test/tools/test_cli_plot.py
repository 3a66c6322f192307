"""
``drone-risk assess --plot``: every assessable scenario can be drawn, in the format named.

What it draws is bounded, and it refuses up front (exit 2, one line) to write what it must
not: an unknown format, the scenario file itself, a file through a link to nothing.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from drone_risk_ros import load_scenario
from drone_risk_ros.core import assess
from drone_risk_ros.tools import cli
from drone_risk_ros.tools import plotting
import pytest

PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'

# A drone sighted behind the CA at t = 30 s: the closest approach is the sighting itself,
# so no course has a collision angle.
BEHIND = """\
time_step: 0.5
drone:
  sightings:
    - {t: 30.0, position: [-500.0, -500.0, 0.0]}
"""


def _many_sightings(n: int) -> str:
    """Return a scenario of a drone sighted n times, 1 s apart, heading for the CA's path."""
    rows = '\n'.join(f'    - {{t: {k:.1f}, position: [{1800.0 - 8 * k}, {1500.0 - 8 * k}, 500.0]}}'
                     for k in range(n))
    return f'time_step: 0.5\nplanning: {{max_trajectories: 9}}\ndrone:\n  sightings:\n{rows}\n'


@pytest.fixture()
def behind(tmp_path: Path) -> Path:
    path = tmp_path / 'behind.yaml'
    path.write_text(BEHIND, encoding='utf-8')
    return path


def _refused(capsys: pytest.CaptureFixture[str], status: int, needle: str) -> str:
    out, err = capsys.readouterr()
    assert status == 2 and out == ''
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith('drone-risk: error: --plot: '), err
    assert needle in lines[0], lines[0]
    return lines[0]


def test_update_without_collision_angle_is_drawn(behind: Path, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    update = assess(load_scenario(behind)).updates[0]
    assert update.mode == 'closest_approach' and update.collision_angle_deg is None
    png = tmp_path / 'behind.png'
    status = cli.main(['assess', str(behind), '--plot', str(png)])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert f'plot written to {png}' in out
    assert png.read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize(('name', 'check'), [
    ('p.svg', lambda b: b.startswith(b'<?xml') and b'<svg' in b[:1000]),
    ('p.pdf', lambda b: b.startswith(b'%PDF-')),
    ('p.PNG', lambda b: b.startswith(PNG_SIGNATURE)),
])
def test_format_follows_the_extension(behind: Path, tmp_path: Path, name: str, check: Any,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / name
    status = cli.main(['assess', str(behind), '--plot', str(path)])
    assert status == 0, capsys.readouterr().err
    assert check(path.read_bytes())


@pytest.mark.parametrize('name', ['p.jpg', 'p', 'p.png.txt'])
def test_unknown_format_is_refused_before_computing(behind: Path, tmp_path: Path, name: str,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    def never(scenario: Any) -> None:
        raise AssertionError('assessed although the plot cannot be written')

    monkeypatch.setattr(cli, 'assess', never)
    status = cli.main(['assess', str(behind), '--plot', str(tmp_path / name)])
    line = _refused(capsys, status, '.png, .svg, .pdf')
    assert (Path(name).suffix or 'no extension') in line
    assert not (tmp_path / name).exists()


def test_scenario_file_is_never_overwritten(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / 'scenario.png'          # a YAML file, whatever its name
    scenario.write_text(BEHIND, encoding='utf-8')
    (tmp_path / 'link.png').symlink_to(scenario)
    os.link(scenario, tmp_path / 'hard.png')
    for target in (scenario, tmp_path / 'link.png', tmp_path / 'hard.png',
                   tmp_path / '.' / 'scenario.png'):
        status = cli.main(['assess', str(scenario), '--plot', str(target)])
        _refused(capsys, status, 'is the scenario file')
    assert scenario.read_text(encoding='utf-8') == BEHIND


def test_link_to_nothing_is_refused(behind: Path, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    link = tmp_path / 'dangling.png'
    link.symlink_to(tmp_path / 'nowhere.png')
    status = cli.main(['assess', str(behind), '--plot', str(link)])
    _refused(capsys, status, 'symbolic link to nothing')
    assert not (tmp_path / 'nowhere.png').exists() and link.is_symlink()


def test_plotting_refuses_an_unknown_format(behind: Path, tmp_path: Path) -> None:
    scenario = load_scenario(behind)
    with pytest.raises(ValueError, match='extension'):
        plotting.plot_assessment(scenario, assess(scenario), tmp_path / 'p.gif')
    assert not (tmp_path / 'p.gif').exists()


def _labels(fig: Any) -> list[str]:
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    for legend in fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]:
        texts += [t.get_text() for t in legend.get_texts()]
    return texts


def test_many_sightings_draw_a_bounded_picture(tmp_path: Path) -> None:
    n = 3 * plotting.MAX_DRAWN_UPDATES
    path = tmp_path / 'many.yaml'
    path.write_text(_many_sightings(n), encoding='utf-8')
    scenario = load_scenario(path)
    result = assess(scenario)
    assert len(result.updates) == n
    drawn = plotting.drawn_updates(result.updates)
    # The latest update, and the one in force at the combined peak, are among those drawn.
    at_peak = max(k for k, u in enumerate(result.updates) if u.sighting.t <= result.peak.t)
    assert len(drawn) == plotting.MAX_DRAWN_UPDATES and {n - 1, at_peak} <= set(drawn)
    fig = plotting.assessment_figure(scenario, result)
    labels = _labels(fig)
    # Only the drawn updates are named, in the plan view and in the P(t) legend ...
    named = {int(t[1:]) - 1 for t in labels if t[:1] == 'S' and t[1:].isdigit()}
    assert named == set(drawn)
    assert sum(t.startswith('S') and ': t = ' in t for t in labels) == len(drawn)
    # ... and the figure says what is left out.
    others = n - len(drawn)
    assert f'{others} other sightings (courses not drawn)' in labels
    assert any(t.startswith(f'{others} other sightings: courses of {len(drawn)} of {n} updates')
               for t in labels)


def test_few_sightings_are_all_drawn(tmp_path: Path) -> None:
    path = tmp_path / 'few.yaml'
    path.write_text(_many_sightings(3), encoding='utf-8')
    scenario = load_scenario(path)
    result = assess(scenario)
    assert plotting.drawn_updates(result.updates) == [0, 1, 2]
    assert not any('other sightings' in t
                   for t in _labels(plotting.assessment_figure(scenario, result)))


def test_time_marks_are_bounded_on_a_long_horizon(tmp_path: Path) -> None:
    path = tmp_path / 'long.yaml'
    path.write_text('time_step: 5.0\nhorizon: 20000.0\n', encoding='utf-8')
    scenario = load_scenario(path)
    fig = plotting.assessment_figure(scenario, assess(scenario))
    plan_view = next(ax for ax in fig.axes if ax.get_title() == 'plan view')
    marks = [t.get_text() for t in plan_view.texts if t.get_text().endswith(' s')]
    assert 1 < len(marks) <= plotting.MAX_TIME_MARKS
    step = float(marks[1][:-2]) - float(marks[0][:-2])
    assert any(f'dots every {step:g} s' in t for t in _labels(fig))
