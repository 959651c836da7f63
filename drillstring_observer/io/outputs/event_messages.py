"""Stick-slip events as diagnostic_msgs/DiagnosticArray CDR bytes (offline, no rclpy)."""

from __future__ import annotations

import math

from drillstring_observer.core.detection import Event
from drillstring_sim.io.bag_writer import typestore

LEVELS = {"none": 0, "mild": 1, "severe": 2}


def event_values(e: Event) -> dict[str, str]:
    period = "nan" if math.isnan(e.period) else f"{e.period:.3f}"
    return {
        "kind": e.kind,
        "severity": e.severity,
        "ssi": f"{e.ssi:.4f}",
        "period_s": period,
        "stick_fraction": f"{e.stick_fraction:.4f}",
        "min_bit_speed": f"{e.min_bit_speed:.4f}",
        "max_bit_speed": f"{e.max_bit_speed:.4f}",
        "start_time": f"{e.episode_start:.3f}",
        "time": f"{e.time:.3f}",
        "rig_state": e.state,
    }


def event_message(e: Event) -> tuple[int, str]:
    """(level, message) of an event: OK when cleared, WARN mild, ERROR severe."""
    level = 0 if e.kind == "clear" else LEVELS[e.severity]
    period = "nan" if math.isnan(e.period) else f"{e.period:.3f}"
    return (
        level,
        f"stick-slip {e.kind}: {e.severity} (SSI {e.ssi:.2f}, period {period} s, stuck {100 * e.stick_fraction:.0f} %)"
        + (f", {e.state}" if e.state else ""),
    )


def event_array_cdr(e: Event, t_ns: int) -> bytes:
    ts = typestore()
    ty = ts.types
    level, msg = event_message(e)
    status = ty["diagnostic_msgs/msg/DiagnosticStatus"](
        level=level,
        name="drillstring_observer: stick-slip",
        message=msg,
        hardware_id="drill_string",
        values=[ty["diagnostic_msgs/msg/KeyValue"](key=k, value=v) for k, v in event_values(e).items()],
    )
    hdr = ty["std_msgs/msg/Header"](
        stamp=ty["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id="drillstring"
    )
    arr = ty["diagnostic_msgs/msg/DiagnosticArray"](header=hdr, status=[status])
    return bytes(ts.serialize_cdr(arr, "diagnostic_msgs/msg/DiagnosticArray"))
