"""The analysis of a log in numbers, as typed values: what summary.json holds (``io/outputs/summary_json``
writes it) and how its counters are folded in while the log streams through."""

from __future__ import annotations

import math
from array import array
from collections import Counter, defaultdict
from dataclasses import dataclass, field

import numpy as np

from drillstring_observer.core.analysis.config import DetectorInput
from drillstring_observer.core.analysis.rig_tally import StateTally, cycle_figures
from drillstring_observer.core.detection import SEVERITIES, DetectorResult, WindowStats
from drillstring_observer.core.estimation import Credibility, Variant
from drillstring_observer.core.lowrate import IndicatorStream, IndicatorSummary
from drillstring_observer.core.smoothing import Estimator

ERROR_SETTLE = 5.0  # s: estimation errors are reported after this much of the log


@dataclass(frozen=True)
class StringModel:
    """The string model the estimate used (``wave.choose_estimator``): ``lumped`` (the two-inertia model) or
    ``wave`` (the wave relation for bit speed and torque-on-bit), the torsional travel time τ [s] and why."""

    kind: str
    travel_time_s: float | None
    why: str


@dataclass(frozen=True)
class ObserverSummary:
    """Whether the log was estimated; if so by what and how many samples it used, else why not."""

    estimated: bool
    reason: str = ""  # why there is no estimate
    design: str = ""
    estimator: Estimator | None = None
    variant: Variant | None = None
    samples_used: int = 0
    samples_skipped: dict[str, int] = field(default_factory=dict)
    resets: dict[str, int] = field(default_factory=dict)
    stick_share: float | None = None  # the stick/slip-aware estimators' share of the rows
    string_model: StringModel | None = None  # with a string geometry: lumped or wave relation, and why


@dataclass(frozen=True)
class StickSlipSummary:
    time_by_severity_s: dict[str, float]
    unclassified_s: float
    too_short_to_classify: bool
    stuck_share: float | None
    episodes_by_severity: dict[str, int]
    events: int
    stick_phases: int
    stick_time_s: float
    mean_stick_duration_s: float | None
    mean_period_s: float | None  # of the cycles, long stops left out (CycleFigures)
    median_period_s: float | None = None
    period_p10_s: float | None = None
    period_p90_s: float | None = None
    long_stops: int = 0  # stick phases longer than the median cycle: not stick-slip cycles
    long_stop_time_s: float = 0.0


@dataclass(frozen=True)
class RigStateSummary:
    """Time in each rig state (``rig_state.STATES``) and the stick-slip shares of the time drilling: on
    bottom and rotating when the log has a WOB (``basis`` "on bottom"), else rotating (``basis`` "rotating")."""

    time_by_state_s: dict[str, float]
    basis: str
    basis_time_s: float
    stick_slip_share: dict[str, float | None]  # mild, severe: share of the basis time
    stuck_share_rotating: float | None  # stick phases (long stops left out) / rotating time


@dataclass(frozen=True)
class SsiSummary:
    mean: float | None
    max: float | None
    p95: float | None


@dataclass(frozen=True)
class EstimationError:
    """RMS errors against the log's true bit speed and torque-on-bit (a simulator's log), after ``after_s``."""

    after_s: float
    bit_speed_rms: float | None
    torque_on_bit_rms: float | None


@dataclass(frozen=True)
class SourceSummary:
    """What the log source read (``drillstring_analyze``'s pipeline fills it)."""

    log: str
    messages: int
    skipped_messages: int
    skipped_rows: dict[str, int] | None = None
    late_samples: int = 0
    salvaged: str | None = None


@dataclass
class Summary:
    """The analysis of one log. The core fills the analysis; the pipeline adds the credibility
    verdict, its timing and the source (``Summary.credibility``, ``timing_s``, ``source``, ``warnings``)."""

    start_time_s: float
    duration_s: float
    samples: int
    sample_rate_hz: float | None
    observer: ObserverSummary
    detector_input: DetectorInput
    stick_slip: StickSlipSummary
    ssi: SsiSummary
    estimation_error: EstimationError | None = None
    credibility: Credibility | None = None
    timing_s: dict[str, float] = field(default_factory=dict)
    source: SourceSummary | None = None
    warnings: list[str] | None = None
    rig_states: RigStateSummary | None = None
    indicators: IndicatorSummary | None = None  # the surface indicators (``core.lowrate``), None: not computed


