"""
The package's sources as a new user's checkout has them, copied for a scratch build.

Building in the repository would leave build/ and *.egg-info there, and build/lib/*.py would
then be linted.
"""

from pathlib import Path
import shutil

ROOT = Path(__file__).resolve().parents[1]
PKG = 'drone_risk_ros'
#: What a build of the package needs from the tree (tests and tools stay behind).
SOURCE_ITEMS = ['setup.py', 'setup.cfg', 'package.xml', 'README.md', 'resource', 'config',
                'launch', 'examples', PKG]


def copy_source(dest: Path) -> None:
    """Copy the source items into ``dest`` (made), leaving caches and build output behind."""
    dest.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns('__pycache__', '*.pyc', '*.egg-info', 'build')
    for item in SOURCE_ITEMS:
        path = ROOT / item
        if path.is_dir():
            shutil.copytree(path, dest / item, ignore=ignore)
        elif path.is_file():
            shutil.copy2(path, dest / item)
