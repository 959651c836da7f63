"""The detector's causal running median, and the median stamp interval of its period."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import median_filter


def causal_median(prev: np.ndarray, x: np.ndarray, w: int) -> np.ndarray:
    """Per sample of x, the median of the last ``w`` samples up to it (``prev``: the samples
    before x in its stream, at least w - 1 of them when there are); a sample with fewer than
    w - 1 earlier samples is taken raw. Odd w by ``scipy.ndimage.median_filter`` (the middle
    element of each window: exactly what ``np.median`` of the sliding windows gives)."""
    raw = np.concatenate([prev, x])
    if w < 2 or raw.size < w:
        return x.copy()
    if w % 2:
        med = median_filter(raw, size=w, mode="nearest")[w // 2 : raw.size - w // 2]
    else:
        med = np.median(np.lib.stride_tricks.sliding_window_view(raw, w), axis=1)
    if med.size >= x.size:
        return med[-x.size :]
    return np.concatenate([x[: x.size - med.size], med])


def median_interval(t: list[int]) -> float:
    """float(np.median(np.diff(t))) of a few integer stamps, in Python."""
    d = sorted(b - a for a, b in zip(t, t[1:]))
    m = len(d) // 2
    return float(d[m]) if len(d) % 2 else (float(d[m - 1]) + float(d[m])) / 2.0
