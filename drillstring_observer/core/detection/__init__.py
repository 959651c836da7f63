"""Detection: stick phases, stick-slip cycles, severity classes and events from a bit-speed signal."""

from __future__ import annotations

from drillstring_observer.core.detection.config import SETTABLE, SEVERITIES, DetectorConfig
from drillstring_observer.core.detection.detector import BatchDetector, StreamingDetector, detect
from drillstring_observer.core.detection.records import DetectorResult, Event, WindowStats

__all__ = [
    "SETTABLE",
    "SEVERITIES",
    "BatchDetector",
    "DetectorConfig",
    "DetectorResult",
    "Event",
    "StreamingDetector",
    "WindowStats",
    "detect",
]
