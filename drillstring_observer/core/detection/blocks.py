"""The detector's walk through a window of samples, block by block (``BlockWalker``, the
part of ``BatchDetector`` that runs once a block; the detector's docstring says how).

Mixed into ``BatchDetector``, whose state it uses: ``block`` (the open ``Block``), ``th``
(its ``Thresholds``), ``sticks``, ``tc``, ``win``, ``opening``, ``period``, ``high`` and
``tail``, and its ``_close``/``_block_at``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from drillstring_observer.core.detection.config import TimeConstants
from drillstring_observer.core.detection.phases import StickPhases, hysteresis, runs_of
from drillstring_observer.core.detection.running_median import causal_median
from drillstring_observer.core.detection.window import Block, Classifier, Thresholds, band_crossings

TAIL = 64  # raw samples kept for the running median across chunks (> MAX_MEDIAN)


@dataclass
class Opening:
    """A stream's start: its first stamp [ns] and first interval [ns] (which size its blocks), and
    its first samples held until that interval is known (None then)."""

    seg_start: int = 0  # read only once the first interval set it, with dt
    dt: int | None = None
    pending: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None


class BlockWalker:
    """Samples p..q of a stream block by block (``_window``, ``_walk``): the steady blocks in
    a few comparisons, the others sample by sample (``_samples``)."""

    # the detector's state and methods this walk uses (annotations only: BatchDetector sets and defines them)
    block: Block | None
    th: Thresholds
    sticks: StickPhases
    tc: TimeConstants
    win: Classifier
    opening: Opening
    period: float
    high: bool
    tail: np.ndarray
    _close: Callable[[int | None], None]
    _block_at: Callable[[int, int], Block]

    def _window(self, t: np.ndarray, b: np.ndarray, s: np.ndarray, p: int, q: int, out: np.ndarray) -> int:
        """Samples p..q of a stream, block by block: their running medians, block edges and
        extremes at once for as long as the block length and median width stay; returns where
        it stopped (q, or the first sample of a block with other constants)."""
        if self.block is None:
            self.block = self._block_at(self.opening.seg_start, int(t[p]))
        elif t[p] >= self.block.end:
            self._close(int(t[p]))
        tc, med = self.tc, self._medians(b, p, q)
        tw = t[p:q]
        cell = (tw - self.block.start) // tc.block_ns
        edges = [0, *(np.flatnonzero(cell[1:] != cell[:-1]) + 1).tolist(), q - p]
        lo = np.minimum.reduceat(med, edges[:-1]).tolist()
        hi = np.maximum.reduceat(med, edges[:-1]).tolist()
        tl, medl, sl = tw.tolist(), med.tolist(), np.abs(s[p:q]).tolist()
        stop = self._walk(tl, med, medl, sl, edges, lo, hi, out, p, tc)
        return q if stop is None else p + stop

    def _walk(
        self,
        tl: list,
        med: np.ndarray,
        medl: list,
        sl: list,
        edges: list,
        lo: list,
        hi: list,
        out: np.ndarray,
        p: int,
        tc0: TimeConstants,
    ) -> int | None:
        """The window's blocks in turn (edges: their first samples; lo, hi: their extremes): each
        closed (``_close``, or ``_close_plain`` when no band crossing may change the period), then taken
        as steady in a few comparisons (``_steady``, in line, and ``_take_steady``) or sample by sample
        (``_samples``). The thresholds stay a tuple (enter, exit, level, band) until ``_samples`` needs them.
        Returns None, or the first sample of a block with another block length or median width."""
        sticks, blk, t0, fresh = self.sticks, cast(Block, self.block), self.th, False
        th = (t0.enter, t0.exit, t0.level, t0.band)
        tc, seg, nb = self.tc, self.opening.seg_start, len(edges) - 1
        enter: float | None  # None: the block is not steady
        for j in range(nb):
            i0, i1 = edges[j], edges[j + 1]
            if j and blk.crossings:  # the period may change: the full close
                self._close(tl[i0])
                tc, blk, t = self.tc, cast(Block, self.block), self.th
                th, fresh = (t.enter, t.exit, t.level, t.band), False
                if tc is not tc0 and (tc.block_ns, tc.median) != (tc0.block_ns, tc0.median):
                    return i0
            elif j:  # the period stays: the plain close
                th, blk = self._close_plain(blk, tc, seg, tl[i0])
                fresh = True
            a, z, enter, exit_ = lo[j], hi[j], th[0], th[1]
            if enter == enter and sticks.turned and a != 0.0 and z != 0.0 and tl[i0] >= seg + tc.settle_ns:  # _steady
                if not sticks.in_phase and (a > exit_ or (z <= exit_ and not sticks.stuck and a >= enter)):
                    blk.parts.append((medl[i0:i1], sl[i0:i1], ()))
                    sticks.stuck = False
                elif z <= exit_ and sticks.stuck and sticks.confirmed:
                    m = medl[i0:i1]
                    blk.parts.append((m, sl[i0:i1], [x * x for x in m]))
                    blk.stuck += i1 - i0
                    blk.stopped = True
                    out[p + i0 : p + i1] = True
                else:
                    enter = None
            else:
                enter = None
            if enter is None:  # not steady: sample by sample
                if fresh:
                    self.th, fresh = Thresholds(*th), False
                self._samples(tl[i0:i1], med[i0:i1], medl[i0:i1], sl[i0:i1], a, z, out[p + i0 : p + i1])
                continue
            self._take_steady(blk, sticks, th, tl, medl, i0, i1, a, z)
        if fresh:
            self.th = Thresholds(*th)
        return None

    def _close_plain(
        self, blk: Block, tc: TimeConstants, seg: int, t_next: int
    ) -> tuple[tuple[float, float, float, float], Block]:
        """``_close`` of a block without band crossings (the period stays): its sums to the classifier
        (``Classifier.add``) and the next block of its length, the one that holds t_next (ns), made
        ``self.block``; returns the next block's thresholds as the tuple (enter, exit, level, band) and it."""
        parts, end, period, size = blk.parts, blk.end, self.period, tc.block_ns
        b, s, sq = parts[0] if len(parts) == 1 else ([x for part in parts for x in part[k]] for k in range(3))
        fsum = math.fsum
        th = self.win.add(
            blk.count,
            fsum(b),
            fsum(s),
            fsum(sq) if sq else 0.0,
            len(sq),
            blk.stuck,
            blk.stopped,
            blk.bmin,
            blk.bmax,
            blk.start,
            end,
            tc,
            period,
            end - seg >= tc.settle_ns and period == period,
        )
        k = (t_next - end) // size
        self.block = blk = Block(end + k * size, end + (k + 1) * size) if k > 0 else Block(end, end + size)
        return th, blk

    def _take_steady(
        self,
        blk: Block,
        sticks: StickPhases,
        th: tuple[float, float, float, float],
        tl: list,
        medl: list,
        i0: int,
        i1: int,
        a: float,
        z: float,
    ) -> None:
        """A steady block's samples i0..i1 (a, z: the extremes of their running medians) taken at once: the
        band crossings when the band state may change, the block's count and extremes, the stick phases'
        extremes and last sample time (th: the thresholds' tuple)."""
        if (a < th[2] - th[3]) if self.high else (z > th[2] + th[3]):  # the band state may change
            self.high = band_crossings(tl[i0:i1], medl[i0:i1], self.high, th[2] + th[3], th[2] - th[3], blk.crossings)
        blk.count += i1 - i0
        x = blk.bmax
        blk.bmax = z if z > x else x  # max(bmax, z), without the builtin's cost
        x, y = blk.bmin, sticks.lo
        blk.bmin, sticks.lo = (a if a < x else x), (a if a < y else y)
        x = sticks.hi
        sticks.hi = z if z > x else x
        sticks.t_last = tl[i1 - 1]

    def _medians(self, b: np.ndarray, p: int, q: int) -> np.ndarray:
        """Causal running median of ``tc.median`` samples over b[p:q] (the raw samples before
        p carried: the width is at most ``MAX_MEDIAN`` < ``TAIL``, so the last ``TAIL`` hold
        every earlier sample a window needs); a sample with fewer earlier samples in its
        stream than the width is taken raw."""
        prev = b[max(0, p - TAIL) : p]
        if prev.size < TAIL and self.tail.size:
            prev = np.concatenate([self.tail, prev])[-TAIL:]
        return causal_median(prev, b[p:q], self.tc.median)

    def _samples(
        self, t: list[int], med: np.ndarray, medl: list, sl: list, lo: float, hi: float, out: np.ndarray
    ) -> None:
        """Samples inside the current block, in order (t ns; ``med``: their running median, also
        as the list ``medl``; ``sl``: |surface speed|; lo, hi: the extremes of med); their stick
        state into ``out``."""
        blk, th, tc, n = cast(Block, self.block), self.th, self.tc, len(medl)
        runs: Sequence[tuple[int, int, bool, float | None, float | None]]  # (extremes None: left to walk_runs)
        if lo == 0.0 or hi == 0.0:  # a signed zero may be either: the extremes as the part's own reduction
            lo, hi = float(med.min()), float(med.max())
        if not th.ready:
            runs, self.high, exit_ = [(0, n, False, lo, hi)], False, math.inf
        else:
            exit_ = th.exit
            if t[0] < self.opening.seg_start + tc.settle_ns:
                settling = (
                    np.asarray(t) < self.opening.seg_start + tc.settle_ns
                )  # (while the period is unknown, revised later)
                runs = runs_of(
                    hysteresis((med < th.enter) & ~settling, (med > th.exit) | settling, self.sticks.stuck), med
                )
            elif lo > exit_ or (hi <= exit_ and not self.sticks.stuck and lo >= th.enter):  # settled (the common case)
                runs = [(0, n, False, lo, hi)]  # above exit, or below it and never below enter
            elif hi <= exit_ and self.sticks.stuck:
                runs = [(0, n, True, lo, hi)]
            else:
                runs = self._stuck_runs(medl, med)
            if (lo < th.bottom) if self.high else (hi > th.top):  # the band state may change
                self.high = band_crossings(t, medl, self.high, th.top, th.bottom, blk.crossings)
        bs = medl if runs[0][3] is None else med  # (the runs' extremes left to walk_runs: no zero in the block)
        blk.stopped |= self.sticks.walk_runs(t, bs, runs, exit_, tc.min_stick_ns, tc.min_slip_ns, lo, hi)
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

    def _stuck_runs(self, medl: list, med: np.ndarray) -> list[tuple[int, int, bool, float | None, float | None]]:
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
        lazy = 0.0 not in medl  # no signed zero: the runs' extremes as walk_runs needs them, from the block's
        if not cuts:
            return [(0, n, first, None, None) if lazy else (0, n, first, float(med.min()), float(med.max()))]
        starts = [0, *cuts]
        if lazy:
            return [(i0, i1, first ^ (k & 1 == 1), None, None) for k, (i0, i1) in enumerate(zip(starts, [*cuts, n]))]
        lows, highs = np.minimum.reduceat(med, starts).tolist(), np.maximum.reduceat(med, starts).tolist()
        return [
            (i0, i1, first ^ (k & 1 == 1), a, b)
            for k, (i0, i1, a, b) in enumerate(zip(starts, [*cuts, n], lows, highs))
        ]

    def _crossings(self, t: list[int], medl: list) -> None:
        """Upward crossings of the band around the mean speed in the block's samples."""
        th = self.th
        self.high = band_crossings(t, medl, self.high, th.top, th.bottom, cast(Block, self.block).crossings)
