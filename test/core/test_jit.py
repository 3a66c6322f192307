"""
The JIT policy (drone_risk_ros.core.jit): where the kernels' cache goes, and plain-Python mode.

Each case runs in a fresh process (numba reads its settings once), with a kernel in a module
of its own in a scratch directory, made read-only where the case asks for it.  Root may write
anywhere: there the child runs without the capabilities that override file permissions
(``setpriv``), so that read-only means read-only.
"""

import json
import os
from pathlib import Path
import shutil
import stat
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: As root, the child runs without these capabilities (see the module docstring).
DROP = ['setpriv', '--bounding-set=-dac_override,-dac_read_search', '--']

KERNEL_MODULE = """
from drone_risk_ros.core.jit import kernel


@kernel
def halve(x):
    return 0.5 * x
"""

CHILD = """
import json, os, sys
sys.path.insert(0, sys.argv[1])
import numba
import kernel_module
from drone_risk_ros.core import jit
value = kernel_module.halve(3.0)
stats = getattr(kernel_module.halve, 'stats', None)
print(json.dumps({
    'value': value, 'jit': isinstance(kernel_module.halve, numba.core.dispatcher.Dispatcher),
    'hits': sum(stats.cache_hits.values()) if stats else None,
    'misses': sum(stats.cache_misses.values()) if stats else None,
    'dir': jit.cache_dir_for(kernel_module.__file__),
    'env': os.environ.get('NUMBA_CACHE_DIR')}))
"""


def _make_tree(tmp_path: Path, read_only: bool) -> Path:
    """Return a directory holding kernel_module.py, read-only (r-x for all) if asked."""
    src = tmp_path / 'src'
    src.mkdir()
    (src / 'kernel_module.py').write_text(KERNEL_MODULE)
    if read_only:
        (src / 'kernel_module.py').chmod(0o444)
        src.chmod(0o555)
    return src


def _home(tmp_path: Path, writable: bool) -> Path:
    home = tmp_path / 'home'
    home.mkdir()
    home.chmod(0o777 if writable else 0o555)
    return home


