"""The package passes ament_pep257 with ament's own settings (run from the package root)."""

from pathlib import Path

from ament_pep257.main import main
import pytest

PACKAGE_ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    # Check the package root whatever directory pytest was started from.
    monkeypatch.chdir(PACKAGE_ROOT)
    rc = main(argv=['.', 'test'])
    assert rc == 0, 'Found code style errors / warnings'
