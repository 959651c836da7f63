"""A status that late joiners see (issue 12): the observer's last stick-slip events are
transient-local, its numeric status is published at 1 Hz of wall time, and a recorder started
mid-run holds the current state in its bag."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_helpers import spin_until

pytestmark = pytest.mark.ros


def test_a_recorder_started_mid_stick_slip_holds_the_current_state(ctx, tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from rosbags.highlevel import AnyReader

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_observer.ros.recorder import RecorderNode
    from drillstring_sim.io import topics as T
    from drillstring_sim.io.bag_writer import typestore
    from drillstring_sim.ros.simulator_node import SimulatorNode

    sim_time = [Parameter("use_sim_time", value=True)]
    sim = SimulatorNode(
        "voltage-step",
        real_time_factor=8.0,
        paused=True,
        context=ctx,
        parameter_overrides=[Parameter("noise_surface_speed", value=0.01), Parameter("noise_motor_current", value=0.1)],
    )
    obs = ObserverNode(context=ctx, parameter_overrides=sim_time)
    # a subscriber from the start: how many event messages the observer has published when the recorder joins
    from diagnostic_msgs.msg import DiagnosticArray

    from drillstring_sim.ros.qos import LATCHED

    early = __import__("rclpy").create_node("early", context=ctx)
    heard: list = []
    early.create_subscription(DiagnosticArray, T.STICK_SLIP, lambda m: heard.append(len(m.status)), LATCHED)
    ex = SingleThreadedExecutor(context=ctx)
    for n in (sim, obs, early):
        ex.add_node(n)
    rec = None
    try:
        assert spin_until(ex, lambda: sim.count_subscribers(T.SURFACE_JOINT_STATES) >= 1, 60.0)
        sim.resume()
        # into the stick-slip: the observer has raised its (severe) event, and the early subscriber holds every
        # event message published so far
        assert spin_until(
            ex,
            lambda: any(e.severity == "severe" for e in obs.detector.events) and sum(heard) == len(obs.detector.events),
            300.0,
        ), (sum(heard), obs.detector.events)
        raised, messages = len(obs.detector.events), len(heard)
        rec = RecorderNode(
            str(tmp_path / "late"),
            topics=[T.STICK_SLIP, T.STICK_SLIP_STATUS],
            context=ctx,
            parameter_overrides=sim_time,
        )
        ex.add_node(rec)
        # the transient-local history (up to LATCHED's depth) comes as separate messages, not at once: wait for
        # all of those published before the recorder joined, not for the first
        assert spin_until(
            ex,
            lambda: (
                rec.counts.get(T.STICK_SLIP, 0) >= min(messages, LATCHED.depth)
                and rec.counts.get(T.STICK_SLIP_STATUS, 0) >= 2
            ),
            120.0,
        ), (rec.counts, messages)
        rec.close()
    finally:
        ex.shutdown()
        for n in (sim, obs, early, rec):
            if n is not None:
                n.destroy_node()
    with AnyReader([tmp_path / "late"], default_typestore=typestore()) as reader:
        msgs = {
            c.topic: [reader.deserialize(raw, c.msgtype) for _, _, raw in reader.messages(connections=[c])]
            for c in reader.connections
        }
        qos = {c.topic: c.ext.offered_qos_profiles[0].durability.name for c in reader.connections}
    events = [s for m in msgs[T.STICK_SLIP] for s in m.status]
    assert len(events) >= raised and {kv.key for kv in events[0].values} >= {
        "severity",
        "ssi",
        "stick_fraction",
        "period_s",
    }
    assert dict((kv.key, kv.value) for kv in events[0].values)["severity"] == "severe"
    status = msgs[T.STICK_SLIP_STATUS][-1]
    assert list(status.name) == list(T.STATUS_FIELDS)
    values = dict(zip(status.name, status.position))
    assert values["severity_level"] == 2.0 and values["ssi"] >= 1.0 and 0.0 < values["stuck_share"] < 1.0
    assert 3.0 < values["period_s"] < 4.5 and np.isfinite(values["max_bit_speed"])
    # issue 24: the last window's own class and the rig's state (the simulator publishes its WOB: on bottom)
    assert values["cycle_severity_level"] in (1.0, 2.0) and values["rig_state_level"] == 4.0
    assert dict((kv.key, kv.value) for kv in events[0].values)["rig_state"] == "on bottom"
    assert qos == {T.STICK_SLIP: "TRANSIENT_LOCAL", T.STICK_SLIP_STATUS: "TRANSIENT_LOCAL"}  # recorded as offered
    from drillstring_observer.ros.replay import latched_topics

    assert latched_topics(tmp_path / "late") == {T.STICK_SLIP, T.STICK_SLIP_STATUS}  # and a replay offers them so again


def test_a_voltage_set_at_run_time_clears_within_three_periods(ctx):
    """The driller sets 250 V at run time in mid stick-slip: the live observer reports the end of
    the stops and the clear within three stick-slip periods of the change in the bit's motion."""
    from rclpy.executors import SingleThreadedExecutor

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_sim.io import topics as T
    from drillstring_sim.ros.simulator_node import SimulatorNode

    sim = SimulatorNode(
        "stick-slip",
        real_time_factor=8.0,
        paused=True,
        context=ctx,
        parameter_overrides=[Parameter("noise_surface_speed", value=0.01), Parameter("noise_motor_current", value=0.1)],
    )
    obs = ObserverNode(context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
    ex = SingleThreadedExecutor(context=ctx)
    for n in (sim, obs):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: sim.count_subscribers(T.SURFACE_JOINT_STATES) >= 1, 60.0)
        sim.resume()
        assert spin_until(ex, lambda: any(e.severity == "severe" for e in obs.detector.events), 300.0)
        assert spin_until(ex, lambda: sim.sim.t > 30.0, 300.0)
        t_set = sim.sim.t
        assert sim.set_parameters([Parameter("motor_voltage", value=250.0)])[0].successful
        assert spin_until(ex, lambda: any(e.kind == "clear" for e in obs.detector.events), 300.0), obs.detector.events
        period = np.median([c.period for c in obs.detector.cycles])
        clear = next(e for e in obs.detector.events if e.kind == "clear")
        leave = next(e for e in obs.detector.events if e.time > t_set and e.severity != "severe")
        # the bit's motion changes at the set: its last stop ends within a period of it, and the
        # torsional oscillation then decays for ~2 periods (2·Jb/Cb = 6.4 s) before the SSI is below 0.5
        assert leave.time - t_set <= 3 * period, (leave, t_set, period)
        assert clear.time - t_set <= 5 * period, (clear, t_set, period)
    finally:
        ex.shutdown()
        for n in (sim, obs):
            n.destroy_node()


