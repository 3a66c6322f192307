"""Run a script with numba's JIT off: the kernels as the plain Python they also are."""

import os
from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def run_without_jit(script: str, *args: str) -> str:
    """Run ``python -c script args`` with NUMBA_DISABLE_JIT=1 in a fresh process; its stdout."""
    env = {**os.environ, 'NUMBA_DISABLE_JIT': '1', 'PYTHONPATH': str(ROOT)}
    done = subprocess.run([sys.executable, '-c', script, *args], env=env, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout
