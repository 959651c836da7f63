"""Blocks of samples and the classification of the last window of them.

A block is ``1/blocks_per_period`` of the stick-slip period (a power of two of the sample
interval, so it changes only when the period does by ~40 %). At each block's end the last
window (one period by default) is classified from its SSI and whether a confirmed stick phase
was open in it, and the thresholds for the next block are set from the last four periods.

Severity (README, "Severity"): ``severe`` (the bit stops: full stick-slip) when SSI >=
``severe_ssi`` (1) and a stick phase lies in the window; ``mild`` (torsional oscillation
without stops) when SSI >= ``mild_ssi`` (0.5); otherwise ``none``. No class before the
stick-slip period is known in a stream (the bit has not been seen oscillating: the wind-up
from rest is not stick-slip), or while the top drive is slower than ``min_surface_speed``.
A class is left only below ``release`` × its thresholds and reported once it has lasted
``dwell``, so a value at a threshold does not chatter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drillstring_observer.core.detector_config import DetectorConfig, TimeConstants
from drillstring_observer.core.detector_records import Event, WindowStats
from drillstring_observer.core.metrics import ssi as ssi_of


class Block:
    """What the samples of one block add up to (filtered bit speed, |surface speed|)."""

    __slots__ = ("bmax", "bmin", "bsum", "count", "crossings", "end", "parts", "ssum", "start", "stop_n", "stop_sq", "stopped", "stuck")

    def __init__(self, start: int, end: int) -> None:
        self.start, self.end = start, end  # ns
        self.count = 0
        self.stuck = 0  # samples below the stick hysteresis
        self.stopped = False  # a confirmed stick phase was open in the block
        self.bmax, self.bmin = -math.inf, math.inf
        self.bsum = self.ssum = 0.0  # sums, set when the block closes (math.fsum of the parts: exact whatever the chunking)
        self.stop_sq = 0.0  # Σ speed² of the samples below the stick hysteresis (the estimate's noise at rest)
        self.stop_n = 0
        self.crossings: list[int] = []  # upward crossings of the band, ns
        self.parts: list[tuple[list, list, list]] = []  # per part fed: bit speeds, |surface speeds|, stop speeds²

    def add(self, b: list[float], s: list[float], stop_sq: list[float]) -> None:
        self.parts.append((b, s, stop_sq))

    def seal(self) -> None:
        """The block is complete: its sums."""
        parts = self.parts
        if len(parts) == 1:
            b, s, q = parts[0]
        else:
            b, s, q = ([x for p in parts for x in p[k]] for k in range(3))
        self.bsum, self.ssum, self.stop_sq, self.stop_n = math.fsum(b), math.fsum(s), math.fsum(q), len(q)
        self.parts = []


@dataclass
class Thresholds:
    """The speeds (rad/s) that the next block's samples are compared with."""

    enter: float = math.nan
    exit: float = math.nan
    level: float = math.nan
    band: float = math.nan

    @property
    def ready(self) -> bool:
        return not math.isnan(self.enter)


def thresholds(cfg: DetectorConfig, count: int, ssum: list[float], stop_sq: list[float], stop_n: int) -> Thresholds:
    """From the mean speeds of the last blocks and the speed seen during their confirmed stops
    (their sample count, Σ|surface speed| per block, Σ stop speed² per block, stop samples)."""
    if not count:
        return Thresholds()
    smean = math.fsum(ssum) / count
    rms = math.sqrt(math.fsum(stop_sq) / stop_n) if stop_n else 0.0
    enter = max(cfg.floor, cfg.enter_fraction * smean)
    exit_ = max(2.0 * cfg.floor, cfg.exit_fraction * smean, enter + cfg.exit_noise * rms)
    exit_ = max(min(exit_, cfg.exit_cap * smean), 1.5 * enter)
    # the crossings are of the mean surface speed: over cycles the bit turns as fast as the top (the twist stays
    # bounded), and a noisy estimate's own mean (or the wind-up's slow bit) would let its wiggles count as cycles
    return Thresholds(enter, exit_, smean, cfg.crossing_band * max(smean, cfg.floor))


