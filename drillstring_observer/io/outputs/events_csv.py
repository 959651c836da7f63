"""events.csv and stick_phases.csv: the detector's events and stick phases (file adapter).

Times are seconds from the log start (``time_s``, ``start_s``, ``end_s``; the start itself
is ``start_time_s`` in summary.json); a log stamped in wall-clock time also gets ISO 8601
UTC columns (``time_utc``, ``start_utc``, ``end_utc``), never raw epoch seconds. Speeds
carry their unit in the header (``min_bit_speed_rad_s`` or ``min_bit_speed_rpm``), the
stuck share is a fraction of the window (0..1); ``rig_state`` the rig's state at the event
(``not rotating``, ``stalled``, ``rotating``, ``off bottom``, ``on bottom``).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from drillstring_observer.core.analysis import AnalysisResult
from drillstring_observer.io.outputs.files import open_output
from drillstring_observer.io.units import SI, OutputUnits, is_wall_clock, iso_utc


def fmt(x: float | None) -> str:
    """A number in a CSV: 6 significant digits, empty for None or NaN."""
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.6g}"


def fmt_time(x: float | None) -> str:
    """A time in s in a CSV: milliseconds, empty for None or NaN."""
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3f}"


def log_start(res: AnalysisResult) -> float:
    """The first stamp of the log [s] (0 for an empty one)."""
    t0 = res.summary.start_time_s
    if t0 is None and res.signals is not None and res.signals.t_ns.size:
        t0 = float(res.signals.t[0])
    return float(t0 or 0.0)


def write_events_csv(res: AnalysisResult, path: Path, units: OutputUnits = SI) -> None:
    t0 = log_start(res)
    utc = is_wall_clock(t0)
    ks = units.speed_scale
    with open_output(path, "w") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "time_s",
                *(["time_utc"] if utc else []),
                "kind",
                "severity",
                "ssi",
                "stuck_share",
                "period_s",
                units.column("min_bit_speed", "speed"),
                units.column("max_bit_speed", "speed"),
                "rig_state",
            ]
        )
        for e in res.detection.events:
            w.writerow(
                [
                    fmt_time(e.time - t0),
                    *([iso_utc(e.time)] if utc else []),
                    e.kind,
                    e.severity,
                    fmt(e.ssi),
                    fmt(e.stick_fraction),
                    fmt(e.period),
                    fmt(e.min_bit_speed * ks),
                    fmt(e.max_bit_speed * ks),
                    e.state,
                ]
            )


def write_phases_csv(res: AnalysisResult, path: Path, units: OutputUnits = SI) -> None:
    t0 = log_start(res)
    utc = is_wall_clock(t0)
    with open_output(path, "w") as fh:
        w = csv.writer(fh)
        w.writerow(["start_s", "end_s", "duration_s", *(["start_utc", "end_utc"] if utc else [])])
        for a, b in res.detection.phases:
            w.writerow(
                [fmt_time(a - t0), fmt_time(b - t0), fmt_time(b - a), *([iso_utc(a), iso_utc(b)] if utc else [])]
            )
