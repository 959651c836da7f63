"""Analysis of a whole log: signals on one time base through estimation, smoothing and detection."""

from __future__ import annotations

from drillstring_observer.core.analysis.alignment import FIELD_OF, SIGNAL_FIELDS, Aligner, align, concat_signals
from drillstring_observer.core.analysis.analyzer import (
    ESTIMATOR_LABELS,
    ESTIMATORS,
    AnalysisConfig,
    AnalysisResult,
    Analyzer,
    Part,
    Signals,
    analyze,
    chunks_of,
)

__all__ = [
    "ESTIMATORS",
    "ESTIMATOR_LABELS",
    "FIELD_OF",
    "SIGNAL_FIELDS",
    "Aligner",
    "AnalysisConfig",
    "AnalysisResult",
    "Analyzer",
    "Part",
    "Signals",
    "align",
    "analyze",
    "chunks_of",
    "concat_signals",
]
