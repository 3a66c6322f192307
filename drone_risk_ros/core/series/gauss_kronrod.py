"""
Nested Gauss rules on [-1, 1]: G1 inside G3 (Gauss-Legendre) inside K7 (Kronrod).

Each rule's nodes contain the previous rule's, so an estimate and the error of the coarser
one come from the same function values: the pair (G1, G3) costs 3 values, the pair
(G3, K7) 7 (the 3 of G3 reused).  G3 integrates polynomials of degree 5 exactly, K7 of
degree 11.  K7's new nodes are the roots of the Stieltjes polynomial of G3 (the even
quartic orthogonal to x P3(x) and x**3 P3(x)) and all weights come from the moments, so
nothing is copied from a table; the tests check the published values (Patterson 1968).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
import math

import numpy as np


@dataclass(frozen=True)
class Rule:
    """Nodes and weights of a rule on [-1, 1] (the weights sum to 2)."""

    nodes: np.ndarray
    weights: np.ndarray


def _moments(n: int) -> np.ndarray:
    """Integrals of x**k over [-1, 1], k = 0 .. n - 1."""
    k = np.arange(n)
    return np.where(k % 2 == 0, 2.0 / (k + 1), 0.0)


def _weights(nodes: np.ndarray) -> np.ndarray:
    """
    Weights that integrate the polynomials of degree < n exactly on n symmetric nodes.

    Symmetric nodes have symmetric weights, so the even moments alone fix them: a system
    in the squares of the distinct nodes, half the size and better conditioned.
    """
    half = nodes[nodes >= 0.0]                   # increasing, 0 first when it is a node
    powers = np.vander(half * half, increasing=True).T
    count = np.where(half == 0.0, 1.0, 2.0)      # +-x share a weight
    w = np.linalg.solve(powers * count, _moments(2 * len(half))[::2])
    return np.concatenate((w[::-1][:len(nodes) - len(half)], w))


def _kronrod_extension_of_g3() -> np.ndarray:
    """Return the 4 nodes K7 adds to G3: roots of x**4 + a x**2 + b, orthogonal to x**k P3."""
    # P3 = (5 x**3 - 3 x) / 2; the conditions for k = 1 and k = 3 are linear in (a, b), with
    # rational moments: solved exactly, then the quadratic in x**2 in floating point.
    def moment(k: int) -> Fraction:
        return Fraction(2, k + 1) if k % 2 == 0 else Fraction(0)

    def with_p3(power: int) -> Fraction:
        return (5 * moment(power + 3) - 3 * moment(power + 1)) / 2

    m11, m12, m21, m22 = with_p3(3), with_p3(1), with_p3(5), with_p3(3)
    r1, r2 = -with_p3(5), -with_p3(7)
    det = m11 * m22 - m12 * m21
    a = (r1 * m22 - m12 * r2) / det
    b = (m11 * r2 - r1 * m21) / det
    root = math.sqrt(a * a - 4 * b)
    big = (-float(a) + root) / 2                 # no cancellation: -a > 0
    squares = sorted((float(b) / big, big))      # the product of the two roots is b
    roots = np.sqrt(squares)
    return np.concatenate((-roots[::-1], roots))


_G3_NODES = np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
G1 = Rule(np.array([0.0]), np.array([2.0]))
G3 = Rule(_G3_NODES, np.array([5.0, 8.0, 5.0]) / 9.0)
_K7_NODES = np.sort(np.concatenate((_G3_NODES, _kronrod_extension_of_g3())))
K7 = Rule(_K7_NODES, _weights(_K7_NODES))
#: Rule pairs (estimate, coarser rule whose difference bounds the error), by level.
LEVELS = ((G3, G1), (K7, G3))
