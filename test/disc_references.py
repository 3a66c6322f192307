"""
The 30-digit P_H references of references/disc_mpmath.py for the tests' cases, kept in a file.

One reference costs mpmath about 0.1 s, and test_disc and test_isotropic ask for hundreds of
them: ``python test/disc_references.py`` runs those two modules with every reference computed
afresh and writes the ones they asked for to test/data/disc_references.json, by their exact
inputs. The tests look them up there; a case missing from the file is computed afresh, with
a warning to write the file anew. test_disc checks a sample of the file against disc_mpmath
on every run, and that it holds every case of its stress set and its named cases.
"""

import atexit
import functools
import json
import os
from pathlib import Path
import subprocess
import sys
from typing import Any, Dict, Sequence, Tuple
import warnings

HERE = Path(__file__).resolve().parent
TABLE = HERE / 'data' / 'disc_references.json'
#: Set (by main) for a run that computes every reference and writes them all to TABLE.
RECORD = 'DRONE_RISK_ROS_RECORD_REFERENCES'
MODULES = ('core/test_disc.py', 'core/test_isotropic.py')
DIGITS = 35          # written: more than the 30 the references carry
_recorded: Dict[str, str] = {}


def key(mean: Sequence[float], cov: Sequence[Sequence[float]], radius: float) -> str:
    """Return the inputs exactly (hexadecimal floats): the case's name in the file."""
    values = (mean[0], mean[1], cov[0][0], cov[0][1], cov[1][0], cov[1][1], radius)
    return ' '.join(float(v).hex() for v in values)


def inputs(name: str) -> Tuple[Tuple[float, float], Tuple[Tuple[float, float], ...], float]:
    """Return (mean, cov, radius) of a case from its name (the inverse of ``key``)."""
    m0, m1, c00, c01, c10, c11, r = (float.fromhex(v) for v in name.split())
    return (m0, m1), ((c00, c01), (c10, c11)), r


@functools.lru_cache(maxsize=None)
def table() -> Dict[str, str]:
    """Return the file's references: case name -> the value's decimal digits."""
    return json.loads(TABLE.read_text(encoding='utf-8')) if TABLE.is_file() else {}


def reference(mean: Sequence[float], cov: Sequence[Sequence[float]], radius: float) -> Any:
    """Return ``disc_mpmath.reference`` of the case (an mpmath number), from the file."""
    import disc_mpmath      # references/, on the path in the tests (conftest.py)
    import mpmath as mp
    name = key(mean, cov, radius)
    if os.environ.get(RECORD):
        value = disc_mpmath.reference(mean, cov, radius)
        _recorded[name] = mp.nstr(value, DIGITS)
        return value
    text = table().get(name)
    if text is None:
        warnings.warn(f'P_H reference of {name} not in {TABLE.name}, computed afresh: write '
                      'the file anew with python test/disc_references.py', stacklevel=2)
        return disc_mpmath.reference(mean, cov, radius)
    with mp.workdps(DIGITS):
        return mp.mpf(text)


def _write_recorded() -> None:
    if _recorded:
        TABLE.write_text(json.dumps(dict(sorted(_recorded.items())), indent=0) + '\n',
                         encoding='utf-8')


if os.environ.get(RECORD):
    atexit.register(_write_recorded)


def main() -> int:
    """Write TABLE anew: run the modules that use it, every reference computed afresh."""
    env = dict(os.environ, **{RECORD: '1'})
    TABLE.unlink(missing_ok=True)
    done = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                           *(str(HERE / m) for m in MODULES)], cwd=HERE.parent, env=env)
    count = len(json.loads(TABLE.read_text(encoding='utf-8'))) if TABLE.is_file() else 0
    print(f'{TABLE}: {count} references')
    return done.returncode


if __name__ == '__main__':
    sys.exit(main())
