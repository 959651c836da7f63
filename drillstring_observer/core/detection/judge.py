"""The judged class: the class of the last windows once it has held, over several periods.

Each block's window (one period: its SSI, the "per-cycle" figure) gets a class of its own, the
*cycle class*. A driller acts on the *judged* class, which changes only when the new one has held:
the blocks since the last change (within the last ``judge_periods``, 4 by default) must spend
``dwell_periods`` (1.5) on the new class's side of the judged one before it is reported, so one
cycle that does not quite reach zero, or one of a higher SSI, changes nothing, and a change of the
operating point is still reported about 2.5 periods after the signal has changed (the window's one
period, then the dwell). After a change the count starts afresh: that is the hysteresis in time
(on top of the ``release`` of the thresholds), so a class does not flip back on the same evidence.
A window the bit was stuck throughout (a long stop) is no evidence either way and changes nothing.
A stream's first class is reported once it has held ``onset_periods`` (0.5) without a break (the
first windows of a stream pass through mild on their way to severe): the onset stays fast.
"""

from __future__ import annotations

import math
from collections import deque

from drillstring_observer.core.detection.config import SEVERITY_LEVEL
from drillstring_observer.core.detection.records import Event


class Judge:
    """The judged class from the cycle classes of the blocks, in order; events when it changes."""

    def __init__(self, events: list[Event]) -> None:
        self.events = events
        self.severity = "none"
        self.held: deque[tuple[int, int, int]] = deque()  # (end ns, duration ns, level) since the last change
        self.up = self.down = 0  # ns of those blocks above / below the judged class
        self.started = False  # a class was reported in this stream (the next ones take the dwell)
        self.run = (0, 0)  # the last blocks' cycle level, how long (ns) it has held since its first block
        self.episode_start = math.nan

    def block(
        self,
        cycle: str,
        t_end: int,
        dur: int,
        need: tuple[int, int, int],
        values: tuple[float, float, float, float, float],
    ) -> None:
        """A block of cycle class ``cycle`` ended at t_end (ns), lasting dur; need = (dwell, onset,
        judge window) in ns; values: the window's (SSI, period, stuck share, min, max bit speed)."""
        dwell, onset, span = need
        lvl, cur = SEVERITY_LEVEL[cycle], SEVERITY_LEVEL[self.severity]
        held = self.held
        held.append((t_end, dur, lvl))
        if lvl > cur:
            self.up += dur
        elif lvl < cur:
            self.down += dur
        while span > 0 and held[0][0] <= t_end - span:
            _, d, lv = held.popleft()
            if lv > cur:
                self.up -= d
            elif lv < cur:
                self.down -= d
        run = self.run[1] + dur if self.run[0] == lvl else 0  # from the end of the run's first block
        self.run = (lvl, run)
        if lvl == cur or ((self.up if lvl > cur else self.down) < dwell if self.started else run < onset):
            return
        kind = "start" if cur == 0 else ("clear" if lvl == 0 else "change")
        t = t_end * 1e-9
        if kind == "start":
            self.episode_start = t
        self.events.append(Event(t, kind, cycle, *values, self.episode_start))
        self.severity, self.started = cycle, True
        held.clear()
        self.up = self.down = 0
