"""Whole-log analysis: observer + detector over aligned signal arrays (pure numpy core); the
batch face of the core objects the observer node runs live, for ``drillstring_analyze`` and tests."""

from __future__ import annotations

import math
import time
from array import array
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from drillstring_observer.core.detection import SEVERITIES, BatchDetector, DetectorConfig, DetectorResult, WindowStats
from drillstring_observer.core.estimation import (
    BatchObserver,
    KalmanTuning,
    ObserverDesign,
    ObserverOptions,
    Variant,
    design_observer,
)
from drillstring_observer.core.smoothing import RtsSmoother, stick_share
from drillstring_observer.core.smoothing.stick import StickAwareSmoother
from drillstring_observer.errors import ObserverDesignError
from drillstring_sim.core.params import DrillStringParams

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
    weight_on_bit: np.ndarray | None = None  # N, measured (a rig's hook-load-derived WOB)
    torque_on_bit: np.ndarray | None = None  # N·m, measured downhole

    @property
    def t(self) -> np.ndarray:
        return self.t_ns * 1e-9

    def concat(self, other: Signals) -> Signals:
        """These samples followed by ``other``'s (the same signals present in both)."""
        return Signals(
            **{k: (None if v is None else np.concatenate((v, getattr(other, k)))) for k, v in vars(self).items()}
        )

    def select(self, rows) -> Signals:
        """The same signals at some samples (a slice gives views, a mask copies)."""
        return Signals(**{k: (None if v is None else v[rows]) for k, v in vars(self).items()})

    def median_period(self) -> float:
        if self.t_ns.size < 2:
            return math.nan
        return float(np.median(np.diff(self.t_ns))) * 1e-9


@dataclass
class AnalysisConfig:
    """What to run over a log: the observer design (a name of ``design_names()``), its
    pole set, the variant (``auto``, ``current`` or ``torque``), the Kalman tuning, the
    detector settings and the observer's gap timeout [s]. The detector runs on the
    estimated bit speed when the observer can run, else on a measured bit speed if the
    log has one. The estimator (``ESTIMATORS``): ``auto`` (the default: the stick/slip-aware
    estimate where ``estimator_choice`` keeps it, the linear RTS one elsewhere), ``smoother``
    (stick/slip-aware everywhere), ``rts`` (the linear Rauch–Tung–Striebel smoother) or ``filter``
    (the causal Kalman filter, equal to the live node); ``poles`` is always the causal filter."""

    design: str = "kalman"
    poles: str = "paper"
    variant: str = "auto"  # auto: current when current+voltage exist, else torque
    tuning: KalmanTuning = field(default_factory=KalmanTuning)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    timeout: float = 1.0
    estimator: str = "auto"
    fine_grid: int = 1  # the stick/slip pass's fine rows per sample interval at low rates (1: off; ``stick_fine``)

    def __post_init__(self) -> None:
        if self.estimator not in ESTIMATORS or not (isinstance(self.fine_grid, int) and 1 <= self.fine_grid <= 100):
            raise ObserverDesignError(
                f"estimator must be {' or '.join(map(repr, ESTIMATORS))}, got {self.estimator!r}"
                if self.estimator not in ESTIMATORS
                else f"fine grid must be an integer 1-100, got {self.fine_grid!r}"
            )


ESTIMATORS = ("auto", "smoother", "rts", "filter")
ESTIMATOR_LABELS = {
    "auto": "auto smoother",
    "smoother": "stick/slip-aware smoother",
    "rts": "RTS smoother",
    "filter": "causal filter",
}


@dataclass
class AnalysisResult:
    signals: Signals | None  # None from Analyzer.finish (the samples went out chunk by chunk)
    design: ObserverDesign | None
    variant: str | None
    z: np.ndarray | None  # (N, n) estimates, NaN where a sample was skipped
    detection: DetectorResult
    detector_source: str  # estimate | measured
    summary: dict
    state_names: tuple[str, ...] = ()
    reason: np.ndarray | None = None  # (N,) int8 why a sample got no estimate (batch_observer.SKIP_REASONS)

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


