"""
Packaging checks: the wheel, package.xml and where the installed package finds its data.

A wheel is what both `pip install .` and `pip install -e .` go through, so its contents are
what a pip user gets. The colcon side is test_colcon.py (and `make test`, which runs this suite
through `colcon test`); the rosdep keys are test_rosdep.py.
"""

import ast
import configparser
from email.parser import Parser
import glob
import os
from pathlib import Path
import subprocess
import sys
import sysconfig
import zipfile

from drone_risk_ros import share
import pytest
from source_copy import copy_source
from source_copy import PKG
from source_copy import ROOT
VERSION = '0.1.0'
CONSOLE_SCRIPTS = {
    'drone-risk': 'drone_risk_ros.tools.cli:main',
    'drone_risk_node': 'drone_risk_ros.ros.node:main',
    'drone-risk-replay': 'drone_risk_ros.tools.replay:main',
    'drone-risk-monitor': 'drone_risk_ros.tools.monitor:main',
}
# What setup.py puts in data_files: (source glob, install directory under the prefix).
DATA_FILES = [
    ('resource/' + PKG, 'share/ament_index/resource_index/packages'),
    ('package.xml', 'share/' + PKG),
    ('config/*.yaml', 'share/' + PKG + '/config'),
    ('config/sros2/*.xml', 'share/' + PKG + '/config/sros2'),
    ('launch/*.py', 'share/' + PKG + '/launch'),
    ('examples/*.yaml', 'share/' + PKG + '/examples'),
]


# Variables through which the environment running the tests would reach into the subprocesses'
# interpreters: under `colcon test` PYTHONPATH holds the workspace's install of this package,
# and a pip run that sees it there takes the package as installed already and installs nothing.
_LEAKING_VARIABLES = ('PYTHONPATH', 'PYTHONHOME', 'PYTHONUSERBASE', 'AMENT_PREFIX_PATH')


def _clean_env():
    """Return this process's environment without the variables that would leak into pip."""
    return {k: v for k, v in os.environ.items() if k not in _LEAKING_VARIABLES}


def _source_files(pattern):
    return sorted(p for p in glob.glob(str(ROOT / pattern)) if os.path.isfile(p))


@pytest.fixture(scope='module')
def wheel(tmp_path_factory):
    """Build a wheel of the project (pip wheel --no-deps) from a scratch copy of the tree."""
    tmp = tmp_path_factory.mktemp('wheel')
    src = tmp / 'src'
    copy_source(src)
    out = tmp / 'dist'
    proc = subprocess.run(
        [sys.executable, '-m', 'pip', 'wheel', '--no-deps', '--disable-pip-version-check',
         '-q', '-w', str(out), str(src)],
        env=_clean_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        timeout=300)
    assert proc.returncode == 0, proc.stdout
    wheels = list(out.glob(PKG + '-*.whl'))
    assert len(wheels) == 1, (wheels, proc.stdout)
    return wheels[0]


@pytest.fixture(scope='module')
def wheel_names(wheel):
    with zipfile.ZipFile(wheel) as zf:
        return set(zf.namelist())


def _read(wheel, name):
    with zipfile.ZipFile(wheel) as zf:
        return zf.read(name).decode()


def test_wheel_name_and_version(wheel):
    assert wheel.name.startswith(f'{PKG}-{VERSION}-py3-none-any')


def test_data_files_in_wheel(wheel_names):
    data = f'{PKG}-{VERSION}.data/data/'
    expected = {
        data + 'share/' + PKG + '/config/default_scenario.yaml',
        data + 'share/' + PKG + '/package.xml',
        data + 'share/ament_index/resource_index/packages/' + PKG,
    }
    for pattern, target in DATA_FILES:
        for path in _source_files(pattern):
            expected.add(data + target + '/' + os.path.basename(path))
    missing = expected - wheel_names
    assert not missing, f'not in the wheel: {sorted(missing)}'


def test_python_sources_in_wheel(wheel_names):
    # Every module under drone_risk_ros/ must be packaged: a directory without __init__.py
    # is silently left out by find_packages().
    sources = sorted(
        p.relative_to(ROOT).as_posix() for p in (ROOT / PKG).rglob('*.py')
        if '__pycache__' not in p.parts)
    missing = [s for s in sources if s not in wheel_names]
    assert not missing, f'modules missing from the wheel (no __init__.py?): {missing}'
    assert not [n for n in wheel_names if n.startswith('test/')], 'tests must not be packaged'


def test_console_scripts_declared(wheel, wheel_names):
    name = f'{PKG}-{VERSION}.dist-info/entry_points.txt'
    assert name in wheel_names
    entry_points = configparser.ConfigParser(delimiters=('=',))
    entry_points.optionxform = str
    entry_points.read_string(_read(wheel, name))
    declared = {k: v.strip() for k, v in entry_points['console_scripts'].items()}
    assert declared == CONSOLE_SCRIPTS


@pytest.mark.parametrize('script', sorted(CONSOLE_SCRIPTS))
def test_console_script_targets_exist(wheel, wheel_names, script):
    module, func = CONSOLE_SCRIPTS[script].split(':')
    filename = module.replace('.', '/') + '.py'
    assert filename in wheel_names, f'{script}: {filename} is not in the package'
    tree = ast.parse(_read(wheel, filename))
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split('.')[0] for a in node.names)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    assert func in names, f'{script}: {filename} defines no {func}()'