def _run(src: Path, home: Path, tmp: Path, cache_dir: str | None = None,
         disable_jit: bool = False) -> dict:
    """Run the kernel in a child process (bound by file permissions); return its report."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith('NUMBA_') and k not in ('XDG_CACHE_HOME',)}
    env.update(HOME=str(home), TMPDIR=str(tmp), PYTHONPATH=str(ROOT),
               PYTHONDONTWRITEBYTECODE='1')
    if cache_dir is not None:
        env['NUMBA_CACHE_DIR'] = cache_dir
    if disable_jit:
        env['NUMBA_DISABLE_JIT'] = '1'
    prefix = []
    if os.geteuid() == 0:
        if shutil.which('setpriv') is None:
            pytest.skip('running as root without setpriv: read-only cannot be enforced')
        prefix = DROP
    done = subprocess.run(prefix + [sys.executable, '-c', CHILD, str(src)], env=env,
                          cwd=str(tmp), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.fixture
def tmp(tmp_path):
    """Return a scratch directory everyone may write in (the child may run as nobody)."""
    tmp_path.chmod(0o777)
    scratch = tmp_path / 'tmp'
    scratch.mkdir()
    scratch.chmod(0o777 | stat.S_ISVTX)
    return scratch


def _cached_files(path: Path) -> list:
    return sorted(p.name for p in path.rglob('*') if p.suffix in ('.nbi', '.nbc'))


def test_writable_tree_caches_beside_the_source(tmp_path, tmp):
    src = _make_tree(tmp_path, read_only=False)
    src.chmod(0o777)
    first = _run(src, _home(tmp_path, writable=False), tmp)
    assert first['value'] == 1.5 and first['jit'] and first['misses'] == 1
    assert first['dir'] == str(src / '__pycache__') and first['env'] is None
    assert _cached_files(src / '__pycache__')
    second = _run(src, tmp_path / 'home', tmp)
    assert second['hits'] == 1 and second['misses'] == 0     # loaded, not compiled


def test_read_only_tree_falls_back_to_the_user_cache(tmp_path, tmp):
    src = _make_tree(tmp_path, read_only=True)
    home = _home(tmp_path, writable=True)
    first = _run(src, home, tmp)
    assert first['value'] == 1.5 and first['env'] is None
    assert Path(first['dir']).is_relative_to(home)
    assert _cached_files(home) and not _cached_files(src)
    assert _run(src, home, tmp)['hits'] == 1


def test_nothing_writable_falls_back_to_a_private_temporary_dir(tmp_path, tmp):
    """Read-only tree and home: no 'no locator available', and the cache still works."""
    src = _make_tree(tmp_path, read_only=True)
    home = _home(tmp_path, writable=False)
    first = _run(src, home, tmp)
    assert first['value'] == 1.5 and first['jit']
    fallback = Path(first['dir'])
    assert first['env'] == str(fallback) and fallback.parent == tmp
    assert stat.S_IMODE(fallback.stat().st_mode) == 0o700
    assert _cached_files(fallback)
    assert _run(src, home, tmp)['hits'] == 1


def test_fallback_dir_of_another_user_is_not_used(tmp_path, tmp):
    """A fallback directory others may write in is refused: the kernel compiles uncached."""
    src = _make_tree(tmp_path, read_only=True)
    home = _home(tmp_path, writable=False)
    planted = tmp / f'drone_risk_ros-numba-{os.geteuid()}'
    planted.mkdir()
    planted.chmod(0o777)
    report = _run(src, home, tmp)
    assert report['value'] == 1.5 and report['dir'] is None and report['env'] is None
    assert not _cached_files(planted)


def test_numba_cache_dir_is_honoured(tmp_path, tmp):
    src = _make_tree(tmp_path, read_only=False)
    src.chmod(0o777)
    chosen = tmp / 'chosen'
    report = _run(src, _home(tmp_path, writable=True), tmp, cache_dir=str(chosen))
    assert report['dir'] == str(chosen) and _cached_files(chosen)
    assert not _cached_files(src)


def test_disable_jit_runs_the_plain_python_function(tmp_path, tmp):
    src = _make_tree(tmp_path, read_only=True)
    report = _run(src, _home(tmp_path, writable=False), tmp, disable_jit=True)
    assert report['value'] == 1.5 and not report['jit']


CALLER = """
from drone_risk_ros.core.jit import kernel

from .callee import constant


@kernel
def halve(x):
    return constant() * x
"""
CALLEE = """
from drone_risk_ros.core.jit import kernel


@kernel
def constant():
    return {}
"""
PACKAGE_CHILD = """
import json, sys
sys.path.insert(0, sys.argv[1])
from kpkg import caller
value = caller.halve(3.0)
print(json.dumps({'value': value, 'hits': sum(caller.halve.stats.cache_hits.values())}))
"""


def test_an_edit_in_a_kernel_the_cached_one_calls_compiles_it_anew(tmp_path):
    """Without the package hash, numba would load the caller with the old callee in it."""
    src = tmp_path / 'src'
    pkg = src / 'kpkg'
    pkg.mkdir(parents=True)
    (pkg / '__init__.py').write_text('')
    (pkg / 'caller.py').write_text(CALLER)
    env = {k: v for k, v in os.environ.items() if not k.startswith('NUMBA_')}
    env.update(PYTHONPATH=str(ROOT), PYTHONDONTWRITEBYTECODE='1')

    def run(factor):
        (pkg / 'callee.py').write_text(CALLEE.format(factor))
        done = subprocess.run([sys.executable, '-c', PACKAGE_CHILD, str(src)], env=env,
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    assert run(0.5) == {'value': 1.5, 'hits': 0}
    assert run(0.5) == {'value': 1.5, 'hits': 1}
    assert run(0.25)['value'] == 0.75
