"""
The checks a scenario's values go through, each raising a ScenarioError that names the key.

A message shows at most one short line of the offending value (:func:`shown`): never the
expansion of a huge value, whatever its size or nesting.
"""

from __future__ import annotations

import math
import reprlib
from typing import Any, Mapping

import numpy as np

from .limits import Bounds, CHOICES, MAGNITUDE_LIMIT, MAX_LIST_ITEMS, NUMBER_BOUNDS
from .number_text import number_text


class ScenarioError(ValueError):
    """A scenario that cannot be evaluated; the message names the offending key."""


SHOWN_CHARS = 80      # the most of a value that a message shows


class _ShortRepr(reprlib.Repr):
    """reprlib's bounded repr, also for subclasses of the built-in types and huge integers."""

    def __init__(self) -> None:
        super().__init__()
        self.maxlevel, self.maxlist, self.maxtuple, self.maxdict = 3, 4, 4, 4
        self.maxstring = self.maxlong = self.maxother = 40

    def repr1(self, x: Any, level: int) -> str:
        if isinstance(x, bool) or x is None:
            return repr(x)
        if isinstance(x, int):
            return self.repr_int(int(x), level)
        if isinstance(x, float):
            return repr(float(x))
        if isinstance(x, str):
            return self.repr_str(x, level)
        if isinstance(x, Mapping):
            return self.repr_dict(x, level)
        if isinstance(x, list):
            return self.repr_list(x, level)
        if isinstance(x, tuple):
            return self.repr_tuple(x, level)
        return self.repr_instance(x, level)

    def repr_int(self, x: int, level: int) -> str:
        # repr() of an integer of more than 4300 digits raises ValueError.
        if x.bit_length() > 128:
            return f'<an integer of {int(x.bit_length() * math.log10(2)) + 1} digits>'
        return super().repr_int(x, level)


_SHORT_REPR = _ShortRepr()


def shown(value: Any) -> str:
    """Return a one-line repr of ``value`` of at most SHOWN_CHARS characters."""
    text = ' '.join(_SHORT_REPR.repr(value).splitlines())
    return text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS - 3] + '...'


def key_name(key: Any) -> str:
    """Return a mapping key as a message names it: as is when short, else shortened."""
    if isinstance(key, str) and len(key) <= SHOWN_CHARS and key.isprintable():
        return key
    return shown(key)


def number(value: Any, key: str, bounds: Bounds) -> float:
    """Check and return a finite real number within ``bounds``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f'{key}: must be a number (got {shown(value)})')
    try:
        x = float(value)
    except OverflowError:
        raise ScenarioError(f'{key}: too large (got {shown(value)})') from None
    if not math.isfinite(x):
        raise ScenarioError(f'{key}: must be finite (got {shown(value)})')
    if abs(x) > MAGNITUDE_LIMIT:
        raise ScenarioError(f'{key}: absurdly large (got {number_text(x)}; limit '
                            f'{number_text(MAGNITUDE_LIMIT)})')
    if x > bounds.high:
        raise ScenarioError(f'{key}: must be <= {number_text(bounds.high)} '
                            f'(got {number_text(x)})')
    if not bounds.admits(x):
        raise ScenarioError(f'{key}: must be {">" if bounds.low_open else ">="} '
                            f'{number_text(bounds.low)} (got {number_text(x)})')
    return x


def integer(value: Any, key: str, bounds: Bounds) -> int:
    """Check and return an integer within ``bounds``."""
    if (isinstance(value, bool) or not isinstance(value, int)
            or not bounds.admits(value)):
        raise ScenarioError(f'{key}: must be {bounds.describe()} (got {shown(value)})')
    return int(value)


def choice(value: Any, key: str, rule: str) -> str:
    """Check and return one of the names allowed for the key ``rule``."""
    names = CHOICES[rule]
    if not isinstance(value, str) or value not in names:
        what = rule.rsplit('.', 1)[-1]      # model, method
        raise ScenarioError(f'{key}: unknown {what} {shown(value)} (expected '
                            f'{" or ".join(map(repr, names))})')
    return value


def vector(value: Any, key: str, bounds: Bounds) -> np.ndarray:
    """Check and return a list of 3 numbers within ``bounds`` as an array."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ScenarioError(f'{key}: must be a list of 3 numbers (got {shown(value)})')
    return np.array([number(v, f'{key}[{i}]', bounds) for i, v in enumerate(value)])


def covariance(value: Any, key: str) -> np.ndarray:
    """Check and return a symmetric PSD 3x3 matrix with no horizontal-vertical terms."""
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ScenarioError(f'{key}: must be a 3x3 matrix (a list of 3 rows of 3 numbers)')
    bounds = NUMBER_BOUNDS['drone.sighting_covariance']
    c = np.array([vector(row, f'{key}[{i}]', bounds) for i, row in enumerate(value)])
    check_covariance(c, key)
    return c


