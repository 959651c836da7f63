"""Stick-slip detector on a bit-speed signal (estimated or measured), on any rig's time scale.

One detector, fed arrays of any length (a whole log, chunks of it, or one sample at a time for
the live node): every state carries over, so any chunking gives the same phases, cycles, events
and statistics.

* The bit speed is filtered by a causal running median (``median_periods`` of the period, at
  least 3 samples): single-sample spikes of a measured speed and the wiggles of an estimate do
  not make or break a stop.
* **Period**: the median interval between upward crossings of the window-mean bit speed with
  a hysteresis band of ±``crossing_band``·Ω̄t (Ω̄t the mean surface speed), over the last six
  crossings; ``period`` fixes it instead. Every time constant follows it
  (``DetectorConfig.constants``): blocks of 1/8 period, a one-period window, a 1.5-period dwell within
  a 4-period judge window (half a period for a stream's first class),
  stops shorter than 5 % of a period ignored; floors from the sample interval.
* **Stick phases** (``stick_phases``): the filtered speed below ``enter`` (5 % of Ω̄t), until
  above ``exit`` (15 % of Ω̄t, raised to 3× the RMS speed seen during earlier stops so a noisy
  estimate's wiggles do not end a stop, at most 50 % of Ω̄t). Stops found before the period is
  first known are revised with its constants once it is.
* **Classes and events** (``window``, ``judge``): per block, the last window's own class (the
  cycle class, beside its per-cycle SSI); the class reported once it has held (the judged class).

A stamp gap longer than ``timeout`` (or a jump back) starts a new stream: its period and
thresholds are learnt again.

How it runs (the thresholds feed back from block to block, so blocks are taken in turn): a
window of up to ``_WINDOW`` samples gets its running medians, block edges and per-block
extremes at once, for as long as the block length and the median width stay (a period that
changes them ends the window at that block); then each block in turn in one loop
(``detector_blocks.BlockWalker._walk``): the block before it closed in line (its sums into
``Classifier.add``, which gives the next thresholds) unless a band crossing in it may change
the period, the steady ones (turning above exit with no phase open, or stuck in a confirmed
one: most of them) in a few comparisons, the others walked run by run (``_samples``); the
windows are classified in batches (``Classifier.classify``, with numpy for 32 or more) after
each ``feed``. Every sum is ``math.fsum`` (exact), every extreme a min/max of values with no
signed zero (else the per-part reductions as before), so the grouping changes no bit.
"""

from __future__ import annotations

import functools
import math
from typing import cast

import numpy as np

from drillstring_observer.core.detection.blocks import TAIL, BlockWalker, Opening
from drillstring_observer.core.detection.config import SEVERITIES, DetectorConfig, TimeConstants
from drillstring_observer.core.detection.phases import StickPhases
from drillstring_observer.core.detection.records import (
    Cycle,
    DetectorResult,
    Event,
    WindowStats,
    report_fields,
    report_values,
)
from drillstring_observer.core.detection.running_median import median_interval
from drillstring_observer.core.detection.window import Block, Classifier, Thresholds

__all__ = [
    "SEVERITIES",
    "BatchDetector",
    "Cycle",
    "DetectorConfig",
    "DetectorResult",
    "Event",
    "StreamingDetector",
    "WindowStats",
    "detect",
    "report_fields",
    "report_values",
]

_WINDOW = 16384  # samples whose medians and block statistics are computed at once (bounded memory)


@functools.lru_cache(maxsize=4096)
def _constants(cfg: DetectorConfig, period: float, dt: int) -> TimeConstants:
    return cfg.constants(period, dt)


