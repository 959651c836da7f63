"""The fleet's tables: one row per log, one per event (file adapter).

``COLUMNS`` declares the row once (name, Arrow type, meaning): the Parquet schema, the CSV's
column order and the README's table come from it. A row is built from the log's own
summary.json as ``drillstring_analyze`` writes it (same numbers, same rounding); a failed log
is a row with ``status`` ``failed``, the ``reason``, and no numbers. Units are SI (s, rad/s,
N·m), as in summary.json.
"""

from __future__ import annotations

import os
from pathlib import Path

import pyarrow as pa
import pyarrow.compute
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from drillstring_observer.io.fleet.inputs import FleetLog
from drillstring_observer.io.outputs import cannot_write

OK, FAILED = "ok", "failed"

COLUMNS: tuple[tuple[str, pa.DataType, str], ...] = (
    ("log", pa.string(), "the log's path as named"),
    ("rig", pa.string(), "rig (from the path or --pattern)"),
    ("well", pa.string(), "well (from the path or --pattern)"),
    ("output", pa.string(), "its drillstring_analyze outputs, relative to DIR"),
    ("status", pa.string(), "ok | failed"),
    ("reason", pa.string(), "why it failed (or what of a damaged log was read)"),
    ("start_time_s", pa.float64(), "log start [s] (epoch for a wall-clock log)"),
    ("start_time_utc", pa.string(), "log start, ISO 8601 UTC, for a wall-clock log"),
    ("duration_s", pa.float64(), "length of the log [s]"),
    ("sample_rate_hz", pa.float64(), "analysis rate [Hz]"),
    ("samples", pa.int64(), "samples analysed"),
    ("observer", pa.string(), "design estimator (variant), or none: why"),
    ("detector_input", pa.string(), "estimate | measured | none"),
    ("time_none_s", pa.float64(), "time without stick-slip [s]"),
    ("time_mild_s", pa.float64(), "time in mild stick-slip [s]"),
    ("time_severe_s", pa.float64(), "time in severe stick-slip [s]"),
    ("stick_slip_share", pa.float64(), "(mild + severe) / all classified time"),
    ("stuck_share", pa.float64(), "share of the stick-slip time the bit was stuck"),
    ("ssi_mean", pa.float64(), "stick-slip index, mean over the windows"),
    ("ssi_p95", pa.float64(), "stick-slip index, 95th percentile"),
    ("events", pa.int64(), "stick-slip events (start, change, clear)"),
    ("median_period_s", pa.float64(), "median stick-slip cycle period [s] (long stops left out)"),
    ("long_stops", pa.int64(), "stick phases longer than the median cycle (not cycles)"),
    ("time_on_bottom_s", pa.float64(), "time rotating on bottom [s] (logs with WOB)"),
    ("time_rotating_s", pa.float64(), "time rotating, on or off bottom [s]"),
    ("time_not_rotating_s", pa.float64(), "time not rotating or stalled [s]"),
    ("drilling_basis", pa.string(), "what the drilling shares are of: on bottom | rotating"),
    ("severe_share_drilling", pa.float64(), "severe stick-slip / time drilling (the basis)"),
    ("mild_share_drilling", pa.float64(), "mild stick-slip / time drilling (the basis)"),
    ("stick_phases", pa.int64(), "confirmed stick phases"),
    ("surface_window_s", pa.float64(), "surface indicators' window [s] (logs at 0.2 Hz or faster)"),
    ("surface_counted_s", pa.float64(), "time the surface indicators counted (rotating on bottom) [s]"),
    ("surface_time_none_s", pa.float64(), "counted time whose bit SSI from the surface torque is below mild [s]"),
    ("surface_time_mild_s", pa.float64(), "counted time of bit SSI from the surface torque 0.5-1 [s]"),
    (
        "surface_time_severe_s",
        pa.float64(),
        "counted time of bit SSI from the surface torque >= 1 (bit stopping) [s]",
    ),
    ("surface_severe_share", pa.float64(), "severe / classified counted time (surface indicators)"),
    ("surface_tsi_median", pa.float64(), "torque spread index (Tmax - Tmin)/Tavg, median over counted windows"),
    ("surface_bit_ssi_p90", pa.float64(), "bit SSI from the surface torque, 90th percentile over counted windows"),
    ("depth_from_m", pa.float64(), "shallowest bit depth of the counted windows [m]"),
    ("depth_to_m", pa.float64(), "deepest bit depth of the counted windows [m]"),
    ("bit_speed_rms_error", pa.float64(), "estimate vs the log's truth [rad/s] (logs with truth)"),
    ("torque_on_bit_rms_error", pa.float64(), "estimate vs the log's truth [N·m] (logs with truth)"),
    ("log_bytes", pa.int64(), "size of the log's files"),
    ("elapsed_s", pa.float64(), "analysis time of the log on its worker [s]"),
)
SCHEMA = pa.schema([(name, typ) for name, typ, _ in COLUMNS])

