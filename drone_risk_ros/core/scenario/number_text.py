"""
How a message writes a number: short, and never the same text for two different values.

``%g`` rounds to 6 digits, so a value just above a limit would print as the limit ("must be
<= 100000 (got 100000)").  :func:`number_text` writes ``%g`` where that reads back as the
value, else the shortest text that does (Python's repr).
"""

from __future__ import annotations

__all__ = ['count_text', 'number_text']


def number_text(x: float) -> str:
    """Return ``x`` as ``%g`` writes it if that reads back as ``x``, else its repr."""
    x = float(x)
    text = f'{x:g}'
    if float(text) == x:
        return text
    text = repr(x)
    return text[:-2] if text.endswith('.0') else text     # 10000001.0: a count


def count_text(x: float) -> str:
    """Return a count in full while floats hold it exactly (to 2^53), else as number_text."""
    x = float(x)
    return f'{x:.0f}' if x.is_integer() and abs(x) <= 2.0 ** 53 else number_text(x)
