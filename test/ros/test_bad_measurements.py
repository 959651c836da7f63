"""Bad measurements into the live observer node: no crash, nothing non-finite published,
every rejection counted by reason in /diagnostics, re-converged 2 s after good data."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import stamps, trajectory
from rclpy.parameter import Parameter
from ros_helpers import spin_until

pytestmark = pytest.mark.ros


def make_graph(ctx):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import BatteryState, JointState
    from std_msgs.msg import Float64

    from drillstring_observer.ros.observer_node import ObserverNode

    obs = ObserverNode(
        context=ctx,
        parameter_overrides=[Parameter("reliable_input", value=True), Parameter("sensor_timeout", value=1.0)],
    )
    feed = rclpy.create_node("feed", context=ctx)
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    pj = feed.create_publisher(JointState, "/drillstring/surface/joint_states", qos)
    pp = feed.create_publisher(BatteryState, "/drillstring/motor/power", qos)
    got = {"est": [], "diag": []}
    feed.create_subscription(
        JointState,
        "/drillstring/estimate/bit",
        lambda m: got["est"].append((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m.velocity[0], m.effort[0])),
        qos,
    )
    feed.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: got["diag"].extend(s for s in m.status if s.name.endswith("observer")),
        100,
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(obs)
    ex.add_node(feed)
    assert spin_until(
        ex,
        lambda: (
            pj.get_subscription_count()
            and pp.get_subscription_count()
            and feed.count_publishers("/drillstring/estimate/bit")
        ),
        60.0,
    )
    return ex, obs, feed, pj, pp, got, (JointState, BatteryState, Float64, qos)


SENT = {"n": 0}


def send(pj, pp, types, t_ns, speed, current, volt=125.0, name="top_drive", velocity=None, power=True):
    from builtin_interfaces.msg import Time
    from std_msgs.msg import Header

    JointState, BatteryState = types[0], types[1]
    h = Header(stamp=Time(sec=int(t_ns // 10**9), nanosec=int(t_ns % 10**9)), frame_id="drillstring")
    vel = [speed] if velocity is None else velocity
    pj.publish(
        JointState(
            header=h, name=[name] if name else [], position=[0.0] * len(vel), velocity=vel, effort=[0.0] * len(vel)
        )
    )
    SENT["n"] += 1
    if power:
        pp.publish(BatteryState(header=h, voltage=volt, current=current))
        SENT["n"] += 1


def drain(ex, obs):
    """Spin until the node has taken every message sent so far (its keep-last depth is 1000:
    an unpaced burst would overwrite samples before they are taken)."""
    assert spin_until(ex, lambda: obs.received >= SENT["n"], 60.0), (obs.received, SENT["n"])


def test_bad_measurements_are_counted_and_estimates_recover(ctx):
    traj = trajectory("voltage-step", rate=100.0, noise=True)
    t = stamps(traj)
    ex, obs, feed, pj, pp, got, types = make_graph(ctx)
    SENT["n"] = 0
    try:

        def good(lo, hi):
            for k in range(lo, hi):
                send(
                    pj,
                    pp,
                    types,
                    t[k],
                    float(traj.surface_speed[k]),
                    float(traj.motor_current[k]),
                    float(traj.truth.voltage[k]),
                )
                if k % 100 == 99:
                    drain(ex, obs)
            drain(ex, obs)

        good(0, 1000)
        # a burst of every kind of bad sample
        k = 1000
        bad = [
            dict(speed=math.nan, current=130.0),
            dict(speed=2.9, current=math.inf),
            dict(speed=2.9, current=130.0, volt=math.nan),
            dict(speed=500.0, current=130.0),
            dict(speed=2.9, current=2e4),
            dict(speed=2.9, current=130.0, velocity=[]),
            dict(speed=2.9, current=130.0, name="kelly"),
            dict(speed=2.9, current=130.0, velocity=[1.0, 2.0], name="top_drive"),
        ]
        for i, b in enumerate(bad):
            send(pj, pp, types, t[k] + (i + 1) * 1_000_000, **b)
        send(pj, pp, types, t[999], 2.9, 130.0)  # out of order
        send(pj, pp, types, t[999], 2.9, 130.0)
        drain(ex, obs)
        good(1000, 1500)
        send(pj, pp, types, t[1499], 2.9, 130.0)  # duplicate stamp
        # a jump back of 10 s (a bag looping), then good data: re-initialise and re-converge
        good(500, 1300)
        # forward past the timeout
        good(2000, 2600)
        assert spin_until(ex, lambda: len(got["est"]) >= 1000 + 500 + 800 + 600 - 5, 120.0), len(got["est"])
        assert spin_until(ex, lambda: any("rejected" in s.message for s in got["diag"]), 30.0)
    finally:
        ex.shutdown()
    est = np.array([e for e in got["est"]])
    assert np.all(np.isfinite(est[:, 1:]))  # nothing non-finite was ever published
    sk = obs.observer.skipped + obs.skipped
    assert sk["nonfinite"] >= 3 and sk["out_of_range"] >= 2 and sk["bad_joint_state"] >= 1 and sk["unknown_joint"] >= 1
    assert sk["out_of_order"] >= 1 and sk["duplicate"] >= 1
    assert obs.observer.resets["time_jump_back"] >= 1 and obs.observer.resets["gap"] >= 1
    # 2 s after each restart of good data, the estimate is back on the truth
    truth = dict(zip(t.tolist(), traj.truth.bit_speed.tolist()))
    for start in (500, 2000):
        seg = [(ts, v) for ts, v, _ in est if t[start] + 2_000_000_000 <= ts < t[start] + 5_000_000_000]
        err = np.array([v - truth[int(ts)] for ts, v in seg])
        assert len(err) > 100 and np.sqrt(np.mean(err**2)) < 0.4, start
    levels = {s.level for s in got["diag"]}
    from diagnostic_msgs.msg import DiagnosticStatus

    assert DiagnosticStatus.WARN in levels
    warn = [s for s in got["diag"] if s.level == DiagnosticStatus.WARN]
    assert any("nonfinite" in s.message or "out_of_range" in s.message or "re-initialised" in s.message for s in warn)


def test_missing_power_and_wrong_type_are_reported(ctx, domain):
    from diagnostic_msgs.msg import DiagnosticStatus

    ex, obs, feed, pj, pp, got, types = make_graph(ctx)
    Float64, qos = types[2], types[3]
    try:
        traj = trajectory("voltage-step", rate=100.0)
        t = stamps(traj)
        SENT["n"] = 0
        for k in range(1200):  # more than the 1000 joint states the node keeps waiting for a partner
            send(pj, pp, types, t[k], float(traj.surface_speed[k]), 130.0, power=False)
            if k % 100 == 99:
                drain(ex, obs)
        drain(ex, obs)
        assert spin_until(ex, lambda: any("no motor power" in s.message for s in got["diag"]), 30.0)
        assert obs.published == 0 and obs.unpaired >= 200
        # a rig tool publishing the wrong type on the power topic, from its own DDS participant
        # (one participant refuses two types on one topic)
        import rclpy

        other = rclpy.Context()
        rclpy.init(context=other, domain_id=domain)
        try:
            rogue = rclpy.create_node("rogue", context=other)
            wrong = rogue.create_publisher(Float64, "/drillstring/motor/power", qos)
            assert spin_until(
                ex,
                lambda: any(
                    s.level == DiagnosticStatus.ERROR and "wrong message type" in s.message for s in got["diag"]
                ),
                60.0,
            ), [(s.level, s.message) for s in got["diag"][-3:]]
            err = [s for s in got["diag"] if s.level == DiagnosticStatus.ERROR][-1]
            assert "std_msgs/msg/Float64" in err.message
            rogue.destroy_publisher(wrong)
            rogue.destroy_node()
        finally:
            rclpy.shutdown(context=other)
        got["diag"].clear()
        assert spin_until(ex, lambda: any(s.level == DiagnosticStatus.STALE for s in got["diag"]), 30.0)
    finally:
        ex.shutdown()
