"""Live samples as typed values, and the pairing of the surface joint state with the motor
power by header stamp (the current variant needs both of one instant)."""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

MAX_PENDING = 1000  # messages held waiting for their partner; older ones are counted unpaired


class LiveSample(NamedTuple):
    """One sample for the observer: stamp [ns], the input u (motor voltage [V] or surface torque
    [N·m]), the outputs y (surface speed [rad/s], and motor current [A] in the current variant),
    the top-drive angle [rad] (NaN when not sent) and the surface speed for the detector."""

    t_ns: int
    u: float
    y: tuple[float, ...]
    top_angle: float
    speed: float


class StampPairer:
    """Pairs surface samples (t, speed, angle) with power samples (t, voltage, current) whose
    stamps are within ``tolerance_ns``; a sample whose partner cannot come any more (the other
    stream is past it) or that waited behind ``MAX_PENDING`` others is counted ``unpaired``."""

    def __init__(self, tolerance_ns: int) -> None:
        self.tolerance_ns = tolerance_ns
        self.tops: deque[tuple[int, float, float]] = deque()
        self.powers: deque[tuple[int, float, float]] = deque()
        self.unpaired = 0

    def top(self, t_ns: int, speed: float, angle: float) -> LiveSample | None:
        """A surface sample in; the measurement it completes, if its power sample is here."""
        partner = self._partner(self.powers, self.tops, (t_ns, speed, angle))
        return None if partner is None else LiveSample(t_ns, partner[1], (speed, partner[2]), angle, speed)

    def power(self, t_ns: int, voltage: float, current: float) -> LiveSample | None:
        """A power sample in; the measurement it completes, if its surface sample is here."""
        js = self._partner(self.tops, self.powers, (t_ns, voltage, current))
        return None if js is None else LiveSample(js[0], voltage, (js[1], current), js[2], js[1])

    def _partner(self, other: deque, mine: deque, item: tuple[int, float, float]):
        t, tol = item[0], self.tolerance_ns
        while other and other[0][0] < t - tol:
            other.popleft()
            self.unpaired += 1
        if other and abs(other[0][0] - t) <= tol:
            return other.popleft()
        mine.append(item)
        while len(mine) > MAX_PENDING:
            mine.popleft()
            self.unpaired += 1
        return None
