"""The summary's rig-state counters and the cycle figures robust to long stops (issue 24).

* Time in each rig state, folded in per part; the severity time of the windows that end while the rig
  drills (on bottom and rotating when the log maps a WOB, else rotating): the stick-slip shares drilling
  engineers report per well are of that time.
* A stick phase longer than the median cycle period is a *long stop* (the bit held for a connection, the
  rig stopped, the string stuck), not a stick-slip cycle: counted apart, and the cycle it starts is left
  out of the period figures (median with its 10th-90th percentile) and of the stuck share.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, replace

import numpy as np

from drillstring_observer.core.detection import DetectorResult, Event, WindowStats
from drillstring_observer.core.detection.rig_state import (
    ON_BOTTOM,
    ROTATING_STATES,
    STATES,
    RigState,
    durations,
    state_name,
    time_in,
)


@dataclass(frozen=True)
class CycleFigures:
    mean_period_s: float | None
    median_period_s: float | None
    period_p10_s: float | None
    period_p90_s: float | None
    long_stops: int
    long_stop_time_s: float
    stick_time_s: float  # of the stick phases that are cycles (long stops left out)


def _clean(v: float) -> float | None:
    return v if math.isfinite(v) else None


def cycle_figures(det: DetectorResult) -> CycleFigures:
    """The period figures of the cycles and the long stops of a detection."""
    periods = np.array([c.period for c in det.cycles])
    limit = float(np.median(periods)) if periods.size else math.inf
    long = [(a, b) for a, b in det.phases if b - a > limit]
    starts = {round(a, 9) for a, _ in long}
    kept = np.array([c.period for c in det.cycles if round(c.start, 9) not in starts])
    if kept.size:
        mean, med = float(np.mean(kept)), float(np.median(kept))
        p10, p90 = (float(x) for x in np.percentile(kept, [10, 90]))
    else:
        mean = med = p10 = p90 = math.nan
    return CycleFigures(
        _clean(mean),
        _clean(med),
        _clean(p10),
        _clean(p90),
        len(long),
        float(math.fsum(b - a for a, b in long)),
        float(math.fsum(b - a for a, b in det.phases if b - a <= limit)),
    )


class StateTally:
    """The rig's states of a log's parts (``feed``), time by state, the severity time of the windows that end
    while drilling (``windows``), and the state of each event (``annotate``)."""

    def __init__(self, gap_ns: int, min_surface_speed: float) -> None:
        self.rig = RigState(min_surface_speed)
        self.annotated = 0  # events given their state so far
        self.codes = np.zeros(0, np.int8)  # the last part's
        self.t_ns = np.zeros(0, np.int64)
        self.before = -1  # the state before the last part
        self.gap_ns = gap_ns
        self.time = [0.0] * len(STATES)
        self.t_prev: int | None = None
        self.last = -1  # the state of the last sample of the parts so far
        self.has_wob = False
        self.drilling_sev: defaultdict[str, float] = defaultdict(float)

    def feed(self, t_ns: np.ndarray, speed: np.ndarray, wob: np.ndarray | None, effort: np.ndarray | None):
        """The states of a part's samples (int8 ``STATES`` codes), folded into the time by state."""
        codes = self.rig.feed(speed, wob, effort)
        self.before = self.last
        self.codes, self.t_ns = codes, t_ns
        if t_ns.size:
            dur = durations(t_ns, self.t_prev, self.gap_ns)
            self.time = [a + b for a, b in zip(self.time, time_in(codes, dur))]
            self.t_prev, self.last, self.has_wob = int(t_ns[-1]), int(codes[-1]), self.rig.has_wob
        return codes

    def state_at(self, times_s: list[float]) -> list[int]:
        """The states at times (s): of the last part's sample at or before each, or of the part before."""
        if not self.t_ns.size:
            return [self.last] * len(times_s)
        t = np.round(np.array(times_s, dtype=float) * 1e9).astype(np.int64)
        i = np.searchsorted(self.t_ns, t, side="right") - 1
        return [int(self.codes[k]) if k >= 0 else self.before for k in i.tolist()]

    def windows(self, stats: list[WindowStats]) -> None:
        """The severity time of the windows ending while drilling."""
        drilling = (ON_BOTTOM,) if self.has_wob else ROTATING_STATES
        for st, code in zip(stats, self.state_at([st.time for st in stats])):
            if code in drilling:
                self.drilling_sev[st.severity] += st.duration

    def annotate(self, events: list[Event]) -> None:
        """The events added since the last call, in place, with the rig's state at their time."""
        new = events[self.annotated :]
        for k, (e, code) in enumerate(zip(new, self.state_at([e.time for e in new]))):
            events[self.annotated + k] = replace(e, state=state_name(code))
        self.annotated = len(events)

    def figures(
        self, stick_time_s: float
    ) -> tuple[dict[str, float], str, float, dict[str, float | None], float | None]:
        """Time by state, the basis, its time, the stick-slip shares of it and the stuck share of rotating time."""
        by_state = {name: round(v, 3) for name, v in zip(STATES, self.time)}
        basis = "on bottom" if self.has_wob else "rotating"
        basis_t = self.time[ON_BOTTOM] if self.has_wob else sum(self.time[k] for k in ROTATING_STATES)
        shares = {s: (self.drilling_sev.get(s, 0.0) / basis_t if basis_t > 0 else None) for s in ("mild", "severe")}
        rotating = sum(self.time[k] for k in ROTATING_STATES)
        stuck = min(1.0, stick_time_s / rotating) if rotating > 0 else None
        return by_state, basis, basis_t, shares, stuck
