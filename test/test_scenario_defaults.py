"""
The default scenario is passed to the core, which imports nothing from outside core/.

``load_scenario(source)`` and ``read_scenario_dict(source)`` lay the input over the default
that drone_risk_ros registers (config/default_scenario.yaml); ``defaults=`` gives others.
"""

from __future__ import annotations

import ast
from pathlib import Path
import subprocess
import sys

from drone_risk_ros.core import (load_scenario, read_scenario_dict,
                                 register_default_scenario, ScenarioError)
from drone_risk_ros.core import scenario as scenario_module
from drone_risk_ros.paths import default_scenario_path
import pytest
import yaml

CORE = Path(scenario_module.__file__).parent


@pytest.fixture()
def registered():
    """Restore the package's registration after a test changes it."""
    saved = scenario_module._default_source
    yield
    register_default_scenario(saved)


def test_the_packaged_default_is_registered():
    packaged = yaml.safe_load(default_scenario_path().read_text(encoding='utf-8'))
    assert read_scenario_dict({}) == packaged
    assert load_scenario({}).planning.method == packaged['planning']['method']


def test_input_is_laid_over_the_registered_default():
    data = read_scenario_dict({'collision_zone': {'radius': 250.0}})
    assert data['collision_zone'] == {'radius': 250.0, 'height': 300.0}


def test_defaults_can_be_passed(tmp_path: Path):
    packaged = read_scenario_dict({})
    other = dict(packaged, collision_zone={'radius': 100.0, 'height': 50.0})
    assert load_scenario({}, defaults=other).collision_zone.radius == 100.0
    path = tmp_path / 'other_defaults.yaml'
    path.write_text(yaml.safe_dump(other), encoding='utf-8')
    scenario = load_scenario({'collision_zone': {'height': 80.0}}, defaults=path)
    assert (scenario.collision_zone.radius, scenario.collision_zone.height) == (100.0, 80.0)
    assert load_scenario({}).collision_zone.radius == packaged['collision_zone']['radius']


def test_a_registered_function_is_called_at_each_use(registered, tmp_path: Path):
    path = tmp_path / 'site_defaults.yaml'
    data = read_scenario_dict({})
    data['time_step'] = 0.5
    path.write_text(yaml.safe_dump(data), encoding='utf-8')
    register_default_scenario(lambda: path)
    assert load_scenario({}).time_step == 0.5
    data['time_step'] = 0.25
    path.write_text(yaml.safe_dump(data), encoding='utf-8')
    assert load_scenario({}).time_step == 0.25


def test_no_registered_default_is_a_scenario_error(registered):
    register_default_scenario(None)
    with pytest.raises(ScenarioError, match='no default scenario'):
        load_scenario({})


def test_a_missing_share_directory_is_a_scenario_error(registered):
    def missing():
        raise FileNotFoundError('cannot find the drone_risk_ros share directory')

    register_default_scenario(missing)
    with pytest.raises(ScenarioError, match='^default scenario: cannot find'):
        load_scenario({})


def test_a_source_that_is_neither_path_nor_mapping_is_refused():
    with pytest.raises(ScenarioError, match='must be a YAML file path or a mapping'):
        load_scenario(42)


@pytest.mark.parametrize('module', sorted(CORE.glob('*.py')), ids=lambda p: p.name)
def test_core_imports_nothing_from_outside_core(module: Path):
    tree = ast.parse(module.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert node.level <= 1, f'{module.name}: from {"." * node.level}{node.module}'
            names = [node.module or ''] if node.level == 0 else []
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        for name in names:
            assert name.split('.')[0] not in ('drone_risk_ros', 'rclpy', 'rcl_interfaces'), (
                f'{module.name}: import {name}')


def test_importing_the_core_imports_no_ros():
    code = ('import sys, drone_risk_ros.core; '
            'print(sorted(m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "rcl_interfaces", "ament_index_python")))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    assert out.strip() == '[]'
