"""
Missing optional dependencies skip the tests that need them, with the reason; nothing else does.

Runs pytest on scratch test modules next to copies of conftest.py and optional_deps.py. Stand-in
packages in the scratch directory play the optional modules, so that this does not depend on
which of them are really installed; hiding one from the import system plays its absence.
"""

import os
from pathlib import Path
import shutil
import subprocess
import sys

from optional_deps import OPTIONAL_MODULES
from optional_deps import REQUIRE_ALL_VARIABLE
import pytest

HERE = Path(__file__).resolve().parent

# Hide the modules named in argv[1] (None in sys.modules: their import raises
# ModuleNotFoundError), then run pytest with the remaining arguments.
RUNNER = ('import sys\n'
          'for name in filter(None, sys.argv[1].split(",")):\n'
          '    sys.modules[name] = None\n'
          'import pytest\n'
          'sys.exit(pytest.main(sys.argv[2:]))\n')

MODULES = {
    'test_needs_rosbags.py': 'from rosbags.rosbag2 import Reader\n\n\n'
                             'def test_reads():\n    assert Reader\n',
    'test_needs_mpmath.py': 'import pytest\n\n\n'
                            'def test_digits():\n'
                            '    from optional_deps import OPTIONAL_MODULES\n'
                            "    mpmath = pytest.importorskip('mpmath', "
                            "reason=OPTIONAL_MODULES['mpmath'])\n"
                            '    assert mpmath.mpf(1) == 1\n',
    'test_plain.py': 'def test_plain():\n    assert True\n',
}


@pytest.fixture
def suite(tmp_path):
    for name in ('conftest.py', 'optional_deps.py'):
        shutil.copy2(HERE / name, tmp_path / name)
    for name, text in MODULES.items():
        (tmp_path / name).write_text(text)
    for name in OPTIONAL_MODULES:   # the stand-ins
        (tmp_path / name).mkdir()
        (tmp_path / name / '__init__.py').write_text('mpf = float\n')
    (tmp_path / 'rosbags' / 'rosbag2.py').write_text('Reader = object\n')

    def run(hidden, *paths, require_all=False):
        env = {k: v for k, v in os.environ.items()
               if k not in ('PYTEST_ADDOPTS', REQUIRE_ALL_VARIABLE)}
        # No plugins from entry points: colcon_core's would load the colcon stand-in.
        env['PYTEST_DISABLE_PLUGIN_AUTOLOAD'] = '1'
        if require_all:
            env[REQUIRE_ALL_VARIABLE] = '1'
        return subprocess.run(
            [sys.executable, '-c', RUNNER, ','.join(hidden), '-q', '-rs', '-p',
             'no:cacheprovider', *(paths or [str(tmp_path)])],
            cwd=str(tmp_path), env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, timeout=120)
    run.path = tmp_path
    return run


def test_everything_runs_where_everything_is_installed(suite):
    proc = suite([])
    assert proc.returncode == 0, proc.stdout
    assert '3 passed' in proc.stdout and 'skipped' not in proc.stdout, proc.stdout


def test_missing_optional_modules_skip_with_their_reason(suite):
    proc = suite(['rosbags', 'mpmath'])
    assert proc.returncode == 0, proc.stdout
    assert '1 passed, 2 skipped' in proc.stdout, proc.stdout
    assert 'test_needs_rosbags.py: rosbags is not installed (pip install rosbags' in proc.stdout
    assert 'mpmath is not installed (pip install mpmath' in proc.stdout, proc.stdout


def test_any_other_import_error_still_fails(suite):
    (suite.path / 'test_broken.py').write_text('import no_such_module_of_this_project\n')
    proc = suite(['rosbags'])
    assert proc.returncode == 2, proc.stdout   # interrupted: error during collection
    assert 'no_such_module_of_this_project' in proc.stdout, proc.stdout


def test_an_installed_but_broken_optional_module_fails(suite):
    # rosbags is there, but a module of it is not: a broken installation, not a skip.
    (suite.path / 'test_needs_rosbags.py').write_text('import rosbags.no_such_submodule\n')
    proc = suite([], str(suite.path / 'test_needs_rosbags.py'))
    assert proc.returncode == 2, proc.stdout
    assert 'rosbags.no_such_submodule' in proc.stdout, proc.stdout


def test_require_all_turns_a_missing_one_into_an_error(suite):
    proc = suite(['mpmath'], require_all=True)
    assert proc.returncode == 4, proc.stdout   # usage error, before any test ran
    assert f'{REQUIRE_ALL_VARIABLE}=1, but not installed: mpmath' in proc.stdout, proc.stdout
    assert 'passed' not in proc.stdout, proc.stdout
    proc = suite([], require_all=True)
    assert proc.returncode == 0, proc.stdout
