"""``drillstring_monitor status``: what the ROS graph holds of ours, through rclpy alone (no ros2 CLI).

The drillstring topics of the graph (the topic table's, and any other under /drillstring/)
with their publishers and the rate measured over a short window; the latest stick-slip
event and status (both transient-local: a late joiner like this one gets the last ones);
and the health every drillstring node reports on /diagnostics (the observer's first).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

from drillstring_observer.core.detection.rig_state import state_name
from drillstring_sim.errors import DrillstringError
from drillstring_sim.io import topics as T

LATCHED_TOPICS = (T.STICK_SLIP, T.STICK_SLIP_STATUS)
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


@dataclass
class Seen:
    """What one topic delivered in the window: message count and the last message."""

    type_name: str
    publishers: int
    count: int = 0
    last: object = None
    seconds: float = 0.0  # how long it was listened to (a topic discovered during the window: less than the window)
    health: dict = field(default_factory=dict)  # /diagnostics: {status name: the latest DiagnosticStatus}


def _message_types() -> dict[str, type]:
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import BatteryState, JointState

    return {
        T.JOINT_STATE: JointState,
        T.BATTERY_STATE: BatteryState,
        T.WRENCH_STAMPED: WrenchStamped,
        T.DIAGNOSTIC_ARRAY: DiagnosticArray,
        "rosgraph_msgs/msg/Clock": Clock,
    }


def ours(topic: str) -> bool:
    return (
        topic in T.SIMULATOR_TOPICS
        or topic in T.OBSERVER_TOPICS
        or topic.startswith("/drillstring/")
        or topic == T.DIAGNOSTICS
    )


def _graph_topics(node) -> dict[str, str]:
    return {n: ts[0] for n, ts in node.get_topic_names_and_types() if ours(n) and ts}


def _discover(ex, node, timeout: float, settle: float = 2.0) -> dict[str, str]:
    """Our topics on the graph ({name: type}): waits up to ``timeout`` s for the first, then
    until the list has not grown for ``settle`` s (DDS discovery of a new participant takes
    seconds on a loaded machine)."""
    found: dict[str, str] = {}
    start = time.monotonic()
    grew = start
    while True:
        now = time.monotonic()
        if (found and now - grew >= settle) or now - start >= timeout + (settle if found else 0.0):
            return found
        ex.spin_once(timeout_sec=0.05)
        names = _graph_topics(node)
        if set(names) - set(found):
            grew = time.monotonic()
        found.update(names)


def _subscribe(node, topics: dict[str, str], seen: dict[str, Seen]) -> dict[str, Seen]:
    """Subscribe to the topics not in ``seen`` yet (added to it)."""
    from drillstring_sim.ros.qos import LATCHED, sensor_qos

    types = _message_types()
    for name, type_name in sorted(topics.items()):
        if name in seen:
            continue
        s = seen[name] = Seen(type_name, node.count_publishers(name))
        cls = types.get(type_name)
        if cls is None:
            continue

        def on_msg(msg, s=s, diag=name == T.DIAGNOSTICS):
            s.count += 1
            s.last = msg
            if diag:
                s.health.update({st.name: st for st in msg.status})

        node.create_subscription(cls, name, on_msg, LATCHED if name in LATCHED_TOPICS else sensor_qos(False))
    return seen


def collect(
    window: float, rclpy_args: list[str] | None = None, context=None, discovery: float = 8.0
) -> tuple[int, dict[str, Seen]]:
    """(ROS domain, what each of our topics delivered in ``window`` s after discovery)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    ctx = context
    if ctx is None:
        ctx = rclpy.Context()
        rclpy.init(args=rclpy_args, context=ctx)
    node = rclpy.create_node(f"drillstring_status_{os.getpid()}", context=ctx, start_parameter_services=False)
    ex = SingleThreadedExecutor(context=ctx)
    try:
        ex.add_node(node)
        topics = _discover(ex, node, discovery)
        if not topics:
            raise DrillstringError(
                f"no drillstring topics on ROS domain {ctx.get_domain_id()} within {discovery:g} s (nothing running, "
                "or another "
                "ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE than the nodes')"
            )
        seen = _subscribe(node, topics, {})
        start = time.monotonic()
        since = dict.fromkeys(seen, start)
        end, look = start + window, start + 0.5
        while (now := time.monotonic()) < end:
            ex.spin_once(timeout_sec=0.05)
            if now >= look:  # a participant discovered late (a loaded machine): its topics join, rated over less time
                for name in set(_subscribe(node, _graph_topics(node), seen)) - set(since):
                    since[name] = now
                look = now + 0.5
        for name, s in seen.items():
            s.seconds = max(1e-3, end - since[name])
            s.publishers = node.count_publishers(name)
        return ctx.get_domain_id(), dict(sorted(seen.items()))
    finally:
        ex.shutdown()
        node.destroy_node()
        if context is None:
            rclpy.try_shutdown(context=ctx)