_FIELDS = ("count", "bsum", "ssum", "stop_sq", "stop_n", "stuck", "stopped", "bmin", "bmax")


class Classifier:
    """The window's class, with hysteresis and dwell; events when the reported class changes.

    The closed blocks are kept as one list per field (``_FIELDS``), of which the last ``kept``
    count: the blocks a deque of at most max(window, threshold blocks) would hold."""

    def __init__(self, cfg: DetectorConfig) -> None:
        self.cfg = cfg
        self.hist: dict[str, list] = {f: [] for f in _FIELDS}
        self.kept = 0
        self.severity = "none"
        self.pending: tuple[str, int] | None = None
        self.episode_start = math.nan
        self.events: list[Event] = []
        self.stats: list[WindowStats] = []
        self.classified_ns = 0  # the time of the windows classified (period known, settled)

    def push(self, blk: Block, tc: TimeConstants, period: float, classify: bool) -> Thresholds:
        """Close a block (it holds at least one sample); returns the thresholds for the next one."""
        blk.seal()
        h = self.hist
        for f, v in zip(h.values(), (blk.count, blk.bsum, blk.ssum, blk.stop_sq, blk.stop_n, blk.stuck, blk.stopped, blk.bmin, blk.bmax)):
            f.append(v)
        self.kept = min(self.kept + 1, max(tc.window_blocks, tc.threshold_blocks))
        if len(h["count"]) > 2 * self.kept + 64:
            for f in _FIELDS:
                del h[f][: -self.kept]
        self._classify(min(tc.window_blocks, self.kept), blk, tc, period, classify)
        k = -min(tc.threshold_blocks, self.kept)
        return thresholds(self.cfg, sum(h["count"][k:]), h["ssum"][k:], h["stop_sq"][k:], sum(h["stop_n"][k:]))

    def _level(self, ssi: float, stopped: bool) -> str:
        cfg = self.cfg
        ks = cfg.release if self.severity == "severe" else 1.0
        km = cfg.release if self.severity != "none" else 1.0
        if ssi >= cfg.severe_ssi * ks and stopped:
            return "severe"
        return "mild" if ssi >= cfg.mild_ssi * km else "none"

    def _classify(self, nw: int, blk: Block, tc: TimeConstants, period: float, classify: bool) -> None:
        """The last ``nw`` blocks (``blk`` the last) classified at its end."""
        cfg, h, t_end = self.cfg, self.hist, blk.end
        n = sum(h["count"][-nw:])
        bmax, bmin = max(h["bmax"][-nw:]), min(h["bmin"][-nw:])
        bmean, smean = math.fsum(h["bsum"][-nw:]) / n, math.fsum(h["ssum"][-nw:]) / n
        stuck = sum(h["stuck"][-nw:]) / n
        ssi = ssi_of(bmax, bmin, bmean, cfg.floor)
        sev = self._level(ssi, any(h["stopped"][-nw:])) if classify and smean >= cfg.min_surface_speed else "none"
        if classify:
            self.classified_ns += blk.end - blk.start
        if sev == self.severity:
            self.pending = None
        elif self.pending is None or self.pending[0] != sev:
            self.pending = (sev, t_end)
        if self.pending is not None and t_end - self.pending[1] >= tc.dwell_ns:
            self.pending = None
            kind = "start" if self.severity == "none" else ("clear" if sev == "none" else "change")
            t = t_end * 1e-9
            if kind == "start":
                self.episode_start = t
            self.events.append(Event(t, kind, sev, ssi, period, stuck, bmin, bmax, self.episode_start))
            self.severity = sev
        self.stats.append(WindowStats(t_end * 1e-9, ssi, stuck, period, bmin, bmax, bmean, smean, self.severity, (blk.end - blk.start) * 1e-9))
