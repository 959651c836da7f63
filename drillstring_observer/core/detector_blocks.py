"""The detector's walk through a window of samples, block by block (``BlockWalker``, the
part of ``BatchDetector`` that runs once a block; the detector's docstring says how).

Mixed into ``BatchDetector``, whose state it uses: ``block`` (the open ``Block``), ``th``
(its ``Thresholds``), ``sticks``, ``tc``, ``win``, ``seg_start``, ``period``, ``high`` and
``tail``, and its ``_close``/``_block_at``.
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.running_median import causal_median
from drillstring_observer.core.stick_phases import hysteresis, runs_of
from drillstring_observer.core.window import Block, Thresholds, band_crossings

TAIL = 64  # raw samples kept for the running median across chunks (> MAX_MEDIAN)


class BlockWalker:
    """Samples p..q of a stream block by block (``_window``): the steady blocks in a few
    comparisons (``_fused``, ``_steady``), the others sample by sample (``_samples``)."""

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
        p carried: the width is at most ``MAX_MEDIAN`` < ``TAIL``, so the last ``TAIL`` hold
        every earlier sample a window needs); a sample with fewer earlier samples in its
        stream than the width is taken raw."""
        prev = b[max(0, p - TAIL) : p]
        if prev.size < TAIL and self.tail.size:
            prev = np.concatenate([self.tail, prev])[-TAIL:]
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