def _level(status) -> str:
    raw = status.level
    n = raw[0] if isinstance(raw, bytes | bytearray) else int(raw)
    return LEVELS.get(n, str(n))


def _values(status, keys: tuple[str, ...] | None = None) -> str:
    kv = {v.key: v.value for v in status.values}
    return ", ".join(f"{k} {kv[k]}" for k in (keys or tuple(kv)) if k in kv)


def report(domain: int, seen: dict[str, Seen], window: float) -> list[str]:
    """The lines ``status`` prints."""
    lines = [f"drillstring topics on ROS domain {domain} (rates over {window:g} s):"]
    width, twidth = max(len(t) for t in seen), max(len(s.type_name) for s in seen.values())
    for name, s in seen.items():
        pubs = f"{s.publishers} publisher{'s' if s.publishers != 1 else ''}"
        rate = "latched" if name in LATCHED_TOPICS else f"{s.count / (s.seconds or window):.1f} msg/s"
        lines.append(f"  {name:<{width}}  {s.type_name:<{twidth}}  {pubs:<13} {rate}")
    missing = [t for t in (*T.SIMULATOR_TOPICS, *T.OBSERVER_TOPICS) if t not in seen]
    if missing:
        lines.append(f"  not on the graph: {', '.join(missing)}")
    lines.append(_event_line(seen.get(T.STICK_SLIP)))
    lines.append(_status_line(seen.get(T.STICK_SLIP_STATUS)))
    lines.extend(_health_lines(seen.get(T.DIAGNOSTICS)))
    return lines


def _event_line(s: Seen | None) -> str:
    if s is None or s.last is None or not s.last.status:
        return "latest stick-slip event: none (no event published yet)"
    st = s.last.status[-1]
    kv = {v.key: v.value for v in st.values}
    at = f" at t = {kv['time']} s" if "time" in kv else ""
    return f"latest stick-slip event: {_level(st)} {st.message}{at}"


def _status_line(s: Seen | None) -> str:
    if s is None or s.last is None:
        return "stick-slip status: none published yet"
    vals = dict(zip(s.last.name, s.last.position, strict=False))
    sev = {0: "none", 1: "mild", 2: "severe"}.get(int(vals.get("severity_level", 0)), "?")
    state = vals.get("rig_state_level", float("nan"))
    parts = [sev] if not math.isfinite(state) else [f"{sev} ({state_name(int(state))})"]
    for key, fmt in (("ssi", "SSI {:.2f}"), ("stuck_share", "stuck {:.0%}"), ("period_s", "period {:.2f} s")):
        v = vals.get(key, float("nan"))
        if math.isfinite(v):  # NaN while unknown: left out, never "nan"
            parts.append(fmt.format(v).replace("%", " %"))
    if vals.get("cycle_severity_level", float("nan")) >= 0:  # the last window alone: the per-cycle SSI's class
        parts.append("last cycle " + {0: "none", 1: "mild", 2: "severe"}.get(int(vals["cycle_severity_level"]), "?"))
    if vals.get("detector_input_level", float("nan")) == 1.0:  # a long string: on the wave relation's estimate
        lag = vals.get("detector_lag_s", float("nan"))
        parts.append("on the wave estimate" + (f" ({lag:.2f} s late)" if math.isfinite(lag) else ""))
    return "stick-slip status: " + ", ".join(parts)


def _health_lines(s: Seen | None) -> list[str]:
    if s is None or not s.health:
        return ["health (/diagnostics): nothing received (the observer reports once a second)"]
    order = sorted(s.health, key=lambda n: (not n.startswith("drillstring_observer"), n))
    lines = ["health (/diagnostics):"]
    for name in order:
        st = s.health[name]
        lines.append(f"  {name}: {_level(st)} {st.message}" + (f" ({_values(st)})" if st.values else ""))
    return lines


def status(window: float, discovery: float, rclpy_args: list[str]) -> int:
    domain, seen = collect(window, rclpy_args, discovery=discovery)
    print("\n".join(report(domain, seen, window)))
    return 0
