"""
The number types of the command lines (argparse ``type=`` callables).

``drone-risk``, ``drone-risk-replay`` and the demo (``python -m drone_risk_ros.tools.demo``)
share them, so that one kind of number is refused with one message everywhere.  Non-finite
values are refused too: a rate, delay or timeout of ``inf`` or ``nan`` would never end or
never start.
"""

import argparse
import math


def _number(text: str) -> float:
    """Return ``text`` as a float, nan if it is not a number."""
    try:
        return float(text)
    except ValueError:
        return math.nan


def positive(text: str) -> float:
    """Parse a finite number > 0."""
    value = _number(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f'must be a positive number (got {text!r})')
    return value


def non_negative(text: str) -> float:
    """Parse a finite number >= 0."""
    value = _number(text)
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f'must be a non-negative number (got {text!r})')
    return value


def non_negative_integer(text: str) -> int:
    """Parse an integer >= 0 (a seed, say)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be a non-negative integer (got {text!r})')
    return value
