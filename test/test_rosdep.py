"""
package.xml declares what the code imports, with keys that rosdep resolves for ROS 2 Jazzy.

A ROS 2 workspace gets this package's dependencies from
``rosdep install --from-paths src --ignore-src --rosdistro jazzy``, which stops on the first key
it cannot resolve. Offline, the declared keys are held against the imports of the package, its
launch file and its tests (no undeclared import, no stale or unknown key), and the ROS packages
among them against the ament index of the ROS installation the tests run on. Where the rosdep
database can be fetched, rosdep itself resolves every key for Ubuntu noble, Jazzy's platform.
"""

import ast
import os
from pathlib import Path
import shutil
import socket
import subprocess
import sys

from catkin_pkg.package import parse_package
from optional_deps import OPTIONAL_MODULES
import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = 'drone_risk_ros'

# Third-party (non-ROS) modules and the rosdep key that installs each on Ubuntu and Debian
# (rosdistro's rosdep/python.yaml). A ROS package's key is its name, which is also the name of
# the Python module it provides.
SYSTEM_KEYS = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'numba': 'python3-numba',
    'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib',
    'pyproj': 'python3-pyproj',
    'xarray': 'python3-xarray',
    'netCDF4': 'python3-netcdf4',
    'tqdm': 'python3-tqdm',
    'pytest': 'python3-pytest',
    'hypothesis': 'python3-hypothesis',
    'catkin_pkg': 'python3-catkin-pkg-modules',
}
# Keys that look plausible but that rosdep cannot resolve, and why (for the failure message).
NOT_KEYS = {
    'ament_python': 'the build type (<export><build_type>), not a package',
    'python3-mpmath': 'there is no such rosdep key: mpmath is an optional test dependency',
    'python3-rosbags': 'there is no such rosdep key: rosbags is an optional dependency',
    'python3-dask': 'no key installs dask.distributed on noble: it is the optional [cluster] '
                    'extra',
}
# Jazzy packages that the ros-jazzy-* wheels on PyPI do not provide, so that a venv's ament
# index lacks them: the launch system, used only by launch/*.py.
NOT_IN_THE_WHEELS = {'launch', 'launch_ros'}

ROSDEP_DATABASE_HOST = 'raw.githubusercontent.com'


def _package():
    return parse_package(str(ROOT / 'package.xml'))


def _keys(depends):
    return {d.name for d in depends}


def _exec_keys(package):
    return _keys(package.exec_depends) | _keys(package.build_export_depends)


def _all_keys(package):
    return (_exec_keys(package) | _keys(package.test_depends) | _keys(package.build_depends)
            | _keys(package.buildtool_depends) | _keys(package.doc_depends))


def _local_modules():
    names = {PKG}
    for folder in (ROOT / 'test', ROOT / 'test' / 'data', ROOT / 'references'):
        names.update(p.stem for p in folder.glob('*.py'))
    return names


def _imports(paths):
    """Return {top-level module: first 'file:line' importing it} for absolute imports."""
    found = {}
    for path in paths:
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.partition('.')[0]
                found.setdefault(top, f'{path.relative_to(ROOT)}:{node.lineno}')
    local = _local_modules()
    return {name: where for name, where in found.items()
            if name not in sys.stdlib_module_names and name not in local}


def _package_sources():
    return sorted((ROOT / PKG).rglob('*.py')) + sorted((ROOT / 'launch').glob('*.py'))


def _test_sources():
    return sorted((ROOT / 'test').rglob('*.py'))


def _key_for(module):
    return SYSTEM_KEYS.get(module, module)


def _undeclared(imports, declared):
    return sorted(f'{where}: {module} (key {_key_for(module)})'
                  for module, where in imports.items()
                  if module not in OPTIONAL_MODULES and _key_for(module) not in declared)


def test_package_imports_are_exec_depends():
    undeclared = _undeclared(_imports(_package_sources()), _exec_keys(_package()))
    assert not undeclared, f'add <exec_depend> to package.xml for: {undeclared}'


def test_test_imports_are_declared():
    package = _package()
    declared = _exec_keys(package) | _keys(package.test_depends)
    undeclared = _undeclared(_imports(_test_sources()), declared)
    assert not undeclared, f'add <test_depend> to package.xml for: {undeclared}'


def test_every_declared_key_is_imported_and_known():
    package = _package()
    imported = {_key_for(m) for m in _imports(_package_sources() + _test_sources())}
    problems = [f'{key}: {NOT_KEYS[key]}' for key in sorted(_all_keys(package)) if key in NOT_KEYS]
    problems += [f'{key}: nothing imports it, or no key of SYSTEM_KEYS names it'
                 for key in sorted(_all_keys(package) - imported) if key not in NOT_KEYS]
    assert not problems, problems