CHUNK = 1 << 17  # samples per chunk of a whole-array analysis (as the log reader hands them out)


@dataclass
class Part:
    """One chunk through the analysis: its signals, estimates and per-sample stick state,
    why a sample got no estimate (``SKIP_REASONS`` indexes, None without an observer) and
    the detector's window statistics completed in this chunk (for the figure's overview)."""

    signals: Signals
    z: np.ndarray | None
    stuck: np.ndarray
    reason: np.ndarray | None = None
    stats: list[WindowStats] = field(default_factory=list)


class Analyzer:
    """The whole-log analysis fed chunk by chunk: memory bounded by the chunk, not the log.

    The first chunk fixes what the log allows (the observer variant from the signals it
    has, the nominal sample period from its median interval); every later chunk goes on
    from the carried observer and detector states, so the results do not depend on the
    chunking. ``finish`` gives the detection and the summary."""

    def __init__(self, params: DrillStringParams, cfg: AnalysisConfig | None = None) -> None:
        self.params = params
        self.cfg = cfg or AnalysisConfig()
        self.started = False
        self.timing = {"observe": 0.0, "detect": 0.0}

    def _start(self, sig: Signals) -> None:
        cfg = self.cfg
        self.started = True
        self.period = period = sig.median_period()
        reasons = []
        variant = choose_variant(sig, cfg.variant)
        if variant is None:
            need = {"current": "motor current and voltage", "torque": "surface torque"}.get(
                cfg.variant, "motor current and voltage, or surface torque"
            )
            reasons.append(f"the log has no {need}")
        if not (period <= MAX_OBSERVER_PERIOD):
            reasons.append(
                f"the log is sampled every {period:.3g} s, too slow to resolve stick-slip "
                f"(periods of a few seconds need at least {1 / MAX_OBSERVER_PERIOD:g} Hz)"
            )
        self.design = self.observer = None
        self.variant = None
        self.reason = "; ".join(reasons)
        self.estimator = cfg.estimator if cfg.design == "kalman" else "filter"
        self.smoother = None
        self.pending: Signals | None = None  # samples fed, not yet out of the smoother
        self.pending_reason: np.ndarray | None = None
        if not reasons:
            self.design = design_observer(self.params, cfg.design, cfg.poles, Variant(variant), cfg.tuning)
            opts = ObserverOptions(sample_period=period, timeout=cfg.timeout)
            if self.estimator == "filter":
                self.observer = BatchObserver(self.design, self.params, opts)
            else:
                self.smoother = make_smoother(self.estimator, self.design, self.params, opts, cfg.fine_grid)
                self.observer = self.smoother.filter
            self.variant = variant
        self.names = self.design.system.state_names if self.design else ()
        if sig.bit_speed_measured is not None and self.observer is None:
            self.source = "measured"
        elif self.observer is not None:
            self.source = "estimate"
        else:
            self.source = "none"
        self.detector = BatchDetector(cfg.detector)
        self.t_first = int(sig.t_ns[0]) if sig.t_ns.size else 0
        self.t_last = self.t_first
        self.samples = 0
        self.truth = sig.bit_speed_true is not None and self.observer is not None
        self.err = [0.0, 0, 0.0, 0]  # squared bit-speed error sum, count; torque-on-bit sum, count
        # window statistics (one per block, 172 800 a day) folded in as they come
        self.sev_time: Counter[str] = Counter()
        self.ssi = array("d")
        self.stuck_samples = self.detected_samples = 0

    def _drain(self) -> list[WindowStats]:
        """The window statistics completed since the last call, folded into the summary's
        counters and handed out (the detector keeps none)."""
        stats = self.detector.stats
        for st in stats:
            self.sev_time[st.severity] += st.duration
        self.ssi.extend(st.ssi for st in stats)
        out = list(stats)
        stats.clear()
        return out

    @property
    def estimated(self) -> bool:
        return self.observer is not None

    def feed(self, sig: Signals) -> Part:
        """The part of the log that is final after this chunk: the chunk itself, or with a
        smoother the samples older than its lag (the rest comes out later, or from ``flush``)."""
        if not self.started:
            self._start(sig)
        z = reason = None
        if self.observer is not None:
            if self.variant == "current":
                u, y = sig.motor_voltage, np.column_stack([sig.surface_speed, sig.motor_current])
            else:
                u, y = sig.surface_torque, sig.surface_speed[:, None]
            t0 = time.perf_counter()
            if self.smoother is None:
                out = self.observer.feed(sig.t_ns, u, y)
                z, reason = out.z, out.reason
            else:
                z = self.smoother.feed(sig.t_ns, u, y)
                sig, reason = self._out(sig, self.smoother.last_reason, z.shape[0])
            self.timing["observe"] += time.perf_counter() - t0
        return self._detect(sig, z, reason)

    def _out(self, sig: Signals | None, reason: np.ndarray | None, k: int) -> tuple[Signals, np.ndarray | None]:
        """The k oldest samples held for the smoother (and why any got no estimate), ``sig``
        (new) held after them."""
        held = sig if self.pending is None else (self.pending if sig is None else self.pending.concat(sig))
        why = (
            reason
            if self.pending_reason is None
            else (self.pending_reason if reason is None else np.concatenate([self.pending_reason, reason]))
        )
        self.pending, self.pending_reason = held.select(slice(k, None)), why[k:]
        return held.select(slice(0, k)), why[:k]

    def flush(self) -> Part | None:
        """The samples still held by the smoother, estimated to the end of the log (None
        without a smoother or when nothing is held); call after the last ``feed``."""
        if self.smoother is None or self.pending is None:
            return None
        t0 = time.perf_counter()
        z = self.smoother.finish()
        self.timing["observe"] += time.perf_counter() - t0
        sig, reason = self._out(None, None, z.shape[0])
        part = self._detect(sig, z, reason)
        self.pending = self.pending_reason = None
        return part

    def _detect(self, sig: Signals, z: np.ndarray | None, reason: np.ndarray | None = None) -> Part:
        if self.source == "measured":
            bit = sig.bit_speed_measured
        elif self.source == "estimate":
            bit = z[:, self.names.index("bit_speed")]
        else:
            bit = None
        t0 = time.perf_counter()
        stuck = (
            self.detector.feed(sig.t_ns, bit, sig.surface_speed) if bit is not None else np.zeros(sig.t_ns.size, bool)
        )
        if bit is not None:
            self.stuck_samples += int(stuck.sum())
            self.detected_samples += int(np.count_nonzero(np.isfinite(bit)))
        stats = self._drain()
        self.timing["detect"] += time.perf_counter() - t0
        if sig.t_ns.size:
            self.samples += int(sig.t_ns.size)
            self.t_last = int(sig.t_ns[-1])
            if self.truth:
                m = sig.t >= self.t_first * 1e-9 + ERROR_SETTLE
                for k, (name, true) in enumerate(
                    (("bit_speed", sig.bit_speed_true), ("torque_on_bit", sig.torque_on_bit_true))
                ):
                    if true is None:
                        continue
                    e = z[m, self.names.index(name)] - true[m]
                    e = e[np.isfinite(e)]
                    self.err[2 * k] += float(np.dot(e, e))
                    self.err[2 * k + 1] += int(e.size)
        return Part(sig, z, stuck, reason, stats)

    def finish(self) -> AnalysisResult:
        """The detection (its window statistics folded into the summary) and the summary; no
        per-sample arrays: those went out with the parts (``flush`` first with a smoother).
        ``detection.stats`` holds the window statistics completed at the end, after the last part."""
        self.flush()
        t0 = time.perf_counter()
        detection = self.detector.finish()
        detection.stats = self._drain()
        self.timing["detect"] += time.perf_counter() - t0
        if self.observer is not None:
            ob = self.observer
            obs_info = {
                "estimated": True,
                "design": self.design.label,
                "estimator": self.estimator,
                "variant": self.variant,
                "samples_used": int(ob.accepted),
                "samples_skipped": dict(+ob.skipped),
                "resets": dict(+ob.resets),
                **stick_share(self.smoother),
            }
        else:
            obs_info = {"estimated": False, "reason": self.reason}
        summary = self._summary(obs_info, detection)
        summary["timing_s"] = {k: round(v, 3) for k, v in self.timing.items()}
        return AnalysisResult(None, self.design, self.variant, None, detection, self.source, summary, self.names)

    def _classified(self, sev_time: Counter, det: DetectorResult) -> dict:
        """The time by severity of the windows classified, the time not classified (no period
        measured yet, or settling), and whether the log was too short to classify at all."""
        classified = self.detector.classified_time
        unclassified = max(0.0, float(sum(sev_time.values())) - classified)
        by_sev = {s: float(sev_time.get(s, 0.0)) for s in SEVERITIES}
        by_sev["none"] = max(
            0.0, by_sev["none"] - unclassified
        )  # windows not classified are reported "none": not a verdict
        return {
            "time_by_severity_s": {s: round(v, 3) for s, v in by_sev.items()},
            "unclassified_s": round(unclassified, 3),
            # stops seen but no period measured: a log without a stop and without a period is not stick-slip
            "too_short_to_classify": bool(self.source != "none" and classified == 0.0 and det.phases),
        }

    def _summary(self, obs_info: dict, det: DetectorResult) -> dict:
        period = self.period
        sev_time = self.sev_time
        episodes = Counter(e.severity for e in det.events if e.kind in ("start", "change"))
        ssi = np.frombuffer(self.ssi, dtype=float) if len(self.ssi) else np.zeros(0)
        stick_durations = [b - a for a, b in det.phases]
        summary = {
            "start_time_s": self.t_first * 1e-9,
            "duration_s": (self.t_last - self.t_first) * 1e-9,
            "samples": self.samples,
            "sample_rate_hz": _clean(1.0 / period) if period and period > 0 else None,
            "observer": obs_info,
            "detector_input": self.source,
            "stick_slip": {
                **self._classified(sev_time, det),
                "stuck_share": round(self.stuck_samples / self.detected_samples, 4) if self.detected_samples else None,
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
        if self.truth:
            e = self.err
            summary["estimation_error"] = {
                "after_s": ERROR_SETTLE,
                "bit_speed_rms": _clean(math.sqrt(e[0] / e[1])) if e[1] else None,
                "torque_on_bit_rms": _clean(math.sqrt(e[2] / e[3])) if e[3] else None,
            }
        return summary


def make_smoother(
    estimator: str, design: ObserverDesign, params: DrillStringParams, opts: ObserverOptions, fine_grid: int = 1
):
    """The smoother named by ``estimator`` (``rts``, ``smoother`` or ``auto``), fed like ``RtsSmoother``."""
    rts = RtsSmoother(design, params, opts)
    return (
        rts if estimator == "rts" else StickAwareSmoother(rts, params, choose=estimator == "auto", fine_max=fine_grid)
    )


def chunks_of(sig: Signals, size: int = CHUNK):
    """Consecutive slices of whole-array signals (views, no copies)."""
    n = sig.t_ns.size
    for lo in range(0, max(n, 1), size):
        yield sig.select(slice(lo, lo + size))


def analyze(sig: Signals, params: DrillStringParams, cfg: AnalysisConfig | None = None) -> AnalysisResult:
    """The analysis of whole arrays (tests, the demo): the chunked ``Analyzer`` over slices
    of ``sig``, with the per-sample estimates and stick states gathered."""
    an = Analyzer(params, cfg)
    zs, stucks, reasons, stats = [], [], [], []
    for part in [*map(an.feed, chunks_of(sig)), an.flush()]:
        if part is not None:
            zs.append(part.z)
            stucks.append(part.stuck)
            reasons.append(part.reason)
            stats.extend(part.stats)
    res = an.finish()
    res.signals = sig
    res.z = np.concatenate(zs) if an.estimated else None
    res.reason = np.concatenate(reasons) if an.estimated else None
    res.detection.stuck = np.concatenate(stucks)
    res.detection.stats = stats + res.detection.stats
    return res


def _clean(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v