def test_wheel_metadata(wheel, wheel_names):
    meta = Parser().parsestr(_read(wheel, f'{PKG}-{VERSION}.dist-info/METADATA'))
    assert meta['Name'] == PKG
    assert meta['Version'] == VERSION
    requires = meta.get_all('Requires-Dist') or []
    base = {r.split(';')[0].strip().lower() for r in requires if 'extra ==' not in r}
    assert base == {'numpy', 'scipy', 'pyyaml', 'numba', 'pyproj'}
    assert not [r for r in requires if 'rclpy' in r], 'rclpy comes from ROS, not from pip'
    assert set(meta.get_all('Provides-Extra') or []) >= {'plot', 'bag', 'test'}
    # colcon test runs pytest only for a package whose 'test' extra names it (else unittest).
    test_extra = {r.split(';')[0].strip().lower() for r in requires
                  if 'extra == "test"' in r.replace("'", '"')}
    assert 'pytest' in test_extra, requires


def test_package_xml_valid():
    from catkin_pkg.package import parse_package
    package = parse_package(str(ROOT / 'package.xml'))
    package.validate()
    assert package.name == PKG
    assert package.version == VERSION
    assert package.package_format == 3
    assert package.get_build_type() == 'ament_python'
    assert list(package.licenses) == ['Apache-2.0']
    exec_depends = {d.name for d in package.exec_depends}
    assert exec_depends >= {
        'rclpy', 'std_msgs', 'geometry_msgs', 'nav_msgs', 'diagnostic_msgs',
        'visualization_msgs', 'builtin_interfaces', 'rosgraph_msgs',
        'python3-numpy', 'python3-scipy', 'python3-yaml', 'python3-numba'}
    assert {d.name for d in package.test_depends} >= {
        'ament_flake8', 'ament_pep257', 'python3-pytest', 'python3-hypothesis',
        'python3-catkin-pkg-modules'}
    # ament_python is the build type, not a package: rosdep stops on a dependency on it.
    assert not package.buildtool_depends, [d.name for d in package.buildtool_depends]


def test_config_found_from_source_tree():
    assert share.share_dir() == ROOT
    assert share.default_scenario_path() == ROOT / 'config' / 'default_scenario.yaml'
    assert share.config_file('default_scenario') == share.default_scenario_path()
    with pytest.raises(FileNotFoundError, match='default_scenario.yaml'):
        share.config_file('no_such_file.yaml')


def _fake_share(prefix):
    share_path = prefix / 'share' / PKG
    (share_path / 'config').mkdir(parents=True)
    (share_path / 'config' / 'default_scenario.yaml').write_text('time_step: 0.1\n')
    index = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    index.mkdir(parents=True)
    (index / PKG).write_text('')
    return share_path


def test_config_found_through_ament_index(tmp_path, monkeypatch):
    pytest.importorskip('ament_index_python')
    share_path = _fake_share(tmp_path / 'install')
    monkeypatch.setattr(share, '_SOURCE_ROOT', tmp_path / 'not_a_checkout')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path / 'install'))
    assert share.share_dir() == share_path
    assert share.default_scenario_path() == share_path / 'config' / 'default_scenario.yaml'


def test_config_found_through_ament_prefix_path_without_ament_index(tmp_path, monkeypatch):
    share_path = _fake_share(tmp_path / 'install')
    monkeypatch.setitem(sys.modules, 'ament_index_python.packages', None)  # import fails
    monkeypatch.setattr(share, '_SOURCE_ROOT', tmp_path / 'not_a_checkout')
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join(
        [str(tmp_path / 'other'), str(tmp_path / 'install')]))
    assert share.share_dir() == share_path


def test_config_found_under_sys_prefix(tmp_path, monkeypatch):
    share_path = _fake_share(tmp_path / 'venv')
    monkeypatch.setattr(share, '_SOURCE_ROOT', tmp_path / 'not_a_checkout')
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    monkeypatch.setattr(sys, 'prefix', str(tmp_path / 'venv'))
    assert share.share_dir() == share_path
    monkeypatch.setattr(sys, 'prefix', str(tmp_path / 'elsewhere'))
    monkeypatch.setattr(sys, 'base_prefix', str(tmp_path / 'elsewhere'))
    with pytest.raises(FileNotFoundError, match='share directory'):
        share.share_dir()


def test_pip_install_puts_scripts_on_path_and_finds_config(wheel, tmp_path):
    """Install the wheel into a throwaway venv, the way `pip install .` does."""
    venv = tmp_path / 'venv'
    env = _clean_env()
    subprocess.run([sys.executable, '-m', 'venv', '--without-pip', str(venv)], env=env,
                   check=True)
    python = venv / 'bin' / 'python'
    proc = subprocess.run(
        [sys.executable, '-m', 'pip', '--python', str(python), 'install', '--no-deps',
         '--no-index', '--disable-pip-version-check', '-q', str(wheel)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout
    for script in CONSOLE_SCRIPTS:
        assert (venv / 'bin' / script).is_file(), f'{script} is not in the venv bin/'
    assert not (venv / 'lib' / PKG).exists(), "setup.cfg's colcon script_dir leaked into pip"
    # The package's dependencies (numpy, ...) come from this test's environment, added after
    # the throwaway venv's own site-packages so that the installed copy is the one imported.
    site = subprocess.run(
        [str(python), '-c', 'import sysconfig; print(sysconfig.get_paths()["purelib"])'],
        env=env, stdout=subprocess.PIPE, text=True, check=True).stdout.strip()
    Path(site, '_outer_env.pth').write_text(sysconfig.get_paths()['purelib'] + '\n')
    proc = subprocess.run(
        [str(python), '-c',
         'from drone_risk_ros import share; '
         'print(share.__file__); print(share.share_dir()); print(share.default_scenario_path())'],
        cwd=str(tmp_path), env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout
    module, share, scenario = proc.stdout.strip().splitlines()[-3:]
    assert Path(module).resolve().is_relative_to(Path(site).resolve())
    assert Path(share).resolve() == (venv / 'share' / PKG).resolve()
    assert Path(scenario).is_file()
