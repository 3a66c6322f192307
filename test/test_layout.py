"""
The layers' boundaries, checked: tools -> ros -> tracking -> core, each importing only below.

- ``core/`` imports nothing from outside ``core/`` (and nothing of ROS);
- ``tracking/`` imports neither rclpy nor a message package;
- no import runs back up the stack (core -> tracking -> ros -> tools);
- outside ``core/``, the core is used through its public face, ``drone_risk_ros.core``.
"""

from __future__ import annotations

import ast
from pathlib import Path
import subprocess
import sys
from typing import Iterator, Optional

import drone_risk_ros
import pytest

PACKAGE = Path(drone_risk_ros.__file__).parent
NAME = 'drone_risk_ros'
#: Rank of each layer: a module may import its own layer and those of a lower rank.
RANKS = {'core': 0, 'tracking': 1, 'share': 1, 'ros': 2, 'tools': 3, '__init__': 4}
#: What only the ROS adapter and the tools may import.
ROS_MODULES = {'rclpy', 'rcl_interfaces', 'rosidl_runtime_py', 'ament_index_python',
               'builtin_interfaces', 'std_msgs', 'geometry_msgs', 'nav_msgs', 'sensor_msgs',
               'diagnostic_msgs', 'visualization_msgs', 'trajectory_msgs', 'rosgraph_msgs',
               'rosbags'}


def module_name(path: Path) -> str:
    """Return the dotted name of a module file of the package."""
    parts = path.relative_to(PACKAGE.parent).with_suffix('').parts
    return '.'.join(parts[:-1] if parts[-1] == '__init__' else parts)


def imported(module: str, source: str, is_package: bool = False) -> Iterator[str]:
    """Yield the absolute names of the modules a module's source imports."""
    package = module if is_package else module.rpartition('.')[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')
                base = base[:len(base) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ''
            submodules = [f'{target}.{a.name}' for a in node.names
                          if _exists(f'{target}.{a.name}')]
            # ``from pkg import module``: the module is what is imported, not the package.
            yield from submodules or [target]


def layer(name: str) -> Optional[str]:
    """Return the layer of one of the package's modules, or None for anything else."""
    parts = name.split('.')
    if parts[0] != NAME:
        return None
    return parts[1] if len(parts) > 1 else '__init__'


def violations(module: str, source: str, is_package: bool = False) -> list[str]:
    """Return what breaks the layering in one module's source."""
    own = layer(module)
    found = []
    for name in imported(module, source, is_package):
        top = name.split('.')[0]
        if top in ROS_MODULES and own in ('core', 'tracking') or (
                own == 'share' and top in ROS_MODULES - {'ament_index_python'}):
            found.append(f'{module} imports {name}: no ROS in {own}/')
        target = layer(name)
        if target is None or target == own:
            continue
        if RANKS[target] >= RANKS[own]:
            found.append(f'{module} imports {name}: {own} may not import {target}')
        elif target == 'core' and name != f'{NAME}.core':
            found.append(f'{module} imports {name}: outside core/, go through '
                         f'{NAME}.core')
    return found


def _exists(name: str) -> bool:
    path = PACKAGE.parent.joinpath(*name.split('.'))
    return path.with_suffix('.py').is_file() or (path / '__init__.py').is_file()


MODULES = sorted(PACKAGE.rglob('*.py'))


@pytest.mark.parametrize('path', MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_run_one_way(path: Path):
    source = path.read_text(encoding='utf-8')
    assert violations(module_name(path), source, path.name == '__init__.py') == []


@pytest.mark.parametrize('module, source, expected', [
    ('drone_risk_ros.core.series.encounter', 'from ...tracking import alerting',
     'core may not import tracking'),
    ('drone_risk_ros.core.series.encounter', 'import drone_risk_ros.share',
     'core may not import share'),
    ('drone_risk_ros.core.vehicles.reach', 'import rclpy', 'no ROS in core/'),
    ('drone_risk_ros.tracking.alerting', 'from std_msgs.msg import Bool', 'no ROS in tracking/'),
    ('drone_risk_ros.tracking.alerting', 'from ..ros import convert',
     'tracking may not import ros'),
    ('drone_risk_ros.ros.node', 'from ..tools import cli', 'ros may not import tools'),
    ('drone_risk_ros.tools.cli', 'from ..core.series.assessment import assess',
     'go through drone_risk_ros.core'),
])
def test_a_forbidden_import_is_found(module: str, source: str, expected: str):
    found = violations(module, source)
    assert len(found) == 1 and expected in found[0], found


def test_allowed_imports_pass():
    assert violations('drone_risk_ros.core.series.encounter',
                      'from ..probability.cylinder import collision_probability_of_planes\n'
                      'import numpy as np') == []
    assert violations('drone_risk_ros.tracking.alerting', 'from ..core import Update') == []
    assert violations('drone_risk_ros.tools.cli', 'from ..ros import node\n'
                      'from ..tracking import alerting\nimport rclpy') == []


@pytest.mark.parametrize('package', ['drone_risk_ros.core', 'drone_risk_ros.tracking',
                                     'drone_risk_ros.ros', 'drone_risk_ros'])
def test_importing_the_lower_layers_loads_no_ros(package: str):
    modules = [module_name(p) for p in MODULES if module_name(p).startswith(package)
               and layer(module_name(p)) in ('core', 'tracking')]
    code = (f'import sys, {package}; import ' + ', '.join(modules or [package]) + '; '
            'print(sorted(m for m in sys.modules if m.split(".")[0] in '
            f'{sorted(ROS_MODULES)!r}))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    assert out.strip() == '[]'
