"""Recorder: bags read back by two independent readers, no loss at 1 kHz, clean stop, kill + repair."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import env, tool
from ros_helpers import spin_until

pytestmark = pytest.mark.ros


def recorder_proc(out: Path, domain: int, *extra: str) -> subprocess.Popen:
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return subprocess.Popen(
        [*tool_cmd("drillstring_record"), "--output", str(out), *extra],
        env=e,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def tool_cmd(name: str) -> list[str]:
    import sys

    exe = Path(sys.executable).parent / name
    return [str(exe)] if exe.exists() else tool(name)


def read_rosbags(bag: Path) -> dict[str, list]:
    from rosbags.highlevel import AnyReader

    out: dict[str, list] = {}
    with AnyReader([bag]) as r:
        for c, t, raw in r.messages():
            out.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
    return out


def read_mcap(bag: Path) -> dict[str, list]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    for f in sorted(bag.glob("*.mcap")):
        with open(f, "rb") as fh:
            for _, ch, msg, dec in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                log_time_order=False
            ):
                out.setdefault(ch.topic, []).append((msg.log_time, msg.publish_time, dec))
    return out


def publisher(ctx, topics: list[str], depth: int = 20000):
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    node = rclpy.create_node("load", context=ctx)
    qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
    pubs = [node.create_publisher(JointState, t, qos) for t in topics]
    return node, pubs, JointState


def wait_matched(pubs, n=1, timeout=120.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all(p.get_subscription_count() >= n for p in pubs):
            return True
        time.sleep(0.05)
    return False


def recorder_counts(node) -> dict[str, int]:
    """{topic: messages written} as the recorder process says in its /diagnostics (1 Hz, wall time)."""
    from diagnostic_msgs.msg import DiagnosticArray

    seen: dict[str, int] = {}

    def on_diag(m):
        for st in m.status:
            if st.name.endswith(": bag"):
                seen.update({kv.key[len("count ") :]: int(kv.value) for kv in st.values if kv.key.startswith("count ")})

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    return seen


def wait_recorded(ctx, node, seen: dict[str, int], topics: list[str], n: int, timeout: float = 120.0) -> bool:
    """Spin ``node`` until the recorder says it wrote ``n`` messages of each topic: a signal sent
    before then stops it with messages still queued for it (a loaded 2-core machine runs the
    recorder seconds behind a 1 kHz publisher)."""
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        return spin_until(ex, lambda: all(seen.get(t, 0) >= n for t in topics), timeout)
    finally:
        ex.shutdown()


def blast(pubs, JointState, rate: float, seconds: float) -> int:
    from builtin_interfaces.msg import Time
    from std_msgs.msg import Header

    n = int(rate * seconds)
    t0 = time.perf_counter()
    for k in range(n):
        ns = k * int(1e9 / rate)
        msg = JointState(
            header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9)),
            name=["top_drive"],
            position=[float(k)],
            velocity=[0.0],
            effort=[0.0],
        )
        for p in pubs:
            p.publish(msg)
        delay = t0 + (k + 1) / rate - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    return n


def test_live_graph_recorded_and_read_back_by_two_readers(ctx, tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_observer.ros.recorder import RecorderNode
    from drillstring_sim.ros.simulator_node import SimulatorNode

    sim = SimulatorNode("voltage-step", real_time_factor=5.0, duration=6.0, paused=True, context=ctx)
    obs = ObserverNode(context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
    rec = RecorderNode(str(tmp_path / "bag"), context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
    ex = SingleThreadedExecutor(context=ctx)
    for n in (sim, obs, rec):
        ex.add_node(n)
    wanted = {
        "/drillstring/surface/joint_states",
        "/drillstring/motor/power",
        "/drillstring/truth/bit",
        "/drillstring/estimate/bit",
    }
    assert spin_until(ex, lambda: (rec.discover() or True) and wanted <= {k for k, v in rec.subs.items() if v}, 60.0)
    sim.resume()
    assert spin_until(ex, lambda: sim.finished and rec.counts.get("/drillstring/truth/bit", 0) >= sim.k, 300.0)
    rec.close()
    ex.shutdown()
    for n in (sim, obs, rec):
        n.destroy_node()
    bag = tmp_path / "bag"
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["version"] == 9
    a, b = read_rosbags(bag), read_mcap(bag)
    assert set(a) == set(b) and wanted <= set(a)
    for topic in a:
        assert len(a[topic]) == len(b[topic]), topic
        for (t1, m1), (t2, pub, m2) in zip(a[topic], b[topic]):
            assert t1 == t2
            if hasattr(m1, "header"):
                assert pub == m1.header.stamp.sec * 10**9 + m1.header.stamp.nanosec
            if hasattr(m1, "velocity"):
                assert list(m1.velocity) == list(m2.velocity) and list(m1.name) == list(m2.name)
    assert len(a["/drillstring/truth/bit"]) == sim.k  # every sample of the simulator
    assert rec.losses() == {}  # and the recorder says so (nothing missing from any stamped stream)
    from mcap.reader import make_reader

    with open(next(bag.glob("*.mcap")), "rb") as fh:
        summary = make_reader(fh).get_summary()
    assert all("offered_qos_profiles" in c.metadata for c in summary.channels.values())
    assert all(
        s.encoding == "ros2msg" and "=" * 80 in s.data.decode()
        for s in summary.schemas.values()
        if "JointState" in s.name
    )


@pytest.mark.exclusive  # every message at 1 kHz, against the wall clock (test/conftest.py)
def test_no_loss_at_1khz_reliable_and_clean_sigint(ctx, domain, tmp_path):
    topics = ["/drillstring/load/a", "/drillstring/load/b", "/drillstring/load/c"]
    node, pubs, JS = publisher(ctx, topics)
    seen = recorder_counts(node)
    proc = recorder_proc(tmp_path / "bag", domain)
    try:
        assert wait_matched(pubs), "recorder did not subscribe"
        time.sleep(0.5)
        n = blast(pubs, JS, 1000.0, 5.0)
        assert wait_recorded(ctx, node, seen, topics, n), (seen, n)
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=60)
        node.destroy_node()
    assert code == 0, proc.stdout.read()[-4000:]
    got = read_rosbags(tmp_path / "bag")
    for t in topics:
        assert len(got[t]) == n, (t, len(got[t]), n)
        assert [m.position[0] for _, m in got[t]] == [float(k) for k in range(n)]


def test_split_by_duration_and_sigterm(ctx, domain, tmp_path):
    node, pubs, JS = publisher(ctx, ["/drillstring/load/a"])
    seen = recorder_counts(node)
    proc = recorder_proc(tmp_path / "bag", domain, "--max-bag-duration", "1")
    try:
        assert wait_matched(pubs)
        time.sleep(0.3)
        n = blast(pubs, JS, 500.0, 3.5)
        assert wait_recorded(ctx, node, seen, ["/drillstring/load/a"], n), (seen, n)
    finally:
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=60)
        node.destroy_node()
    assert code == 0
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert len(meta["relative_file_paths"]) >= 3
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert counts["/drillstring/load/a"] == n
    assert sum(f["message_count"] for f in meta["files"]) == sum(counts.values())
    assert len(read_rosbags(tmp_path / "bag")["/drillstring/load/a"]) == n


@pytest.mark.slow  # a fault test (the recorder killed): make test-slow
def test_sigkill_then_repair_loses_at_most_the_last_second(ctx, domain, tmp_path):
    node, pubs, JS = publisher(ctx, ["/drillstring/load/a"])
    proc = recorder_proc(tmp_path / "bag", domain)
    try:
        assert wait_matched(pubs)
        time.sleep(0.3)
        n = blast(pubs, JS, 500.0, 4.0)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=5)
    finally:
        node.destroy_node()
    bag = tmp_path / "bag"
    assert not (bag / "metadata.yaml").exists()
    # drillstring_analyze-style direct reading works on the unrepaired directory
    from drillstring_observer.io.logs.repair import needs_salvage

    assert needs_salvage(bag)
    r = subprocess.run(
        [*tool_cmd("drillstring_record"), "--repair", str(bag)], capture_output=True, text=True, env=env(), timeout=300
    )
    assert r.returncode == 0, r.stderr
    got = read_rosbags(bag)["/drillstring/load/a"]
    values = [m.position[0] for _, m in got]
    assert values == [float(k) for k in range(len(values))]  # a prefix, nothing corrupt
    assert len(values) >= n - 500 * 1.5  # at most ~1 s (plus the kill latency) lost
    assert np.all(np.diff([t for t, _ in got]) >= 0)


def test_recorder_reports_samples_lost_and_late_from_the_stamps(ctx, tmp_path):
    """A stream that misses samples (a stamp gap) or delivers one late is reported in /diagnostics
    and in the recorder's final line, not recorded silently."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from drillstring_observer.ros.recorder import RecorderNode
    from drillstring_sim.ros import messages as M
    from drillstring_sim.ros.qos import RELIABLE

    src = __import__("rclpy").create_node("source", context=ctx)
    pub = src.create_publisher(JointState, "/drillstring/surface/joint_states", RELIABLE)
    rec = RecorderNode(str(tmp_path / "bag"), context=ctx)
    diag = []
    src.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diag.extend(m.status), 10)
    ex = SingleThreadedExecutor(context=ctx)
    for n in (src, rec):
        ex.add_node(n)
    try:
        assert spin_until(
            ex,
            lambda: (
                (rec.discover() or True)
                and rec.subs.get("/drillstring/surface/joint_states")
                and pub.get_subscription_count() >= 1
            ),
            60.0,
        )
        stamps = [k * 10_000_000 for k in range(100) if not 40 <= k < 50] + [45 * 10_000_000]  # 10 missing, 1 late
        for t in stamps:
            pub.publish(
                JointState(header=M.header(t), name=["top_drive"], position=[0.0], velocity=[1.0], effort=[0.0])
            )
        assert spin_until(ex, lambda: rec.counts.get("/drillstring/surface/joint_states", 0) == len(stamps), 60.0)
        assert rec.losses() == {"/drillstring/surface/joint_states": (10, 1)}
        assert spin_until(
            ex, lambda: any(s.level == DiagnosticStatus.WARN and "10 lost, 1 late" in s.message for s in diag), 30.0
        )
    finally:
        rec.close()
        ex.shutdown()
        for n in (src, rec):
            n.destroy_node()
