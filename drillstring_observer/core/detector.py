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
  (``DetectorConfig.constants``): blocks of 1/8 period, a one-period window, a half-period dwell,
  stops shorter than 5 % of a period ignored; floors from the sample interval.
* **Stick phases** (``stick_phases``): the filtered speed below ``enter`` (5 % of Ω̄t), until
  above ``exit`` (15 % of Ω̄t, raised to 3× the RMS speed seen during earlier stops so a noisy
  estimate's wiggles do not end a stop, at most 50 % of Ω̄t). Stops found before the period is
  first known are revised with its constants once it is.
* **Classes and events** (``window``): per block, from the last window.

A stamp gap longer than ``timeout`` (or a jump back) starts a new stream: its period and
thresholds are learnt again.

How it runs (the thresholds feed back from block to block, so blocks are taken in turn): a
window of up to ``_WINDOW`` samples gets its running medians, block edges and per-block
extremes at once, for as long as the block length and the median width stay (a period that
changes them ends the window at that block); then each block in turn, the steady ones
(turning above exit with no phase open, or stuck in a confirmed one: most of them) in a few
comparisons, the others walked run by run; the windows are classified in batches
(``Classifier.classify``) after each ``feed``. Every sum is ``math.fsum`` (exact), so the
grouping changes no bit.
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.detector_config import SEVERITIES, DetectorConfig, TimeConstants
from drillstring_observer.core.detector_records import Cycle, DetectorResult, Event, WindowStats, report_fields, report_values
from drillstring_observer.core.running_median import causal_median, median_interval
from drillstring_observer.core.stick_phases import StickPhases, hysteresis, runs_of
from drillstring_observer.core.window import Block, Classifier, Thresholds, band_crossings

__all__ = ["SEVERITIES", "BatchDetector", "Cycle", "DetectorConfig", "DetectorResult", "Event", "StreamingDetector",
           "WindowStats", "detect", "report_fields", "report_values"]

_TAIL = 64  # raw samples kept for the running median across chunks (> MAX_MEDIAN)
_WINDOW = 16384  # samples whose medians and block statistics are computed at once (bounded memory)


class BatchDetector:
    """``feed`` arrays (NaN samples ignored), ``finish`` for everything found."""

    def __init__(self, cfg: DetectorConfig | None = None) -> None:
        self.cfg = cfg or DetectorConfig()
        self._tmo = int(round(self.cfg.timeout * 1e9))
        self._tcs: dict[tuple[float, int], TimeConstants] = {}
        self.sticks = StickPhases()
        self.events: list[Event] = []
        self.stats: list[WindowStats] = []
        self.t_prev: int | None = None
        self._classified_ns = 0  # of the streams ended
        self.win: Classifier | None = None
        self._new_stream()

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
        if self.win is not None:
            self.win.classify()
            self._classified_ns += self.win.classified_ns
        self.win = Classifier(self.cfg)
        self.win.events, self.win.stats = self.events, self.stats
        self.sticks.reset()
        self.seg_start: int | None = None
        self.dt: int | None = None
        self.period = self.cfg.period if self.cfg.period > 0 else math.nan
        self.crossings: list[int] = []
        self.block: Block | None = None
        self.th = Thresholds()
        self.high = False
        self.tail = np.zeros(0)
        self.tc = self.cfg.constants(self.period, 1)
        self.pending: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # a stream's first sample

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
            d = np.diff(t_ns[idx[i:]])
            bad = np.flatnonzero((d <= 0) | (d > self._tmo))
            j = i + 1 + (int(bad[0]) if bad.size else d.size)  # a run of increasing stamps without a gap
            sel = idx[i:j]
            out[sel] = self._run(t_ns[sel], b[sel], s[sel])
            self.t_prev = int(t_ns[sel[-1]])
            i = j
        self.win.classify()
        return out

    def _run(self, t: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Samples of one stream in time order: block by block."""
        if self.dt is None:  # the first interval of a stream sizes its blocks: wait for it
            if self.pending is not None:
                n0 = self.pending[0].size
                t, b, s = (np.concatenate([p, x]) for p, x in zip(self.pending, (t, b, s)))
                return self._run_sized(t, b, s)[n0:]
            if t.size < 2:
                self.pending = (t, b, s)
                return np.zeros(t.size, dtype=bool)
        return self._run_sized(t, b, s)

    def _run_sized(self, t: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
        out = np.zeros(t.size, dtype=bool)
        if self.dt is None:
            self.seg_start, self.dt, self.pending = int(t[0]), max(int(t[1] - t[0]), 1), None
            self.tc = self.cfg.constants(self.period, self.dt)
        k = 0
        while k < t.size:
            k = self._window(t, b, s, k, min(t.size, k + _WINDOW), out)
        self.tail = np.concatenate([self.tail, b[-_TAIL:]])[-_TAIL:]
        return out

    def _block_at(self, start: int, t: int) -> Block:
        """The block of length ``tc.block_ns`` from ``start`` that holds time t."""
        n = max(0, (t - start) // self.tc.block_ns)
        return Block(start + n * self.tc.block_ns, start + (n + 1) * self.tc.block_ns)

    def _window(self, t: np.ndarray, b: np.ndarray, s: np.ndarray, p: int, q: int, out: np.ndarray) -> int:
        """Samples p..q of a stream, block by block: their running medians, block edges and
        extremes at once for as long as the block length and median width stay; returns where
        it stopped (q, or the first sample of a block with other constants)."""
        if self.block is None:
            self.block = self._block_at(self.seg_start, int(t[p]))
        elif t[p] >= self.block.end:
            self._close(int(t[p]))
        tc, med = self.tc, self._medians(b, p, q)
        tw = t[p:q]
        cell = (tw - self.block.start) // tc.block_ns
        edges = [0, *(np.flatnonzero(cell[1:] != cell[:-1]) + 1).tolist(), q - p]
        lo = np.minimum.reduceat(med, edges[:-1]).tolist()
        hi = np.maximum.reduceat(med, edges[:-1]).tolist()
        tl, medl, sl = tw.tolist(), med.tolist(), np.abs(s[p:q]).tolist()
        j, nb, opened = 0, len(edges) - 1, False
        while j < nb:
            i0, i1 = edges[j], edges[j + 1]
            if not opened:  # (opened: the block before closed by _fused, and this one found not steady)
                if j:
                    self._close(tl[i0])
                    if self.tc is not tc and (self.tc.block_ns, self.tc.median) != (tc.block_ns, tc.median):
                        return p + i0
                opened = not self._steady(tl, medl, sl, i0, i1, lo[j], hi[j], out, p)
            if opened:
                self._samples(tl[i0:i1], med[i0:i1], medl[i0:i1], sl[i0:i1], lo[j], hi[j], out[p + i0 : p + i1])
            j, opened = self._fused(tl, medl, sl, edges, lo, hi, j + 1, out, p)
        return q

    def _fused(self, tl: list, medl: list, sl: list, edges: list, lo: list, hi: list, j: int, out: np.ndarray,
               p: int) -> tuple[int, bool]:
        """``_close`` and ``_steady`` of blocks j, j+1, ... of the window in one loop, the open
        block and the thresholds as local values, for as long as each block closes without a
        band crossing (the period, hence the constants, stay) and the next is steady. Returns
        the next block and whether it is opened already (the one before closed; not steady)."""
        blk, nb = self.block, len(edges) - 1
        if j >= nb or blk.crossings:
            return j, False
        sticks, tc, add, period, seg, fsum = self.sticks, self.tc, self.win.add, self.period, self.seg_start, math.fsum
        size, settle_ns, known = tc.block_ns, tc.settle_ns, self.period == self.period
        start, end, n, nst, stopped, bmin, bmax = blk.start, blk.end, blk.count, blk.stuck, blk.stopped, blk.bmin, blk.bmax
        b, s, sq = ([x for part in blk.parts for x in part[k]] for k in range(3)) if len(blk.parts) > 1 else blk.parts[0]
        high, stuck, slo, shi, cross = self.high, sticks.stuck, sticks.lo, sticks.hi, []
        free, held = not sticks.in_phase, sticks.stuck and sticks.confirmed and sticks.in_phase
        while True:  # close the open block, then block j: steady, or the loop ends
            i0, i1 = edges[j], edges[j + 1]
            th = add(n, fsum(b), fsum(s), fsum(sq) if sq else 0.0, len(sq), nst, stopped, bmin, bmax, start, end, tc, period,
                     end - seg >= settle_ns and known)
            k = (tl[i0] - end) // size
            start, end = (end + k * size, end + (k + 1) * size) if k > 0 else (end, end + size)
            enter, exit_, a, z = th[0], th[1], lo[j], hi[j]
            if not (enter == enter and sticks.turned and a != 0.0 and z != 0.0 and tl[i0] >= seg + settle_ns):
                break
            if free and (a > exit_ or (z <= exit_ and not stuck and a >= enter)):
                b, s, sq, nst, stopped, stuck = medl[i0:i1], sl[i0:i1], (), 0, False, False
            elif held and z <= exit_ and stuck:
                b = medl[i0:i1]
                s, sq, nst, stopped = sl[i0:i1], [x * x for x in b], i1 - i0, True
                out[p + i0 : p + i1] = True
            else:
                break
            n, bmin, bmax = i1 - i0, a, z  # (a fresh block's extremes: min(inf, a), max(-inf, z))
            slo, shi = (a if a < slo else slo), (z if z > shi else shi)
            if (a < th[2] - th[3]) if high else (z > th[2] + th[3]):  # the band state may change
                high = band_crossings(tl[i0:i1], b, high, th[2] + th[3], th[2] - th[3], cross)
            sticks.t_last = tl[i1 - 1]
            j += 1
            if j >= nb or cross:
                break
        opened = j < nb and not cross
        self.block = blk = Block(start, end)
        if not opened:  # block j - 1 fed, open
            blk.count, blk.stuck, blk.stopped, blk.bmin, blk.bmax, blk.crossings = n, nst, stopped, bmin, bmax, cross
            blk.parts.append((b, s, sq))
        self.th, self.high, sticks.stuck, sticks.lo, sticks.hi = Thresholds(*th), high, stuck, slo, shi
        return j, opened

    def _steady(self, tl: list, medl: list, sl: list, i0: int, i1: int, a: float, z: float, out: np.ndarray, p: int) -> bool:
        """The common blocks, as ``_samples`` would take them, at a fraction of the cost: settled,
        and either turning (above exit, or never below enter) with no stick phase open, or stuck
        below exit in a confirmed one (samples i0..i1 of the window; a, z their extremes).
        False: not such a block, nothing done. (``x if x < y else y`` is ``min(y, x)``.)"""
        th, sticks = self.th, self.sticks
        if not (th.ready and sticks.turned and a != 0.0 and z != 0.0 and tl[i0] >= self.seg_start + self.tc.settle_ns):
            return False  # (a signed zero: as _samples takes it)
        blk = self.block
        exit_ = th.exit
        if not sticks.in_phase and (a > exit_ or (z <= exit_ and not sticks.stuck and a >= th.enter)):
            blk.parts.append((medl[i0:i1], sl[i0:i1], ()))
            sticks.stuck = False
        elif z <= exit_ and sticks.stuck and sticks.confirmed:
            m = medl[i0:i1]
            blk.parts.append((m, sl[i0:i1], [x * x for x in m]))
            blk.stuck += i1 - i0
            blk.stopped = True
            out[p + i0 : p + i1] = True
        else:
            return False
        if (a < th.bottom) if self.high else (z > th.top):  # the band state may change
            self._crossings(tl[i0:i1], medl[i0:i1])
        blk.count += i1 - i0
        x = blk.bmax
        blk.bmax = z if z > x else x
        x = blk.bmin
        blk.bmin = a if a < x else x
        x = sticks.lo
        sticks.lo = a if a < x else x
        x = sticks.hi
        sticks.hi = z if z > x else x
        sticks.t_last = tl[i1 - 1]
        return True

    def _medians(self, b: np.ndarray, p: int, q: int) -> np.ndarray:
        """Causal running median of ``tc.median`` samples over b[p:q] (the raw samples before
        p carried: the width is at most ``MAX_MEDIAN`` < ``_TAIL``, so the last ``_TAIL`` hold
        every earlier sample a window needs); a sample with fewer earlier samples in its
        stream than the width is taken raw."""
        prev = b[max(0, p - _TAIL) : p]
        if prev.size < _TAIL and self.tail.size:
            prev = np.concatenate([self.tail, prev])[-_TAIL:]
        return causal_median(prev, b[p:q], self.tc.median)

    def _samples(self, t: list[int], med: np.ndarray, medl: list, sl: list, lo: float, hi: float, out: np.ndarray) -> None:
        """Samples inside the current block, in order (t ns; ``med``: their running median, also
        as the list ``medl``; ``sl``: |surface speed|; lo, hi: the extremes of med); their stick
        state into ``out``."""
        blk, th, tc, n = self.block, self.th, self.tc, len(medl)
        if lo == 0.0 or hi == 0.0:  # a signed zero may be either: the extremes as the part's own reduction
            lo, hi = float(med.min()), float(med.max())
        if not th.ready:
            runs, self.high, exit_ = [(0, n, False, lo, hi)], False, math.inf
        else:
            exit_ = th.exit
            if t[0] < self.seg_start + tc.settle_ns:
                settling = np.asarray(t) < self.seg_start + tc.settle_ns  # (while the period is unknown, revised later)
                runs = runs_of(hysteresis((med < th.enter) & ~settling, (med > th.exit) | settling, self.sticks.stuck), med)
            elif lo > exit_ or (hi <= exit_ and not self.sticks.stuck and lo >= th.enter):  # settled (the common case)
                runs = [(0, n, False, lo, hi)]  # above exit, or below it and never below enter
            elif hi <= exit_ and self.sticks.stuck:
                runs = [(0, n, True, lo, hi)]
            else:
                runs = self._stuck_runs(medl, med)
            if (lo < th.bottom) if self.high else (hi > th.top):  # the band state may change
                self.high = band_crossings(t, medl, self.high, th.top, th.bottom, blk.crossings)
        blk.stopped |= self.sticks.walk_runs(t, med, runs, exit_, tc.min_stick_ns, tc.min_slip_ns, lo, hi)
        sq: list[float] = []  # stop speeds²: the estimate's (or sensor's) noise at rest
        for i0, i1, st, _, _ in runs:
            if st:
                out[i0:i1] = True
                sq += [x * x for x in medl[i0:i1]]
        blk.parts.append((medl, sl, sq))
        blk.count += n
        blk.stuck += len(sq)
        x = blk.bmax
        blk.bmax = hi if hi > x else x  # max(bmax, hi)
        x = blk.bmin
        blk.bmin = lo if lo < x else x

    def _stuck_runs(self, medl: list, med: np.ndarray) -> list[tuple[int, int, bool, float, float]]:
        """The stick hysteresis over a settled block's samples, as runs of equal state (``runs_of``)."""
        th, n, st = self.th, len(medl), self.sticks.stuck
        enter, exit_, first, cuts = th.enter, th.exit, st, []
        for i, x in enumerate(medl):
            if st:
                if x > exit_:
                    st = False
                    cuts.append(i)
            elif x < enter:
                st = True
                cuts.append(i)
        if cuts and cuts[0] == 0:
            first, cuts = not first, cuts[1:]
        if not cuts:
            return [(0, n, first, float(med.min()), float(med.max()))]
        starts = [0, *cuts]
        if 0.0 not in medl:  # no signed zero: the runs' extremes as walk_runs needs them, from the block's
            return [(i0, i1, first ^ (k & 1 == 1), None, None) for k, (i0, i1) in enumerate(zip(starts, [*cuts, n]))]
        lows, highs = np.minimum.reduceat(med, starts).tolist(), np.maximum.reduceat(med, starts).tolist()
        return [(i0, i1, first ^ (k & 1 == 1), a, b) for k, (i0, i1, a, b) in enumerate(zip(starts, [*cuts, n], lows, highs))]

    def _crossings(self, t: list[int], medl: list) -> None:
        """Upward crossings of the band around the mean speed in the block's samples."""
        th = self.th
        self.high = band_crossings(t, medl, self.high, th.top, th.bottom, self.block.crossings)

    # ------------------------------------------------------------------ blocks
    def _close(self, t_next: int | None) -> None:
        """The current block is over (a sample at or past its end came, or the stream ended)."""
        blk = self.block
        if blk.crossings:
            self._update_period(blk.crossings)
        tc, period, end = self.tc, self.period, blk.end
        self.th = self.win.push(blk, tc, period, end - self.seg_start >= tc.settle_ns and period == period)  # (settled)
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
        self.tc = self._constants(self.period, self.dt)
        if first:
            self.sticks.revise(self.seg_start, self.tc.settle_ns, self.tc.min_stick_ns, self.tc.min_slip_ns)

    def _constants(self, period: float, dt: int) -> TimeConstants:
        """``cfg.constants``, remembered: a measured period is a median of stamp intervals, so
        the same few values come back again and again."""
        tc = self._tcs.get((period, dt))
        if tc is None:
            if len(self._tcs) > 4096:
                self._tcs.clear()
            tc = self._tcs[period, dt] = self.cfg.constants(period, dt)
        return tc

    def _end_stream(self) -> None:
        if self.pending is not None:  # a stream of one sample: nothing to detect in it
            self.pending = None
        if self.block is not None:
            self._close(None)
        self.sticks.close()
        self._new_stream()

    def finish(self, stuck: np.ndarray | None = None) -> DetectorResult:
        """Close the last block and an open stick phase; everything found."""
        self._end_stream()
        return DetectorResult(np.zeros(0, bool) if stuck is None else stuck, list(self.phases), list(self.cycles),
                              list(self.events), list(self.stats))


class StreamingDetector(BatchDetector):
    """One sample at a time (the live node): ``step(t_ns, bit_speed, surface_speed)``; new
    events appear in ``events``. The same detector as the batch face: samples are gathered and
    fed in small chunks (``BUFFER`` samples or ``BUFFER_S`` of stream time, whichever comes
    first), which gives the same results as any other chunking at a fraction of the cost per
    sample; an event is therefore seen at most that much later. ``flush`` feeds what waits (the
    node's timer calls it, so a stalled input delays nothing)."""

    BUFFER = 16
    BUFFER_S = 0.1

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

    def finish(self, stuck: np.ndarray | None = None) -> DetectorResult:
        self.flush()
        return super().finish(stuck)

    def result(self, stuck: np.ndarray | None = None) -> DetectorResult:
        self.flush()
        return DetectorResult(np.zeros(0, bool) if stuck is None else stuck, list(self.phases), list(self.cycles),
                              list(self.events), list(self.stats))


def detect(t_ns: np.ndarray, bit_speed: np.ndarray, surface_speed: np.ndarray, cfg: DetectorConfig | None = None) -> DetectorResult:
    """The detector over whole arrays (NaN samples ignored)."""
    det = BatchDetector(cfg)
    stuck = det.feed(t_ns, bit_speed, surface_speed)
    return det.finish(stuck)
