"""
The combined collision risk of several drones: P_any(t) = 1 - prod_k (1 - P_k(t)).

This is the probability that at least one of the drones is inside the CA's collision zone
at ``t``, assuming the drones' positions are independent (each series is that of one drone
alone; drones flying in formation, or one operator steering several, break the
assumption).

Every update's series lies on the liftoff-aligned grid of :mod:`.time_grid` and runs to the
horizon, so series of different drones line up by sample index; the combination covers the
samples that every series has, from the newest update's first sample to the horizon.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np

from .peak import Peak

__all__ = ['CombinedRisk', 'combine']


class Series(Protocol):
    """What :func:`combine` reads of an update (``core.Update`` is one)."""

    t: np.ndarray
    probability: np.ndarray
    first_sample: int


@dataclass(frozen=True, eq=False)
class CombinedRisk:
    """The combined series and each drone's series on the same samples."""

    first_sample: int          # t[0] = first_sample * time_step
    t: np.ndarray              # (N,) s since liftoff
    probability: np.ndarray    # (N,) P_any(t)
    each: np.ndarray           # (K, N) P_k(t), in the order of the updates

    @property
    def peak(self) -> Peak:
        """Largest combined probability and its (first) time; ``None`` for no samples."""
        return Peak.of(self.t, self.probability)


def combine(updates: Sequence[Series]) -> CombinedRisk:
    """
    Combine the series of independent drones, from the newest first sample to the horizon.

    Raises ValueError for no updates, or for series that do not end on the same sample
    (they were computed for different horizons or time steps).
    """
    if not updates:
        raise ValueError('no series to combine')
    ends = {u.first_sample + len(u.probability) for u in updates}
    if len(ends) != 1:
        raise ValueError(f'the series end on different samples: {sorted(ends)}')
    newest = max(updates, key=lambda u: u.first_sample)
    first = newest.first_sample
    each = np.array([np.asarray(u.probability, dtype=float)[first - u.first_sample:]
                     for u in updates]).reshape(len(updates), -1)
    # 1 - prod(1 - P_k) folded as P += (1 - P) P_k: exact for one drone, and no cancellation
    # for small probabilities (1 - prod(1 - P_k) would lose them below 1e-16).
    probability = np.zeros(each.shape[1])
    for p in each:
        probability = probability + (1.0 - probability) * p
    return CombinedRisk(first, np.array(newest.t, dtype=float), probability, each)
