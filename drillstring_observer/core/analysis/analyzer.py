"""Whole-log analysis: observer + detector over aligned signal arrays (pure numpy core); the
batch face of the core objects the observer node runs live, for ``drillstring_analyze`` and tests."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from drillstring_observer.core.analysis.config import AnalysisConfig, DetectorInput
from drillstring_observer.core.analysis.signals import Signals, choose_variant
from drillstring_observer.core.analysis.summary import ObserverSummary, StringModel, Summary, Tally
from drillstring_observer.core.detection import BatchDetector, DetectorResult, WindowStats
from drillstring_observer.core.estimation import (
    BatchObserver,
    ObserverDesign,
    ObserverOptions,
    Variant,
    design_observer,
    fastest_mode_period,
)
from drillstring_observer.core.lowrate import COLUMNS, IndicatorRows, IndicatorStream, IndicatorSummary
from drillstring_observer.core.smoothing import Estimator, make_smoother, stick_share
from drillstring_observer.core.wave import WaveCredibility, WaveSmoother, choose_estimator, make_wave_smoother
from drillstring_sim.core.distributed.string import LUMPED_SHARE
from drillstring_sim.core.params import DrillStringParams

MODE_SAMPLES = 8  # samples a torsional period the wave relation needs (bench/lowrate.py --rates: 9-16 → 7-11 %)
GAP_SAMPLES = 2.5  # a stamp gap starts a new stream from the timeout, or this many nominal intervals if longer
CHUNK = 1 << 15  # samples per chunk of a whole-array analysis (as the log reader hands them out: OUT_CHUNK)


def torsional_period(p: DrillStringParams) -> float:
    """The period [s] of the two-inertia model's torsional mode, 2π/√(k·(1/Jt + 1/Jb)): the string's shortest."""
    return 2.0 * math.pi / math.sqrt(p.k * (1.0 / p.Jt + 1.0 / p.Jb))


def resolution(period: float, fastest: float, torsional: float, wave: bool) -> list[str]:
    """Why samples every ``period`` s cannot carry an estimate (none when they can): the model's fastest mode
    (string or drive) aliased (the credibility rule), or, where the wave relation makes the estimate (a long string,
    ``wave``), fewer than MODE_SAMPLES samples a torsional period: its fronts are placed between samples, and at
    3-6 samples a period the bit-speed error on 1-3 km strings is 15-38 % of the mean surface speed, at 9-16 it is
    7-11 % (``bench/lowrate.py --rates``). The two-inertia model of a short string is estimated from fewer (a lab
    rig at 3.3 samples a period: 2 % of its mean speed, ``test_stiff_motor``)."""
    if not period < fastest:
        return [
            f"the log is sampled every {period:.3g} s, too slow to resolve the rig model's fastest oscillation "
            f"(a period of {fastest:.3g} s, string or drive: it needs more than {1 / fastest:.3g} Hz)"
        ]
    if wave and not period <= torsional / MODE_SAMPLES:
        return [
            f"the log is sampled every {period:.3g} s, too slow for the wave relation on this long string (its "
            f"torsional period {torsional:.3g} s needs {MODE_SAMPLES} samples a period: {MODE_SAMPLES / torsional:.3g}"
            " Hz or more)"
        ]
    return []


NO_GEOMETRY = (
    "no string geometry: the two-inertia model, right while the torque's travel time down the pipe is under "
    f"{LUMPED_SHARE:.0%} of the period (a short string, a lab rig); on a longer string it is off by up to several "
    "times the mean speed, and the surface signals cannot tell: give the string's geometry: in --params"
)


@dataclass
class AnalysisResult:
    signals: Signals | None  # None from Analyzer.finish (the samples went out chunk by chunk)
    design: ObserverDesign | None
    variant: Variant | None
    z: np.ndarray | None  # (N, n) estimates, NaN where a sample was skipped
    detection: DetectorResult
    detector_input: DetectorInput
    summary: Summary
    state_names: tuple[str, ...] = ()
    reason: np.ndarray | None = None  # (N,) int8 why a sample got no estimate (estimation.SKIP_REASONS)
    indicators: IndicatorRows | None = None  # the surface indicators' windows (``core.lowrate``)

    @property
    def bit_speed_est(self) -> np.ndarray | None:
        return None if self.z is None else self.z[:, self.state_names.index("bit_speed")]

    @property
    def torque_on_bit_est(self) -> np.ndarray | None:
        return None if self.z is None else self.z[:, self.state_names.index("torque_on_bit")]


@dataclass
class Part:
    """One chunk through the analysis: its signals, estimates and per-sample stick state,
    why a sample got no estimate (``SKIP_REASONS`` indexes, None without an observer) and
    the detector's window statistics completed in this chunk (for the figure's overview), and the rig's
    state per sample (``rig_state.STATES`` codes)."""

    signals: Signals
    z: np.ndarray | None
    stuck: np.ndarray
    reason: np.ndarray | None = None
    stats: list[WindowStats] = field(default_factory=list)
    states: np.ndarray | None = None


@dataclass
class _Held:
    """The samples fed to a smoother and not yet out of it, and why any got no estimate."""

    signals: Signals
    reason: np.ndarray


class Analyzer:
    """The whole-log analysis fed chunk by chunk: memory bounded by the chunk, not the log.

    The first chunk fixes what the log allows (the observer variant from the signals it
    has, the nominal sample period from its median interval); every later chunk goes on
    from the carried observer and detector states, so the results do not depend on the
    chunking. ``finish`` gives the detection and the summary."""

    def __init__(self, params: DrillStringParams, cfg: AnalysisConfig | None = None) -> None:
        self.params = params
        self.cfg = cfg or AnalysisConfig()
        self.timing = {"observe": 0.0, "detect": 0.0}
        self.detector: BatchDetector | None = None  # made with the first chunk

    def _start(self, sig: Signals) -> None:
        cfg = self.cfg
        self.period = period = sig.median_period()
        reasons = []
        variant = choose_variant(sig, cfg.variant)
        if variant is None:
            need = {"current": "motor current and voltage", "torque": "surface torque"}.get(
                cfg.variant, "motor current and voltage, or surface torque"
            )
            reasons.append(f"the log has no {need}")
        self.design = self.observer = self.smoother = None
        self.variant = None
        self.estimator = Estimator(cfg.estimator) if cfg.design == "kalman" else Estimator.FILTER
        self.held: _Held | None = None
        design = None if variant is None else design_observer(self.params, cfg.design, cfg.poles, variant, cfg.tuning)
        if design is not None:
            wave = (
                self.estimator is not Estimator.FILTER
                and choose_estimator(cfg.geometry, None, 1 / period).kind == "wave"
            )
            reasons += resolution(period, fastest_mode_period(design), torsional_period(self.params), wave)
        self.reason = "; ".join(reasons)
        if design is not None and variant is not None and not reasons:
            self.design = design
            opts = ObserverOptions(sample_period=period, timeout=max(cfg.timeout, GAP_SAMPLES * period))
            if self.estimator is Estimator.FILTER:
                self.observer = BatchObserver(self.design, self.params, opts)
            else:
                self.smoother = make_smoother(self.estimator, self.design, self.params, opts, cfg.fine_grid)
                names = self.design.system.state_names
                self.smoother, _ = make_wave_smoother(
                    self.smoother, cfg.geometry, names, variant, self.params.K, period
                )
                self.observer = self.smoother.filter
            self.variant = variant
        self.names = self.design.system.state_names if self.design else ()
        if self.observer is not None:
            self.source = DetectorInput.ESTIMATE
        else:
            self.source = DetectorInput.MEASURED if sig.bit_speed_measured is not None else DetectorInput.NONE
        gap = max(cfg.detector.timeout, GAP_SAMPLES * period)  # a log every 3 s is not a gap at every sample
        self.detector = BatchDetector(replace(cfg.detector, timeout=gap) if math.isfinite(gap) else cfg.detector)
        self.tally = Tally(
            int(sig.t_ns[0]) if sig.t_ns.size else 0,
            sig.bit_speed_true is not None and self.estimated,
            self.detector.cfg.timeout,
            cfg.detector.min_surface_speed,
        )
        self.tally.indicators = self._indicators(sig, period)

    def _indicators(self, sig: Signals, period: float) -> IndicatorStream | None:
        """The surface indicators' stream, for a log at ``min_rate_hz`` or faster (the bands the detector's)."""
        cfg = self.cfg
        ind = replace(cfg.indicators, mild_ssi=cfg.detector.mild_ssi, severe_ssi=cfg.detector.severe_ssi)
        if not (period <= 1.0 / ind.min_rate_hz):
            return None
        has = {name for name in ("weight_on_bit", *COLUMNS) if getattr(sig, name) is not None}
        return IndicatorStream(ind, cfg.geometry, period, has)

    def _drain(self) -> list[WindowStats]:
        """The window statistics completed since the last call, folded into the summary's
        counters and handed out (the detector keeps none)."""
        assert self.detector is not None
        stats = self.detector.stats
        self.tally.windows(stats)
        out = list(stats)
        stats.clear()
        return out

    @property
    def estimated(self) -> bool:
        return self.observer is not None

    def feed(self, sig: Signals) -> Part:
        """The part of the log that is final after this chunk: the chunk itself, or with a
        smoother the samples older than its lag (the rest comes out later, or from ``flush``)."""
        if self.detector is None:
            self._start(sig)
        z = reason = None
        if self.observer is not None:
            assert self.variant is not None
            u, y = sig.observer_io(self.variant)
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
        held = self.held
        if held is None:
            assert sig is not None and reason is not None
            all_sig, why = sig, reason
        else:
            all_sig = held.signals if sig is None else held.signals.concat(sig)
            why = held.reason if reason is None else np.concatenate([held.reason, reason])
        self.held = _Held(all_sig.select(slice(k, None)), why[k:])
        return all_sig.select(slice(0, k)), why[:k]

    def flush(self) -> Part | None:
        """The samples still held by the smoother, estimated to the end of the log (None
        without a smoother or when nothing is held); call after the last ``feed``."""
        if self.smoother is None or self.held is None:
            return None
        t0 = time.perf_counter()
        z = self.smoother.finish()
        self.timing["observe"] += time.perf_counter() - t0
        sig, reason = self._out(None, None, z.shape[0])
        part = self._detect(sig, z, reason)
        self.held = None
        return part

    def _detect(self, sig: Signals, z: np.ndarray | None, reason: np.ndarray | None = None) -> Part:
        if self.source is DetectorInput.MEASURED:
            bit = sig.bit_speed_measured
        elif self.source is DetectorInput.ESTIMATE:
            assert z is not None
            bit = z[:, self.names.index("bit_speed")]
        else:
            bit = None
        assert self.detector is not None
        t0 = time.perf_counter()
        effort = sig.motor_current if sig.motor_current is not None else sig.surface_torque
        states = self.tally.states.feed(sig.t_ns, sig.surface_speed, sig.weight_on_bit, effort)
        if self.tally.indicators is not None:
            self.tally.indicators.feed({name: getattr(sig, name) for name in ("t_ns", *COLUMNS)}, states)
        stuck = (
            self.detector.feed(sig.t_ns, bit, sig.surface_speed) if bit is not None else np.zeros(sig.t_ns.size, bool)
        )
        self.tally.part(sig.t_ns, bit, stuck)
        stats = self._drain()
        self.tally.states.annotate(self.detector.events)
        self.timing["detect"] += time.perf_counter() - t0
        if sig.t_ns.size and self.tally.truth and z is not None:
            bit_est, tob_est = z[:, self.names.index("bit_speed")], z[:, self.names.index("torque_on_bit")]
            self.tally.errors(sig.t, ((bit_est, sig.bit_speed_true), (tob_est, sig.torque_on_bit_true)))
        return Part(sig, z, stuck, reason, stats, states)

    def finish(self) -> AnalysisResult:
        """The detection (its window statistics folded into the summary) and the summary; no
        per-sample arrays: those went out with the parts (``flush`` first with a smoother).
        ``detection.stats`` holds the window statistics completed at the end, after the last part."""
        self.flush()
        assert self.detector is not None
        t0 = time.perf_counter()
        events = self.detector.events
        detection = self.detector.finish()
        detection.stats = self._drain()
        self.tally.states.annotate(events)
        detection.events = list(events)
        self.timing["detect"] += time.perf_counter() - t0
        ind = self.tally.indicators
        if ind is not None:
            ind.finish()
        summary = self._summary(detection)
        summary.timing_s = {k: round(v, 3) for k, v in self.timing.items()}
        res = AnalysisResult(None, self.design, self.variant, None, detection, self.source, summary, self.names)
        res.indicators = ind.all_rows() if ind is not None else None
        return res

    def _indicator_summary(self) -> IndicatorSummary | None:
        ind = self.tally.indicators
        if ind is not None:
            return ind.summary()
        if not math.isfinite(self.period):
            return None
        why = (
            f"the log is sampled every {self.period:.3g} s, slower than {self.cfg.indicators.min_rate_hz:g} Hz: "
            "no surface indicators (a field period's swing falls between the samples)"
        )
        return IndicatorSummary.nothing(why)

    def _observer_summary(self) -> ObserverSummary:
        if self.observer is None or self.design is None:
            return ObserverSummary(False, reason=self.reason)
        ob = self.observer
        return ObserverSummary(
            True,
            design=self.design.label,
            estimator=self.estimator,
            variant=self.variant,
            samples_used=int(ob.accepted),
            samples_skipped=dict(+ob.skipped),
            resets=dict(+ob.resets),
            stick_share=stick_share(self.smoother),
            string_model=self._string_model(),
        )

    def _string_model(self) -> StringModel | None:
        """The string model used (``wave.make_wave_smoother`` chose the same); without a geometry the two-inertia
        model, and the summary says what that assumes (nothing in a log of surface signals tells a long string)."""
        if self.smoother is None:
            return None
        if self.cfg.geometry is None:
            return StringModel("lumped", None, NO_GEOMETRY)
        c = choose_estimator(self.cfg.geometry, None, 1.0 / self.period)
        tau = c.travel_time if math.isfinite(c.travel_time) else None
        return StringModel(c.kind, tau, c.why)

    def wave_credibility(self) -> WaveCredibility | None:
        """The wave relation's own check of its estimate (a bit that turns backwards), None without it: the
        lumped model's innovations judge the lumped model, not the wave relation's estimate."""
        return self.smoother.credibility() if isinstance(self.smoother, WaveSmoother) else None

    def _summary(self, det: DetectorResult) -> Summary:
        period, tally = self.period, self.tally
        assert self.detector is not None
        rate = 1.0 / period if period and period > 0 else None
        return Summary(
            start_time_s=tally.t_first * 1e-9,
            duration_s=(tally.t_last - tally.t_first) * 1e-9,
            samples=tally.samples,
            sample_rate_hz=rate if rate is None or np.isfinite(rate) else None,
            observer=self._observer_summary(),
            detector_input=self.source,
            stick_slip=tally.stick_slip(det, self.detector.classified_time, self.source),
            ssi=tally.ssi_summary(),
            estimation_error=tally.estimation_error(),
            rig_states=tally.rig_states(det),
            indicators=self._indicator_summary(),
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
    res.z = np.concatenate([z for z in zs if z is not None]) if an.estimated else None
    res.reason = np.concatenate([r for r in reasons if r is not None]) if an.estimated else None
    res.detection.stuck = np.concatenate(stucks)
    res.detection.stats = stats + res.detection.stats
    return res
