"""Blocks of samples and the classification of the last window of them.

A block is ``1/blocks_per_period`` of the stick-slip period (a power of two of the sample
interval, so it changes only when the period does by ~40 %). At each block's end the last
window (one period by default) is classified from its SSI and whether a confirmed stick phase
was open in it (its *cycle class*), and the thresholds for the next block are set from the last
four periods.

SSI (``metrics.ssi``): (max − min) / (2 · mean) of the filtered bit speed over the window, the
convention of Simulator4nDOF; 1 means the bit just reaches zero.

Severity (README, "Severity"): ``severe`` (the bit stops: full stick-slip) when SSI >=
``severe_ssi`` (1) and a stick phase lies in the window; ``mild`` (torsional oscillation
without stops) when SSI >= ``mild_ssi`` (0.5); otherwise ``none``. No class before the
stick-slip period is known in a stream (the bit has not been seen oscillating: the wind-up
from rest is not stick-slip), or while the top drive is slower than ``min_surface_speed``.
A cycle class is left only below ``release`` × its thresholds. The class reported (events,
``WindowStats.severity``) is the judged one (``judge``): it changes only once the new one has
held ``dwell_periods`` within the last ``judge_periods``.
"""

from __future__ import annotations

import math
from dataclasses import fields
from itertools import accumulate

import numpy as np

from drillstring_observer.core.detection.config import DetectorConfig, TimeConstants
from drillstring_observer.core.detection.judge import Judge
from drillstring_observer.core.detection.records import Event, WindowStats


class Block:
    """What the samples of one block add up to (filtered bit speed, |surface speed|)."""

    __slots__ = ("bmax", "bmin", "count", "crossings", "end", "parts", "start", "stopped", "stuck")

    def __init__(self, start: int, end: int) -> None:
        self.start, self.end = start, end  # ns
        self.count = 0
        self.stuck = 0  # samples below the stick hysteresis
        self.stopped = False  # a confirmed stick phase was open in the block
        self.bmax, self.bmin = -math.inf, math.inf
        self.crossings: list[int] = []  # upward crossings of the band, ns
        # per part fed: bit speeds, |surface speeds|, the speeds² of the samples below the stick hysteresis (the
        # estimate's noise at rest); summed when the block closes (math.fsum: exact whatever the chunking)
        self.parts: list[tuple[list, list, list | tuple]] = []

    def add(self, b: list[float], s: list[float], stop_sq: list[float]) -> None:
        self.parts.append((b, s, stop_sq))


class Thresholds:
    """The speeds (rad/s) that the next block's samples are compared with: a stop enters
    below ``enter`` and leaves above ``exit``; the band around the mean speed ``level`` is
    ``top`` = level + band and ``bottom`` = level - band. NaN (not ``ready``) before any."""

    __slots__ = ("band", "bottom", "enter", "exit", "level", "ready", "top")

    def __init__(
        self, enter: float = math.nan, exit: float = math.nan, level: float = math.nan, band: float = math.nan
    ) -> None:
        self.enter, self.exit, self.level, self.band = enter, exit, level, band
        self.top, self.bottom = level + band, level - band
        self.ready = not math.isnan(enter)


def band_crossings(t: list[int], b: list[float], high: bool, top: float, bottom: float, cross: list[int]) -> bool:
    """The upward crossings of the band (bottom, top) by the speeds b at times t (ns) appended
    to ``cross``; ``high``: above the band before the first sample. Returns it after the last."""
    for i, x in enumerate(b):
        if high:
            if x < bottom:
                high = False
        elif x > top:
            high = True
            cross.append(t[i])
    return high


_NONE = (math.nan, math.nan, math.nan, math.nan)


