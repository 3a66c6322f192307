"""
Double-double arithmetic on numpy arrays: a value is the unevaluated sum of two doubles.

``two_sum`` and ``two_prod`` are the error-free transformations of Knuth and Dekker (1971):
they return the rounded result and its rounding error exactly, so that a + b = s + e and
a b = p + e hold without error.  The double-double operations built on them carry about
twice the precision of a double (relative error a few units of 2**-104).  Dekker's split
multiplies by 2**27 + 1: the operands of the products must stay below about 2**995 and their
products above the subnormal range, which the callers ensure by rescaling by powers of two.
Everything works elementwise on arrays; a double-double is passed as the pair (hi, lo).
"""

from __future__ import annotations

import numpy as np

__all__ = ['add', 'div', 'mul', 'mul_double', 'sqrt', 'square', 'two_prod', 'two_square',
           'two_sum']

_SPLIT = 134217729.0  # 2**27 + 1


def two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (s, e) with s = fl(a + b) and a + b = s + e exactly (Knuth)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _split(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (hi, lo) with a = hi + lo and both halves of at most 26 significant bits."""
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi


def two_prod(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (p, e) with p = fl(a b) and a b = p + e exactly (Dekker)."""
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def two_square(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (p, e) with p = fl(a**2) and a**2 = p + e exactly (one split)."""
    p = a * a
    ah, al = _split(a)
    return p, ((ah * ah - p) + 2.0 * ah * al) + al * al


def add(x: tuple, y: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x + y."""
    s, e = two_sum(x[0], y[0])
    e = e + (x[1] + y[1])
    hi = s + e
    return hi, e - (hi - s)


def mul(x: tuple, y: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x y."""
    p, e = two_prod(x[0], y[0])
    e = e + (x[0] * y[1] + x[1] * y[0])
    hi = p + e
    return hi, e - (hi - p)


def mul_double(x: tuple, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x b for a double b."""
    p, e = two_prod(x[0], b)
    e = e + x[1] * b
    hi = p + e
    return hi, e - (hi - p)


def square(x: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x**2."""
    p, e = two_square(x[0])
    e = e + 2.0 * x[0] * x[1]
    hi = p + e
    return hi, e - (hi - p)


def div(x: tuple, y: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double x / y (y != 0): one correction of the double quotient."""
    q1 = x[0] / y[0]
    p, e = mul_double(y, q1)
    rh, _ = add(x, (-p, -e))                     # x - q1 y
    q2 = rh / y[0]
    hi = q1 + q2
    return hi, q2 - (hi - q1)


def sqrt(x: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Return the double-double square root of x >= 0 (0 for x = 0): one Newton step."""
    s = np.sqrt(x[0])
    p, e = two_square(s)
    rh, _ = add(x, (-p, -e))                     # x - s**2
    with np.errstate(divide='ignore', invalid='ignore'):
        c = np.where(s > 0, rh / (2.0 * s), 0.0)
    hi = s + c
    return hi, c - (hi - s)
