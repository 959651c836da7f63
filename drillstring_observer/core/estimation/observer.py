"""The PI unknown-input observer run on samples: the streaming face ``StreamingObserver``
(one sample in, one estimate out) and what both faces share.

What happens to a sample (``batch_observer`` follows the same rules on arrays):

* a sample with NaN/Inf or an absurd value is skipped and counted (never reaches z);
* a duplicate stamp (closer than 1 µs), or one slightly out of order, is skipped and counted;
* a gap longer than ``timeout`` (either direction: a dropout, a bag looping, a
  restarted simulator) re-initialises the state from that sample;
* otherwise z_k = F·z_{k−1} + G1·w_{k−1} + G0·w_k with the recursion for the interval.
  Intervals within ``jitter`` (fraction) of the nominal period use the nominal
  recursion; others use their own, on a grid of periods (``off_nominal``).

Initialisation assumes steady rotation: Ω̂b = Ω̂t = measured speed, k·ϕ̂ from the
torque balance at the top, T̂ob = k·ϕ̂ − Cb·Ω̂t.
"""

from __future__ import annotations

import math
import threading
from collections import Counter
from dataclasses import dataclass, field
from typing import NamedTuple, cast

import numpy as np

from drillstring_observer.core.estimation.design import ObserverDesign, Variant
from drillstring_observer.errors import ObserverDesignError
from drillstring_sim.core.params import DrillStringParams

SKIP_REASONS = ("nonfinite", "out_of_range", "duplicate", "out_of_order")
MIN_INTERVAL_NS = 1000  # stamps closer than 1 µs are the same sample (duplicates)
RESET_REASONS = ("start", "gap", "time_jump_back")


class Measurement(NamedTuple):
    """One sample for the observer: stamp [ns], known input u (voltage [V] or surface
    torque [N·m]), outputs y (surface speed [rad/s], and motor current [A] for the
    current variant)."""

    t_ns: int
    u: float
    y: tuple[float, ...] | np.ndarray


@dataclass(frozen=True)
class SampleLimits:
    """Plausibility limits of a measurement (SI): beyond them a sample is rejected."""

    speed: float = 100.0  # rad/s
    current: float = 10_000.0  # A
    voltage: float = 5_000.0  # V
    torque: float = 1e6  # N·m

    def ok(self, variant: Variant, u: float, y: np.ndarray) -> bool:
        if abs(y[0]) > self.speed:
            return False
        if variant is Variant.CURRENT:
            return abs(y[1]) <= self.current and abs(u) <= self.voltage
        return abs(u) <= self.torque

    def ok_array(self, variant: Variant, u: np.ndarray, y: np.ndarray) -> np.ndarray:
        good = np.abs(y[:, 0]) <= self.speed
        if variant is Variant.CURRENT:
            return good & (np.abs(y[:, 1]) <= self.current) & (np.abs(u) <= self.voltage)
        return good & (np.abs(u) <= self.torque)


@dataclass
class ObserverOptions:
    sample_period: float | None = None  # s; None: learned from the first interval
    timeout: float = 1.0  # s
    jitter: float = 0.05  # fraction of the nominal period
    limits: SampleLimits = field(default_factory=SampleLimits)


def variant_of(design: ObserverDesign) -> Variant:
    """The variant a design observes (from its known input)."""
    return Variant.CURRENT if design.system.input_name == "voltage" else Variant.TORQUE


def initial_state(design: ObserverDesign, params: DrillStringParams, u: float, y: np.ndarray) -> np.ndarray:
    """Steady-rotation state consistent with one sample (u, y)."""
    p = params
    speed = float(y[0])
    if design.system.input_name == "voltage":
        current = float(y[1])
        twist_torque = p.K * current - p.Ct * speed
        return np.array([twist_torque / p.k, speed, speed, current, twist_torque - p.Cb * speed])
    twist_torque = float(u) - p.Ct * speed
    return np.array([twist_torque / p.k, speed, speed, twist_torque - p.Cb * speed])


def quantise_us(dt: float) -> float:
    return round(dt * 1e6) * 1e-6


_FINE = math.log1p(1e-2)  # 1 % grid for intervals within [1/4, 4] × nominal
_COARSE = math.log1p(5e-2)  # 5 % grid beyond (bursts and stalls), down to 1 µs and up to the timeout
_NEAR = 4.0


def off_nominal(dt: float, nominal: float) -> float:
    """An irregular interval rounded to a grid (1 % near the nominal period, 5 % far from
    it), then to the microsecond: jittery or bursty stamps need a few hundred designs
    (cached, computed ahead by ``prewarm``), not one per microsecond (a Kalman design
    costs ~1.5 ms, a pole placement up to ~14 ms)."""
    step = _FINE if nominal / _NEAR <= dt <= nominal * _NEAR else _COARSE
    return quantise_us(math.exp(round(math.log(dt) / step) * step))


def off_nominal_array(dts: np.ndarray, nominal: float) -> np.ndarray:
    """``off_nominal`` over an array (the batch path): the same scalar function on each
    distinct interval, so batch and streaming round identically (numpy's vector log/exp
    may differ from ``math`` in the last bit)."""
    values, inverse = np.unique(dts, return_inverse=True)
    return np.array([off_nominal(v, nominal) for v in values.tolist()])[inverse]


