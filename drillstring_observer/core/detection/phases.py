"""Stick phases and cycles from the per-sample stick state (times in integer ns).

A stop (the filtered bit speed below ``enter``, hysteresis up to ``exit``) becomes a stick
phase once it has lasted ``min_stick``; it ends when the speed has stayed above ``exit`` for
``min_slip`` (a shorter rise is estimation noise: the phase goes on). The bit must have turned
first: the wind-up from rest, when the string twists up before the bit ever moves, is not a
stick phase. A cycle runs from one stick phase's start to the next.
"""

from __future__ import annotations

import math
from bisect import bisect_left

import numpy as np

from drillstring_observer.core.detection.records import Cycle


def hysteresis(enter_mask: np.ndarray, exit_mask: np.ndarray, init: bool = False) -> np.ndarray:
    """State per sample: True after an enter sample, until an exit sample (exit wins);
    ``init`` before the first of either."""
    if exit_mask.all():  # the common blocks first: no change of state inside them
        return np.zeros(exit_mask.size, dtype=bool)
    if not exit_mask.any():
        if enter_mask.all():
            return np.ones(enter_mask.size, dtype=bool)
        if not enter_mask.any():
            return np.full(enter_mask.size, init, dtype=bool)
    mark = np.where(exit_mask, -1, np.where(enter_mask, 1, 0))
    idx = np.where(mark != 0, np.arange(mark.size), -1)
    last = np.maximum.accumulate(idx) if idx.size else idx
    out = np.full(mark.size, init, dtype=bool)
    ok = last >= 0
    out[ok] = mark[last[ok]] == 1
    return out


def runs_of(stuck: np.ndarray, b: np.ndarray) -> list[tuple[int, int, bool, float, float]]:
    """The runs of equal stick state of a block's samples (first index, end index, stuck, min
    and max of b over the run), in order."""
    change = np.flatnonzero(stuck[1:] != stuck[:-1])
    if not change.size:  # one run: the whole block
        return [(0, stuck.size, bool(stuck[0]), float(b.min()), float(b.max()))]
    starts = np.concatenate(([0], change + 1))
    return list(
        zip(
            starts.tolist(),
            [*starts[1:].tolist(), stuck.size],
            stuck[starts].tolist(),
            np.minimum.reduceat(b, starts).tolist(),
            np.maximum.reduceat(b, starts).tolist(),
        )
    )


def _extremes(b: np.ndarray | list[float], i: int, j: int) -> tuple[float, float]:
    """min and max of b[i:j] (a list: one with no zero, whose extremes any reduction gives alike)."""
    if isinstance(b, list):
        part = b[i:j]
        return min(part), max(part)
    arr = b[i:j]
    return float(arr.min()), float(arr.max())


