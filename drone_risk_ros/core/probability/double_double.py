"""
Double-double arithmetic as numba kernels: a value is the unevaluated sum of two doubles.

``two_sum`` and ``two_prod`` are the error-free transformations of Knuth and Dekker (1971):
they return the rounded result and its rounding error exactly, so that a + b = s + e and
a b = p + e hold without error.  The double-double operations built on them carry about
twice the precision of a double (relative error a few units of 2**-104).  Dekker's split
multiplies by 2**27 + 1: the operands of the products must stay below about 2**995 and their
products above the subnormal range, which the callers ensure by rescaling by powers of two.
A double-double is passed as the pair (hi, lo).  The kernels take doubles (what the other
kernels call them with) or, elementwise, arrays; they are compiled without fused
multiply-adds (numba's default), which would break the error-free transformations.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel

__all__ = ['add', 'div', 'mul', 'mul_double', 'split', 'sqrt', 'square', 'two_prod',
           'two_square', 'two_sum']

_SPLIT = 134217729.0  # 2**27 + 1
_TINY = np.finfo(float).tiny


@kernel
def two_sum(a, b):
    """Return (s, e) with s = fl(a + b) and a + b = s + e exactly (Knuth)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@kernel
def split(a):
    """Return (hi, lo) with a = hi + lo and both halves of at most 26 significant bits."""
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi


@kernel
def two_prod(a, b):
    """Return (p, e) with p = fl(a b) and a b = p + e exactly (Dekker)."""
    p = a * b
    ah, al = split(a)
    bh, bl = split(b)
    return p, (((ah * bh - p) + ah * bl) + al * bh) + al * bl


@kernel
def two_square(a):
    """Return (p, e) with p = fl(a**2) and a**2 = p + e exactly (one split)."""
    p = a * a
    ah, al = split(a)
    return p, ((ah * ah - p) + (2.0 * ah) * al) + al * al


@kernel
def _renormalise(p, e):
    """Return (hi, lo) = (fl(p + e), e - (hi - p))."""
    hi = p + e
    return hi, e - (hi - p)


@kernel
def _add_high(x, y):
    """Return the high part of the double-double x + y (what ``add`` returns first)."""
    s, e = two_sum(x[0], y[0])
    return s + (e + (x[1] + y[1]))


@kernel
def add(x, y):
    """Return the double-double x + y."""
    s, e = two_sum(x[0], y[0])
    return _renormalise(s, e + (x[1] + y[1]))


@kernel
def mul(x, y):
    """Return the double-double x y."""
    p, e = two_prod(x[0], y[0])
    return _renormalise(p, e + (x[0] * y[1] + x[1] * y[0]))


@kernel
def mul_double(x, b):
    """Return the double-double x b for a double b."""
    p, e = two_prod(x[0], b)
    return _renormalise(p, e + x[1] * b)


@kernel
def square(x):
    """Return the double-double x**2."""
    p, e = two_square(x[0])
    return _renormalise(p, e + (2.0 * x[0]) * x[1])


@kernel
def div(x, y):
    """Return the double-double x / y (y != 0): one correction of the double quotient."""
    q1 = x[0] / y[0]
    p, e = mul_double(y, q1)
    return _renormalise(q1, _add_high(x, (-p, -e)) / y[0])      # (x - q1 y) / y


@kernel
def sqrt(x):
    """Return the double-double square root of x >= 0 (0 for x = 0): one Newton step."""
    s = np.sqrt(x[0])
    p, e = two_square(s)
    # x - s**2 over 2 s; for x = 0 both are 0 (s is never below _TINY otherwise).
    return _renormalise(s, _add_high(x, (-p, -e)) / (2.0 * np.maximum(s, _TINY)))
