"""
The default scenario is passed to the core, which imports nothing from outside core/.

``drone_risk_ros.load_scenario(source)`` and ``read_scenario_dict(source)`` lay the input over
the packaged config/default_scenario.yaml; the core's own take the defaults as an argument.
"""

from __future__ import annotations

from pathlib import Path

from drone_risk_ros import core, share
from drone_risk_ros import load_scenario, read_scenario_dict
from drone_risk_ros.core import ScenarioError
from drone_risk_ros.share import default_scenario_path
import pytest
import yaml

CORE = Path(core.__file__).parent


def test_the_packaged_default_is_laid_under_every_input():
    packaged = yaml.safe_load(default_scenario_path().read_text(encoding='utf-8'))
    assert read_scenario_dict({}) == packaged
    assert load_scenario({}).planning.method == packaged['planning']['method']


def test_input_is_laid_over_the_packaged_default():
    data = read_scenario_dict({'collision_zone': {'radius': 250.0}})
    assert data['collision_zone'] == {'radius': 250.0, 'height': 300.0}


def test_the_core_takes_its_defaults_as_an_argument(tmp_path: Path):
    packaged = read_scenario_dict({})
    other = dict(packaged, collision_zone={'radius': 100.0, 'height': 50.0})
    assert core.load_scenario({}, other).collision_zone.radius == 100.0
    path = tmp_path / 'other_defaults.yaml'
    path.write_text(yaml.safe_dump(other), encoding='utf-8')
    scenario = core.load_scenario({'collision_zone': {'height': 80.0}}, defaults=path)
    assert (scenario.collision_zone.radius, scenario.collision_zone.height) == (100.0, 80.0)
    assert load_scenario({}).collision_zone.radius == packaged['collision_zone']['radius']
    with pytest.raises(TypeError):
        core.load_scenario({})      # no hidden default in the core


def test_a_missing_share_directory_is_a_scenario_error(monkeypatch: pytest.MonkeyPatch):
    def missing():
        raise FileNotFoundError('cannot find the drone_risk_ros share directory')

    monkeypatch.setattr(share, 'default_scenario_path', missing)
    with pytest.raises(ScenarioError, match='^default scenario: cannot find'):
        load_scenario({})


def test_a_source_that_is_neither_path_nor_mapping_is_refused():
    with pytest.raises(ScenarioError, match='must be a YAML file path or a mapping'):
        load_scenario(42)
