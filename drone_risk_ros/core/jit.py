"""
The JIT policy of the core's compiled kernels: one decorator, ``kernel``, for all of them.

Every kernel is ``numba.njit(cache=True, nogil=True, error_model='numpy')``: compiled on its
first call (only what a run needs), kept in numba's on-disk cache for the next process, and
free of the GIL so that threads can share the work.  ``error_model='numpy'`` gives IEEE
results (inf, NaN) for a division by zero, as numpy does; the kernels are written not to
divide by zero in the first place, so that ``NUMBA_DISABLE_JIT=1`` runs the same code as
plain Python with the same results.  No kernel is passed as a first-class function value, so
none gets numba's C-callable wrapper (``no_cfunc_wrapper``): about a fifth of the cold compile
of a small kernel, for nothing.

The cache must work from a read-only install too (a ROS install space, a site-packages owned
by root).  numba caches beside the sources (``__pycache__``) where that is writable, else in
the user cache directory (``~/.cache/numba``); where neither is writable it would fail with
"no locator available".  So, unless ``NUMBA_CACHE_DIR`` is set (it is honoured as it is),
a kernel whose source directory and the user cache directory are both read-only gets a
per-user directory under the system's temporary directory as ``NUMBA_CACHE_DIR``.

numba checks a cached kernel against its own source file only, not against the kernels and
tables it uses from other files; so the cache key here also holds a hash of every source
file of the core: an edit anywhere in it compiles the kernels anew.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import os
from pathlib import Path
import tempfile

import numba
from numba.core import config
from numba.core.caching import FunctionCache
from numba.misc.appdirs import AppDirs

__all__ = ['cache_dir_for', 'kernel']

_OPTIONS = {'cache': True, 'nogil': True, 'error_model': 'numpy', 'no_cfunc_wrapper': True}
_ENV = 'NUMBA_CACHE_DIR'


def kernel(function=None, **options):
    """
    Compile a function with the core's JIT policy (as ``@kernel``, or called with options).

    ``options`` are passed on to ``numba.njit`` over the policy's own (cache, nogil, numpy
    error model).
    """
    if function is None:
        return functools.partial(kernel, **options)
    options = {**_OPTIONS, **options}
    cached = options.pop('cache') and cache_dir_for(inspect.getfile(function)) is not None
    compiled = numba.njit(cache=False, **options)(function)
    if cached and isinstance(compiled, numba.core.dispatcher.Dispatcher):  # (not plain mode)
        compiled._cache = _PackageCache(function)   # what enable_caching() sets, keyed more
    return compiled


class _PackageCache(FunctionCache):
    """numba's cache of a kernel, its key extended by the hash of its package's sources."""

    def _index_key(self, sig, codegen):
        return super()._index_key(sig, codegen) + (_package_hash(self._py_func.__module__),)


def _package_hash(module: str) -> str:
    """
    Return the hash of the sources of the kernels' package that ``module`` belongs to.

    That is its ``core`` package where it lies in one (kernels call nothing outside it, so
    that an edit of the node or the tools compiles no kernel anew), else its top-level one.
    """
    parts = module.split('.')
    root = parts[:parts.index('core') + 1] if 'core' in parts[:-1] else parts[:1]
    return _sources_hash('.'.join(root))


@functools.lru_cache(maxsize=None)
def _sources_hash(package: str) -> str:
    """Return the hash of a package's sources (once per package: every kernel asks)."""
    top = __import__(package, fromlist=['__name__'])
    source = Path(inspect.getfile(top))
    files = sorted(source.parent.rglob('*.py')) if source.name == '__init__.py' else [source]
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(source.parent)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


@functools.lru_cache(maxsize=None)
def _writable(path: str) -> bool:
    """Return whether ``path`` is (or can be made) a directory this process can write in."""
    try:
        os.makedirs(path, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def _temporary_cache_dir() -> str | None:
    """
    Return the per-user fallback cache directory under the system's temporary directory.

    Made private to the user (mode 0700); None if it cannot be, or if it exists but is not
    the user's own or others may write in it (the cache holds code that numba loads).
    """
    getuid = getattr(os, 'getuid', None)         # (none on Windows)
    user = str(getuid()) if getuid else os.environ.get('USERNAME', 'user')
    path = os.path.join(tempfile.gettempdir(), f'drone_risk_ros-numba-{user}')
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        status = os.stat(path)
    except OSError:
        return None
    if getuid and (status.st_uid != getuid() or status.st_mode & 0o022):
        return None
    return path if _writable(path) else None


def cache_dir_for(source: str) -> str | None:
    """
    Return where numba will cache the kernels of the file ``source``; set it up if needed.

    ``NUMBA_CACHE_DIR`` if set; else the source's ``__pycache__`` or numba's user cache
    directory, the first writable one; else the temporary fallback, which then becomes
    ``NUMBA_CACHE_DIR`` for this process (and its children); None if there is none either
    (the kernels are then compiled without a cache), or if ``source`` is not a file.
    """
    if not os.path.isfile(source):               # (no file: no cache)
        return None
    chosen = os.environ.get(_ENV)
    if chosen:
        return chosen
    in_tree = os.path.join(os.path.dirname(os.path.abspath(source)), '__pycache__')
    if _writable(in_tree):
        return in_tree
    user_wide = AppDirs(appname='numba', appauthor=False).user_cache_dir
    if _writable(user_wide):
        return user_wide
    fallback = _temporary_cache_dir()
    if fallback is None:
        return None
    os.environ[_ENV] = fallback
    config.reload_config()                       # numba reads its settings from the env
    if config.CACHE_DIR != fallback:             # (reload_config sees changes only)
        config.CACHE_DIR = fallback
    return fallback
