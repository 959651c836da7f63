"""The analysis' outputs: CSVs, summary.json, results.mcap, the report figure, the console, the output folder."""

from __future__ import annotations

from drillstring_observer.io.outputs.calibration import draw_calibration, string_lines, write_params_yaml
from drillstring_observer.io.outputs.console import (
    credibility_warning,
    estimation_line,
    headline,
    indicator_lines,
    plural,
    print_events,
    rig_line,
)
from drillstring_observer.io.outputs.estimates_csv import EstimatesCsv
from drillstring_observer.io.outputs.estimates_parquet import EstimatesParquet
from drillstring_observer.io.outputs.event_messages import event_message, event_values
from drillstring_observer.io.outputs.events_csv import write_events_csv, write_phases_csv
from drillstring_observer.io.outputs.figure import draw_report
from drillstring_observer.io.outputs.files import cannot_write
from drillstring_observer.io.outputs.folder import ensure_folder, prepare_output, staged_output
from drillstring_observer.io.outputs.indicators_csv import write_indicators_csv
from drillstring_observer.io.outputs.plot_data import Plot
from drillstring_observer.io.outputs.report import write_estimates_csv, write_report_png, write_results_mcap
from drillstring_observer.io.outputs.results_mcap import (
    DECIMATED,
    DECIMATED_NS,
    FULL,
    NONE,
    RESULTS_MODES,
    ResultsMcap,
)
from drillstring_observer.io.outputs.summary_json import rounded, summary_dict, write_summary

__all__ = [
    "DECIMATED",
    "DECIMATED_NS",
    "FULL",
    "NONE",
    "RESULTS_MODES",
    "EstimatesCsv",
    "EstimatesParquet",
    "Plot",
    "ResultsMcap",
    "cannot_write",
    "credibility_warning",
    "draw_calibration",
    "draw_report",
    "ensure_folder",
    "estimation_line",
    "event_message",
    "event_values",
    "headline",
    "indicator_lines",
    "plural",
    "prepare_output",
    "print_events",
    "rig_line",
    "rounded",
    "staged_output",
    "string_lines",
    "summary_dict",
    "write_estimates_csv",
    "write_events_csv",
    "write_indicators_csv",
    "write_params_yaml",
    "write_phases_csv",
    "write_report_png",
    "write_results_mcap",
    "write_summary",
]
