"""The operating point the live advice is for (numbers only): the setting the driller moves and the WOB.

With the paper's DC motor the setting is the drive's voltage (heard on the power topic). A speed-controlled top
drive's is its set point, which no surface channel carries: under a PI the top's speed is its set point on
average (the integral leaves no mean error, also in stick-slip, where the top speed swings about it), so the
setting is the top speed's mean over ``window`` seconds, an exponential one (a first-order lag of that time
constant). The window is two of the string's first natural periods (``for_string``): long enough to average a
stick-slip cycle out, short enough to follow the driller's change within a minute on a 5 km string.
"""

from __future__ import annotations

import math

from drillstring_sim.core.distributed.string import first_period
from drillstring_sim.core.params import Geometry

PERIODS = 2.0  # first natural periods the top speed is averaged over
DEFAULT_WINDOW = 10.0  # s, without a geometry (the paper's rig: ~3 stick-slip cycles)


class OperatingPoint:
    """``voltage`` [V] and ``wob`` [kg] as last heard; ``top_speed(t_ns, speed)`` feeds the mean surface speed."""

    def __init__(self, window: float = DEFAULT_WINDOW) -> None:
        if not (math.isfinite(window) and window > 0):
            raise ValueError(f"window must be > 0 s, got {window!r}")
        self.window = float(window)
        self.voltage = self.wob = self.mean_speed = math.nan
        self._last_ns: int | None = None
        self._weight = 0.0  # how much of the window the mean has seen (1: settled)

    @classmethod
    def for_string(cls, geometry: Geometry | None) -> OperatingPoint:
        return cls(PERIODS * first_period(geometry) if geometry is not None else DEFAULT_WINDOW)

    def top_speed(self, t_ns: int, speed: float) -> None:
        """A surface-speed sample [rad/s] at ``t_ns``; a non-finite one or one out of order is passed over."""
        if not math.isfinite(speed) or (self._last_ns is not None and t_ns <= self._last_ns):
            return
        if self._last_ns is None or not math.isfinite(self.mean_speed):
            self.mean_speed, self._last_ns = float(speed), t_ns
            return
        a = 1.0 - math.exp(-(t_ns - self._last_ns) * 1e-9 / self.window)
        self.mean_speed += a * (speed - self.mean_speed)
        self._weight += (1.0 - self._weight) * a
        self._last_ns = t_ns

    def setting(self, unit: str) -> float:
        """The setting in ``unit`` ("V": the voltage; "rad/s": the mean top speed once it has seen 95 % of its
        window, NaN before)."""
        if unit == "V":
            return self.voltage
        return self.mean_speed if self._weight >= 0.95 else math.nan
