"""Stick-slip detector on a bit-speed signal (estimated or measured), streaming and batch.

Definitions (SI units, times in s):

* **Stick phase**: the bit speed falls below ``enter`` and stays below ``exit``
  (hysteresis) for at least ``min_stick``; it ends when the speed stays above
  ``exit`` for ``min_slip`` (shorter excursions are estimation noise: merged). ``enter = max(floor, enter_fraction·Ω̄t)``
  and ``exit = max(2·floor, exit_fraction·Ω̄t)`` with Ω̄t the mean surface speed of
  the last window, so the threshold follows the driller's speed.
* **Cycle**: from one stick start to the next: period, min/max bit speed.
* **Window statistics** every ``block`` seconds over the last ``window`` seconds:
  SSI = (max Ωb − min Ωb)/(2·mean Ωb), stick fraction (share of samples stuck),
  dominant period (median interval between upward crossings of the window mean bit
  speed, with a hysteresis band of ±``crossing_band``·Ω̄t so sensor noise is not counted).
* **Severity**: ``severe`` when SSI >= ``severe_ssi`` (1: the bit stops) and the bit is
  stuck at least ``severe_stick_fraction`` (40 %) of the window; ``mild`` when
  SSI >= ``mild_ssi`` (0.5): torsional oscillation, or short stops; else ``none``.
  A class is left only when its thresholds are undercut by the factor ``release``
  (0.85), and a new class is reported once it has lasted ``dwell`` (3 s), so a value
  hovering at a threshold does not chatter. No classification
  while the top drive turns slower than ``min_surface_speed`` (not drilling).
* **Settling**: the first ``settle`` seconds after the stream starts or resumes after a gap
  are not used: the observer starts from an assumed steady rotation and needs about a second
  to converge, and its transient would count as stick-slip.
* **Events**: ``start`` (none → mild/severe), ``change`` (mild ↔ severe), ``clear`` (→ none),
  stamped at the end of the block where the window statistics changed class.

Streaming and batch run the same block logic (``_Window``) on block aggregates built
per sample (streaming) or with numpy (batch); sums use ``math.fsum`` in both, so the
two faces agree exactly.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from drillstring_sim.errors import ParameterError

SEVERITIES = ("none", "mild", "severe")


@dataclass(frozen=True)
class DetectorConfig:
    block: float = 0.5
    window: float = 20.0
    enter_fraction: float = 0.05
    exit_fraction: float = 0.15
    floor: float = 0.05
    min_stick: float = 0.2
    min_slip: float = 0.25  # s above `exit` that ends a stick phase (shorter: noise, merged)
    mild_ssi: float = 0.5
    severe_ssi: float = 1.0
    severe_stick_fraction: float = 0.4
    release: float = 0.85  # a class is left only below release × its entry thresholds
    dwell: float = 3.0  # s a new class must last before it is reported
    min_surface_speed: float = 0.3
    crossing_band: float = 0.25  # fraction of the window mean surface speed
    settle: float = 2.0  # s after the start of a stream (or a reset) whose samples are not used
    timeout: float = 1.0

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ParameterError(f"detector {name} must be a finite number >= 0, got {value!r}")
        if self.block <= 0 or self.window < self.block:
            raise ParameterError(f"detector needs block > 0 and window >= block, got block={self.block}, window={self.window}")
        if not self.enter_fraction < self.exit_fraction:
            raise ParameterError(
                f"detector enter_fraction must be < exit_fraction, got {self.enter_fraction} >= {self.exit_fraction}"
            )
        if not self.mild_ssi <= self.severe_ssi:
            raise ParameterError(f"detector mild_ssi must be <= severe_ssi, got {self.mild_ssi} > {self.severe_ssi}")
        if self.floor <= 0:
            raise ParameterError(f"detector floor must be > 0, got {self.floor}")

    @property
    def blocks_per_window(self) -> int:
        return max(1, int(round(self.window / self.block)))


@dataclass(frozen=True)
class Event:
    time: float
    kind: str  # start | change | clear
    severity: str
    ssi: float
    period: float
    stick_fraction: float
    min_bit_speed: float
    max_bit_speed: float
    episode_start: float  # when this stick-slip episode started


@dataclass(frozen=True)
class Cycle:
    start: float
    period: float
    min_bit_speed: float
    max_bit_speed: float


@dataclass(frozen=True)
class WindowStats:
    time: float  # end of the block
    ssi: float
    stick_fraction: float
    period: float
    min_bit_speed: float
    max_bit_speed: float
    mean_bit_speed: float
    mean_surface_speed: float
    severity: str


@dataclass
class _Block:
    index: int
    count: int
    stuck: int
    bmax: float
    bmin: float
    bsum: float
    ssum: float


class _Window:
    """The block-level logic shared by both faces: window stats, severity, events."""

    def __init__(self, cfg: DetectorConfig) -> None:
        self.cfg = cfg
        self.blocks: deque[_Block] = deque()
        self.crossings: list[float] = []
        self.severity = "none"
        self.pending: tuple[str, float] | None = None
        self.episode_start = math.nan
        self.events: list[Event] = []
        self.stats: list[WindowStats] = []
        # thresholds for the samples of the next block
        self.enter = math.nan
        self.exit = math.nan
        self.level = math.nan  # crossing level (window mean bit speed)
        self.band = math.nan

    def push(self, blk: _Block) -> WindowStats | None:
        cfg = self.cfg
        nb = cfg.blocks_per_window
        self.blocks.append(blk)
        while self.blocks and self.blocks[0].index <= blk.index - nb:
            self.blocks.popleft()
        count = sum(b.count for b in self.blocks)
        if count == 0:
            return None
        t_end = (blk.index + 1) * cfg.block
        live = [b for b in self.blocks if b.count]
        bmax = max(b.bmax for b in live)
        bmin = min(b.bmin for b in live)
        bmean = math.fsum(b.bsum for b in live) / count
        smean = math.fsum(b.ssum for b in live) / count
        stuck = sum(b.stuck for b in live) / count
        ssi = (bmax - bmin) / (2.0 * max(bmean, cfg.floor))
        lo = bisect_right(self.crossings, t_end - cfg.window)
        cr = self.crossings[lo:]
        period = float(np.median(np.diff(cr))) if len(cr) >= 3 else math.nan
        del self.crossings[: max(0, lo - 1)]
        filled = len(live) >= min(4, nb)
        if smean < cfg.min_surface_speed or not filled:
            sev = "none"
        else:
            keep_severe = cfg.release if self.severity == "severe" else 1.0
            keep_mild = cfg.release if self.severity != "none" else 1.0
            if ssi >= cfg.severe_ssi * keep_severe and stuck >= cfg.severe_stick_fraction * keep_severe:
                sev = "severe"
            elif ssi >= cfg.mild_ssi * keep_mild:
                sev = "mild"
            else:
                sev = "none"
        if sev == self.severity:
            self.pending = None
        elif self.pending is None or self.pending[0] != sev:
            self.pending = (sev, t_end)
        if self.pending is not None and t_end - self.pending[1] >= cfg.dwell - 1e-9:
            self.pending = None
            if self.severity == "none":
                kind = "start"
                self.episode_start = t_end
            elif sev == "none":
                kind = "clear"
            else:
                kind = "change"
            self.events.append(Event(t_end, kind, sev, ssi, period, stuck, bmin, bmax, self.episode_start))
            self.severity = sev
        st = WindowStats(t_end, ssi, stuck, period, bmin, bmax, bmean, smean, self.severity)
        self.stats.append(st)
        self.enter = max(cfg.floor, cfg.enter_fraction * smean)
        self.exit = max(2.0 * cfg.floor, cfg.exit_fraction * smean)
        self.level = bmean
        self.band = cfg.crossing_band * max(smean, cfg.floor)
        return st


@dataclass
class DetectorResult:
    stuck: np.ndarray  # (N,) bool, per sample (hysteresis state)
    phases: list[tuple[float, float]]  # confirmed stick phases (start, end)
    cycles: list[Cycle]
    events: list[Event]
    stats: list[WindowStats]


class StreamingDetector:
    """One sample at a time: ``step(t, bit_speed, surface_speed)``; new events in ``events``."""

    def __init__(self, cfg: DetectorConfig | None = None) -> None:
        self.cfg = cfg or DetectorConfig()
        self._block_ns = int(round(self.cfg.block * 1e9))
        self._timeout_ns = int(round(self.cfg.timeout * 1e9))
        self._settle_ns = int(round(self.cfg.settle * 1e9))
        self.phases: list[tuple[float, float]] = []
        self.cycles: list[Cycle] = []
        self.events: list[Event] = []
        self.stats: list[WindowStats] = []
        self._new_window()

    def _new_window(self) -> None:
        self.win = _Window(self.cfg)
        self.t_prev: int | None = None
        self.seg_start: int | None = None
        self.block_index: int | None = None
        self._bvals: list[float] = []
        self._svals: list[float] = []
        self._bstuck = 0
        self.stuck = False  # raw hysteresis state
        self.in_phase = False
        self.releasing = False
        self.release_t = math.nan
        self.high = False
        self.cand_start = math.nan
        self.cand_acc = [math.inf, -math.inf]
        self.cycle_start = math.nan
        self.cycle_acc = [math.inf, -math.inf]
        self.confirmed = False

    @property
    def severity(self) -> str:
        return self.win.severity

    def _close_block(self) -> None:
        if self.block_index is None:
            return
        blk = _Block(
            self.block_index,
            len(self._bvals),
            self._bstuck,
            max(self._bvals) if self._bvals else -math.inf,
            min(self._bvals) if self._bvals else math.inf,
            math.fsum(self._bvals),
            math.fsum(self._svals),
        )
        n_ev = len(self.win.events)
        st = self.win.push(blk)
        if st is not None:
            self.stats.append(st)
        self.events.extend(self.win.events[n_ev:])
        self._bvals, self._svals, self._bstuck = [], [], 0

    def finish(self) -> None:
        """Close the open block and an open stick phase (end of a log, or a reset)."""
        self._close_block()
        self.block_index = None
        if self.in_phase and self.t_prev is not None:
            self._finalize(self.release_t if self.releasing else self.t_prev * 1e-9)
        self.stuck = False

    def step(self, t_ns: int, bit_speed: float, surface_speed: float) -> None:
        if not (math.isfinite(bit_speed) and math.isfinite(surface_speed)):
            return
        if self.t_prev is not None:
            d = t_ns - self.t_prev
            if d <= 0 and -d <= self._timeout_ns:
                return
            if abs(d) > self._timeout_ns:
                self.finish()
                keep = (self.phases, self.cycles, self.events, self.stats)
                self._new_window()
                self.phases, self.cycles, self.events, self.stats = keep
        self.t_prev = t_ns
        if self.seg_start is None:
            self.seg_start = t_ns
        if t_ns - self.seg_start < self._settle_ns:
            return
        t = t_ns * 1e-9
        kb = t_ns // self._block_ns
        if kb != self.block_index:
            self._close_block()
            self.block_index = kb
        w = self.win
        cfg = self.cfg
        enabled = not math.isnan(w.enter)
        if self.releasing and t - self.release_t >= cfg.min_slip - 1e-12:
            self._finalize(self.release_t)
        # stick hysteresis
        if not enabled or (self.stuck and bit_speed > w.exit):
            if self.stuck and self.in_phase:
                self.releasing = True
                self.release_t = t
            self.stuck = False
        elif not self.stuck and bit_speed < w.enter:
            self.stuck = True
            if self.releasing:
                self.releasing = False  # a noise excursion: the same phase goes on
            else:
                self.in_phase = True
                self.cand_start = t
                self.confirmed = False
                self.cand_acc = [math.inf, -math.inf]
        if self.stuck and not self.confirmed and t - self.cand_start >= cfg.min_stick - 1e-12:
            self._confirm()
        acc = self.cand_acc if self.in_phase and not self.confirmed else self.cycle_acc
        acc[0] = min(acc[0], bit_speed)
        acc[1] = max(acc[1], bit_speed)
        # upward crossings of the window mean
        if enabled:
            if not self.high and bit_speed > w.level + w.band:
                self.high = True
                w.crossings.append(t)
            elif self.high and bit_speed < w.level - w.band:
                self.high = False
        else:
            self.high = False
        self._bvals.append(bit_speed)
        self._svals.append(abs(surface_speed))
        self._bstuck += self.stuck

    def _confirm(self) -> None:
        self.confirmed = True
        if not math.isnan(self.cycle_start):
            self.cycles.append(Cycle(self.cycle_start, self.cand_start - self.cycle_start, *self.cycle_acc))
        self.cycle_start = self.cand_start
        self.cycle_acc = self.cand_acc

    def _finalize(self, end: float) -> None:
        """The phase is over (ended at ``end``): keep it if confirmed, else it was a dip."""
        if self.confirmed:
            self.phases.append((self.cand_start, end))
        else:
            self.cycle_acc = [min(self.cycle_acc[0], self.cand_acc[0]), max(self.cycle_acc[1], self.cand_acc[1])]
        self.confirmed = False
        self.in_phase = False
        self.releasing = False

    def result(self, stuck: np.ndarray | None = None) -> DetectorResult:
        return DetectorResult(np.zeros(0, bool) if stuck is None else stuck, list(self.phases), list(self.cycles), list(self.events), list(self.stats))


def _hysteresis(enter_mask: np.ndarray, exit_mask: np.ndarray) -> np.ndarray:
    """State per sample: True after an enter sample, until an exit sample (exit wins)."""
    mark = np.where(exit_mask, -1, np.where(enter_mask, 1, 0))
    idx = np.where(mark != 0, np.arange(mark.size), -1)
    last = np.maximum.accumulate(idx)
    out = np.zeros(mark.size, dtype=bool)
    ok = last >= 0
    out[ok] = mark[last[ok]] == 1
    return out


def detect(t_ns: np.ndarray, bit_speed: np.ndarray, surface_speed: np.ndarray, cfg: DetectorConfig | None = None) -> DetectorResult:
    """Batch detector over arrays (NaN samples ignored); same results as streaming."""
    cfg = cfg or DetectorConfig()
    t_ns = np.asarray(t_ns, dtype=np.int64)
    b = np.asarray(bit_speed, dtype=float)
    s = np.asarray(surface_speed, dtype=float)
    good = np.isfinite(b) & np.isfinite(s)
    stuck_all = np.zeros(t_ns.size, dtype=bool)
    out = StreamingDetector(cfg)  # holds the accumulated results
    idx = np.flatnonzero(good)
    if idx.size == 0:
        return out.result(stuck_all)
    tv = t_ns[idx]
    d = np.diff(tv)
    tmo = int(round(cfg.timeout * 1e9))
    if np.all(d > 0):
        keep = np.ones(idx.size, dtype=bool)
        seg = np.concatenate(([0], np.flatnonzero(d > tmo) + 1, [idx.size]))
    else:  # rare: out-of-order stamps, decide sample by sample like step()
        keep = np.zeros(idx.size, dtype=bool)
        cuts = [0]
        prev = None
        for j, t in enumerate(tv.tolist()):
            if prev is not None:
                dd = t - prev
                if dd <= 0 and -dd <= tmo:
                    continue
                if abs(dd) > tmo:
                    cuts.append(j)
            keep[j] = True
            prev = t
        seg = np.array(cuts + [idx.size])
    settle_ns = int(round(cfg.settle * 1e9))
    for a, e in zip(seg[:-1].tolist(), seg[1:].tolist()):
        sel = idx[a:e][keep[a:e]]
        if sel.size:
            sel = sel[t_ns[sel] - t_ns[sel[0]] >= settle_ns]
        if sel.size:
            stuck_all[sel] = _detect_segment(out, t_ns[sel], b[sel], s[sel], cfg)
    return out.result(stuck_all)


def _detect_segment(out: StreamingDetector, t_ns: np.ndarray, b: np.ndarray, s: np.ndarray, cfg: DetectorConfig) -> np.ndarray:
    out.finish()
    out._new_window()
    win = out.win
    t = t_ns * 1e-9
    kb = t_ns // int(round(cfg.block * 1e9))
    starts = np.concatenate(([0], np.flatnonzero(np.diff(kb)) + 1))
    ends = np.append(starts[1:], kb.size)
    sabs = np.abs(s)
    bmax = np.maximum.reduceat(b, starts)
    bmin = np.minimum.reduceat(b, starts)
    # pass 1: thresholds per block depend only on the window's speeds (not on sticking)
    probe = _Window(cfg)
    enter = np.empty(starts.size)
    exit_ = np.empty(starts.size)
    level = np.empty(starts.size)
    band = np.empty(starts.size)
    bsums = [math.fsum(b[i:j].tolist()) for i, j in zip(starts.tolist(), ends.tolist())]
    ssums = [math.fsum(sabs[i:j].tolist()) for i, j in zip(starts.tolist(), ends.tolist())]
    for k in range(starts.size):
        enter[k], exit_[k], level[k], band[k] = probe.enter, probe.exit, probe.level, probe.band
        probe.push(_Block(int(kb[starts[k]]), int(ends[k] - starts[k]), 0, float(bmax[k]), float(bmin[k]), bsums[k], ssums[k]))
    rep = np.repeat(np.arange(starts.size), ends - starts)
    en, ex = enter[rep], exit_[rep]
    enabled = ~np.isnan(en)
    stuck = _hysteresis(enabled & (b < en), ~enabled | (b > ex))
    lv, bd = level[rep], band[rep]
    high = _hysteresis(enabled & (b > lv + bd), ~enabled | (b < lv - bd))
    up = np.flatnonzero(high & ~np.concatenate(([False], high[:-1])))
    crossing_times = t[up]
    # stick phases (raw hysteresis runs, merged across excursions shorter than min_slip)
    on = np.flatnonzero(stuck & ~np.concatenate(([False], stuck[:-1])))
    off = np.flatnonzero(~stuck & np.concatenate(([False], stuck[:-1])))
    raw = []
    for i0 in on.tolist():
        j = int(np.searchsorted(off, i0))
        raw.append((i0, int(off[j]) if j < off.size else None))
    merged: list[list] = []  # [start index, exit index or None, last stuck sample index]
    for i0, i1 in raw:
        last = (i1 - 1) if i1 is not None else t.size - 1
        if merged and merged[-1][1] is not None and t[i0] - t[merged[-1][1]] < cfg.min_slip - 1e-12:
            merged[-1][1], merged[-1][2] = i1, last
        else:
            merged.append([i0, i1, last])
    phases_idx = [(i0, i1) for i0, i1, last in merged if t[last] - t[i0] >= cfg.min_stick - 1e-12]
    for i0, i1 in phases_idx:
        out.phases.append((float(t[i0]), float(t[i1]) if i1 is not None else float(t[-1])))
    for (i0, _), (j0, _) in zip(phases_idx[:-1], phases_idx[1:]):
        out.cycles.append(Cycle(float(t[i0]), float(t[j0] - t[i0]), float(b[i0:j0].min()), float(b[i0:j0].max())))
    # pass 2: the window logic with the stick counts
    stuck_counts = np.add.reduceat(stuck.astype(np.int64), starts)
    ci = 0
    for k in range(starts.size):
        # crossings that happened in samples up to the end of this block
        n_cross = int(np.searchsorted(up, int(ends[k]), side="left"))
        win.crossings.extend(crossing_times[ci:n_cross].tolist())
        ci = n_cross
        n_ev = len(win.events)
        st = win.push(_Block(int(kb[starts[k]]), int(ends[k] - starts[k]), int(stuck_counts[k]), float(bmax[k]), float(bmin[k]), bsums[k], ssums[k]))
        if st is not None:
            out.stats.append(st)
        out.events.extend(win.events[n_ev:])
    out.win = _Window(cfg)
    out.block_index = None
    return stuck
