"""
Double-double arithmetic on numpy arrays: a value is the unevaluated sum of two doubles.

``two_sum`` and ``two_prod`` are the error-free transformations of Knuth and Dekker (1971):
they return the rounded result and its rounding error exactly, so that a + b = s + e and
a b = p + e hold without error.  The double-double operations built on them carry about
twice the precision of a double (relative error a few units of 2**-104).  Dekker's split
multiplies by 2**27 + 1: the operands of the products must stay below about 2**995 and their
products above the subnormal range, which the callers ensure by rescaling by powers of two.
Everything works elementwise on arrays; a double-double is passed as the pair (hi, lo).
A caller that multiplies one operand several times can pass its ``split`` to ``two_prod``,
``two_square``, ``mul_double`` and ``square`` (the same values, without splitting it again).
"""

from __future__ import annotations

import numpy as np

__all__ = ['add', 'div', 'mul', 'mul_double', 'split', 'sqrt', 'square', 'two_prod',
           'two_square', 'two_sum']

_SPLIT = 134217729.0  # 2**27 + 1


def two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (s, e) with s = fl(a + b) and a + b = s + e exactly (Knuth)."""
    s = a + b
    bb = s - a
    e = a - (s - bb)
    e += b - bb
    return s, e


def split(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (hi, lo) with a = hi + lo and both halves of at most 26 significant bits."""
    hi = _SPLIT * a
    hi -= hi - a                                 # c - (c - a), c = (2**27 + 1) a
    return hi, a - hi


def two_prod(a: np.ndarray, b: np.ndarray, a_parts: tuple | None = None,
             b_parts: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return (p, e) with p = fl(a b) and a b = p + e exactly (Dekker); parts: ``split``."""
    p = a * b
    ah, al = split(a) if a_parts is None else a_parts
    bh, bl = split(b) if b_parts is None else b_parts
    e = ah * bh
    e -= p
    e += ah * bl
    e += al * bh
    e += al * bl
    return p, e                                  # ((ah bh - p) + ah bl + al bh) + al bl


def two_square(a: np.ndarray, parts: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return (p, e) with p = fl(a**2) and a**2 = p + e exactly (one split, or ``parts``)."""
    p = a * a
    ah, al = split(a) if parts is None else parts
    e = ah * ah
    e -= p
    twice = 2.0 * ah
    twice *= al
    e += twice
    e += al * al
    return p, e                                  # ((ah ah - p) + 2 ah al) + al al


def add(x: tuple, y: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x + y."""
    s, e = two_sum(x[0], y[0])
    e += x[1] + y[1]
    return _renormalise(s, e)


def mul(x: tuple, y: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x y."""
    p, e = two_prod(x[0], y[0])
    cross = x[0] * y[1]
    cross += x[1] * y[0]
    e += cross
    return _renormalise(p, e)


def mul_double(x: tuple, b: np.ndarray, x_parts: tuple | None = None,
               b_parts: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x b for a double b (parts: ``split`` of x's high part, b)."""
    p, e = two_prod(x[0], b, x_parts, b_parts)
    e += x[1] * b
    return _renormalise(p, e)


def square(x: tuple, parts: tuple | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x**2 (``parts``: ``split`` of x's high part)."""
    p, e = two_square(x[0], parts)
    cross = 2.0 * x[0]
    cross *= x[1]
    e += cross
    return _renormalise(p, e)


def div(x: tuple, y: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x / y (y != 0): one correction of the double quotient."""
    q1 = x[0] / y[0]
    p, e = mul_double(y, q1)
    q2 = _add_high(x, (-p, -e))                  # x - q1 y
    q2 /= y[0]
    return _renormalise(q1, q2)


def sqrt(x: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double square root of x >= 0 (0 for x = 0): one Newton step."""
    s = np.sqrt(x[0])
    p, e = two_square(s)
    rh = _add_high(x, (-p, -e))                  # x - s**2
    if s.all():                                  # the common case: no zero, no mask
        c = rh / (2.0 * s)
    else:
        with np.errstate(divide='ignore', invalid='ignore'):
            c = np.where(s > 0, rh / (2.0 * s), 0.0)
    return _renormalise(s, c)


def _add_high(x: tuple, y: tuple) -> np.ndarray:
    """Return the high part of the double-double x + y (what ``add`` returns first)."""
    s, e = two_sum(x[0], y[0])
    e += x[1] + y[1]
    return s + e


def _renormalise(p: np.ndarray, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (hi, lo) = (fl(p + e), e - (hi - p)); overwrites ``e`` (a temporary)."""
    hi = p + e
    e -= hi - p
    return hi, e
