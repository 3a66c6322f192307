"""The package passes ament_flake8 with ament's own settings (run from the package root)."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

PACKAGE_ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    # ament_flake8 checks (and walks) the current directory: make it the package root
    # whatever directory pytest was started from.
    monkeypatch.chdir(PACKAGE_ROOT)
    rc, errors = main_with_errors(argv=[])
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)
