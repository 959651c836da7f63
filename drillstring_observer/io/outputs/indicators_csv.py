"""indicators.csv and indicator_events.csv: the surface indicators per window and their episodes (file adapter).

One row per window (``core.lowrate``): its start and end (seconds from the log start, UTC beside for a
wall-clock log), whether it counted (rotating on bottom), the bit's depth, the string's first-mode period there,
the torque spread index, the rpm spread, the bit's SSI estimated from the torque swing (``bit_ssi_lower_bound``
1 where an averaging channel leaves it a lower bound), its class (empty: not classified), the downhole tool's SSI
where the log has one, the mean surface speed and the period the samples resolve. The events: a ``start`` and an
``end`` row for each run of windows of one class above none, with its largest SSI and depth.
"""

from __future__ import annotations

import csv
from pathlib import Path

from drillstring_observer.core.analysis import AnalysisResult
from drillstring_observer.core.lowrate import CLASSES, UNCLASSIFIED
from drillstring_observer.io.outputs.events_csv import fmt, fmt_time, log_start
from drillstring_observer.io.outputs.files import open_output
from drillstring_observer.io.units import SI, OutputUnits, is_wall_clock, iso_utc


def write_indicators_csv(res: AnalysisResult, out: Path, units: OutputUnits = SI) -> bool:
    """indicators.csv and indicator_events.csv in ``out``; False (nothing written) without indicators."""
    rows, ind = res.indicators, res.summary.indicators
    if rows is None or ind is None:
        return False
    t0 = log_start(res)
    utc = is_wall_clock(t0)
    ks = units.speed_scale
    with open_output(out / "indicators.csv", "w") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "start_s",
                *(["start_utc"] if utc else []),
                "end_s",
                "on_bottom",
                "bit_depth_m",
                "string_period_s",
                "torque_spread_index",
                "rpm_spread",
                "bit_ssi_est",
                "bit_ssi_lower_bound",
                "class",
                "bit_ssi_measured",
                units.column("mean_surface_speed", "speed"),
                "resolved_period_s",
            ]
        )
        for i in range(len(rows)):
            start = rows.start_ns[i] * 1e-9
            c = int(rows.cls[i])
            w.writerow(
                [
                    fmt_time(start - t0),
                    *([iso_utc(start)] if utc else []),
                    fmt_time(rows.end_ns[i] * 1e-9 - t0),
                    int(rows.on_bottom[i]),
                    fmt(float(rows.depth_m[i])),
                    fmt(float(rows.period_s[i])),
                    fmt(float(rows.tsi[i])),
                    fmt(float(rows.rpm_spread[i])),
                    fmt(float(rows.bit_ssi[i])),
                    int(rows.lower_bound[i]),
                    "" if c == UNCLASSIFIED else CLASSES[c],
                    fmt(float(rows.measured_ssi[i])),
                    fmt(float(rows.mean_speed[i]) * ks),
                    fmt(float(rows.resolved_period_s[i])),
                ]
            )
    with open_output(out / "indicator_events.csv", "w") as fh:
        w = csv.writer(fh)
        w.writerow(
            ["time_s", *(["time_utc"] if utc else []), "kind", "severity", "max_bit_ssi", "bit_depth_m", "rig_state"]
        )
        for e in ind.episodes:
            for kind, t_ns in (("start", e.start_ns), ("end", e.end_ns)):
                t = t_ns * 1e-9
                row = [fmt_time(t - t0), *([iso_utc(t)] if utc else []), kind, e.severity, fmt(e.max_bit_ssi)]
                w.writerow([*row, fmt(e.depth_m), "on bottom" if ind.on_bottom_from != "rotating" else "rotating"])
    return True
