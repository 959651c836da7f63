"""The observer's fixed-lag output on a real DDS graph: with lag:=0.5 a second estimate on
/drillstring/estimate/bit_smoothed, 0.5 s behind the live one and stamped with its sample's
time, closer to the truth; with lag 0 nothing there; refused with the poles design; recorded
by the recorder, left out by the replay and ignored by drillstring_analyze."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_helpers import spin_until

pytestmark = pytest.mark.ros

SMOOTHED = "/drillstring/estimate/bit_smoothed"


def key(m) -> int:
    return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec


def graph(ctx, lag: float, record_to=None, duration: float = 10.0):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_observer.ros.recorder import RecorderNode
    from drillstring_sim.ros.simulator_node import SimulatorNode

    noise = [Parameter("noise_surface_speed", value=0.01), Parameter("noise_motor_current", value=0.1)]
    sim = SimulatorNode(
        "voltage-step", real_time_factor=8.0, duration=duration, paused=True, context=ctx, parameter_overrides=noise
    )
    obs = ObserverNode(
        context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True), Parameter("lag", value=lag)]
    )
    probe = rclpy.create_node("probe", context=ctx)
    nodes = [sim, obs, probe]
    if record_to is not None:
        nodes.append(
            RecorderNode(str(record_to), context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
        )
    got = {"est": {}, "truth": {}, "smoothed": {}, "newest": None}

    def on_est(m):
        got["est"][key(m)] = m.velocity[0]
        got["newest"] = key(m)

    def on_smoothed(m):  # (bit speed, the newest live estimate's stamp when it came)
        got["smoothed"][key(m)] = (m.velocity[0], got["newest"])

    probe.create_subscription(JointState, "/drillstring/estimate/bit", on_est, 2000)
    probe.create_subscription(JointState, SMOOTHED, on_smoothed, 2000)
    probe.create_subscription(
        JointState, "/drillstring/truth/bit", lambda m: got["truth"].__setitem__(key(m), m.velocity[0]), 2000
    )
    ex = SingleThreadedExecutor(context=ctx)
    for n in nodes:
        ex.add_node(n)
    assert spin_until(
        ex,
        lambda: (
            probe.count_publishers(SMOOTHED) == 1
            and sim.count_subscribers("/drillstring/surface/joint_states") >= 1
            and sim.count_subscribers("/drillstring/motor/power") >= 1
        ),
        60.0,
    )
    return ex, nodes, got


def teardown(ex, nodes):
    ex.shutdown()
    for n in nodes:
        n.destroy_node()


def test_lag_publishes_a_delayed_smoothed_estimate(ctx):
    ex, nodes, got = graph(ctx, 0.5)
    sim, obs = nodes[0], nodes[1]
    try:
        sim.resume()
        assert spin_until(
            ex, lambda: sim.finished, 600.0
        )  # one executor for all: ~1.5 s idle, 60 s at load 13 on 2 cores
        assert spin_until(ex, lambda: len(got["smoothed"]) >= obs.lagged.published >= sim.k - 52, 120.0), (
            sim.k,
            obs.lagged.published,
        )
    finally:
        teardown(ex, nodes)
    sm, est, truth = got["smoothed"], got["est"], got["truth"]
    assert set(sm) <= set(est)  # stamped with the sample's own time
    behind = np.array([(newest - t) * 1e-9 for t, (_, newest) in sm.items()])
    # published when the sample 0.5 s later is estimated (the probe may see that one's live estimate just after)
    assert np.median(behind) == pytest.approx(0.5, abs=0.011) and behind.min() >= 0.45, np.percentile(
        behind, [0, 50, 100]
    )
    common = sorted(t for t in sm if t > 5e9 and t in truth)
    assert len(common) > 400
    e_sm = np.sqrt(np.mean([(sm[t][0] - truth[t]) ** 2 for t in common]))
    e_f = np.sqrt(np.mean([(est[t] - truth[t]) ** 2 for t in common]))
    assert e_sm * 3 < e_f, (e_sm, e_f)  # ~0.02 vs ~0.2 rad/s
    assert obs.lagged.published == len(sm)


def test_lag_0_publishes_nothing_there_and_poles_refuse_a_lag(ctx):
    ex, nodes, got = graph(ctx, 0.0)
    sim, obs = nodes[0], nodes[1]
    try:
        sim.resume()
        assert spin_until(ex, lambda: len(got["est"]) >= 300, 300.0)
        spin_until(ex, lambda: False, 0.2)
        assert got["smoothed"] == {} and obs.lagged.core is None
        res = obs.set_parameters_atomically([Parameter("design", value="poles"), Parameter("lag", value=0.5)])
        assert not res.successful and "lag 0.5 s needs design 'kalman'" in res.reason
        assert obs.set_parameters([Parameter("lag", value=1.0)])[0].successful and obs.lagged.core.lag == 1.0
    finally:
        teardown(ex, nodes)


def test_smoothed_topic_is_recorded_left_out_by_replay_and_ignored_by_analyze(ctx, tmp_path):
    from rosbags.highlevel import AnyReader

    from drillstring_observer.cli.analyze import main as analyze
    from drillstring_observer.ros.replay import ReplayOptions, _left_out

    ex, nodes, got = graph(ctx, 0.5, record_to=tmp_path / "bag", duration=6.0)
    sim, rec = nodes[0], nodes[3]
    try:
        # the recorder subscribed, and the observer's publisher matched it (and the probe) before the first message
        assert spin_until(
            ex,
            lambda: (
                (rec.discover() or True)
                and SMOOTHED in {k for k, v in rec.subs.items() if v}
                and nodes[1].pubs.smoothed.get_subscription_count() >= 2
            ),
            60.0,
        )
        sim.resume()
        obs = nodes[1]
        # the recorder and the probe are separate subscribers: wait until each holds every smoothed
        # message the observer published (CI once stopped with the recorder one message ahead)
        assert spin_until(
            ex,
            lambda: (
                sim.finished
                and obs.lagged.published >= sim.k - 52
                and rec.counts.get(SMOOTHED, 0) == len(got["smoothed"]) == obs.lagged.published
            ),
            600.0,
        ), (dict(rec.counts), len(got["smoothed"]), obs.lagged.published)
        rec.close()
    finally:
        teardown(ex, nodes)
    with AnyReader([tmp_path / "bag"]) as reader:
        conns = [c for c in reader.connections if c.topic == SMOOTHED]
        stamps = [key(reader.deserialize(raw, c.msgtype)) for c, _, raw in reader.messages(connections=conns)]
    assert len(stamps) >= sim.k - 52 and stamps == sorted(got["smoothed"])
    assert rec.losses() == {}
    assert SMOOTHED in _left_out(ReplayOptions(log=tmp_path / "bag"))
    out = tmp_path / "out"
    assert analyze([str(tmp_path / "bag"), "--output", str(out), "--no-figure", "--causal"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["observer"]["estimated"] and "bit_smoothed" not in json.dumps(summary)
