"""The stick-slip detector's settings, and the time constants they give on a rig's time scale.

Every time constant of the detector is a multiple of the stick-slip period measured from the
signal itself (``period`` in s fixes it instead), with floors from the sample interval; each
can also be set in seconds (``window``, ``dwell``, ``min_stick``, ``min_slip``, ``settle``:
0 = derived from the period). Speeds are rad/s; thresholds are fractions of the mean surface
speed, so they follow the driller's speed and the rig's scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from drillstring_sim.errors import ParameterError

SEVERITIES = ("none", "mild", "severe")
SEVERITY_LEVEL = {s: i for i, s in enumerate(SEVERITIES)}


@dataclass(frozen=True)
class DetectorConfig:
    # time constants, in periods of the stick-slip cycle (or seconds, when the override is > 0)
    window_periods: float = 1.0  # the window of the per-cycle SSI and of each block's cycle class
    judge_periods: float = 4.0  # the class is judged over the cycle classes of this many periods (judge.py)
    dwell_periods: float = 1.5  # a new class must have held this long (in the judge window) to be reported
    onset_periods: float = 0.5  # and a stream's first class this long: the onset stays fast
    settle_periods: float = 1.0  # after the period is first known in a stream
    min_stick_periods: float = 0.05  # a stop shorter than this is not a stick phase
    min_slip_periods: float = 0.05  # a rise above `exit` shorter than this does not end one
    median_periods: float = 0.05  # width of the running median (removes spikes and estimate wiggles)
    threshold_periods: float = 4.0  # the mean speeds and the stuck-noise level behind the thresholds
    blocks_per_period: int = 8
    period: float = 0.0  # s; > 0: use this period instead of measuring it
    window: float = 0.0  # s overrides (0 = from the period)
    dwell: float = 0.0
    settle: float = 0.0
    min_stick: float = 0.0
    min_slip: float = 0.0
    # before the period is known
    initial_block: float = 0.1  # s
    min_block_samples: int = 4
    min_median: int = 3  # samples: a single-sample spike never makes or breaks a stick phase
    # thresholds (fractions of the mean surface speed Ω̄t)
    enter_fraction: float = 0.05
    exit_fraction: float = 0.15
    exit_noise: float = 3.0  # exit >= enter + exit_noise × RMS of the speed during confirmed stops
    exit_cap: float = 0.5  # exit <= exit_cap × Ω̄t
    crossing_band: float = 0.35  # period from upward crossings of mean Ωb ± crossing_band × Ω̄t
    floor: float = 0.02  # rad/s, smallest threshold (and mean in the SSI)
    # severity (SSI bands, README "Severity")
    mild_ssi: float = 0.5
    severe_ssi: float = 1.0
    release: float = 0.85  # a class is left only below release × its thresholds
    min_surface_speed: float = 0.3  # rad/s: slower, the top drive is not drilling: no class
    timeout: float = 1.0  # s: a stamp gap this long starts a new stream

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise ParameterError(f"detector {f.name} must be a finite number >= 0, got {v!r}")
        if not self.enter_fraction < self.exit_fraction:
            raise ParameterError(
                f"detector enter_fraction must be < exit_fraction, got {self.enter_fraction} >= {self.exit_fraction}"
            )
        if not self.mild_ssi <= self.severe_ssi:
            raise ParameterError(f"detector mild_ssi must be <= severe_ssi, got {self.mild_ssi} > {self.severe_ssi}")
        for name in ("floor", "window_periods", "blocks_per_period", "min_block_samples", "initial_block", "timeout"):
            if getattr(self, name) <= 0:
                raise ParameterError(f"detector {name} must be > 0, got {getattr(self, name)}")

    def constants(self, period: float, dt_ns: int) -> TimeConstants:
        """The time constants for a stick-slip period (s; NaN while unknown) and sample interval."""
        known = not math.isnan(period)

        def ns(override: float, periods: float, floor_samples: int) -> int:
            if override > 0:
                return int(round(override * 1e9))
            return max(floor_samples * dt_ns, int(round(periods * period * 1e9)) if known else 0)

        if known:
            want = period * 1e9 / self.blocks_per_period
            k = max(0, round(math.log2(max(want / dt_ns, 1.0))))
            block = max(self.min_block_samples * dt_ns, int(dt_ns * 2**k))
        else:
            block = max(self.min_block_samples * dt_ns, int(self.initial_block * 1e9))
        width = self.min_median
        if known:
            width = max(self.min_median, int(round(self.median_periods * period * 1e9 / dt_ns)) | 1)
        window = ns(self.window, self.window_periods, 0) if known or self.window > 0 else 16 * block
        return TimeConstants(
            block_ns=block,
            window_blocks=max(1, int(round(window / block))),
            threshold_blocks=max(1, int(round(self.threshold_periods * self.blocks_per_period))) if known else 16,
            dwell_ns=ns(self.dwell, self.dwell_periods, 0),
            judge_ns=max(ns(0.0, self.judge_periods, 0), ns(self.dwell, self.dwell_periods, 0)),
            onset_ns=min(ns(0.0, self.onset_periods, 0), ns(self.dwell, self.dwell_periods, 0)),
            settle_ns=ns(self.settle, self.settle_periods, 0),
            min_stick_ns=ns(self.min_stick, self.min_stick_periods, 2),
            min_slip_ns=ns(self.min_slip, self.min_slip_periods, 2),
            median=min(width, MAX_MEDIAN),
        )


MAX_MEDIAN = 63  # samples

# what a user sets, by parameter and by command-line option: field -> (unit, meaning, upper limit)
SETTABLE = {
    "period": ("s", "stick-slip period; 0 = measured from the bit speed", 3600.0),
    "window": (
        "s",
        "window of the per-cycle SSI and of each block's cycle class; 0 = window_periods × the period",
        3600.0,
    ),
    "dwell": (
        "s",
        "a new class is reported once it has held this long in the judge window; 0 = dwell_periods × the period",
        3600.0,
    ),
    "min_stick": ("s", "shortest stop counted as a stick phase; 0 = min_stick_periods × the period", 600.0),
    "min_slip": (
        "s",
        "a rise above the exit threshold shorter than this does not end a stick phase; 0 = from the period",
        600.0,
    ),
    "settle": ("s", "time after a stream starts or resumes without a class; 0 = settle_periods × the period", 3600.0),
    "window_periods": ("periods", "window of the per-cycle SSI and cycle class", 100.0),
    "dwell_periods": ("periods", "dwell before a new class is reported", 100.0),
    "judge_periods": ("periods", "the class is judged over the cycle classes of this many periods", 100.0),
    "min_stick_periods": ("periods", "shortest stick phase", 1.0),
    "enter_fraction": ("", "a stop starts below this fraction of the mean surface speed", 1.0),
    "exit_fraction": ("", "and ends above this fraction (at least)", 1.0),
    "mild_ssi": ("", "SSI from which stick-slip is mild (torsional oscillation)", 100.0),
    "severe_ssi": ("", "SSI from which, with a stop in the window, it is severe (the bit stops)", 100.0),
}


@dataclass(frozen=True)
class TimeConstants:
    """The detector's time constants in force (integer ns, counts of blocks or samples)."""

    block_ns: int
    window_blocks: int
    threshold_blocks: int
    dwell_ns: int
    settle_ns: int
    min_stick_ns: int
    min_slip_ns: int
    median: int
    judge_ns: int = 0  # the judge window (0: unbounded)
    onset_ns: int = 0  # a stream's first class is reported once it has held this
