"""Offline and live agree: a bag through drillstring_replay + the live observer node gives
the estimates and events of drillstring_analyze on the same bag."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import env, tool
from rclpy.parameter import Parameter
from ros_helpers import spin_until

pytestmark = pytest.mark.ros


DURATION = 24.0  # s of log: 12 s at 125 V, then 200 V (stick-slip, severe throughout: issue 12)
VARYING = 36.0  # s of field-varying (issue 24: WOB ±15 % and μs from stop to stop, with noise)


def exe(name):
    p = Path(sys.executable).parent / name
    return [str(p)] if p.exists() else tool(name)


def open_gate(ex, node, subs: list, topics: dict) -> None:
    """Once every subscription in ``subs`` matched a replay publisher, a second subscriber on each topic of
    ``topics`` ({name: type}) for a replay started with ``--wait-subscribers 2``. Discovery runs both ways: the
    replay's writer can match a subscription before that subscription matched the writer, and a volatile
    reader drops what a writer it does not know yet sends it (with --delay 0 and one subscriber, a run lost the
    log's first samples). The second subscriber exists only once the first ones matched, so the replay, which
    waits for it, starts after."""
    from rclpy.qos import qos_profile_sensor_data

    assert spin_until(ex, lambda: all(s.get_publisher_count() >= 1 for s in subs), 300.0), [
        s.get_publisher_count() for s in subs
    ]
    for topic, cls in topics.items():
        node.create_subscription(cls, topic, lambda m: None, qos_profile_sensor_data)


@pytest.fixture(scope="module", params=["voltage-step", "field-varying"])
def bag(tmp_path_factory, request):
    d = tmp_path_factory.mktemp("replay")
    if request.param == "voltage-step":
        scen = d / "noisy.yaml"
        scen.write_text(
            f"duration: {DURATION:g}\nvoltage: [[0, 125], [12, 200]]\nnoise: "
            f"{{surface_speed: 0.01, motor_current: 0.1}}\n"
        )
        args, duration = ["--scenario", str(scen)], DURATION
    else:  # a rig-like varying log (its own sensor noise)
        args, duration = ["--scenario", "field-varying", "--duration", f"{VARYING:g}"], VARYING
    (d / "duration").write_text(f"{duration:g}")
    subprocess.run(
        [*exe("drillstring_sim"), *args, "--output", str(d / "bag")],
        check=True,
        env=env(),
        capture_output=True,
    )
    out = d / "analysis"
    subprocess.run(
        [*exe("drillstring_analyze"), str(d / "bag"), "--output", str(out), "--csv", "--no-figure", "--causal"],
        check=True,
        env=env(),
        capture_output=True,
    )
    return d


@pytest.mark.exclusive  # a 2x replay into one executor loses samples beside a busy worker (test/conftest.py)
def test_replay_through_live_observer_matches_analyze(ctx, domain, bag):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import BatteryState, JointState

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_sim.io import topics as T

    obs = ObserverNode(
        context=ctx,
        parameter_overrides=[Parameter("use_sim_time", value=True), Parameter("reliable_input", value=True)],
    )
    import rclpy

    probe = rclpy.create_node("probe", context=ctx)
    est, events = {}, []
    probe.create_subscription(
        JointState,
        "/drillstring/estimate/bit",
        lambda m: est.__setitem__(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, (m.velocity[0], m.effort[0])),
        5000,
    )
    probe.create_subscription(DiagnosticArray, "/drillstring/stick_slip", lambda m: events.extend(m.status), 100)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(obs)
    ex.add_node(probe)
    samples = round(float((bag / "duration").read_text() if (bag / "duration").exists() else DURATION) * 100) + 1
    offline_events = [
        (r["kind"], r["severity"], r["time_s"], r["rig_state"])
        for r in csv.DictReader((bag / "analysis" / "events.csv").read_text().splitlines())
    ]
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    # the replay starts once the observer's subscriptions matched its publishers (a fixed --delay 2 was too short
    # for DDS discovery on a loaded machine: samples published before the match never reach the observer)
    # --rate 2, not 4: one executor runs the observer, /clock and the probe in this process, and at 4x (1600
    # messages/s in) a loaded 2-core machine fell behind by more than the subscriptions' depth of 1000 (2217 of
    # 4001 estimates once, with the machine at load 5); 2x keeps up at load 5 (and 2 busy loops)
    replay = subprocess.Popen(
        [*exe("drillstring_replay"), str(bag / "bag"), "--rate", "2", "--delay", "0", "--wait-subscribers", "2"],
        env=e,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        open_gate(
            ex,
            probe,
            list(obs.subs),
            {T.SURFACE_JOINT_STATES: JointState, T.MOTOR_POWER: BatteryState, T.WEIGHT_ON_BIT: WrenchStamped},
        )
        assert spin_until(ex, lambda: replay.poll() is not None and len(est) >= samples, 600.0), (
            len(est),
            replay.poll(),
        )
        # the detector looks at its last samples in the observer's 1 Hz (wall time) status timer: its last events can
        # come a second or more after the last estimate
        assert spin_until(ex, lambda: len(events) >= len(offline_events), 60.0), (len(events), len(offline_events))
        spin_until(ex, lambda: False, 0.5)
    finally:
        if replay.poll() is None:
            replay.send_signal(signal.SIGINT)
        out, _ = replay.communicate(timeout=60)
        ex.shutdown()
        obs.destroy_node()
        probe.destroy_node()
    assert replay.returncode == 0, out
    rows = list(csv.DictReader((bag / "analysis" / "estimates.csv").read_text().splitlines()))
    off = np.array([round(float(r["time_s"]) * 1e9) for r in rows])
    offline = np.array([[float(r["bit_speed_est_rad_s"]), float(r["torque_on_bit_est_N_m"])] for r in rows])
    live = np.array([est[k] for k in off])
    assert np.max(np.abs(live[:, 0] - offline[:, 0])) < 1e-6
    assert np.max(np.abs(live[:, 1] - offline[:, 1])) < 1e-3
    live_events = [
        (kv["kind"], kv["severity"], f"{float(kv['time']):.3f}", kv["rig_state"])
        for kv in (dict((x.key, x.value) for x in s.values) for s in events)
    ]
    assert (
        live_events == offline_events and len(live_events) >= 1
    )  # voltage-step: severe throughout (issue 12: 200 V still stops the bit)


def _bag_with_outputs(path: Path, n: int = 100) -> Path:
    """A log holding an observer's input and its recorded output (as a recorded demo does)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    js, hdr, tm = (
        store.types[t] for t in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {
            t: w.add_connection(t, "sensor_msgs/msg/JointState", typestore=store)
            for t in ("/drillstring/surface/joint_states", "/drillstring/estimate/bit")
        }
        for k in range(n):
            t = 10**9 + k * 10_000_000
            msg = js(
                header=hdr(stamp=tm(sec=t // 10**9, nanosec=t % 10**9), frame_id="drillstring"),
                name=["x"],
                position=np.array([0.0]),
                velocity=np.array([float(k)]),
                effort=np.array([0.0]),
            )
            for c in conns.values():
                w.write(c, t, bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState")))
    return path


@pytest.mark.parametrize(("args", "estimates"), [([], 0), (["--all-topics"], 100)], ids=["inputs-only", "all-topics"])
def test_replay_publishes_only_the_inputs_by_default(ctx, domain, tmp_path, args, estimates):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    log = _bag_with_outputs(tmp_path / "log")
    probe = rclpy.create_node("probe", context=ctx)
    got = {"/drillstring/surface/joint_states": 0, "/drillstring/estimate/bit": 0}
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    subs = {
        topic: probe.create_subscription(
            JointState, topic, lambda m, topic=topic: got.__setitem__(topic, got[topic] + 1), qos
        )
        for topic in got
    }
    replayed = [t for t in got if t == "/drillstring/surface/joint_states" or estimates]
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(probe)
    # the replay publishes volatile: it starts once the probe matched each replayed topic (a fixed --delay 3 was too
    # short for discovery on a loaded machine: 31 of 100 received); with --delay 0 and --rate 0 a replay that did
    # not wait would send all 100 before discovery ends
    replay = subprocess.Popen(
        [*exe("drillstring_replay"), str(log), "--rate", "0", "--delay", "0", "--wait-subscribers", "2", *args],
        env={**env(), "ROS_DOMAIN_ID": str(domain)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        open_gate(ex, probe, [subs[t] for t in replayed], dict.fromkeys(replayed, JointState))
        assert spin_until(
            ex,
            lambda: (
                replay.poll() is not None
                and got["/drillstring/surface/joint_states"] >= 100
                and got["/drillstring/estimate/bit"] >= estimates
            ),
            300.0,
        ), got
        spin_until(ex, lambda: False, 0.3)
    finally:
        if replay.poll() is None:
            replay.send_signal(signal.SIGINT)
        _, err = replay.communicate(timeout=60)
        ex.shutdown()
        probe.destroy_node()
    assert replay.returncode == 0, err
    assert got == {"/drillstring/surface/joint_states": 100, "/drillstring/estimate/bit": estimates}
    n = 100 + estimates
    tail = " (left out: /drillstring/estimate/bit; --all-topics replays them)" if not estimates else ""
    assert err.splitlines()[-1] == f"drillstring_replay: {n} messages replayed from {log}{tail}", err


def test_wait_subscribers_below_0_is_one_line(tmp_path):
    log = _bag_with_outputs(tmp_path / "log", n=2)
    r = subprocess.run(
        [*exe("drillstring_replay"), str(log), "--wait-subscribers", "-1"],
        env=env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2 and r.stderr == "drillstring_replay: error: --wait-subscribers must be >= 0, got -1\n", (
        r.stderr
    )