class Tally:
    """The summary's counters, folded in as the parts of a log go by (bounded memory: the window
    statistics, one per detector block, 172 800 a day, leave only their severity time and SSI)."""

    def __init__(self, t_first_ns: int, truth: bool, gap_s: float = 1.0, min_surface_speed: float = 0.3) -> None:
        self.states = StateTally(int(round(gap_s * 1e9)), min_surface_speed)
        self.t_first = self.t_last = t_first_ns
        self.samples = 0
        self.truth = truth  # the log has the true bit speed and there is an estimate to compare
        self.err: list[float] = [0.0, 0, 0.0, 0]  # squared bit-speed error sum, count; torque-on-bit sum, count
        self.sev_time: defaultdict[str, float] = defaultdict(float)
        self.ssi = array("d")
        self.stuck_samples = self.detected_samples = 0
        self.indicators: IndicatorStream | None = None  # the surface indicators' windows (a log at >= 0.2 Hz)

    def windows(self, stats: list[WindowStats]) -> None:
        for st in stats:
            self.sev_time[st.severity] += st.duration
        self.ssi.extend(st.ssi for st in stats)
        self.states.windows(stats)

    def part(self, t_ns: np.ndarray, bit: np.ndarray | None, stuck: np.ndarray) -> None:
        if bit is not None:
            self.stuck_samples += int(stuck.sum())
            self.detected_samples += int(np.count_nonzero(np.isfinite(bit)))
        if t_ns.size:
            self.samples += int(t_ns.size)
            self.t_last = int(t_ns[-1])

    def errors(self, t: np.ndarray, pairs) -> None:
        """Fold in the estimation errors of (estimate, truth or None) pairs, bit speed then torque-on-bit."""
        m = t >= self.t_first * 1e-9 + ERROR_SETTLE
        for k, (est, true) in enumerate(pairs):
            if true is None:
                continue
            e = est[m] - true[m]
            e = e[np.isfinite(e)]
            self.err[2 * k] += float(np.dot(e, e))
            self.err[2 * k + 1] += int(e.size)

    def estimation_error(self) -> EstimationError | None:
        if not self.truth:
            return None
        e = self.err
        return EstimationError(
            ERROR_SETTLE,
            _clean(math.sqrt(e[0] / e[1])) if e[1] else None,
            _clean(math.sqrt(e[2] / e[3])) if e[3] else None,
        )

    def stick_slip(self, det: DetectorResult, classified: float, source: DetectorInput) -> StickSlipSummary:
        """The time by severity of the windows classified, the time not classified (no period
        measured yet, or settling), whether the log was too short to classify at all, and the stick phases."""
        sev_time = self.sev_time
        unclassified = max(0.0, float(sum(sev_time.values())) - classified)
        by_sev = {s: float(sev_time.get(s, 0.0)) for s in SEVERITIES}
        # windows not classified are reported "none": not a verdict
        by_sev["none"] = max(0.0, by_sev["none"] - unclassified)
        episodes = Counter(e.severity for e in det.events if e.kind in ("start", "change"))
        stick_durations = [b - a for a, b in det.phases]
        cyc = cycle_figures(det)
        return StickSlipSummary(
            time_by_severity_s={s: round(v, 3) for s, v in by_sev.items()},
            unclassified_s=round(unclassified, 3),
            # stops seen but no period measured: a log without a stop and without a period is not stick-slip
            too_short_to_classify=bool(source is not DetectorInput.NONE and classified == 0.0 and det.phases),
            stuck_share=round(self.stuck_samples / self.detected_samples, 4) if self.detected_samples else None,
            episodes_by_severity={s: int(episodes.get(s, 0)) for s in SEVERITIES[1:]},
            events=len(det.events),
            stick_phases=len(det.phases),
            stick_time_s=float(sum(stick_durations)),
            mean_stick_duration_s=_clean(float(np.mean(stick_durations))) if stick_durations else None,
            mean_period_s=cyc.mean_period_s,
            median_period_s=cyc.median_period_s,
            period_p10_s=cyc.period_p10_s,
            period_p90_s=cyc.period_p90_s,
            long_stops=cyc.long_stops,
            long_stop_time_s=cyc.long_stop_time_s,
        )

    def rig_states(self, det: DetectorResult) -> RigStateSummary:
        by_state, basis, basis_t, shares, stuck = self.states.figures(cycle_figures(det).stick_time_s)
        return RigStateSummary(
            time_by_state_s=by_state,
            basis=basis,
            basis_time_s=round(basis_t, 3),
            stick_slip_share={k: (None if v is None else round(v, 4)) for k, v in shares.items()},
            stuck_share_rotating=None if stuck is None else round(stuck, 4),
        )

    def ssi_summary(self) -> SsiSummary:
        ssi = np.frombuffer(self.ssi, dtype=float) if len(self.ssi) else np.zeros(0)
        if not ssi.size:
            return SsiSummary(None, None, None)
        return SsiSummary(
            _clean(float(np.mean(ssi))), _clean(float(np.max(ssi))), _clean(float(np.percentile(ssi, 95)))
        )


def _clean(v: float) -> float | None:
    return None if not math.isfinite(v) else v