def test_package_imports_are_not_test_only():
    # Something the installed package imports must be installed with it, not only for tests.
    package = _package()
    test_only = _keys(package.test_depends) - _exec_keys(package)
    used = sorted(f'{where}: {module}' for module, where in _imports(_package_sources()).items()
                  if _key_for(module) in test_only)
    assert not used, f'make these <exec_depend>: {used}'


def _ament_index_packages():
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes += [sys.prefix]
    names = set()
    for prefix in prefixes:
        index = Path(prefix, 'share', 'ament_index', 'resource_index', 'packages')
        if index.is_dir():
            names.update(p.name for p in index.iterdir())
    return names


def test_ros_dependencies_are_packages_of_this_ros_installation():
    installed = _ament_index_packages()
    if not installed:
        pytest.skip('no ament index here (AMENT_PREFIX_PATH, sys.prefix): no ROS installation')
    system = set(SYSTEM_KEYS.values())
    package = _package()
    ros_keys = _all_keys(package) - system - set(NOT_KEYS)
    unknown = sorted(ros_keys - installed - NOT_IN_THE_WHEELS)
    assert not unknown, f'not a package of this ROS installation: {unknown}'


# ------------------------------------------------------------- against the rosdep database
def _tool(name):
    """Return the path of a command of this interpreter's environment, else of PATH, or None."""
    here = str(Path(sys.executable).parent)
    return shutil.which(name, path=os.pathsep.join([here, os.environ.get('PATH', '')]))


def _reachable(host, timeout=10.0):
    try:
        socket.create_connection((host, 443), timeout=timeout).close()
    except OSError as error:
        return error
    return None


def _resolved_installers(output):
    """Return {key: installer} from the output of ``rosdep resolve KEY...``."""
    installers, key = {}, None
    for line in output.splitlines():
        line = line.strip()
        if line.startswith('#ROSDEP[') and line.endswith(']'):
            key = line[len('#ROSDEP['):-1]
        elif line.startswith('#') and key is not None and key not in installers:
            installers[key] = line[1:].strip()
    return installers


@pytest.fixture(scope='module')
def rosdep(tmp_path_factory):
    """Run rosdep on a database of its own, fetched into a scratch ROS_HOME."""
    pytest.importorskip('rosdep2', reason=OPTIONAL_MODULES['rosdep2'])
    executable = _tool('rosdep')
    if executable is None:
        pytest.skip(OPTIONAL_MODULES['rosdep2'])
    error = _reachable(ROSDEP_DATABASE_HOST)
    if error is not None:
        pytest.skip(f'the rosdep database ({ROSDEP_DATABASE_HOST}) is not reachable from '
                    f'here ({error}): only the offline checks of this file ran')
    home = tmp_path_factory.mktemp('rosdep')
    env = dict(os.environ, ROS_HOME=str(home / 'ros_home'),
               ROSDEP_SOURCE_PATH=str(home / 'sources.list.d'))
    env.pop('ROS_DISTRO', None)

    def run(*args, timeout=120):
        return subprocess.run([executable, *args], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, timeout=timeout)

    for args in (['init'], ['update', '--rosdistro', 'jazzy']):
        proc = run(*args, timeout=600)
        assert proc.returncode == 0, f'rosdep {" ".join(args)}:\n{proc.stdout}{proc.stderr}'
    # A workspace as a user has it: src/ holding this package.
    src = home / 'ws' / 'src'
    (src / PKG).mkdir(parents=True)
    shutil.copy2(ROOT / 'package.xml', src / PKG / 'package.xml')
    run.src = src
    return run


def test_rosdep_sees_the_keys_of_package_xml(rosdep):
    proc = rosdep('keys', '--from-paths', str(rosdep.src), '--ignore-src')
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert set(proc.stdout.split()) == _all_keys(_package()), proc.stdout + proc.stderr


def test_rosdep_resolves_every_key_with_apt_on_noble(rosdep):
    # Every key declared, and every key SYSTEM_KEYS vouches for; apt only: a pip rule cannot
    # be installed by the ROS build farm (nor into Ubuntu's externally managed Python).
    keys = sorted(_all_keys(_package()) | set(SYSTEM_KEYS.values()))
    proc = rosdep('resolve', '--os=ubuntu:noble', '--rosdistro=jazzy', *keys)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    installers = _resolved_installers(proc.stdout)
    assert set(installers) == set(keys), proc.stderr + proc.stdout
    not_apt = {key: installer for key, installer in installers.items() if installer != 'apt'}
    assert not not_apt, f'not installed with apt on Ubuntu noble: {not_apt}'


def test_rosdep_install_would_install_everything(rosdep):
    proc = rosdep('install', '--from-paths', str(rosdep.src), '--ignore-src',
                  '--rosdistro', 'jazzy', '--os=ubuntu:noble', '--simulate', '--default-yes')
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, output
    assert 'Cannot locate rosdep definition' not in output, output
