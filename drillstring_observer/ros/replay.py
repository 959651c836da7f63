"""The replay of ``drillstring_replay LOG``: republish a log onto the ROS graph, like ``ros2 bag play``.

Original topics with their original serialized bytes (or, with ``--map``, the mapped
signals as our own topic table), paced by the log's time × ``--rate``, with ``/clock``
so a live observer can run with ``use_sim_time:=true``. ``--loop`` starts over (the
time jumps back and the observer re-initialises).
"""

from __future__ import annotations

import math
import signal
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from drillstring_sim.errors import BagError
from drillstring_sim.io import topics as T
from drillstring_sim.ros import messages as M
from drillstring_sim.ros.qos import offered

NODE_NAME = "drillstring_replay"


class _Pacer:
    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.t0_log: int | None = None
        self.t0_wall = 0.0

    def wait(self, t_log: int) -> None:
        if self.t0_log is None:
            self.t0_log, self.t0_wall = t_log, time.monotonic()
            return
        if self.rate <= 0:
            return
        due = self.t0_wall + (t_log - self.t0_log) * 1e-9 / self.rate
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)


@contextmanager
def opened(path: Path):
    """An open rosbags reader on the log (a cut-short bag is salvaged into a temp dir)."""
    from drillstring_observer.io.logs import salvaging
    from drillstring_observer.io.logs.sources import open_rosbags

    def attempt(log: Path, salvage):
        if salvage is not None:
            if salvage.report.messages == 0:
                raise BagError(f"{path}: no readable messages ({salvage.report.describe()})")
            print(
                f"drillstring_replay: {(salvage.note + '; ') if salvage.note else ''}cut-short log, replaying what "
                "was readable: "
                f"{salvage.report.describe()}",
                file=sys.stderr,
            )
        reader = open_rosbags(log)
        try:
            yield reader
        finally:
            reader.close()

    yield from salvaging(path, attempt)


def log_topics(path: Path, topics: list[str] | None) -> dict[str, str]:
    """{topic: message type} of a log."""
    with opened(path) as reader:
        return {c.topic: c.msgtype for c in reader.connections if topics is None or c.topic in topics}


def latched_topics(path: Path) -> set[str]:
    """The topics of a log whose recorded publishers all offered transient-local durability
    (the events and status of the observer): a replay offers them the same way."""
    from rosbags.interfaces import QosDurability

    out: dict[str, bool] = {}
    with opened(path) as reader:
        for c in reader.connections:
            profiles = getattr(c.ext, "offered_qos_profiles", None) or []
            latched = bool(profiles) and all(
                getattr(q, "durability", None) == QosDurability.TRANSIENT_LOCAL for q in profiles
            )
            out[c.topic] = out.get(c.topic, True) and latched
    return {t for t, v in out.items() if v}


def raw_messages(path: Path, start: float, duration: float, topics: list[str] | None):
    """(connection, log time ns, raw bytes) in log-time order, within the window."""
    with opened(path) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        lo = reader.start_time + int(start * 1e9)
        hi = lo + int(duration * 1e9) if duration > 0 else None
        messages = reader.messages(connections=conns, start=lo, stop=hi)
        while True:
            try:
                conn, t, raw = next(messages)
            except StopIteration:
                return
            except Exception as err:  # rosbags: CRC mismatch, truncated record, ...
                raise BagError(
                    f"{path}: damaged after {t if 'conn' in dir() else 'the start'}: "
                    f"{str(err).splitlines()[0] if str(err) else type(err).__name__}"
                    " (drillstring_record --repair makes it readable)"
                ) from None
            yield conn, t, bytes(raw)