def _window_min(x: np.ndarray, a: np.ndarray, e: np.ndarray, op: np.ufunc) -> np.ndarray:
    """op (np.minimum or np.maximum) of x over each window [a, e) (e > a), by doubling: the
    reduction of the window's first 2^k and last 2^k values (k = floor(log2(e - a)))."""
    w = e - a
    out = x[a].copy()
    level, span = x, 1
    while True:
        pick = (w >= span) & (w < 2 * span)
        if pick.any():
            out[pick] = op(level[a[pick]], level[e[pick] - span])
        if not (w >= 2 * span).any():
            return out
        level, span = op(level[:-span], level[span:]), 2 * span


def window_columns(h: tuple[list, ...], starts: list[int], c0: int, e1: int) -> tuple[list, ...] | None:
    """The windows' sample counts, stuck shares, stop flags, min and max speeds with numpy (the
    blocks of hist ``h`` from each start to the block after it, the last ending at e1; c0 the
    earliest start), as the Python reductions give them; None when a block extreme is a zero
    (min/max return the first of -0.0 and 0.0, numpy either)."""
    count, _, _, _, _, stuck, stopped, bmin, bmax = h
    lo, hi = np.array(bmin[c0:e1]), np.array(bmax[c0:e1])
    if not (lo.all() and hi.all()):
        return None
    a = np.array(starts) - c0
    e = np.arange(e1 - c0 - a.size + 1, e1 - c0 + 1)
    pn, ps, pq = (np.concatenate(([0], np.cumsum(f[c0:e1], dtype=np.int64))) for f in (count, stuck, stopped))
    n = pn[e] - pn[a]
    return (
        n.tolist(),
        ((ps[e] - ps[a]) / n).tolist(),
        (pq[e] > pq[a]).tolist(),
        _window_min(lo, a, e, np.minimum).tolist(),
        _window_min(hi, a, e, np.maximum).tolist(),
    )


_STAT_FIELDS = tuple(f.name for f in fields(WindowStats))
_BATCH = 32  # windows classified at once with numpy (fewer: in Python, cheaper for the live node's few)
_FIELDS = ("count", "bsum", "ssum", "stop_sq", "stop_n", "stuck", "stopped", "bmin", "bmax")