def _grid(step: float, lo: float, hi: float) -> list[float]:
    return [
        quantise_us(math.exp(k * step))
        for k in range(math.ceil(math.log(lo) / step), math.floor(math.log(hi) / step) + 1)
    ]


def off_nominal_periods(nominal: float, timeout: float) -> tuple[list[float], list[float]]:
    """Every period ``off_nominal`` can return for intervals in [1 µs, timeout]: (near, far)."""
    near = _grid(_FINE, nominal / _NEAR, nominal * _NEAR)
    far = _grid(_COARSE, 1e-6, nominal / _NEAR) + _grid(_COARSE, nominal * _NEAR, max(timeout, nominal * _NEAR))
    return sorted({p for p in near if p > 0}), sorted({p for p in far if p > 0})


def _design_all(design: ObserverDesign, periods: list[float]) -> None:
    for dt in periods:
        try:
            design.discrete(dt)
        except ObserverDesignError:
            pass  # designed (and reported) when such an interval really comes


def prewarm(design: ObserverDesign, nominal: float, timeout: float = 1.0, background: bool = True) -> int:
    """Compute the recursion of every off-nominal interval ahead of time, so a live node
    does not stall on a design in mid-stream: the nominal one now, the rest (nearest to
    nominal first: jitter, then bursts down to 1 µs and stalls up to the timeout) in a
    background thread when ``background``; a sample whose design is not ready yet computes
    it itself, with the same result. Each costs ~10-30 ms (Kalman) or ~40-90 ms (poles), so
    designing the 140 within 1/2-2x nominal before the first estimate stalled a node's first
    sample (or its switch to another design) by 1.5-4 s (Kalman) and 4-12 s (poles) on 2 cores.
    Returns the count."""
    near, far = off_nominal_periods(nominal, timeout)
    later = sorted((p for p in near + far if p != nominal), key=lambda p: abs(math.log(p / nominal)))
    _design_all(design, [nominal])
    if background:
        threading.Thread(target=_design_all, args=(design, later), name="observer-prewarm", daemon=True).start()
    else:
        _design_all(design, later)
    return 1 + len(later)


class StreamingObserver:
    """One sample in, one estimate out (the live node's face of the observer).

    ``warm=True`` computes the off-nominal recursions once the nominal period is known
    (~0.3 s, once), so later irregular intervals cost a dictionary look-up."""

    def __init__(
        self,
        design: ObserverDesign,
        params: DrillStringParams,
        options: ObserverOptions | None = None,
        warm: bool = False,
    ) -> None:
        self.design = design
        self.params = params
        self.options = options or ObserverOptions()
        self.variant = variant_of(design)
        self.nominal = None if self.options.sample_period is None else quantise_us(self.options.sample_period)
        self.warm = warm
        if warm and self.nominal is not None:
            prewarm(design, self.nominal, self.options.timeout)
        self.z: np.ndarray | None = None
        self.w_prev: np.ndarray | None = None
        self.t_prev: int | None = None
        self.skipped: Counter[str] = Counter()
        self.resets: Counter[str] = Counter()
        self.accepted = 0
        self._timeout_ns = int(self.options.timeout * 1e9)

    def reset(self) -> None:
        self.z = self.w_prev = self.t_prev = None

    def period(self, dt: float) -> float:
        if self.nominal is None:
            self.nominal = quantise_us(dt)
            if self.warm:
                prewarm(self.design, self.nominal, self.options.timeout)
        if abs(dt - self.nominal) <= self.options.jitter * self.nominal:
            return self.nominal
        return off_nominal(dt, self.nominal)

    def step(self, t_ns: int | Measurement, u: float | None = None, y=None) -> np.ndarray | None:
        """Process one sample, a ``Measurement`` or (stamp ns, input, outputs); the estimate
        z or None if skipped."""
        if isinstance(t_ns, Measurement):
            t_ns, u, y = t_ns
        u = cast(float, u)  # (given with the stamp, or by the Measurement)
        y = np.asarray(y, dtype=float)
        if not (math.isfinite(u) and np.all(np.isfinite(y))):
            self.skipped["nonfinite"] += 1
            return None
        if not self.options.limits.ok(self.variant, u, y):
            self.skipped["out_of_range"] += 1
            return None
        w = np.concatenate(([u], y))
        if self.t_prev is not None:
            d_ns = t_ns - self.t_prev
            if 0 <= d_ns < MIN_INTERVAL_NS:
                self.skipped["duplicate"] += 1
                return None
            if d_ns < 0 and -d_ns <= self._timeout_ns:
                self.skipped["out_of_order"] += 1
                return None
            if abs(d_ns) > self._timeout_ns:
                self.resets["gap" if d_ns > 0 else "time_jump_back"] += 1
                self.z = None
        if self.z is None:
            if self.t_prev is None:
                self.resets["start"] += 1
            self.z = initial_state(self.design, self.params, u, y)
        else:
            obs = self.design.discrete(self.period((t_ns - cast(int, self.t_prev)) * 1e-9))
            self.z = obs.F @ self.z + obs.G1 @ self.w_prev + obs.G0 @ w
        self.w_prev = w
        self.t_prev = t_ns
        self.accepted += 1
        return self.z
