"""What the command-line tests share: how to start the installed ``drone-risk``."""

import os
from pathlib import Path
import sys


def drone_risk_command() -> list[str]:
    """Return the installed console script, or ``python -m drone_risk_ros.cli``."""
    script = Path(sys.executable).with_name('drone-risk')
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script)]
    return [sys.executable, '-m', 'drone_risk_ros.cli']
