"""Analysis of a whole log: signals on one time base through estimation, smoothing and detection."""

from __future__ import annotations

from drillstring_observer.core.analysis.alignment import FIELD_OF, SIGNAL_FIELDS, Aligner, align, concat_signals
from drillstring_observer.core.analysis.analyzer import (
    AnalysisResult,
    Analyzer,
    Part,
    analyze,
    chunks_of,
)
from drillstring_observer.core.analysis.config import AnalysisConfig, DetectorInput
from drillstring_observer.core.analysis.signals import Signals, choose_variant
from drillstring_observer.core.analysis.summary import (
    EstimationError,
    ObserverSummary,
    SourceSummary,
    SsiSummary,
    StickSlipSummary,
    Summary,
)

__all__ = [
    "FIELD_OF",
    "SIGNAL_FIELDS",
    "Aligner",
    "AnalysisConfig",
    "AnalysisResult",
    "Analyzer",
    "DetectorInput",
    "EstimationError",
    "ObserverSummary",
    "Part",
    "Signals",
    "SourceSummary",
    "SsiSummary",
    "StickSlipSummary",
    "Summary",
    "align",
    "analyze",
    "choose_variant",
    "chunks_of",
    "concat_signals",
]
