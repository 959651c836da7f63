"""What the surface indicators take: their window, the on-bottom rule, the severity bands, and what the log's
channels are (a raw sample, an interval average, per-interval extremes)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from drillstring_sim.errors import ParameterError

OPERATOR_WINDOW = 3.0  # s: an operator's published surface index, (Tmax − Tmin)/Tavg of raw 1 Hz torque over 3 s


@dataclass(frozen=True)
class IndicatorConfig:
    """``window_s`` 0 picks the window from the string: ``periods`` first-mode periods (two: every window holds a
    whole cycle at any phase), at least ``min_samples`` samples; without a geometry ``fallback_window_s``. A
    window counts when ``on_bottom_share`` of its samples are rotating on bottom. The bands are the detector's
    (README "Severity"): bit SSI ≥ ``severe_ssi`` is the bit stopping, ≥ ``mild_ssi`` torsional oscillation."""

    window_s: float = 0.0
    periods: float = 2.0
    min_samples: int = 8
    fallback_window_s: float = 20.0
    on_bottom_share: float = 0.9
    mild_ssi: float = 0.5
    severe_ssi: float = 1.0
    min_rate_hz: float = 0.2  # slower logs get no indicators (a 5 s sample misses any field period's swing)
    min_attenuation: float = 0.5  # an average that keeps less of the swing than this gives a lower bound only
    torque_average_s: float = 0.0  # the torque channel is an average over this interval (0: a raw sample)
    speed_average_s: float = 0.0  # the same for the rpm channel

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise ParameterError(f"indicators {f.name} must be a finite number >= 0, got {v!r}")
        if not self.mild_ssi <= self.severe_ssi:
            raise ParameterError(f"indicators mild_ssi must be <= severe_ssi, got {self.mild_ssi} > {self.severe_ssi}")
        if not 0 < self.on_bottom_share <= 1:
            raise ParameterError(f"indicators on_bottom_share must be in (0, 1], got {self.on_bottom_share}")
        if self.periods <= 0 or self.min_samples < 2:
            raise ParameterError("indicators periods must be > 0 and min_samples >= 2")


def attenuation(average_s: float, period_s: float) -> float:
    """The share of a sinusoid's swing of period ``period_s`` an interval average over ``average_s`` keeps:
    |sin(πa/P) / (πa/P)| (1 for a raw sample)."""
    if average_s <= 0:
        return 1.0
    if not (period_s > 0 and math.isfinite(period_s)):
        return math.nan
    x = math.pi * average_s / period_s
    return abs(math.sin(x) / x)