class StickPhases:
    """The stick-phase state machine, walked run by run of equal stick state."""

    def __init__(self) -> None:
        self.phases: list[tuple[float, float]] = []
        self.cycles: list[Cycle] = []
        self.reset()

    def reset(self) -> None:
        """A new stream: nothing open, the bit has not turned yet."""
        self.stuck = False
        self.turned = False
        self.in_phase = self.confirmed = self.releasing = False
        self.cand_start = self.release_t = 0
        self.cycle_start: int | None = None
        self.lo, self.hi = math.inf, -math.inf
        self.t_last: int | None = None

    def walk_runs(
        self,
        t: list[int],
        b: np.ndarray | list[float],
        runs,
        exit_: float,
        min_stick: int,
        min_slip: int,
        lo: float = math.nan,
        hi: float = math.nan,
    ) -> bool:
        """The samples (t ns, filtered speed b) of one block as runs of equal stick state
        (first index, end index, stuck, min and max of b, in order: ``runs_of``); True if a
        confirmed phase was open in them (the block counts as stopped). Runs whose extremes are
        None (b holds no zero: any grouping gives the same extremes; b may then be a list) take
        them from the block's, lo and hi, or from b at a confirmation."""
        if (
            len(runs) == 1 and self.turned and not self.in_phase and not runs[0][2]
        ):  # turning, no phase: the extremes only
            self._extend(*(runs[0][3:] if runs[0][3] is not None else (lo, hi)))
            self.stuck, self.t_last = False, t[-1]
            return False
        stopped = self.in_phase and self.confirmed
        lazy, since = runs[0][3] is None, 0  # lazy: b[since:] not yet in the cycle's extremes
        for i0, i1, st, a, z in runs:
            edge = i0 > 0 or st != self.stuck
            t0, tl = t[i0], t[i1 - 1]
            if not self.turned:
                self.turned = not st and (_extremes(b, i0, i1)[1] if lazy else z) > exit_
            elif st:
                if edge:
                    if self.releasing and t0 - self.release_t >= min_slip:
                        self._finalize(self.release_t)
                    self._stick_on(t0)
                if not self.confirmed and tl - self.cand_start >= min_stick:
                    j = bisect_left(t, self.cand_start + min_stick, i0, i1)
                    k = since if lazy else i0
                    self._extend(*_extremes(b, k, j + 1))
                    self._confirm()
                    since = j + 1
                    a, z = _extremes(b, j + 1, i1) if j + 1 < i1 and not lazy else (math.inf, -math.inf)
            else:
                if edge and self.in_phase:
                    self.releasing, self.release_t = True, t0
                if self.releasing and tl - self.release_t >= min_slip:
                    self._finalize(self.release_t)
            if not lazy:
                self._extend(a, z)
            stopped |= self.in_phase and self.confirmed
            self.stuck = st
        if lazy and since < len(t):
            self._extend(*((lo, hi) if since == 0 else _extremes(b, since, len(t))))
        self.t_last = t[-1]
        return stopped

    def _extend(self, lo: float, hi: float) -> None:
        x = self.lo
        self.lo = lo if lo < x else x  # min(self.lo, lo), without the builtin's cost
        x = self.hi
        self.hi = hi if hi > x else x

    def _stick_on(self, t: int) -> None:
        if self.releasing:
            self.releasing = False  # a noise excursion: the same phase goes on
        else:
            self.in_phase, self.confirmed, self.cand_start = True, False, t

    def _confirm(self) -> None:
        self.confirmed = True
        if self.cycle_start is not None:
            self.cycles.append(
                Cycle(self.cycle_start * 1e-9, (self.cand_start - self.cycle_start) * 1e-9, self.lo, self.hi)
            )
        self.cycle_start = self.cand_start
        self.lo, self.hi = math.inf, -math.inf

    def _finalize(self, end: int) -> None:
        if self.confirmed:
            self.phases.append((self.cand_start * 1e-9, end * 1e-9))
        self.in_phase = self.confirmed = self.releasing = False

    def close(self) -> None:
        """The stream ends: an open phase ends at its release (or the last sample)."""
        if self.in_phase and self.t_last is not None:
            self._finalize(self.release_t if self.releasing else self.t_last)

    def revise(self, since: int, settle: int, min_stick: int, min_slip: int) -> None:
        """The phases found since ``since`` (ns, a stream's start) with provisional constants,
        revised with the first real ones (the period became known): those starting within
        ``settle`` of the stream's start dropped (the observer's initial transient), the rest
        merged across gaps shorter than ``min_slip`` and kept if at least ``min_stick`` long;
        the cycles between them merged likewise."""
        first = since * 1e-9
        keep = [p for p in self.phases if p[0] < first]
        merged: list[list[float]] = []
        for a, b in (p for p in self.phases if p[0] >= first + settle * 1e-9):
            if merged and (a - merged[-1][1]) * 1e9 < min_slip:
                merged[-1][1] = b
            else:
                merged.append([a, b])
        mine = [(a, b) for a, b in merged if (b - a) * 1e9 >= min_stick]
        self.phases = keep + mine
        old = [c for c in self.cycles if c.start >= first]
        self.cycles = [c for c in self.cycles if c.start < first]
        starts = [a for a, _ in mine] + ([self.cand_start * 1e-9] if self.in_phase and self.confirmed else [])
        for a, b in zip(starts, starts[1:]):
            inside = [c for c in old if a - 1e-12 <= c.start < b - 1e-12]
            lo = min((c.min_bit_speed for c in inside), default=math.nan)
            hi = max((c.max_bit_speed for c in inside), default=math.nan)
            self.cycles.append(Cycle(a, b - a, lo, hi))
        self.cycle_start = int(round(starts[-1] * 1e9)) if starts else None
