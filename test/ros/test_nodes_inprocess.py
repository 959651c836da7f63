"""Simulator and observer nodes on a real DDS graph, one executor, one Context per test."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_helpers import spin_until

pytestmark = pytest.mark.ros


def graph(ctx, scenario="voltage-step", rtf=8.0, noise=True, **obs_kw):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_sim.ros.simulator_node import SimulatorNode

    over = [Parameter("noise_surface_speed", value=0.01), Parameter("noise_motor_current", value=0.1)] if noise else []
    sim = SimulatorNode(scenario, real_time_factor=rtf, paused=True, context=ctx, parameter_overrides=over)
    obs = ObserverNode(context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)], **obs_kw)
    probe = __import__("rclpy").create_node("probe", context=ctx)
    got = {"est": {}, "truth": {}, "events": [], "diag": []}

    def key(m):
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec

    probe.create_subscription(
        JointState,
        "/drillstring/estimate/bit",
        lambda m: got["est"].__setitem__(key(m), (m.velocity[0], m.effort[0])),
        1000,
    )
    probe.create_subscription(
        JointState,
        "/drillstring/truth/bit",
        lambda m: got["truth"].__setitem__(key(m), (m.velocity[0], m.effort[0])),
        1000,
    )
    probe.create_subscription(DiagnosticArray, "/drillstring/stick_slip", lambda m: got["events"].extend(m.status), 100)
    probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: got["diag"].extend(m.status), 100)
    ex = SingleThreadedExecutor(context=ctx)
    for n in (sim, obs, probe):
        ex.add_node(n)
    assert spin_until(
        ex,
        lambda: (
            probe.count_publishers("/drillstring/estimate/bit")
            and obs.count_publishers("/drillstring/motor/power")
            and sim.count_subscribers("/drillstring/surface/joint_states") >= 1
        ),
        60.0,
    )
    sim.resume()
    return ex, sim, obs, probe, got


def teardown(ex, *nodes):
    ex.shutdown()
    for n in nodes:
        n.destroy_node()


def test_estimate_converges_and_events_are_published(ctx):
    from diagnostic_msgs.msg import DiagnosticStatus

    ex, sim, obs, probe, got = graph(ctx)
    try:
        assert spin_until(ex, lambda: len(got["est"]) >= 2500, 300.0), len(got["est"])
        common = sorted(k for k in set(got["est"]) & set(got["truth"]) if k > 5e9)
        err = np.array([got["est"][k][0] - got["truth"][k][0] for k in common])
        assert len(common) > 1500 and np.sqrt(np.mean(err**2)) < 0.3
        assert spin_until(ex, lambda: any(s.level == DiagnosticStatus.ERROR for s in got["events"]), 120.0)
        st = next(s for s in got["events"] if s.level == DiagnosticStatus.ERROR)
        assert isinstance(st.level, bytes) and st.level == DiagnosticStatus.ERROR
        keys = {kv.key for kv in st.values}
        assert {"ssi", "period_s", "stick_fraction", "min_bit_speed", "max_bit_speed", "start_time"} <= keys
        assert spin_until(ex, lambda: any(s.name.endswith("observer") for s in got["diag"]), 30.0)
        health = [s for s in got["diag"] if s.name.endswith("observer")][-1]
        assert health.level == DiagnosticStatus.OK and {kv.key for kv in health.values} >= {
            "input_rate_hz",
            "last_sample_age_s",
            "samples_skipped",
            "design",
        }
    finally:
        teardown(ex, sim, obs, probe)


def test_wob_drop_clears_stick_slip(ctx):
    from diagnostic_msgs.msg import DiagnosticStatus

    ex, sim, obs, probe, got = graph(ctx, "wob-step", rtf=12.0)
    try:
        assert spin_until(
            ex,
            lambda: any(dict((kv.key, kv.value) for kv in s.values).get("kind") == "clear" for s in got["events"]),
            300.0,
        )
        clear = [s for s in got["events"] if dict((kv.key, kv.value) for kv in s.values)["kind"] == "clear"][-1]
        assert clear.level == DiagnosticStatus.OK
        assert float(dict((kv.key, kv.value) for kv in clear.values)["time"]) > 20.0
    finally:
        teardown(ex, sim, obs, probe)


def test_runtime_parameters_refused_with_reason_and_node_keeps_running(ctx):
    ex, sim, obs, probe, got = graph(ctx, rtf=4.0)
    try:
        assert spin_until(ex, lambda: len(got["est"]) > 50, 120.0)
        bad = sim.set_parameters([Parameter("motor_voltage", value=5000.0)])[0]
        assert not bad.successful and "motor_voltage" in bad.reason
        assert not sim.set_parameters([Parameter("publish_rate", value=10.0)])[0].successful
        ok = sim.set_parameters([Parameter("motor_voltage", value=200.0)])[0]
        assert ok.successful and sim.sim.voltage == 200.0
        assert not obs.set_parameters([Parameter("design", value="lqg")])[0].successful
        assert obs.design.label == "kalman"
        refused = obs.set_parameters([Parameter("poles", value="1,2")])[0]
        assert not refused.successful and "need 5 poles" in refused.reason
        res = obs.set_parameters_atomically(
            [Parameter("design", value="poles"), Parameter("poles", value="paper-perturbed")]
        )
        assert res.successful and obs.design.label.startswith("poles(-10,-100")
        n = len(got["est"])
        assert spin_until(ex, lambda: len(got["est"]) > n + 50, 120.0)
    finally:
        teardown(ex, sim, obs, probe)


def test_observer_reports_stale_input(ctx):
    from diagnostic_msgs.msg import DiagnosticStatus

    ex, sim, obs, probe, got = graph(ctx, rtf=4.0)
    try:
        assert spin_until(ex, lambda: len(got["est"]) > 50, 120.0)
        sim.paused = True
        got["diag"].clear()
        assert spin_until(
            ex, lambda: any(s.level == DiagnosticStatus.STALE for s in got["diag"] if s.name.endswith("observer")), 60.0
        )
    finally:
        teardown(ex, sim, obs, probe)


def test_live_noise_equals_offline(ctx):
    """The same scenario and seed give the same noisy measurements live and offline
    (one stream per sensor; a draw per sample live equals the offline array draw)."""
    import dataclasses

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import BatteryState, JointState

    from drillstring_sim.core.scenarios import SensorNoise, preset, simulate
    from drillstring_sim.ros.simulator_node import SimulatorNode

    over = [Parameter("noise_surface_speed", value=0.01), Parameter("noise_motor_current", value=0.1)]
    sim = SimulatorNode(
        "voltage-step", duration=3.0, real_time_factor=0.0, paused=True, context=ctx, parameter_overrides=over
    )
    probe = rclpy.create_node("probe", context=ctx)
    got = {"speed": {}, "effort": {}, "current": {}}

    def key(m):
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec

    def on_top(m):
        got["speed"][key(m)], got["effort"][key(m)] = m.velocity[0], m.effort[0]

    probe.create_subscription(JointState, "/drillstring/surface/joint_states", on_top, 1000)
    probe.create_subscription(
        BatteryState, "/drillstring/motor/power", lambda m: got["current"].__setitem__(key(m), m.current), 1000
    )
    ex = SingleThreadedExecutor(context=ctx)
    for n in (sim, probe):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: sim.count_subscribers("/drillstring/motor/power") >= 1, 60.0)
        sim.resume()
        assert spin_until(ex, lambda: sim.finished and len(got["speed"]) == len(got["current"]) == sim.k, 120.0), len(
            got["speed"]
        )
    finally:
        teardown(ex, sim, probe)
    off = simulate(dataclasses.replace(preset("voltage-step"), noise=SensorNoise(0.01, 0.1)), rate=100.0, duration=3.0)
    t = np.round(off.t * 1e9).astype(np.int64)
    assert sorted(got["speed"]) == t.tolist()
    speed = np.array([got["speed"][k] for k in t.tolist()])
    current = (
        np.array([got["effort"][k] for k in t.tolist()]) / sim.sim.params.K
    )  # the effort is K·i in double precision
    assert np.std(off.surface_speed - off.truth.top_speed) > 0.005  # noise there to compare
    np.testing.assert_allclose(speed, off.surface_speed, rtol=0, atol=1e-9)
    np.testing.assert_allclose(current, off.motor_current, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(
        [got["current"][k] for k in t.tolist()], off.motor_current, rtol=1e-6
    )  # float32 on the wire


@pytest.mark.parametrize("own_process", [False, True])
def test_simulator_behind_publishes_a_burst_a_tick(ctx, own_process):
    """A stalled process does not publish its backlog at once: one sample a tick in a shared
    executor, twice a tick's samples in a process of its own, and the schedule starts again from
    there (the simulated clock slows down)."""
    from drillstring_sim.ros.simulator_node import SimulatorNode

    sim = SimulatorNode("voltage-step", real_time_factor=8.0, own_process=own_process, context=ctx)
    try:
        # one sample of wall time is 10 ms / 8; in its own process the timer ticks every 5 ms (TICK_FLOOR) with 4
        period, burst = (5_000_000, 8) if own_process else (1_250_000, 1)
        assert sim.timer.timer_period_ns == period and sim.burst == burst
        sim.pacing.t0_wall -= 10.0  # 10 s of wall time lost: 8000 samples due
        import time

        for n in range(1, 4):
            if n > 1:  # wall time for a sample or more to come due (a fast tick takes less than a sample, 1.25 ms)
                time.sleep(0.003)
            t_tick = time.monotonic()  # before the tick: it restarts the schedule as it begins, then integrates
            before = sim.k
            sim._tick()
            # the first tick is a whole burst; after it the schedule restarted, so a tick carries what came due since
            assert sim.k - before == burst if n == 1 else 1 <= sim.k - before <= burst
        # the schedule restarted at the last tick: due now is k plus the samples of the wall time since
        # (a loaded machine may stall anywhere here: the clock is read after _due), not the 8000 of the lost 10 s
        due = sim.pacing.due(sim.k, sim.period_ns)
        since = (time.monotonic() - t_tick) * sim.rtf * 1e9 / sim.period_ns
        assert due <= sim.k + 2 + since, (due, sim.k, since)
        sim.set_parameters([Parameter("real_time_factor", value=0.5)])
        assert sim.timer.timer_period_ns == 10_000_000 and sim.burst == 1
    finally:
        sim.destroy_node()
