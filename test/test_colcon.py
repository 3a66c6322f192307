"""
colcon builds the package where ROS 2 looks for it, and `colcon test` runs pytest and fails.

Two traps of colcon are guarded here: it tests a Python package with pytest only when its
setup.py names pytest in the 'test' extra (otherwise it falls back to unittest, which finds
none of these tests and reports success), and `colcon test` exits 0 even when tests fail unless
given --return-code-on-test-failure. A scratch workspace holds a copy of the package whose
test/ is two small tests, one failing on purpose. (`make test` runs the whole suite through
colcon in the same way.)
"""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

from optional_deps import OPTIONAL_MODULES
import pytest
from source_copy import copy_source
from source_copy import PKG
CONSOLE_SCRIPTS = ['drone-risk', 'drone_risk_node', 'drone-risk-replay', 'drone-risk-monitor']

# The scratch package's tests: one that checks where it imports the package from, one failing.
PASSING_TEST = """
from pathlib import Path

import drone_risk_ros


def test_imports_the_workspace_copy():
    assert Path(drone_risk_ros.__file__).resolve().parents[1] == Path.cwd().resolve()
"""
FAILING_TEST = """
def test_fails_on_purpose():
    assert 1 + 1 == 3, 'the failure colcon must report'
"""


def _colcon():
    pytest.importorskip('colcon_core', reason=OPTIONAL_MODULES['colcon_core'])
    here = str(Path(sys.executable).parent)
    path = shutil.which('colcon', path=os.pathsep.join([here, os.environ.get('PATH', '')]))
    if path is None:
        pytest.skip(OPTIONAL_MODULES['colcon_core'])
    return path


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    """Return (run colcon in a scratch workspace, its path) with the package in src/."""
    colcon = _colcon()
    ws = tmp_path_factory.mktemp('colcon_ws')
    src = ws / 'src' / PKG
    copy_source(src)
    (src / 'test').mkdir()
    (src / 'test' / 'test_passing.py').write_text(PASSING_TEST)
    # Run by `colcon test` itself (as `make test` does), this test inherits the PYTEST_ADDOPTS
    # that colcon set for it; the inner colcon sets its own.
    env = {k: v for k, v in os.environ.items() if k != 'PYTEST_ADDOPTS'}

    def run(*args):
        return subprocess.run([colcon, *args], cwd=str(ws), env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, timeout=300)

    proc = run('build', '--base-paths', 'src', '--event-handlers', 'console_direct+')
    assert proc.returncode == 0, proc.stdout
    return run, ws


def _junit(ws):
    """Return (suite name, tests, failures + errors, failing test names) of colcon's result."""
    root = ET.parse(ws / 'build' / PKG / 'pytest.xml').getroot()
    suite = root if root.tag == 'testsuite' else root.find('testsuite')
    failing = sorted(case.get('name') for case in suite.iter('testcase')
                     if case.find('failure') is not None or case.find('error') is not None)
    return (suite.get('name'), int(suite.get('tests')),
            int(suite.get('failures')) + int(suite.get('errors')), failing)


def test_build_installs_where_ros2_run_and_the_ament_index_look(workspace):
    _, ws = workspace
    prefix = ws / 'install' / PKG
    for script in CONSOLE_SCRIPTS:   # `ros2 run drone_risk_ros <script>` looks in lib/<pkg>/
        assert (prefix / 'lib' / PKG / script).is_file(), script
    assert not (prefix / 'bin').exists(), 'setup.cfg script_dir: scripts belong in lib/<pkg>'
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / PKG).is_file()
    for name in ('package.xml', 'config/default_scenario.yaml', 'config/drone_risk_node.yaml',
                 'launch/drone_risk.launch.py'):
        assert (prefix / 'share' / PKG / name).is_file(), name
    modules = list(prefix.glob(f'lib/python3*/site-packages/{PKG}/core/series/assessment.py'))
    assert len(modules) == 1, modules


def test_colcon_test_runs_pytest_and_reports_the_failure(workspace):
    run, ws = workspace
    (ws / 'src' / PKG / 'test' / 'test_failing.py').write_text(FAILING_TEST)
    proc = run('test', '--packages-select', PKG, '--return-code-on-test-failure',
               '--event-handlers', 'console_direct+')
    assert proc.returncode != 0, proc.stdout
    name, tests, failed, failing = _junit(ws)
    assert (name, tests, failed) == ('pytest', 2, 1), proc.stdout  # pytest's, not a dummy
    assert failing == ['test_fails_on_purpose'], proc.stdout
    result = run('test-result', '--test-result-base', str(ws / 'build' / PKG), '--verbose')
    assert result.returncode != 0, result.stdout
    assert 'test_fails_on_purpose' in result.stdout, result.stdout
    assert 'the failure colcon must report' in result.stdout, result.stdout


def test_colcon_test_passes_when_every_test_passes(workspace):
    run, ws = workspace
    (ws / 'src' / PKG / 'test' / 'test_failing.py').unlink(missing_ok=True)
    proc = run('test', '--packages-select', PKG, '--return-code-on-test-failure',
               '--event-handlers', 'console_direct+')
    assert proc.returncode == 0, proc.stdout
    assert _junit(ws) == ('pytest', 1, 0, []), proc.stdout
    result = run('test-result', '--test-result-base', str(ws / 'build' / PKG))
    assert result.returncode == 0, result.stdout