class Classifier:
    """The window's class, with hysteresis and dwell; events when the reported class changes.

    The closed blocks are kept as one list per field (``hist``, in ``_FIELDS`` order), of
    which the last ``kept`` count: the blocks a deque of at most max(window, threshold
    blocks) would hold. ``push`` gives the next block's thresholds at once; the windows are
    classified in batches (``classify``: at the latest before the results are read)."""

    def __init__(self, cfg: DetectorConfig) -> None:
        self.cfg = cfg
        self.hist: tuple[list, ...] = tuple([] for _ in _FIELDS)
        self.todo: list[
            tuple[int, int, int, tuple[int, int, int], float, bool]
        ] = []  # per block to classify: window blocks, end, duration, (dwell, onset, judge ns), period, classify
        self.kept = 0
        self._k = self._n = self._q = 0  # the thresholds' last blocks: how many, their samples, their stop samples
        self._rms = 0.0  # that of the last call's stop speeds (valid when it had stops)
        self._th_cfg = (
            cfg.floor,
            cfg.enter_fraction,
            cfg.exit_fraction,
            cfg.exit_noise,
            cfg.exit_cap,
            cfg.crossing_band,
        )
        self.cycle = "none"  # the last window's own class (its release thresholds follow it)
        self.events: list[Event] = []
        self.judge = Judge(self.events)
        self.stats: list[WindowStats] = []
        self.classified_ns = 0  # the time of the windows classified (period known, settled)

    @property
    def severity(self) -> str:
        """The judged class."""
        return self.judge.severity

    def use_events(self, events: list[Event]) -> None:
        """Append the events to ``events`` (the detector's list over its streams)."""
        self.events = self.judge.events = events

    def push(self, blk: Block, tc: TimeConstants, period: float, classify: bool) -> Thresholds:
        """Close a block (it holds at least one sample); returns the thresholds for the next one."""
        parts = blk.parts  # the block's sums (math.fsum of its parts: exact whatever the chunking)
        if len(parts) == 1:
            b, s, q = parts[0]
        else:
            b, s, q = ([x for p in parts for x in p[k]] for k in range(3))
        blk.parts = []
        fsum = math.fsum
        return Thresholds(
            *self.add(
                blk.count,
                fsum(b),
                fsum(s),
                fsum(q) if q else 0.0,
                len(q),
                blk.stuck,
                blk.stopped,
                blk.bmin,
                blk.bmax,
                blk.start,
                blk.end,
                tc,
                period,
                classify,
            )
        )

    def add(
        self,
        n: int,
        bsum: float,
        ssum: float,
        sq: float,
        nq: int,
        stuck: int,
        stopped: bool,
        bmin: float,
        bmax: float,
        start: int,
        end: int,
        tc: TimeConstants,
        period: float,
        classify: bool,
    ) -> tuple[float, float, float, float]:
        """A closed block's figures (``push``: its samples, Σ bit speed, Σ |surface speed|, Σ and
        number of its stop speeds², stuck samples, stopped, extremes, start and end ns); the next
        block's (enter, exit, level, band)."""
        h = self.hist
        count, stop_n, ssums, sqs = h[0], h[4], h[2], h[3]
        count.append(n)
        h[1].append(bsum)
        ssums.append(ssum)
        sqs.append(sq)
        stop_n.append(nq)
        h[5].append(stuck)
        h[6].append(stopped)
        h[7].append(bmin)
        h[8].append(bmax)
        wb, tb = tc.window_blocks, tc.threshold_blocks
        m, kept = (wb if wb > tb else tb), self.kept + 1
        self.kept = kept = m if m < kept else kept
        need = (tc.dwell_ns, tc.onset_ns, tc.judge_ns)
        self.todo.append((wb if wb < kept else kept, end, end - start, need, period, classify))
        k = tb if tb < kept else kept  # the thresholds' blocks: the last k (their integer sums kept running)
        same = False  # the same stop speeds² as the last call's (a zero in, a zero out): its rms holds
        if k == self._k:
            self._n += n - count[-k - 1]
            self._q += nq - stop_n[-k - 1]
            same = sq == 0.0 and sqs[-k - 1] == 0.0 and nq == 0 and stop_n[-k - 1] == 0
        elif k == self._k + 1:
            self._n += n
            self._q += nq
        else:
            self._n, self._q = sum(count[-k:]), sum(stop_n[-k:])
        self._k = k
        if not self._n:
            return _NONE
        return self._thresholds(ssums, sqs, k, same)

    def _thresholds(self, ssums: list, sqs: list, k: int, same: bool) -> tuple[float, float, float, float]:
        """The next block's (enter, exit, level, band) from the last k blocks (``add``'s running sums; ``same``:
        the last call's stop speed rms holds)."""
        fsum = math.fsum
        # the thresholds from the mean speeds of these blocks and the speed seen during their confirmed stops:
        # enter = max(floor, enter_fraction Ω̄t), exit = max(min(max(2 floor, exit_fraction Ω̄t, enter + exit_noise
        # rms), exit_cap Ω̄t), 1.5 enter), band = crossing_band max(Ω̄t, floor); ``b if b > a else a`` is max(a, b)
        # exactly (NaN and signed zeros alike) at a fraction of the builtin's cost. The crossings are of the mean
        # surface speed: over cycles the bit turns as fast as the top (the twist stays bounded), and a noisy
        # estimate's own mean (or the wind-up's slow bit) would let its wiggles count as cycles.
        floor, ef, xf, noise, cap, band = self._th_cfg
        smean = fsum(ssums[-k:]) / self._n
        enter = ef * smean
        enter = enter if enter > floor else floor  # max(floor, enter_fraction * smean)
        exit_, x = 2.0 * floor, xf * smean
        exit_ = x if x > exit_ else exit_
        if self._q:
            if not same:
                self._rms = math.sqrt(fsum(sqs[-k:]) / self._q)
            x = enter + noise * self._rms
        else:
            x = enter + noise * 0.0
        exit_ = x if x > exit_ else exit_
        x = cap * smean
        exit_ = x if x < exit_ else exit_
        x = 1.5 * enter
        return enter, (x if x > exit_ else exit_), smean, band * (floor if floor > smean else smean)

    def classify(self) -> None:
        """Classify the windows of the blocks closed since the last call, in order."""
        todo, h = self.todo, self.hist
        if not todo:
            return
        count, bsum, ssum, _, _, stuck, stopped, bmin, bmax = h
        e1 = len(count)
        ends = range(e1 - len(todo) + 1, e1 + 1)  # end (exclusive) of each block's window in hist
        starts = [e - w[0] for e, w in zip(ends, todo)]
        c0 = min(starts)  # prefix sums of the integer fields from the earliest window start (a window
        # that grew with the period reaches further back than the batch's first one)
        cols = window_columns(h, starts, c0, e1) if len(todo) >= _BATCH else None
        if cols is None:
            pn, ps, pq = (list(accumulate(f[c0:e1], initial=0)) for f in (count, stuck, stopped))
            n = [pn[e - c0] - pn[a - c0] for a, e in zip(starts, ends)]
            share = [(ps[e - c0] - ps[a - c0]) / m for a, e, m in zip(starts, ends, n)]
            stop = [pq[e - c0] > pq[a - c0] for a, e in zip(starts, ends)]
            low = [min(bmin[a:e]) for a, e in zip(starts, ends)]
            top = [max(bmax[a:e]) for a, e in zip(starts, ends)]
        else:
            n, share, stop, low, top = cols
        fsum = math.fsum
        bmean = [fsum(bsum[a:e]) / m for a, e, m in zip(starts, ends, n)]
        smean = [fsum(ssum[a:e]) / m for a, e, m in zip(starts, ends, n)]
        floor = self.cfg.floor
        ssi = [(x - y) / (2.0 * (floor if floor > z else z)) for x, y, z in zip(top, low, bmean)]  # metrics.ssi
        self._severities(todo, ssi, share, low, top, bmean, smean, stop)
        self.todo = []
        keep = max(self.kept, max(w[0] for w in todo)) + 64
        if e1 > 2 * keep:
            for f in h:
                del f[:-keep]

    def _severities(
        self, todo: list, ssi: list, share: list, low: list, top: list, bmean: list, smean: list, stop: list
    ) -> None:
        """The class of each window in turn (hysteresis and dwell), its statistics and events."""
        cfg = self.cfg
        min_speed, append, new = cfg.min_surface_speed, self.stats.append, object.__new__
        severe, mild, release = cfg.severe_ssi, cfg.mild_ssi, cfg.release
        judge = self.judge
        for (_, t_end, dur, need, period, classify), x, f, lw, tp, bm, sm, sp in zip(
            todo, ssi, share, low, top, bmean, smean, stop
        ):
            if not classify or not sm >= min_speed:
                sev = "none"
            else:  # _level, inline
                cur = self.cycle
                if x >= severe * (release if cur == "severe" else 1.0) and sp:
                    sev = "severe"
                else:
                    sev = "mild" if x >= mild * (release if cur != "none" else 1.0) else "none"
            if classify:
                self.classified_ns += dur
            self.cycle = sev
            # a window the bit was stuck throughout (a long stop: the bit held, or the string stuck while the top
            # turns) is no evidence either way: it changes no class (it was "clear, none, stuck 100 %")
            if (sev != judge.severity or judge.held) and not (f >= 1.0 and sev == "none"):
                judge.block(sev, t_end, dur, need, (x, period, f, lw, tp))
            st = new(WindowStats)  # WindowStats(...) without the frozen dataclass's per-field setattr
            st.__dict__.update(
                zip(_STAT_FIELDS, (t_end * 1e-9, x, f, period, lw, tp, bm, sm, judge.severity, dur * 1e-9, sev))
            )
            append(st)