class BatchDetector(BlockWalker):
    """``feed`` arrays (NaN samples ignored), ``finish`` for everything found."""

    def __init__(self, cfg: DetectorConfig | None = None) -> None:
        self.cfg = cfg or DetectorConfig()
        self.sticks = StickPhases()
        self.events: list[Event] = []
        self.stats: list[WindowStats] = []
        self.t_prev: int | None = None
        self._classified_ns = 0  # of the streams ended
        self._start_stream()

    @property
    def phases(self) -> list[tuple[float, float]]:
        return self.sticks.phases

    @property
    def cycles(self) -> list[Cycle]:
        return self.sticks.cycles

    @property
    def severity(self) -> str:
        return self.win.severity

    @property
    def latest(self) -> WindowStats | None:
        """The last window's statistics (for a status display)."""
        return self.win.stats[-1] if self.win.stats else None

    @property
    def classified_time(self) -> float:
        """Seconds of the windows classified: 0 while no stick-slip period could be measured
        (a log shorter than the settle time and a few periods is too short to classify)."""
        return (self._classified_ns + self.win.classified_ns) * 1e-9

    def _new_stream(self) -> None:
        self.win.classify()
        self._classified_ns += self.win.classified_ns
        self._start_stream()

    def _start_stream(self) -> None:
        self.win = Classifier(self.cfg)
        self.win.use_events(self.events)
        self.win.stats = self.stats
        self.sticks.reset()
        self.opening = Opening()
        self.period = self.cfg.period if self.cfg.period > 0 else math.nan
        self.crossings: list[int] = []
        self.block: Block | None = None
        self.th = Thresholds()
        self.high = False
        self.tail = np.zeros(0)
        self.tc = self.cfg.constants(self.period, 1)

    # ------------------------------------------------------------------ feeding
    def feed(self, t_ns: np.ndarray, bit_speed: np.ndarray, surface_speed: np.ndarray) -> np.ndarray:
        """The next samples, in any chunks; their stick state (False where not used)."""
        t_ns = np.asarray(t_ns, dtype=np.int64)
        b, s = np.asarray(bit_speed, dtype=float), np.asarray(surface_speed, dtype=float)
        out = np.zeros(t_ns.size, dtype=bool)
        idx = np.flatnonzero(np.isfinite(b) & np.isfinite(s))
        i = 0
        while i < idx.size:
            t0 = int(t_ns[idx[i]])
            if self.t_prev is not None:
                d = t0 - self.t_prev
                if d <= 0 and -d <= self._tmo:  # duplicate or slightly out of order: skipped
                    i += 1
                    continue
                if abs(d) > self._tmo:
                    self._end_stream()
            steps = np.diff(t_ns[idx[i:]])
            bad = np.flatnonzero((steps <= 0) | (steps > self._tmo))
            j = i + 1 + (int(bad[0]) if bad.size else steps.size)  # a run of increasing stamps without a gap
            sel = idx[i:j]
            out[sel] = self._run(t_ns[sel], b[sel], s[sel])
            self.t_prev = int(t_ns[sel[-1]])
            i = j
        self.win.classify()
        return out

    def _run(self, t: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Samples of one stream in time order: block by block."""
        if self.opening.dt is None:  # the first interval of a stream sizes its blocks: wait for it
            if self.opening.pending is not None:
                n0 = self.opening.pending[0].size
                t, b, s = (np.concatenate([p, x]) for p, x in zip(self.opening.pending, (t, b, s)))
                return self._run_sized(t, b, s)[n0:]
            if t.size < 2:
                self.opening.pending = (t, b, s)
                return np.zeros(t.size, dtype=bool)
        return self._run_sized(t, b, s)

    def _run_sized(self, t: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
        out = np.zeros(t.size, dtype=bool)
        if self.opening.dt is None:
            self.opening.seg_start, self.opening.dt, self.opening.pending = int(t[0]), max(int(t[1] - t[0]), 1), None
            self.tc = self.cfg.constants(self.period, self.opening.dt)
        k = 0
        while k < t.size:
            k = self._window(t, b, s, k, min(t.size, k + _WINDOW), out)
        self.tail = np.concatenate([self.tail, b[-TAIL:]])[-TAIL:]
        return out

    def _block_at(self, start: int, t: int) -> Block:
        """The block of length ``tc.block_ns`` from ``start`` that holds time t."""
        n = max(0, (t - start) // self.tc.block_ns)
        return Block(start + n * self.tc.block_ns, start + (n + 1) * self.tc.block_ns)

    # ------------------------------------------------------------------ blocks
    def _close(self, t_next: int | None) -> None:
        """The current block is over (a sample at or past its end came, or the stream ended)."""
        blk = cast(Block, self.block)
        if blk.crossings:
            self._update_period(blk.crossings)
        tc, period, end = self.tc, self.period, blk.end
        self.th = self.win.push(
            blk, tc, period, end - self.opening.seg_start >= tc.settle_ns and period == period
        )  # (settled)
        if t_next is None:
            self.block = None
        else:  # the block of the new length from this one's end that holds t_next
            n, size = (t_next - end) // tc.block_ns, tc.block_ns
            self.block = Block(end + n * size, end + (n + 1) * size) if n > 0 else Block(end, end + size)

    def _update_period(self, crossings: list[int]) -> None:
        if self.cfg.period > 0 or not crossings:
            return
        self.crossings = (self.crossings + crossings)[-6:]
        if len(self.crossings) < 3:
            return
        first = math.isnan(self.period)
        self.period = median_interval(self.crossings) * 1e-9
        self.tc = self._constants(self.period, cast(int, self.opening.dt))
        if first:
            self.sticks.revise(self.opening.seg_start, self.tc.settle_ns, self.tc.min_stick_ns, self.tc.min_slip_ns)

    def _constants(self, period: float, dt: int) -> TimeConstants:
        """``cfg.constants``, remembered: a measured period is a median of stamp intervals, so
        the same few values come back again and again."""
        return _constants(self.cfg, period, dt)

    @property
    def _tmo(self) -> int:
        """The gap [ns] beyond which a new stream starts."""
        return int(round(self.cfg.timeout * 1e9))

    def _end_stream(self) -> None:
        if self.opening.pending is not None:  # a stream of one sample: nothing to detect in it
            self.opening.pending = None
        if self.block is not None:
            self._close(None)
        self.sticks.close()
        self._new_stream()

    def finish(self, stuck: np.ndarray | None = None) -> DetectorResult:
        """Close the last block and an open stick phase; everything found."""
        self._end_stream()
        return DetectorResult(
            np.zeros(0, bool) if stuck is None else stuck,
            list(self.phases),
            list(self.cycles),
            list(self.events),
            list(self.stats),
        )


class StreamingDetector(BatchDetector):
    """One sample at a time (the live node): ``step(t_ns, bit_speed, surface_speed)``; new
    events appear in ``events``. The same detector as the batch face: samples are gathered and
    fed in small chunks (``BUFFER`` samples or ``BUFFER_S`` of stream time, whichever comes
    first), which gives the same results as any other chunking at a fraction of the cost per
    sample; an event is therefore seen at most that much later. ``flush`` feeds what waits (the
    node's timer calls it, so a stalled input delays nothing)."""

    BUFFER = 16
    BUFFER_S = 0.1
    # window statistics kept: a live reader needs only the newest (a block's, every 1/8 period or 32
    # samples); kept all, they grew by ~30 a second at 1 kHz, ~500 MB a day
    KEPT_STATS = 4096

    def __init__(self, cfg: DetectorConfig | None = None) -> None:
        super().__init__(cfg)
        self._buf: list[tuple[int, float, float]] = []

    def step(self, t_ns: int, bit_speed: float, surface_speed: float) -> None:
        self._buf.append((int(t_ns), float(bit_speed), float(surface_speed)))
        if len(self._buf) >= self.BUFFER or self._buf[-1][0] - self._buf[0][0] >= self.BUFFER_S * 1e9:
            self.flush()

    def flush(self) -> None:
        if self._buf:
            t, b, s = zip(*self._buf)
            self._buf = []
            self.feed(np.array(t, dtype=np.int64), np.array(b), np.array(s))
            if len(self.stats) > 2 * self.KEPT_STATS:
                del self.stats[: -self.KEPT_STATS]  # in place: the classifier appends to this list

    def finish(self, stuck: np.ndarray | None = None) -> DetectorResult:
        self.flush()
        return super().finish(stuck)

    def result(self, stuck: np.ndarray | None = None) -> DetectorResult:
        self.flush()
        return DetectorResult(
            np.zeros(0, bool) if stuck is None else stuck,
            list(self.phases),
            list(self.cycles),
            list(self.events),
            list(self.stats),
        )


def detect(
    t_ns: np.ndarray, bit_speed: np.ndarray, surface_speed: np.ndarray, cfg: DetectorConfig | None = None
) -> DetectorResult:
    """The detector over whole arrays (NaN samples ignored)."""
    det = BatchDetector(cfg)
    stuck = det.feed(t_ns, bit_speed, surface_speed)
    return det.finish(stuck)