def mapped_messages(path: Path | tuple[Path, ...], fmap_path: str, start: float, duration: float):
    """Our topic table built from the mapped signals: (topic, msg type, stamp ns, message)."""
    import numpy as np
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import BatteryState, JointState
    from std_msgs.msg import Header

    from drillstring_observer.io.logs import iter_signals, load_map

    nan = math.nan
    lo = hi = None
    for sig in iter_signals(path, load_map(fmap_path)):  # chunk by chunk: memory bounded on day-long logs
        t = sig.t_ns
        if lo is None:
            lo = int(t[0]) + int(start * 1e9)
            hi = lo + int(duration * 1e9) if duration > 0 else None
        for k in np.flatnonzero((t >= lo) & ((t < hi) if hi is not None else True)).tolist():
            st = Time(sec=int(t[k] // 1_000_000_000), nanosec=int(t[k] % 1_000_000_000))
            hdr = Header(stamp=st, frame_id=T.FRAME_ID)
            torque = float(sig.surface_torque[k]) if sig.surface_torque is not None else nan
            speed = float(sig.surface_speed[k])
            yield (
                T.SURFACE_JOINT_STATES,
                JointState,
                int(t[k]),
                JointState(header=hdr, name=[T.TOP_JOINT], position=[nan], velocity=[speed], effort=[torque]),
            )
            if sig.motor_current is not None and sig.motor_voltage is not None:
                yield (
                    T.MOTOR_POWER,
                    BatteryState,
                    int(t[k]),
                    BatteryState(
                        header=hdr,
                        voltage=float(sig.motor_voltage[k]),
                        current=float(sig.motor_current[k]),
                        temperature=nan,
                        charge=nan,
                        capacity=nan,
                        design_capacity=nan,
                        percentage=nan,
                        present=True,
                    ),
                )
            if sig.bit_speed_true is not None and np.isfinite(sig.bit_speed_true[k]):
                tob = float(sig.torque_on_bit_true[k]) if sig.torque_on_bit_true is not None else nan
                yield (
                    T.TRUTH_BIT,
                    JointState,
                    int(t[k]),
                    JointState(
                        header=Header(stamp=st, frame_id=T.FRAME_ID + "_truth"),
                        name=[T.BIT_JOINT],
                        position=[nan],
                        velocity=[float(sig.bit_speed_true[k])],
                        effort=[tob],
                    ),
                )


@dataclass(frozen=True)
class ReplayOptions:
    """What to replay and how (the options of ``drillstring_replay``; times in s)."""

    log: Path | tuple[Path, ...]  # a tuple: the files of one rig export (with map)
    rate: float = 1.0  # log seconds per wall second; 0 = as fast as possible
    loop: bool = False
    map: str | None = None  # field map YAML: the mapped signals on our topics
    start: float = 0.0
    duration: float = 0.0  # 0 = to the end
    delay: float = 1.0  # wall seconds for subscribers to match before the first message
    topics: tuple[str, ...] | None = T.INPUT_TOPICS  # raw mode: only these (None: every topic of the log)
    wait_subscribers: int = 0  # first wait until each replayed topic (but /clock) has this many matched subscribers


def replay(opts: ReplayOptions, rclpy_args: list[str]) -> int:
    """Publish the log onto the graph (``rclpy.init(args=rclpy_args)``), paced, with ``/clock``;
    0 when done or stopped (SIGINT, SIGTERM)."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    rclpy.init(args=rclpy_args)
    node = rclpy.create_node(NODE_NAME)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    clock_pub = node.create_publisher(Clock, T.CLOCK, qos)
    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.__setitem__("now", True))
    try:
        pubs = _publishers(node, opts, qos)  # publishers first, so subscribers match before the first message is sent
        _wait_for_subscribers(pubs, opts.wait_subscribers, stop)
        time.sleep(opts.delay)
        if not opts.map and not any(p is not None for p in pubs.values()):
            raise BagError(_nothing_to_replay(opts))
        sent = _play(opts, pubs, clock_pub, stop)
        late = _unacknowledged([*pubs.values(), clock_pub])
        if late:
            print(
                f"drillstring_replay: warning: not acknowledged within {ACK_WAIT_S:g} s: {', '.join(late)}",
                file=sys.stderr,
            )
        if sent == 0 and not stop["now"]:
            raise BagError(
                f"{_name(opts.log)}: no messages to replay"
                + (" in the chosen window" if opts.start or opts.duration else "")
            )
        print(f"drillstring_replay: {sent} messages replayed from {_name(opts.log)}{_left_out(opts)}", file=sys.stderr)
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


ACK_WAIT_S = 5.0  # s, at the end: how long reliable subscribers get to acknowledge what was sent


def _unacknowledged(pubs: list) -> list[str]:
    """The topics whose reliable subscribers have not all acknowledged every message within ``ACK_WAIT_S``
    (together). Without this wait the node was destroyed right after the last publish, and a subscriber
    still taking a burst (``--rate 0``) lost its tail: 67 of 100 received (``test_replay.py``, CI 2026-12-24)."""
    from rclpy.duration import Duration

    end = time.monotonic() + ACK_WAIT_S
    late = []
    for pub in pubs:
        if pub is not None and not pub.wait_for_all_acked(Duration(seconds=max(0.0, end - time.monotonic()))):
            late.append(pub.topic_name)
    return late


def _wait_for_subscribers(pubs: dict, n: int, stop: dict) -> None:
    """Until each publisher matched ``n`` subscriptions (the publisher's own count: a volatile message
    sent before a subscriber matched never reaches it, and a fixed delay is too short for DDS
    discovery on a loaded machine)."""
    live = [p for p in pubs.values() if p is not None]
    while n and not stop["now"] and not all(p.get_subscription_count() >= n for p in live):
        time.sleep(0.05)


def _name(log: Path | tuple[Path, ...]) -> str:
    return " ".join(map(str, log)) if isinstance(log, tuple) else str(log)


def _nothing_to_replay(opts: ReplayOptions) -> str:
    wanted = ", ".join(opts.topics or ())
    return (
        f"{opts.log}: none of the topics to replay ({wanted}) is in the log: --map FILE publishes a field log's "
        "signals, "
        "--topics or --all-topics its own topics"
    )


def _left_out(opts: ReplayOptions) -> str:
    """What the line says of the topics not replayed (the recorded outputs of an observer, by default)."""
    if opts.map or opts.topics is None:
        return ""
    skipped = sorted(set(log_topics(opts.log, None)) - set(opts.topics))
    return f" (left out: {', '.join(skipped)}; --all-topics replays them)" if skipped else ""


def _publishers(node, opts: ReplayOptions, qos) -> dict[str, object]:
    """{topic: publisher, or None when its type is not available here (or for /clock, published by the replay)}."""
    from sensor_msgs.msg import BatteryState, JointState

    from drillstring_observer.ros.recorder import message_class

    topics = list(opts.topics) if opts.topics is not None else None
    pubs: dict[str, object] = {}
    if opts.map:
        for topic, cls in (
            (T.SURFACE_JOINT_STATES, JointState),
            (T.MOTOR_POWER, BatteryState),
            (T.TRUTH_BIT, JointState),
        ):
            pubs[topic] = node.create_publisher(cls, topic, qos)
        return pubs
    latched = latched_topics(opts.log)
    for topic, msgtype in log_topics(opts.log, topics).items():
        try:
            q = offered(True) if topic in latched else qos
            pubs[topic] = node.create_publisher(message_class(msgtype), topic, q) if topic != T.CLOCK else None
        except (ImportError, AttributeError, ValueError):
            node.get_logger().warning(f"{topic}: type {msgtype} is not available here: skipped")
            pubs[topic] = None
    return pubs


def _source(opts: ReplayOptions):
    """(topic, log time ns, message or its serialized bytes) of one pass over the log."""
    if opts.map:
        for topic, _cls, t, msg in mapped_messages(opts.log, opts.map, opts.start, opts.duration):
            yield topic, t, msg
    else:
        topics = list(opts.topics) if opts.topics is not None else None
        for conn, t, raw in raw_messages(opts.log, opts.start, opts.duration, topics):
            yield conn.topic, t, raw


def _play(opts: ReplayOptions, pubs: dict, clock_pub, stop: dict) -> int:
    """Publish every pass (one, or until stopped with ``loop``); the number of messages sent."""
    sent = 0
    while not stop["now"]:
        pacer = _Pacer(opts.rate)
        last_clock = -1
        for topic, t, payload in _source(opts):
            if stop["now"]:
                break
            pub = pubs.get(topic)
            if pub is None:
                continue
            pacer.wait(t)
            if t != last_clock:
                clock_pub.publish(M.clock(t))
                last_clock = t
            pub.publish(payload)
            sent += 1
        if not opts.loop:
            break
    return sent