EVENT_COLUMNS: tuple[tuple[str, pa.DataType, str], ...] = (
    ("log", pa.string(), "the log's path as named"),
    ("rig", pa.string(), "rig"),
    ("well", pa.string(), "well"),
    ("time_s", pa.float64(), "when [s], the log's clock"),
    ("time_from_start_s", pa.float64(), "when [s], from the log start"),
    ("kind", pa.string(), "start | change | clear"),
    ("severity", pa.string(), "none | mild | severe"),
    ("ssi", pa.float64(), "stick-slip index"),
    ("period_s", pa.float64(), "stick-slip period [s]"),
    ("stick_fraction", pa.float64(), "share of the window the bit was stuck"),
    ("min_bit_speed", pa.float64(), "[rad/s]"),
    ("max_bit_speed", pa.float64(), "[rad/s]"),
    ("episode_start_s", pa.float64(), "when this episode started [s], the log's clock"),
    ("rig_state", pa.string(), "the rig's state then: not rotating | stalled | rotating | off bottom | on bottom"),
)
EVENT_SCHEMA = pa.schema([(name, typ) for name, typ, _ in EVENT_COLUMNS])

DEPTH_COLUMNS: tuple[tuple[str, pa.DataType, str], ...] = (
    ("log", pa.string(), "the log's path as named"),
    ("rig", pa.string(), "rig"),
    ("well", pa.string(), "well"),
    ("depth_from_m", pa.float64(), "bit depth range start [m] (empty: no depth in the log)"),
    ("depth_to_m", pa.float64(), "bit depth range end [m]"),
    ("period_s", pa.float64(), "the string's first-mode period used over the range [s]"),
    ("stiffness", pa.float64(), "the string's lumped stiffness k used [N·m/rad]"),
    ("windows", pa.int64(), "counted windows in the range"),
    ("time_none_s", pa.float64(), "counted time below mild [s]"),
    ("time_mild_s", pa.float64(), "counted time mild [s]"),
    ("time_severe_s", pa.float64(), "counted time severe (the bit stopping) [s]"),
)
DEPTH_SCHEMA = pa.schema([(name, typ) for name, typ, _ in DEPTH_COLUMNS])


def _observer(doc: dict) -> str:
    obs = doc["observer"]
    if not obs.get("estimated"):
        return f"none: {obs.get('reason', '')}"
    return f"{obs['design']} {obs.get('estimator', 'filter')} ({obs['variant']})"


def _share(sev: dict) -> float | None:
    total = sum(v for v in sev.values() if v is not None)
    return round((sev.get("mild", 0.0) + sev.get("severe", 0.0)) / total, 6) if total > 0 else None


def _states(rs: dict | None) -> dict:
    """The rig-state columns of a summary's ``rig_states`` (None: an older summary, no columns filled)."""
    if not rs:
        return {}
    t = rs["time_by_state_s"]
    share = rs.get("stick_slip_share") or {}
    return {
        "time_on_bottom_s": t.get("on bottom"),
        "time_rotating_s": sum(t.get(k, 0.0) for k in ("rotating", "off bottom", "on bottom")),
        "time_not_rotating_s": t.get("not rotating", 0.0) + t.get("stalled", 0.0),
        "drilling_basis": rs.get("basis"),
        "severe_share_drilling": share.get("severe"),
        "mild_share_drilling": share.get("mild"),
    }


def _surface(ind: dict | None) -> dict:
    """The surface-indicator columns of a summary's ``surface_indicators`` (None: not computed)."""
    if not ind or not ind.get("windows"):
        return {}
    t = ind.get("time_by_class_s") or {}
    ranges = [r for r in ind.get("depth_ranges") or [] if r.get("from_m") is not None]
    return {
        "surface_window_s": ind.get("window_s"),
        "surface_counted_s": ind.get("counted_time_s"),
        "surface_time_none_s": t.get("none"),
        "surface_time_mild_s": t.get("mild"),
        "surface_time_severe_s": t.get("severe"),
        "surface_severe_share": (ind.get("share_by_class") or {}).get("severe"),
        "surface_tsi_median": ind.get("tsi_median"),
        "surface_bit_ssi_p90": ind.get("bit_ssi_p90"),
        "depth_from_m": min((r["from_m"] for r in ranges), default=None),
        "depth_to_m": max((r["to_m"] for r in ranges), default=None),
    }


def depth_rows(log: FleetLog, doc: dict) -> list[dict]:
    """The surface indicators' depth ranges of one log (summary.json's) as table rows."""
    ind = doc.get("surface_indicators") or {}
    out = []
    for r in ind.get("depth_ranges") or []:
        t = r.get("time_by_class_s") or {}
        out.append(
            {
                "log": log.path,
                "rig": log.rig,
                "well": log.well,
                "depth_from_m": r.get("from_m"),
                "depth_to_m": r.get("to_m"),
                "period_s": r.get("period_s"),
                "stiffness": r.get("stiffness"),
                "windows": r.get("windows"),
                "time_none_s": t.get("none"),
                "time_mild_s": t.get("mild"),
                "time_severe_s": t.get("severe"),
            }
        )
    return out


