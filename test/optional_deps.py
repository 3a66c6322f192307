"""
The test dependencies that a ROS 2 workspace set up by rosdep alone may lack.

rosdep installs what package.xml declares, and these have no rosdep key that installs them on
Ubuntu (rosbags and mpmath), or are workspace tools rather than dependencies (colcon, rosdep).
Tests that need one of them skip, with the reason below, where it is missing: a test module
whose import fails on one through test/conftest.py, a single test through
``pytest.importorskip``.

In the development environment (requirements-dev.txt installs them all) a skip would hide a
lost dependency: with ``DRONE_RISK_ROS_REQUIRE_ALL=1`` in the environment, as `make test` sets
it, a missing one stops the run at the start instead.
"""

import importlib.util
from typing import List, Optional

REQUIRE_ALL_VARIABLE = 'DRONE_RISK_ROS_REQUIRE_ALL'

# Top-level module name: the reason a test that needs it gives for skipping.
OPTIONAL_MODULES = {
    'rosbags': 'rosbags is not installed (pip install rosbags; no rosdep key): '
               'no rosbag2 reading or writing',
    'mpmath': 'mpmath is not installed (pip install mpmath; no rosdep key): '
              'no high-precision reference',
    'colcon_core': 'colcon is not installed (pip install colcon-common-extensions)',
    'rosdep2': 'rosdep is not installed (pip install rosdep)',
    'distributed': "dask.distributed is not installed (pip install 'drone_risk_ros[cluster]'; "
                   'no rosdep key): no Dask cluster for drone-risk map',
}


def is_missing(name: str) -> bool:
    """Return whether the top-level module ``name`` cannot be imported here."""
    try:
        return importlib.util.find_spec(name) is None
    except (ImportError, ValueError):
        return True


def missing() -> List[str]:
    """Return the optional modules that are not installed, sorted."""
    return sorted(name for name in OPTIONAL_MODULES if is_missing(name))


def missing_optional_module(error: Optional[BaseException]) -> Optional[str]:
    """
    Return the optional module whose absence raised ``error``, or None.

    None also for an optional module that is installed but fails to import: that is a broken
    installation, which must not pass for a skip.
    """
    if not isinstance(error, ModuleNotFoundError) or not error.name:
        return None
    name = error.name.partition('.')[0]
    if name in OPTIONAL_MODULES and is_missing(name):
        return name
    return None
