"""The detector's metrics, one pure function each (SI units: rad/s, s)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np


def ssi(max_bit_speed: float, min_bit_speed: float, mean_bit_speed: float, floor: float) -> float:
    """Stick-slip index SSI = (max Ωb − min Ωb) / (2 · mean Ωb) of the bit speed over the window (the
    convention of Simulator4nDOF): 0 for a steady bit, 1 when the bit just reaches zero (its speed swings
    from 0 to twice its mean), above 1 when it stops and then spins faster still. The detector takes it
    over each one-period window (the per-cycle SSI of the status topic and the CSVs); the mean is taken at
    least ``floor`` (rad/s, > 0), so a string at rest does not divide by ~0."""
    return (max_bit_speed - min_bit_speed) / (2.0 * max(mean_bit_speed, floor))


def stick_fraction(stuck_samples: int, samples: int) -> float:
    """Share of the samples with the bit stuck."""
    return stuck_samples / samples


def mean_of(sums: Iterable[float], samples: int) -> float:
    """Mean over ``samples`` from partial sums (``math.fsum``: exact whatever the grouping)."""
    return math.fsum(sums) / samples


def dominant_period(crossings: Sequence[float]) -> float:
    """Median interval between upward crossings (s); NaN with fewer than three."""
    return float(np.median(np.diff(crossings))) if len(crossings) >= 3 else math.nan