def base_row(log: FleetLog, status: str, reason: str | None, log_bytes: int | None = None) -> dict:
    row = dict.fromkeys(SCHEMA.names)
    row.update(log=log.path, rig=log.rig, well=log.well, status=status, reason=reason, log_bytes=log_bytes)
    return row


def failed_row(log: FleetLog, reason: str, log_bytes: int | None = None) -> dict:
    return base_row(log, FAILED, reason, log_bytes)


def ok_row(log: FleetLog, doc: dict, output: str, log_bytes: int, elapsed: float) -> dict:
    """The row of a log analysed: every number as its summary.json (``doc``) has it."""
    ss, ssi, err = doc["stick_slip"], doc.get("ssi") or {}, doc.get("estimation_error") or {}
    sev = ss["time_by_severity_s"]
    row = base_row(log, OK, doc.get("source", {}).get("salvaged"), log_bytes)
    row.update(
        output=output,
        start_time_s=doc.get("start_time_s"),
        start_time_utc=doc.get("start_time_utc"),
        duration_s=doc.get("duration_s"),
        sample_rate_hz=doc.get("sample_rate_hz"),
        samples=doc.get("samples"),
        observer=_observer(doc),
        detector_input=doc.get("detector_input"),
        time_none_s=sev.get("none"),
        time_mild_s=sev.get("mild"),
        time_severe_s=sev.get("severe"),
        stick_slip_share=_share(sev),
        stuck_share=ss.get("stuck_share"),
        ssi_mean=ssi.get("mean"),
        ssi_p95=ssi.get("p95"),
        events=ss.get("events"),
        median_period_s=ss.get("median_period_s"),
        long_stops=ss.get("long_stops"),
        **_states(doc.get("rig_states")),
        **_surface(doc.get("surface_indicators")),
        stick_phases=ss.get("stick_phases"),
        bit_speed_rms_error=err.get("bit_speed_rms"),
        torque_on_bit_rms_error=err.get("torque_on_bit_rms"),
        elapsed_s=round(elapsed, 3),
    )
    return row


def event_rows(log: FleetLog, events, t_start: float) -> list[dict]:
    """The detector's events of one log (``core.detector_records.Event``) as table rows."""
    return [
        {
            "log": log.path,
            "rig": log.rig,
            "well": log.well,
            "time_s": e.time,
            "time_from_start_s": e.time - t_start,
            "kind": e.kind,
            "severity": e.severity,
            "ssi": e.ssi,
            "period_s": e.period,
            "stick_fraction": e.stick_fraction,
            "min_bit_speed": e.min_bit_speed,
            "max_bit_speed": e.max_bit_speed,
            "episode_start_s": e.episode_start,
            "rig_state": e.state or None,
        }
        for e in events
    ]


def _publish(path: Path, write) -> None:
    """``write(tmp)`` then rename onto ``path``: nothing half-written has the final name."""
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise cannot_write(path, err) from None


WELL_SUMS = ("duration_s", "surface_counted_s", "surface_time_none_s", "surface_time_mild_s", "surface_time_severe_s")


def well_table(table: pa.Table) -> pa.Table:
    """Per rig and well: the logs, their time and the surface indicators' counted time per class, with the shares
    of the classified counted time (pyarrow's group_by)."""
    ok = table.filter(pa.compute.equal(table["status"], OK))
    g = ok.group_by(["rig", "well"]).aggregate([("log", "count"), *((c, "sum") for c in WELL_SUMS)])
    g = g.rename_columns(["logs" if n == "log_count" else n.removesuffix("_sum") for n in g.column_names])
    classified = pa.compute.add(
        pa.compute.add(g["surface_time_none_s"], g["surface_time_mild_s"]), g["surface_time_severe_s"]
    )
    for c in ("none", "mild", "severe"):
        share = pa.compute.divide(
            g[f"surface_time_{c}_s"], pa.compute.if_else(pa.compute.greater(classified, 0), classified, None)
        )
        g = g.append_column(f"surface_{c}_share", share)
    return g.sort_by([("rig", "ascending"), ("well", "ascending")])


def write_tables(rows: list[dict], events: list[dict], out: Path, depths: list[dict] | None = None) -> None:
    """fleet.parquet, fleet.csv, fleet_events.parquet, the per-well table fleet_wells.csv and the per-depth-range
    table fleet_depths.parquet/.csv in ``out``."""
    table = pa.Table.from_pylist(rows, schema=SCHEMA)
    _publish(out / "fleet.parquet", lambda p: pq.write_table(table, p))
    _publish(out / "fleet.csv", lambda p: pacsv.write_csv(table, p))
    ev = pa.Table.from_pylist(events, schema=EVENT_SCHEMA)
    _publish(out / "fleet_events.parquet", lambda p: pq.write_table(ev, p))
    wells = well_table(table)
    _publish(out / "fleet_wells.csv", lambda p: pacsv.write_csv(wells, p))
    dt = pa.Table.from_pylist(depths or [], schema=DEPTH_SCHEMA)
    _publish(out / "fleet_depths.parquet", lambda p: pq.write_table(dt, p))
    _publish(out / "fleet_depths.csv", lambda p: pacsv.write_csv(dt, p))