def check_covariance(c: np.ndarray, key: str) -> None:
    """
    Raise ScenarioError unless ``c`` is a valid 3x3 covariance for this model.

    Valid: symmetric, eigenvalues and horizontal-vertical terms within 1e-9 of the largest
    entry (at least 1 m^2) of PSD and 0.  What is within that rounding is computed as
    :func:`model_covariance` of it.
    """
    if c.shape != (3, 3) or not np.all(np.isfinite(c)):
        raise ScenarioError(f'{key}: must be a finite 3x3 matrix')
    scale = max(float(np.max(np.abs(c))), 1.0)
    if not np.allclose(c, c.T, rtol=0.0, atol=1e-9 * scale):
        raise ScenarioError(f'{key}: must be symmetric')
    if np.min(np.linalg.eigvalsh(0.5 * (c + c.T))) < -1e-9 * scale:
        raise ScenarioError(f'{key}: must be positive semi-definite')
    if np.any(np.abs(c[:2, 2]) > 1e-9 * scale):
        raise ScenarioError(f'{key}: horizontal-vertical covariance terms must be 0 (the '
                            'model keeps horizontal and vertical errors independent, '
                            'paper Eq. 22)')


def model_covariance(c: np.ndarray) -> np.ndarray:
    """
    Return the covariance the model computes with for a valid ``c`` (check_covariance).

    ``c`` itself when its horizontal block (symmetric, exactly) and its vertical variance
    are PSD; else the nearest such matrix (Frobenius norm): the symmetric part with the
    negative eigenvalues of its horizontal block and a negative vertical variance set to 0.
    For a valid ``c`` that moves each entry by at most about 1e-9 of its largest entry.  The
    horizontal-vertical terms are kept, not used (the model takes them as 0).
    """
    c = np.asarray(c, dtype=float)
    a, b, b_t, d, z = c[0, 0], c[0, 1], c[1, 0], c[1, 1], c[2, 2]
    scale = max(abs(a), abs(b), abs(d))
    if b == b_t and z >= 0.0 and (scale == 0.0 or (
            a >= 0.0 and d >= 0.0 and (a / scale) * (d / scale) >= (b / scale) ** 2)):
        return c
    out = c.copy()
    w, v = np.linalg.eigh(0.5 * (c[:2, :2] + c[:2, :2].T))
    horizontal = (v * np.maximum(w, 0.0)) @ v.T
    out[:2, :2] = 0.5 * (horizontal + horizontal.T)     # its diagonal is >= 0
    out[2, 2] = max(z, 0.0)
    return out


class Section:
    """
    A mapping of the scenario being checked, with its dotted key for the messages.

    ``rule`` is the key with ``[]`` for list indices, under which limits.py keeps the
    bounds: the section ``aircraft.phases[3]`` has the rule ``aircraft.phases[]``.
    """

    def __init__(self, data: Any, key: str, rule: str, allowed: set[str]):
        if not isinstance(data, Mapping):
            raise ScenarioError(f'{key or "scenario"}: must be a mapping of keys '
                                f'(got {shown(data)})')
        unknown = sorted(key_name(k) for k in data if k not in allowed)
        if unknown:
            raise ScenarioError(f'{self._join(key, unknown[0])}: unknown key (expected one '
                                f'of {", ".join(sorted(allowed))})')
        self.data, self.path, self.rule_path = data, key, rule

    @staticmethod
    def _join(path: str, name: str) -> str:
        return f'{path}.{name}' if path else name

    def key(self, name: str) -> str:
        """Return the dotted key of ``name`` in this section."""
        return self._join(self.path, name)

    def rule(self, name: str) -> str:
        """Return the key of ``name`` in limits.py's tables."""
        return self._join(self.rule_path, name)

    def has(self, name: str) -> bool:
        """Return whether ``name`` is given and not null."""
        return self.data.get(name) is not None

    def raw(self, name: str) -> Any:
        """Return the unchecked value of ``name``."""
        if name not in self.data:
            raise ScenarioError(f'{self.key(name)}: missing')
        return self.data[name]

    def number(self, name: str) -> float:
        """Return the checked number ``name``."""
        return number(self.raw(name), self.key(name), NUMBER_BOUNDS[self.rule(name)])

    def integer(self, name: str) -> int:
        """Return the checked integer ``name``."""
        return integer(self.raw(name), self.key(name), NUMBER_BOUNDS[self.rule(name)])

    def vector(self, name: str) -> np.ndarray:
        """Return the checked 3-vector ``name``."""
        return vector(self.raw(name), self.key(name), NUMBER_BOUNDS[self.rule(name)])

    def choice(self, name: str) -> str:
        """Return the checked name ``name``."""
        return choice(self.raw(name), self.key(name), self.rule(name))

    def child(self, name: str, allowed: set[str]) -> Section:
        """Return the section ``name``."""
        return Section(self.raw(name), self.key(name), self.rule(name), allowed)

    def items(self, name: str, allowed: set[str], what: str, least: int = 1
              ) -> list[Section]:
        """Return the list ``name`` as sections: at least ``least``, at most MAX_LIST_ITEMS."""
        raw, key = self.raw(name), self.key(name)
        if not isinstance(raw, list) or len(raw) < least:
            wanted = {0: 'a list of', 1: 'a non-empty list of'}.get(least,
                                                                    f'a list of at least {least}')
            raise ScenarioError(f'{key}: must be {wanted} {what} (got {shown(raw)})')
        if len(raw) > MAX_LIST_ITEMS:
            raise ScenarioError(f'{key}: {len(raw)} {what}, more than the limit of '
                                f'{MAX_LIST_ITEMS}')
        rule = self.rule(name) + '[]'
        return [Section(item, f'{key}[{i}]', rule, allowed) for i, item in enumerate(raw)]
