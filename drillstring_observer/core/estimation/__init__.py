"""Estimation: the PI unknown-input observer of the paper (eq. 12-16) and its Kalman form, streaming and batch."""

from __future__ import annotations

from drillstring_observer.core.estimation.augmented import POLE_PRESETS, Variant, parse_poles
from drillstring_observer.core.estimation.batch import SKIP_REASONS, BatchObserver
from drillstring_observer.core.estimation.credibility import (
    Credibility,
    InnovationMonitor,
    LogCredibility,
    fastest_mode_period,
)
from drillstring_observer.core.estimation.design import ObserverDesign, design_observer
from drillstring_observer.core.estimation.discretise import DiscreteObserver, van_loan
from drillstring_observer.core.estimation.gains import (
    TABLE1_TUNING,
    TUNING_SCALING,
    KalmanTuning,
    design_names,
    kalman_model,
    kalman_steady,
)
from drillstring_observer.core.estimation.linear_run import run_real
from drillstring_observer.core.estimation.observer import ObserverOptions, StreamingObserver, off_nominal_array
from drillstring_sim.core.stream_gaps import StreamGaps

__all__ = [
    "POLE_PRESETS",
    "SKIP_REASONS",
    "TABLE1_TUNING",
    "TUNING_SCALING",
    "BatchObserver",
    "Credibility",
    "DiscreteObserver",
    "InnovationMonitor",
    "KalmanTuning",
    "LogCredibility",
    "ObserverDesign",
    "ObserverOptions",
    "StreamGaps",
    "StreamingObserver",
    "Variant",
    "design_names",
    "design_observer",
    "fastest_mode_period",
    "kalman_model",
    "kalman_steady",
    "off_nominal_array",
    "parse_poles",
    "run_real",
    "van_loan",
]
