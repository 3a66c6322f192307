"""
Suite-wide pytest set-up: optional dependencies (optional_deps.py), the children's imports.

A test module that cannot be imported because an optional dependency is missing is reported
as skipped, with the reason, instead of as a collection error; any other import error still
fails. With DRONE_RISK_ROS_REQUIRE_ALL=1 every optional dependency must be installed.
"""

import importlib.util
import os
from pathlib import Path
import sys

# The independent references (references/), shared with the benchmarks.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'references'))

import optional_deps  # noqa: E402, I100 - test/ itself is on the path already
import pytest  # noqa: E402


def _children_import_this_copy() -> None:
    """
    Put the drone_risk_ros this run imports first on the PYTHONPATH of every child process.

    Under ``colcon test`` pytest imports the source tree while PYTHONPATH names the install
    space, where the console scripts would find a second copy: its numba kernels would each be
    compiled cold a second time (about 30 s of the suite), and a child would run other code
    than the test compares it with.
    """
    spec = importlib.util.find_spec('drone_risk_ros')     # found, not imported
    if spec is None or spec.origin is None:
        return
    root = str(Path(spec.origin).resolve().parents[1])
    rest = [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p and p != root]
    os.environ['PYTHONPATH'] = os.pathsep.join([root] + rest)


_children_import_this_copy()


@pytest.fixture(scope='module')
def make_bags():
    """test/data/make_bags.py as a module (it needs rosbags: skipped without)."""
    import recorded_bags
    return recorded_bags.load_make_bags()


def pytest_configure(config):
    if os.environ.get(optional_deps.REQUIRE_ALL_VARIABLE) == '1':
        absent = optional_deps.missing()
        if absent:
            raise pytest.UsageError(
                f'{optional_deps.REQUIRE_ALL_VARIABLE}=1, but not installed: '
                + '; '.join(optional_deps.OPTIONAL_MODULES[name] for name in absent))


class _SkippingModule(pytest.Module):
    """A test module that skips when its import stops on a missing optional dependency."""

    def collect(self):
        try:
            return super().collect()
        except self.CollectError as error:
            name = optional_deps.missing_optional_module(error.__cause__)
            if name is None:
                raise
            pytest.skip(f'{self.path.name}: {optional_deps.OPTIONAL_MODULES[name]}')


def pytest_pycollect_makemodule(module_path, parent):
    if module_path.name == '__init__.py':
        return None
    return _SkippingModule.from_parent(parent, path=module_path)
