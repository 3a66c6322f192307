"""
What the benchmarks share: the machine they ran on, and their section of docs/benchmarks.md.

Not a benchmark itself (``make bench`` runs it and it only prints the machine).
"""

import datetime
import json
import os
from pathlib import Path
import platform
import re
import subprocess
import sys
import time
from typing import Optional

import numpy as np
import scipy

#: Where the benchmarks leave their figures for bench/bench_targets.py (not committed).
RESULTS = Path(__file__).resolve().parent / 'results'

_LSCPU_KEYS = ('Architecture', 'CPU(s)', 'Model name', 'CPU family', 'Model:', 'Thread(s)',
               'Hypervisor', 'L1d', 'L2', 'L3')


def machine() -> dict:
    """Return CPU model, cores, an lscpu excerpt, versions, date and load average."""
    try:
        lscpu = subprocess.run(['lscpu'], capture_output=True, text=True, check=False).stdout
        model = re.search(r'Model name:\s*(.+)', lscpu).group(1).strip()
    except (OSError, AttributeError):
        lscpu, model = '', platform.processor() or 'unknown'
    excerpt = [' '.join(line.split()) for line in lscpu.splitlines()
               if line.startswith(_LSCPU_KEYS)]
    return {'cpu': model, 'cores': os.cpu_count(), 'python': platform.python_version(),
            'lscpu': excerpt, 'numpy': np.__version__, 'scipy': scipy.__version__,
            'linux': platform.release(),
            'date': datetime.datetime.now().astimezone().strftime('%Y-%m-%d %H:%M %Z'),
            'load': ' '.join(f'{x:.2f}' for x in os.getloadavg())}


def replace_section(path: Path, heading: str, section: str) -> None:
    """Replace (or append) the ``heading`` section of the markdown file, leaving the others."""
    old = path.read_text(encoding='utf-8') if path.exists() else '# Benchmarks\n'
    pattern = re.compile(rf'^{re.escape(heading)}\n.*?(?=^## |\Z)', re.S | re.M)
    if pattern.search(old):
        new = pattern.sub(lambda _: section.rstrip('\n') + '\n\n', old, count=1)
    else:
        new = old.rstrip('\n') + '\n\n' + section
    path.write_text(new.rstrip('\n') + '\n', encoding='utf-8')


def publish(section: str, text: str, record: Optional[Path], name: Optional[str] = None,
            figures: Optional[dict] = None) -> None:
    """
    Print a benchmark's section; leave its figures for bench_targets.py; record it.

    ``figures`` go to ``bench/results/<name>.json``; with ``record`` the section replaces
    its namesake in that markdown file.
    """
    print(text)
    if name is not None:
        RESULTS.mkdir(parents=True, exist_ok=True)
        (RESULTS / f'{name}.json').write_text(json.dumps(figures, indent=1))
    if record is not None:
        replace_section(record, section, text)
        print(f'recorded in {record}', file=sys.stderr)


def round_robin(calls: list, runs: int, warmups: int = 3) -> np.ndarray:
    """
    CPU times (s) of ``runs`` runs of each call, after ``warmups`` runs: (len(calls), runs).

    Round robin, one run of each call in turn: a burst of load from the machine's other
    jobs then falls on all of them alike, not on one case's whole block of runs.
    """
    for call in calls:
        for _ in range(warmups):
            call()
    cpu = np.empty((len(calls), runs))
    for i in range(runs):
        for k, call in enumerate(calls):
            c0 = time.process_time()
            call()
            cpu[k, i] = time.process_time() - c0
    return cpu


if __name__ == '__main__':
    print(machine())
