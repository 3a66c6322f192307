"""The peak of a series: its highest probability and when, the one shape every layer uses."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np


@dataclass(frozen=True)
class Peak:
    """A series' largest probability and its (first) time; both None for no samples."""

    t: Optional[float]
    probability: Optional[float]

    @classmethod
    def of(cls, t: np.ndarray, p: np.ndarray) -> Peak:
        """Return the peak of the series ``p`` at the times ``t``."""
        if len(t) == 0:
            return cls(None, None)
        i = int(np.argmax(p))
        return cls(float(t[i]), float(p[i]))

    @property
    def value(self) -> float:
        """Return the peak probability, 0 for a series without samples (what alerts read)."""
        return self.probability if self.probability is not None else 0.0

    @property
    def time_or_nan(self) -> float:
        """Return the peak's time, NaN for a series without samples (what reports carry)."""
        return self.t if self.t is not None else float('nan')

    def to_dict(self) -> dict[str, Any]:
        """Return ``{'t': ..., 'probability': ...}`` (JSON: null for no samples)."""
        return {'t': self.t, 'probability': self.probability}
