"""What the command-line tests share: how to start the installed ``drone-risk``, and check it."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

# The address space a child ``drone-risk`` may use where a test caps it: far more than any
# accepted scenario needs, far less than a runaway input would take on a shared machine.
MEMORY_CAP = 2 * 2 ** 30


def drone_risk_command() -> list[str]:
    """Return the installed console script, or ``python -m drone_risk_ros.tools.cli``."""
    script = Path(sys.executable).with_name('drone-risk')
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script)]
    return [sys.executable, '-m', 'drone_risk_ros.tools.cli']


def _cap_memory() -> None:  # pragma: no cover - runs in the child process
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def run_drone_risk(args: list[str], cwd: Path, timeout: float = 300.0,
                   cap_memory: bool = False) -> subprocess.CompletedProcess[str]:
    """
    Run ``drone-risk ARGS`` in a child process; its memory capped at MEMORY_CAP if asked.

    ``timeout`` is a bound on a hostile input, not a claim about speed: it is generous.
    """
    env = dict(os.environ, MPLBACKEND='Agg')
    return subprocess.run(drone_risk_command() + args, cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout,
                          preexec_fn=_cap_memory if cap_memory else None)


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