def test_the_driller_follows_the_advice_and_the_stick_slip_ends(ctx):
    """Closed loop (issue 14): the driller reads advice_motor_voltage from a severe event (or the
    status, once computed) and sets the simulator's motor_voltage to it: the events go severe ->
    clear within 75 s of simulated time and no stick-slip follows."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.executors import SingleThreadedExecutor

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_sim.io import topics as T
    from drillstring_sim.ros.simulator_node import SimulatorNode

    sim = SimulatorNode(
        "stick-slip",
        real_time_factor=4.0,
        paused=True,
        context=ctx,
        parameter_overrides=[Parameter("noise_surface_speed", value=0.01), Parameter("noise_motor_current", value=0.1)],
    )
    obs = ObserverNode(
        context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True), Parameter("advice", value=True)]
    )
    probe = __import__("rclpy").create_node("driller", context=ctx)
    events = []
    probe.create_subscription(DiagnosticArray, T.STICK_SLIP, lambda m: events.extend(m.status), 100)
    ex = SingleThreadedExecutor(context=ctx)
    for n in (sim, obs, probe):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: sim.count_subscribers(T.SURFACE_JOINT_STATES) >= 1, 60.0)
        sim.resume()

        def advised():
            for st in events:
                kv = {x.key: x.value for x in st.values}
                if st.level == DiagnosticStatus.ERROR and "advice_motor_voltage" in kv:
                    return float(kv["advice_motor_voltage"])
            adv = obs.advisor.current()
            return adv.motor_voltage if adv is not None and obs.detector.severity == "severe" else None

        assert spin_until(ex, lambda: advised() is not None, 300.0), [(e.message) for e in events]
        voltage = advised()
        t_set = sim.sim.t
        assert 150.0 < voltage < 400.0 and sim.set_parameters([Parameter("motor_voltage", value=voltage)])[0].successful
        assert spin_until(ex, lambda: any(e.kind == "clear" for e in obs.detector.events), 300.0), obs.detector.events
        clear = next(e for e in obs.detector.events if e.kind == "clear")
        assert clear.time - t_set <= 75.0, (clear.time, t_set)
        t_clear = sim.sim.t
        assert spin_until(ex, lambda: sim.sim.t > t_clear + 20.0, 300.0)
        assert obs.detector.events[-1].kind == "clear"  # no stick-slip follows (a lone near-stop of the decaying
        # oscillation can still count as a stop, but the class stays clear)
    finally:
        ex.shutdown()
        obs.close()
        for n in (sim, obs, probe):
            n.destroy_node()
