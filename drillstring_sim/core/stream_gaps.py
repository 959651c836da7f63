"""Lost and late samples of a stream, from its own stamps (numbers only).

A sensor stream (the surface joint states, the motor power, the estimates) is stamped at a regular
interval; the interval is learnt from the first ``LEARN`` intervals (their median, when they agree
to ``REGULAR``: an irregular stream, events or diagnostics, is not judged). Afterwards a gap of more
than 1.5 intervals counts round(gap / interval) − 1 samples lost, and a stamp older than the newest
seen counts one sample late (it arrived after a later one).
"""

from __future__ import annotations

import statistics

LEARN = 16
REGULAR = 1.2  # the first intervals' largest / smallest


class StreamGaps:
    """``add(t_ns)`` per message; ``lost`` and ``late`` so far."""

    def __init__(self) -> None:
        self.last: int | None = None
        self.intervals: list[int] = []
        self.nominal: int | None = None  # ns; None while learning, 0 for an irregular stream
        self.lost = 0
        self.late = 0

    def add(self, t_ns: int) -> None:
        if self.last is None:
            self.last = t_ns
            return
        d = t_ns - self.last
        if d <= 0:
            self.late += d < 0
            return
        self.last = t_ns
        if self.nominal is None:
            self.intervals.append(d)
            if len(self.intervals) == LEARN:
                regular = max(self.intervals) <= REGULAR * min(self.intervals)
                self.nominal = int(statistics.median(self.intervals)) if regular else 0
            return
        if self.nominal and d > 1.5 * self.nominal:
            self.lost += round(d / self.nominal) - 1
