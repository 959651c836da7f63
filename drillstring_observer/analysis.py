"""Whole-log analysis: observer + detector over aligned signal arrays (pure numpy core).

The same core objects run live in the observer node; this module is the batch face
used by ``drillstring_analyze`` and the tests.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from drillstring_sim.params import DrillStringParams

from .design import Design, KalmanTuning, ObserverDesign, Variant, design_observer
from .detector import SEVERITIES, DetectorConfig, DetectorResult, detect
from .observer import ObserverOptions, run

# a log sampled slower than this cannot resolve a stick-slip cycle (periods of seconds)
MAX_OBSERVER_PERIOD = 0.2  # s (5 Hz)
ERROR_SETTLE = 5.0  # s: estimation errors are reported after this much of the log


@dataclass
class Signals:
    """Aligned signals on one time base (the surface speed's); SI units, NaN = missing."""

    t_ns: np.ndarray
    surface_speed: np.ndarray
    motor_current: np.ndarray | None = None
    motor_voltage: np.ndarray | None = None
    surface_torque: np.ndarray | None = None
    bit_speed_measured: np.ndarray | None = None
    bit_speed_true: np.ndarray | None = None
    torque_on_bit_true: np.ndarray | None = None

    @property
    def t(self) -> np.ndarray:
        return self.t_ns * 1e-9

    def median_period(self) -> float:
        if self.t_ns.size < 2:
            return math.nan
        return float(np.median(np.diff(self.t_ns))) * 1e-9


@dataclass
class AnalysisConfig:
    design: str = "kalman"
    poles: str = "paper"
    variant: str = "auto"  # auto: current when current+voltage exist, else torque
    tuning: KalmanTuning = field(default_factory=KalmanTuning)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    timeout: float = 1.0


@dataclass
class AnalysisResult:
    signals: Signals
    design: ObserverDesign | None
    variant: str | None
    z: np.ndarray | None  # (N, n) estimates, NaN where a sample was skipped
    detection: DetectorResult
    detector_source: str  # estimate | measured
    summary: dict
    state_names: tuple[str, ...] = ()

    @property
    def bit_speed_est(self) -> np.ndarray | None:
        return None if self.z is None else self.z[:, self.state_names.index("bit_speed")]

    @property
    def torque_on_bit_est(self) -> np.ndarray | None:
        return None if self.z is None else self.z[:, self.state_names.index("torque_on_bit")]


def choose_variant(sig: Signals, wanted: str) -> str | None:
    has_current = sig.motor_current is not None and sig.motor_voltage is not None
    has_torque = sig.surface_torque is not None
    if wanted == "current":
        return "current" if has_current else None
    if wanted == "torque":
        return "torque" if has_torque else None
    return "current" if has_current else ("torque" if has_torque else None)


def analyze(sig: Signals, params: DrillStringParams, cfg: AnalysisConfig | None = None) -> AnalysisResult:
    cfg = cfg or AnalysisConfig()
    period = sig.median_period()
    reasons = []
    variant = choose_variant(sig, cfg.variant)
    if variant is None:
        need = {"current": "motor current and voltage", "torque": "surface torque"}.get(cfg.variant, "motor current and voltage, or surface torque")
        reasons.append(f"the log has no {need}")
    if not (period <= MAX_OBSERVER_PERIOD):
        reasons.append(
            f"the log is sampled every {period:.3g} s, too slow to resolve stick-slip "
            f"(periods of a few seconds need at least {1 / MAX_OBSERVER_PERIOD:g} Hz)"
        )
    z = None
    design = None
    obs_info: dict = {"estimated": False}
    timing: dict[str, float] = {}
    if not reasons:
        design = design_observer(params, Design(cfg.design), cfg.poles, Variant(variant), cfg.tuning)
        if variant == "current":
            u, y = sig.motor_voltage, np.column_stack([sig.surface_speed, sig.motor_current])
        else:
            u, y = sig.surface_torque, sig.surface_speed[:, None]
        t_obs = time.perf_counter()
        res = run(design, params, sig.t_ns, u, y, ObserverOptions(sample_period=period, timeout=cfg.timeout))
        timing["observe"] = round(time.perf_counter() - t_obs, 3)
        z = res.z
        obs_info = {
            "estimated": True,
            "design": design.label,
            "variant": variant,
            "samples_used": int(res.accepted.sum()),
            "samples_skipped": dict(res.skipped),
            "resets": dict(res.resets),
        }
    else:
        obs_info["reason"] = "; ".join(reasons)
    names = design.system.state_names if design else ()
    if sig.bit_speed_measured is not None and (z is None or cfg.variant == "measured"):
        source, bit = "measured", sig.bit_speed_measured
    elif z is not None:
        source, bit = "estimate", z[:, names.index("bit_speed")]
    else:
        source, bit = "none", None
    t_det = time.perf_counter()
    if bit is not None:
        detection = detect(sig.t_ns, bit, sig.surface_speed, cfg.detector)
    else:
        detection = detect(sig.t_ns[:0], np.zeros(0), np.zeros(0), cfg.detector)
    timing["detect"] = round(time.perf_counter() - t_det, 3)
    summary = _summary(sig, period, obs_info, detection, source, z, names, cfg)
    summary["timing_s"] = timing
    return AnalysisResult(sig, design, variant if z is not None else None, z, detection, source, summary, names)


def _rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else math.nan


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _summary(sig, period, obs_info, det: DetectorResult, source, z, names, cfg) -> dict:
    t = sig.t
    duration = float(t[-1] - t[0]) if t.size else 0.0
    sev_time = Counter()
    for st in det.stats:
        sev_time[st.severity] += cfg.detector.block
    episodes = Counter(e.severity for e in det.events if e.kind in ("start", "change"))
    ssi = np.array([s.ssi for s in det.stats if s.severity != "none" or True])
    stick_durations = [b - a for a, b in det.phases]
    summary = {
        "duration_s": duration,
        "samples": int(t.size),
        "sample_rate_hz": _clean(1.0 / period) if period and period > 0 else None,
        "observer": obs_info,
        "detector_input": source,
        "stick_slip": {
            "time_by_severity_s": {s: float(sev_time.get(s, 0.0)) for s in SEVERITIES},
            "episodes_by_severity": {s: int(episodes.get(s, 0)) for s in SEVERITIES[1:]},
            "events": len(det.events),
            "stick_phases": len(det.phases),
            "stick_time_s": float(sum(stick_durations)),
            "mean_stick_duration_s": _clean(float(np.mean(stick_durations))) if stick_durations else None,
            "mean_period_s": _clean(float(np.mean([c.period for c in det.cycles]))) if det.cycles else None,
        },
        "ssi": {
            "mean": _clean(float(np.mean(ssi))) if ssi.size else None,
            "max": _clean(float(np.max(ssi))) if ssi.size else None,
            "p95": _clean(float(np.percentile(ssi, 95))) if ssi.size else None,
        },
    }
    if z is not None and sig.bit_speed_true is not None:
        m = t >= t[0] + ERROR_SETTLE
        summary["estimation_error"] = {
            "after_s": ERROR_SETTLE,
            "bit_speed_rms": _clean(_rms(z[m, names.index("bit_speed")] - sig.bit_speed_true[m])),
            "torque_on_bit_rms": _clean(_rms(z[m, names.index("torque_on_bit")] - sig.torque_on_bit_true[m])),
        }
    return summary
