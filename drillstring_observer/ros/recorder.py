"""The ``drillstring_recorder`` node of the ``drillstring_record`` tool (ROS + file adapter).

Subscribes to the selected topics with ``raw=True`` (the serialized CDR bytes, never
decoded) and writes a rosbag2 bag directory through ``BagWriter``: log time = receive
time on the node's clock (simulated under ``use_sim_time``), publish time = the
header stamp read straight from the CDR bytes where the type has a header. Topics
appearing later are picked up by a discovery timer. SIGINT/SIGTERM close the bag
cleanly; after a SIGKILL ``drillstring_record --repair DIR`` rebuilds it.
"""

from __future__ import annotations

import importlib
import re
import struct

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from drillstring_sim.core.stream_gaps import StreamGaps
from drillstring_sim.errors import BagError, ConfigError
from drillstring_sim.io import topics as T
from drillstring_sim.io.bag_writer import BagWriter
from drillstring_sim.io.bag_writer import QosProfile as BagQos
from drillstring_sim.ros.messages import ns

NODE_NAME = "drillstring_recorder"
DEFAULT_REGEX = r"^/drillstring/.*|^/diagnostics$"


def message_class(type_name: str):
    """``sensor_msgs/msg/JointState`` → the rclpy message class."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def has_header(cls) -> bool:
    fields = list(cls.get_fields_and_field_types().items())
    return bool(fields) and fields[0] == ("header", "std_msgs/Header")


def header_stamp(data: bytes) -> int | None:
    """Header stamp (ns) of a CDR message whose first field is std_msgs/Header."""
    if len(data) < 12:
        return None
    fmt = "<iI" if data[1] == 1 else ">iI"
    return ns(*struct.unpack_from(fmt, data, 4))


class RecorderNode(Node):
    def __init__(
        self,
        output: str,
        topics: list[str] | None = None,
        regex: str | None = None,
        force: bool = False,
        max_bag_size: int = 0,
        max_bag_duration: float = 0.0,
        **kwargs,
    ) -> None:
        super().__init__(NODE_NAME, **kwargs)
        try:
            self.pattern = re.compile(regex) if regex else (None if topics else re.compile(DEFAULT_REGEX))
        except re.error as err:
            raise ConfigError(f"--regex {regex!r}: {err}") from None
        self.wanted = {t if t.startswith("/") else "/" + t for t in (topics or [])}
        self.bag = BagWriter(
            output, force=force, max_bag_size=max_bag_size, max_bag_duration=max_bag_duration, flush_period=1.0
        )
        self.output = output
        self.subs: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self.gaps: dict[str, StreamGaps] = {}  # stamped topics: samples lost or late, from their stamps
        self.error: str | None = None
        self.closed = False
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.pub_diag = self.create_publisher(DiagnosticArray, T.DIAGNOSTICS, 10)
        self.discover_timer = self.create_timer(0.2, self.discover, clock=self._wall)
        self.flush_timer = self.create_timer(0.5, self._flush, clock=self._wall)
        self.diag_timer = self.create_timer(1.0, self._diagnostics, clock=self._wall)
        self.discover()
        self.get_logger().info(f"recording to {output}")

    def _selected(self, name: str) -> bool:
        if name in self.wanted:
            return True
        return self.pattern is not None and bool(self.pattern.match(name))

    def discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name in self.subs or not self._selected(name) or len(types) != 1:
                continue
            try:
                cls = message_class(types[0])
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"{name}: type {types[0]} not available here, not recorded")
                self.subs[name] = None
                continue
            pubs = self.get_publishers_info_by_topic(name)
            if not pubs:
                continue
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
            transient = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=10000,
                reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
            )
            offered = [
                BagQos(
                    "reliable" if p.qos_profile.reliability == ReliabilityPolicy.RELIABLE else "best_effort",
                    "transient_local" if p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile",
                    "keep_last",
                    int(p.qos_profile.depth),
                )
                for p in pubs
            ]
            try:
                self.bag.add_topic(name, types[0], offered)
            except BagError as err:
                self._fail(err)
                return
            stamped = has_header(cls)
            self.counts[name] = 0
            self.subs[name] = self.create_subscription(
                cls, name, lambda data, n=name, s=stamped: self._on_message(n, s, data), qos, raw=True
            )
            self.get_logger().info(f"recording {name} ({types[0]}, {'reliable' if reliable else 'best effort'})")

    def hot_subscriptions(self) -> list:
        """Every recorded topic, taken by the process's lean loop (``drillstring_sim/ros/hot_loop.py``)."""
        return [s for s in self.subs.values() if s is not None]

    def _on_message(self, topic: str, stamped: bool, data: bytes) -> None:
        if self.error is not None or self.closed:
            return
        log_ns = self.get_clock().now().nanoseconds
        pub_ns = header_stamp(data) if stamped else None
        try:
            self.bag.write(topic, data, log_ns, pub_ns if pub_ns is not None else log_ns)
        except BagError as err:
            self._fail(err)
            return
        self.counts[topic] += 1
        if pub_ns is not None:
            self.gaps.setdefault(topic, StreamGaps()).add(pub_ns)

    def losses(self) -> dict[str, tuple[int, int]]:
        """{topic: (samples lost, samples late)} where any, judged from each stream's stamps."""
        return {t: (g.lost, g.late) for t, g in sorted(self.gaps.items()) if g.lost or g.late}

    def loss_text(self) -> str:
        return "; ".join(f"{t}: {lost} lost, {late} late" for t, (lost, late) in self.losses().items())

    def _flush(self) -> None:
        if self.error is None and not self.closed:
            try:
                self.bag.flush()
            except BagError as err:
                self._fail(err)

    def _fail(self, err: Exception) -> None:
        if self.error is None:
            self.error = str(err)
            self.get_logger().error(
                f"recording stopped: {err}; what was written before stays readable "
                f"(drillstring_record --repair {self.output})"
            )

    def _diagnostics(self) -> None:
        level = DiagnosticStatus.ERROR if self.error else DiagnosticStatus.OK
        msg = self.error or f"recording {len(self.counts)} topics"
        losses = self.losses()
        if losses and not self.error:
            level, msg = (
                DiagnosticStatus.WARN,
                f"samples missing from the stamps of {len(losses)} topic(s): {self.loss_text()}",
            )
        values = [KeyValue(key=f"count {k}", value=str(v)) for k, v in sorted(self.counts.items())]
        values += [
            KeyValue(key=f"{what} {k}", value=str(n))
            for k, pair in losses.items()
            for what, n in zip(("lost", "late"), pair)
        ]
        st = DiagnosticStatus(
            level=level, name=f"{NODE_NAME}: bag", message=msg, hardware_id=str(self.output), values=values
        )
        self.pub_diag.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()), status=[st]))

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self.bag.close()
        except BagError as err:
            self.get_logger().error(f"closing the bag failed: {err}")
            return
        total = sum(self.counts.values())
        if self.losses():
            self.get_logger().warning(f"recorded {total} messages to {self.output}; INCOMPLETE: {self.loss_text()}")
        else:
            self.get_logger().info(
                f"recorded {total} messages to {self.output}; no sample missing from the stamped streams"
            )
