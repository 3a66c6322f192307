"""What the command-line tests share: how to start the installed ``drone-risk``, and check it."""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
import os
from pathlib import Path
import signal
import subprocess
import sys
from typing import Any, Callable, Hashable, Iterable

# The address space a child ``drone-risk`` may use where a test caps it: far more than any
# accepted scenario needs, far less than a runaway input would take on a shared machine.
MEMORY_CAP = 2 * 2 ** 30


def drone_risk_command() -> list[str]:
    """Return the installed console script, or ``python -m drone_risk_ros.tools.cli``."""
    script = Path(sys.executable).with_name('drone-risk')
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script)]
    return [sys.executable, '-m', 'drone_risk_ros.tools.cli']


def _as_at_a_terminal() -> None:  # pragma: no cover - runs in the child process
    # A suite started in the background of a script (`pytest ... &`) inherits SIGINT ignored,
    # and Python keeps an ignored SIGINT ignored: a child would never see a Ctrl-C.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cap_memory() -> None:  # pragma: no cover - runs in the child process
    import resource
    _as_at_a_terminal()
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def start_drone_risk(args: list[str], cwd: Path, cap_memory: bool = False
                     ) -> subprocess.Popen[str]:
    """
    Start ``drone-risk ARGS`` in a child process; its memory capped at MEMORY_CAP if asked.

    Its SIGINT is Python's default (a KeyboardInterrupt), whatever this process inherited.
    """
    env = dict(os.environ, MPLBACKEND='Agg')
    return subprocess.Popen(drone_risk_command() + args, cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_cap_memory if cap_memory else _as_at_a_terminal)


def finish(proc: subprocess.Popen[str], timeout: float = 300.0
           ) -> subprocess.CompletedProcess[str]:
    """
    Wait for a started child; return what it printed and its exit status.

    ``timeout`` is a bound on a hostile input, not a claim about speed: it is generous.
    """
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def run_drone_risk(args: list[str], cwd: Path, timeout: float = 300.0,
                   cap_memory: bool = False) -> subprocess.CompletedProcess[str]:
    """Run ``drone-risk ARGS`` in a child process (see start_drone_risk and finish)."""
    return finish(start_drone_risk(args, cwd, cap_memory), timeout)


class Pool:
    """
    Runs that a module's tests check one by one, started ahead of them, ``workers`` at a time.

    A test of one child ``drone-risk`` leaves the machine's other cores idle; a pool started on
    the runs in the order of the tests keeps them busy, and each test waits only for its own.
    """

    def __init__(self, workers: int = 2) -> None:
        """Create the pool (its threads each wait on one child process)."""
        cores = len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else 1
        self._executor = ThreadPoolExecutor(max(1, min(workers, cores)))
        self._runs: dict[Hashable, Future] = {}

    def start(self, key: Hashable, run: Callable[..., Any], *args: Any) -> None:
        """Start ``run(*args)``, its result kept under ``key``."""
        assert key not in self._runs, f'{key!r} started twice'
        self._runs[key] = self._executor.submit(run, *args)

    def result(self, key: Hashable) -> Any:
        """Wait for the run of ``key``; return what it returned (or raise what it raised)."""
        return self._runs[key].result()

    def close(self) -> None:
        """Cancel the runs not started yet; wait for the others."""
        self._executor.shutdown(cancel_futures=True)


def selected(request: Any, test: Callable[..., Any], argname: str) -> Iterable[Any]:
    """Yield the values of ``argname`` of the selected cases of ``test``, in the run's order."""
    for item in request.session.items:
        callspec = getattr(item, 'callspec', None)
        if (item.module is request.module and item.originalname == test.__name__
                and callspec):
            yield callspec.params[argname]


def ahead(request: Any, runs: dict[Callable[..., Any], Callable[[Any], Any]],
          argname: str) -> Pool:
    """
    Start ``runs[test](value)`` for the ``argname`` value of each selected case of each test.

    A test takes its own with ``pool.result(value)``: the values must differ across the tests.
    """
    pool = Pool()
    for test, run in runs.items():
        for value in selected(request, test, argname):
            pool.start(value, run, value)
    return pool


def check_one_line_error(status: int, out: str, err: str, key: str) -> str:
    """Assert exit status 2 and one ``drone-risk: error:`` line naming ``key``; return it."""
    assert 'Traceback' not in err
    assert status == 2, f'exit status {status}, stderr: {err[:2000]!r}'
    lines = err.splitlines()
    assert len(lines) == 1, f'expected one line on stderr, got {err[:2000]!r}'
    assert lines[0].startswith('drone-risk: error: '), lines[0]
    assert key in lines[0], f'{key!r} not named in {lines[0]!r}'
    assert out == ''
    return lines[0]
