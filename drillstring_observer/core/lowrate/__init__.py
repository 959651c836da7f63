"""Stick-slip from the logs rigs keep (1 Hz and slower): surface indicators per window of the time rotating on
bottom, the bit's SSI from the surface torque swing through the string's impedance, and the string as it grows
with depth (issue 25)."""

from drillstring_observer.core.lowrate.config import OPERATOR_WINDOW, IndicatorConfig, attenuation
from drillstring_observer.core.lowrate.stream import IndicatorStream, window_length
from drillstring_observer.core.lowrate.string_depth import StringAt, bha_length, string_at
from drillstring_observer.core.lowrate.summary import DepthRange, Episode, IndicatorSummary, summarize
from drillstring_observer.core.lowrate.windows import (
    CLASSES,
    COLUMNS,
    RECORDER_SIGNALS,
    UNCLASSIFIED,
    IndicatorRows,
    window_rows,
)

__all__ = [
    "CLASSES",
    "COLUMNS",
    "OPERATOR_WINDOW",
    "RECORDER_SIGNALS",
    "UNCLASSIFIED",
    "DepthRange",
    "Episode",
    "IndicatorConfig",
    "IndicatorRows",
    "IndicatorStream",
    "IndicatorSummary",
    "StringAt",
    "attenuation",
    "bha_length",
    "string_at",
    "summarize",
    "window_length",
    "window_rows",
]
