"""The wave relation in the live chain: ``LiveSample``s in, the bit estimate of the samples now final out.

A long string's bit speed (``wave.choose_estimator`` says "wave") is the wave relation's, not the two-inertia
model's: ``WaveFeed`` hands the samples to the core's ``LiveWaveEstimator`` (the drive torque at the string: the
surface torque, or K·i) in batches of ``BATCH_S`` of stream time (its cost is one pass over a window of a few
lags, not one per sample) and gives back ``WaveRow``s, each stamped with the exact stamp of the sample it is an
estimate for, ``lag`` s (τ plus the smoothing's half-widths, fixed from the first periods' noise) behind the
newest sample, with that sample's surface speed (what the detector needs beside the bit speed). A stamp gap
longer than ``gap_s`` or a jump back starts a new estimator (the relation needs a uniform time base); a sample
with a non-finite speed or torque is left out (``skipped``). No estimate within τ of a (re)start: none handed out.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from drillstring_observer.core.live.pairing import LiveSample
from drillstring_observer.core.wave import EstimatorChoice, LiveWaveEstimator, WaveString, chosen_string
from drillstring_sim.core.params import Geometry

BATCH_S = 0.1  # s of stream time handed to the estimator at once


class WaveRow(NamedTuple):
    """The wave estimate of one sample: its stamp [ns], bit speed [rad/s], torque on bit [N·m], surface speed."""

    t_ns: int
    bit_speed: float
    torque_on_bit: float
    surface_speed: float


class WaveFeed:
    """``push(sample)`` → the ``WaveRow``s now final (module docstring); ``variant`` "torque" or "current"."""

    def __init__(self, string: WaveString, variant: str, K: float, gap_s: float) -> None:
        self.string, self.variant, self.K = string, variant, float(K)
        self.gap_ns = int(round(gap_s * 1e9))
        self.core: LiveWaveEstimator | None = None
        self.rows: list[tuple[int, float, float]] = []  # (t_ns, surface speed, drive torque) not yet handed over
        self.held: deque[tuple[int, float]] = deque()  # (t_ns, surface speed) handed over, no estimate out yet
        self.origin = 0  # ns: the estimator's time base (its times are seconds from here: exact for any stamp)
        self.t_last: int | None = None  # ns, of the newest sample taken
        self.skipped = 0  # samples with a non-finite speed or torque

    @property
    def lag(self) -> float:
        """The estimate's delay [s] behind the newest sample (NaN until the smoothing is fixed)."""
        return self.core.lag if self.core is not None else math.nan

    def push(self, s: LiveSample) -> list[WaveRow]:
        torque = s.u if self.variant == "torque" else self.K * s.y[1]
        if not (math.isfinite(s.speed) and math.isfinite(torque)):
            self.skipped += 1
            return []
        if self.t_last is not None and (s.t_ns <= self.t_last or s.t_ns - self.t_last > self.gap_ns):
            self.restart()
        self.t_last = s.t_ns
        self.rows.append((s.t_ns, s.speed, torque))
        if (s.t_ns - self.rows[0][0]) * 1e-9 >= BATCH_S:
            return self._feed()
        return []

    def restart(self) -> None:
        """A new time base (a gap, a time jump, a re-initialised filter): what is held is dropped."""
        self.core, self.rows, self.held = None, [], deque()

    def _feed(self) -> list[WaveRow]:
        stamps = np.array([r[0] for r in self.rows], dtype=np.int64)
        speed, torque = (np.array([r[k] for r in self.rows]) for k in (1, 2))
        self.rows = []
        if self.core is None:
            if stamps.size < 2:
                return []
            self.origin = int(stamps[0])
            self.core = LiveWaveEstimator(self.string, float(np.median(np.diff(stamps))) * 1e-9)
        self.held.extend(zip(stamps.tolist(), speed.tolist()))
        _, bit, tob = self.core.feed((stamps - self.origin) * 1e-9, speed, torque)
        out = []
        for wb, tb in zip(bit.tolist(), tob.tolist()):  # the estimator hands out every sample once, in order
            t_ns, surface = self.held.popleft()
            if math.isfinite(wb) and math.isfinite(tb):
                out.append(WaveRow(t_ns, wb, tb, surface))
        return out


@dataclass
class DetectorFeed:
    """What the live detector runs on, by the analysis's rule (``wave.chosen_string`` of the rig's geometry):
    ``wave`` None: the lumped (two-inertia) estimate of each sample as it comes; else the ``WaveFeed``'s rows,
    ``lag`` s late, stamped with their samples' stamps. ``rows``: the wave rows the last sample made final (the
    node publishes them); ``why``: the choice's reason."""

    choice: EstimatorChoice
    wave: WaveFeed | None = None
    rows: list[WaveRow] = field(default_factory=list)

    @staticmethod
    def of(geometry: Geometry | None, variant: str, K: float, gap_s: float) -> DetectorFeed:
        string, choice = chosen_string(geometry)
        return DetectorFeed(choice, None if string is None else WaveFeed(string, variant, K, gap_s))

    @property
    def kind(self) -> str:
        """The input's name: "wave" or "lumped"."""
        return "lumped" if self.wave is None else "wave"

    @property
    def lag(self) -> float:
        """The detector's input delay [s]: 0 lumped, the wave estimate's (NaN until its smoothing is fixed)."""
        return 0.0 if self.wave is None else self.wave.lag

    @property
    def why(self) -> str:
        return self.choice.why

    def push(self, s: LiveSample) -> list[WaveRow]:
        """The sample to the wave relation (nothing lumped); the rows it made final, kept in ``rows``."""
        self.rows = [] if self.wave is None else self.wave.push(s)
        return self.rows
