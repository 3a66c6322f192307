"""
Where the package's installed data (config/, examples/, launch/) lives, and its defaults.

:func:`load_scenario` and :func:`read_scenario_dict` are the core's, with the packaged
config/default_scenario.yaml laid under every input.

No environment variable is needed. The share directory is looked up in this order:

1. the source tree, when this module itself is imported from a source checkout (an editable
   ``pip install -e .`` or ``python -m pytest`` from the repository): ``Path(__file__).parents[1]``
   holds ``package.xml``, ``setup.py`` and ``config/``. Editable installs install no data_files,
   and a source checkout must never read a stale installed copy of its own config;
2. the ament index (``ament_index_python``), when it is importable and ``AMENT_PREFIX_PATH``
   knows the package (a colcon build, a ROS install);
3. ``<sys.prefix>/share/drone_risk_ros`` (a plain ``pip install .``, which installs the
   data_files under the environment's prefix but sets no ``AMENT_PREFIX_PATH``).

This module imports neither rclpy nor anything else from ROS at import time.
"""

import os
from pathlib import Path
import sys
from typing import Any, Dict, Optional, Union

from . import core

PACKAGE_NAME = 'drone_risk_ros'

_SOURCE_ROOT = Path(__file__).resolve().parents[1]


def _source_tree() -> Optional[Path]:
    """Return the source checkout this module is imported from, or None."""
    root = _SOURCE_ROOT
    if ((root / 'package.xml').is_file() and (root / 'setup.py').is_file()
            and (root / 'config').is_dir()):
        return root
    return None


def _ament_share() -> Optional[Path]:
    """Return the share directory known to the ament index, or None."""
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        # The same look-up by hand (a colcon build run by an interpreter without ament_index).
        for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
            marker = Path(prefix, 'share', 'ament_index', 'resource_index', 'packages',
                          PACKAGE_NAME)
            if prefix and marker.is_file():
                share = Path(prefix, 'share', PACKAGE_NAME)
                return share if share.is_dir() else None
        return None
    try:
        share = Path(get_package_share_directory(PACKAGE_NAME))
    except Exception:  # PackageNotFoundError, AMENT_PREFIX_PATH unset or empty, ...
        return None
    return share if share.is_dir() else None


def _prefix_share() -> Optional[Path]:
    """Return ``<sys.prefix>/share/drone_risk_ros`` if a pip install put it there, or None."""
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix)):
        share = Path(prefix) / 'share' / PACKAGE_NAME
        if (share / 'config').is_dir():
            return share
    return None


def share_dir() -> Path:
    """
    Return the package's share directory (holding config/, examples/, launch/).

    Raises FileNotFoundError when no installed or source copy can be found.
    """
    for finder in (_source_tree, _ament_share, _prefix_share):
        share = finder()
        if share is not None:
            return share
    raise FileNotFoundError(
        f'cannot find the {PACKAGE_NAME} share directory: not a source checkout '
        f'({_SOURCE_ROOT}), not in the ament index (AMENT_PREFIX_PATH), and no '
        f'{Path(sys.prefix) / "share" / PACKAGE_NAME}')


def config_dir() -> Path:
    """Return the directory of the packaged parameter and scenario files."""
    return share_dir() / 'config'


def config_file(name: Union[str, Path]) -> Path:
    """
    Return the path of the packaged config file ``name`` ('.yaml' is added if missing).

    Raises FileNotFoundError, naming the files that are there, when it does not exist.
    """
    name = str(name)
    if not Path(name).suffix:
        name += '.yaml'
    directory = config_dir()
    path = directory / name
    if not path.is_file():
        available = sorted(p.name for p in directory.glob('*.yaml'))
        raise FileNotFoundError(
            f'no config file {name!r} in {directory} (available: {", ".join(available)})')
    return path


def default_scenario_path() -> Path:
    """Return the path of the default scenario, config/default_scenario.yaml."""
    return config_file('default_scenario.yaml')


def _packaged_defaults() -> Path:
    try:
        return default_scenario_path()
    except OSError as exc:     # e.g. the package's share directory cannot be found
        raise core.ScenarioError(f'default scenario: {exc}') from None


def read_scenario_dict(source: core.Source) -> Dict[str, Any]:
    """Return ``source`` laid over the packaged default scenario, not yet checked."""
    return core.read_scenario_dict(source, _packaged_defaults())


def load_scenario(source: core.Source) -> core.Scenario:
    """Load ``source`` over the packaged default scenario and check it."""
    return core.load_scenario(source, _packaged_defaults())
