"""Writing analysis results (file adapter): one module per output, gathered here.

estimates.csv (``estimates_csv``), events.csv and stick_phases.csv (``events_csv``),
summary.json (``summary_json``), report.png (``plot_data`` gathers, ``figure`` draws),
results.mcap (``results_mcap``); units of what a person reads in ``out_units``. The
``write_*`` functions take a whole-array result (``core.analysis.analyze``); the pipeline
feeds the same writers chunk by chunk.
"""

from __future__ import annotations

from pathlib import Path

from drillstring_observer.core.analysis import AnalysisResult, Part, chunks_of
from drillstring_observer.io.outputs.estimates_csv import EstimatesCsv
from drillstring_observer.io.outputs.events_csv import write_events_csv, write_phases_csv
from drillstring_observer.io.outputs.figure import draw_report, robust_limits
from drillstring_observer.io.outputs.plot_data import PLOT_BUCKETS, Envelope, Plot, envelope, spans
from drillstring_observer.io.outputs.results_mcap import RESULTS_CHUNK, ResultsMcap
from drillstring_observer.io.outputs.summary_json import write_summary
from drillstring_observer.io.units import FIELD, SI, OutputUnits

_spans = spans  # the name the tests knew

__all__ = [
    "FIELD",
    "PLOT_BUCKETS",
    "RESULTS_CHUNK",
    "SI",
    "Envelope",
    "EstimatesCsv",
    "OutputUnits",
    "Plot",
    "ResultsMcap",
    "draw_report",
    "envelope",
    "parts_of",
    "robust_limits",
    "spans",
    "write_estimates_csv",
    "write_events_csv",
    "write_phases_csv",
    "write_report_png",
    "write_results_mcap",
    "write_summary",
]


def parts_of(res: AnalysisResult):
    """A whole-array result as the parts a chunked run hands out (views, no copies); the
    window statistics go with the first."""
    lo = 0
    for sig in chunks_of(res.signals):
        n = sig.t_ns.size
        z = None if res.z is None else res.z[lo : lo + n]
        reason = None if res.reason is None else res.reason[lo : lo + n]
        yield Part(sig, z, res.detection.stuck[lo : lo + n], reason, list(res.detection.stats) if lo == 0 else [])
        lo += n


def write_estimates_csv(res: AnalysisResult, path: Path, units: OutputUnits = SI) -> None:
    w = EstimatesCsv(path, units)
    for part in parts_of(res):
        w.add(part, res.state_names)
    w.close()


def write_report_png(res: AnalysisResult, path: Path, title: str = "", units: OutputUnits = SI) -> dict:
    """The figure of a whole-array result (returns ``draw_report``'s y-limits)."""
    plot = Plot(res.signals.t_ns.size)
    for part in parts_of(res):
        plot.add(part, res.state_names)
    return draw_report(plot, res, path, title, units)


def write_results_mcap(res: AnalysisResult, path: Path) -> int:
    """results.mcap of a whole-array result (0 and no file when there is no estimate)."""
    if res.z is None:
        return 0
    w = ResultsMcap(path, res.state_names)
    for part in parts_of(res):
        w.add(part, res.detection.events)
    return w.close(res.detection.events)
