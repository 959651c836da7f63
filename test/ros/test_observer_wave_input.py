"""The observer node's stick-slip detector on a long string, on a real DDS graph (an in-process executor): with the
string's geometry in ``params_file`` the status (/drillstring/stick_slip/status) and /diagnostics say the detector
runs on the wave estimate, its lag (≥ τ) late, and the events it publishes are at the wave estimate's times; with
the lumped fields only, they say the lumped one (lag 0)."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter
from ros_helpers import feed_string_log, spin_until

pytestmark = pytest.mark.ros

STATUS = "/drillstring/stick_slip/status"
EVENTS = "/drillstring/stick_slip"
DIAGNOSTICS = "/diagnostics"


def params_file(tmp_path, scn, geometry: bool) -> str:
    from drillstring_sim.core.params import from_geometry
    from drillstring_sim.io.config import geometry_yaml

    path = tmp_path / ("string.yaml" if geometry else "lumped.yaml")
    if geometry:
        path.write_text(geometry_yaml(scn.geometry))
    else:
        path.write_text("".join(f"{k}: {v!r}\n" for k, v in from_geometry(scn.geometry).as_dict().items()))
    return str(path)


def run_node(ctx, path: str, log) -> dict:
    """The log through an observer node on ``path`` (torque variant); what the probe heard: the last status
    (name → value), the observer's last diagnostics (key → value), and the events' times."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from drillstring_observer.ros.observer_node import ObserverNode

    overrides = [Parameter("variant", value="torque"), Parameter("params_file", value=path)]
    obs = ObserverNode(context=ctx, parameter_overrides=overrides)
    probe = rclpy.create_node("probe", context=ctx)
    heard: dict = {"status": [], "diag": [], "events": []}
    probe.create_subscription(JointState, STATUS, lambda m: heard["status"].append(dict(zip(m.name, m.position))), 10)
    probe.create_subscription(
        DiagnosticArray,
        DIAGNOSTICS,
        lambda m: heard["diag"].extend({v.key: v.value for v in s.values} for s in m.status if "observer" in s.name),
        10,
    )
    probe.create_subscription(
        DiagnosticArray,
        EVENTS,
        lambda m: heard["events"].extend(float({v.key: v.value for v in s.values}["time"]) for s in m.status),
        100,
    )
    ex = SingleThreadedExecutor(context=ctx)
    for n in (obs, probe):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: obs.pubs.status.get_subscription_count() >= 1, 20.0)
        assert spin_until(ex, lambda: obs.pubs.diag.get_subscription_count() >= 1, 20.0)
        feed_string_log(obs, ex, log)
        n_status, n_diag = len(heard["status"]), len(heard["diag"])
        obs._status()
        obs._diagnostics()
        assert spin_until(ex, lambda: len(heard["status"]) > n_status and len(heard["diag"]) > n_diag, 20.0)
        return {"status": heard["status"][-1], "diag": heard["diag"][-1], "events": heard["events"]}
    finally:
        obs.close()
        ex.shutdown()
        for n in (obs, probe):
            n.destroy_node()


def test_on_a_long_string_the_status_says_the_wave_input(ctx, tmp_path):
    from drillstring_observer.core.wave import WaveString
    from drillstring_sim.core.distributed import simulate_string, string_preset

    scn = string_preset("string-3km").replace(duration=60.0, elements=30)
    log = simulate_string(scn)
    got = run_node(ctx, params_file(tmp_path, scn, True), log)
    tau = WaveString.from_geometry(scn.geometry).total_travel_time
    status, diag = got["status"], got["diag"]
    lag = float(diag["detector_lag_s"])
    print(f"status {status}; detector input {diag['detector_input']} {lag} s; events at {got['events']}")
    assert status["detector_input_level"] == 1.0 and status["detector_lag_s"] == pytest.approx(lag, abs=1e-3)
    assert diag["detector_input"] == "wave" and lag >= tau and "τ" in diag["detector_input_why"]
    assert (
        status["severity_level"] == 2.0 and status["stuck_share"] > 0.3
    )  # the string stick-slips, the bit stuck ~half
    assert got["events"] and max(got["events"]) <= log.t[-1] - lag  # the events are at the wave estimate's times


def test_without_the_geometry_the_status_says_the_lumped_input(ctx, tmp_path):
    from drillstring_sim.core.distributed import simulate_string, string_preset

    scn = string_preset("string-3km").replace(duration=8.0, elements=20)
    got = run_node(ctx, params_file(tmp_path, scn, False), simulate_string(scn))
    assert got["status"]["detector_input_level"] == 0.0 and got["status"]["detector_lag_s"] == 0.0
    assert got["diag"]["detector_input"] == "lumped" and float(got["diag"]["detector_lag_s"]) == 0.0


def test_torque_variant_on_a_long_string_advises_the_set_speed(ctx, tmp_path):
    """With the torque variant, a long string's geometry and ``advice:=true``, the advisor is handed the distributed
    string under the speed control ``advice_drive`` names (``soft`` here; ``stiff`` by default) and, as the
    setting, the mean top speed heard on the surface topic (the set point, 2 rad/s) with the WOB heard on its
    topic; the map's rows are then computed in the background."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from drillstring_observer.core.advice.plant import StringPlant
    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_sim.core.distributed import simulate_string, string_preset
    from drillstring_sim.io import topics as T
    from drillstring_sim.ros import messages as M

    # the setting is known once the mean has seen 3 of its windows (2 first periods each, 8.7 s here)
    scn = string_preset("string-1km").replace(duration=30.0, elements=20)
    log = simulate_string(scn)
    overrides = [
        Parameter("variant", value="torque"),
        Parameter("params_file", value=params_file(tmp_path, scn, True)),
        Parameter("advice", value=True),
        Parameter("advice_drive", value="soft"),
        Parameter("reliable_input", value=True),
    ]
    obs = ObserverNode(context=ctx, parameter_overrides=overrides)
    feed = rclpy.create_node("feed", context=ctx)
    qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    top, wob = (
        feed.create_publisher(JointState, T.SURFACE_JOINT_STATES, qos),
        feed.create_publisher(WrenchStamped, T.WEIGHT_ON_BIT, qos),
    )
    ex = SingleThreadedExecutor(context=ctx)
    for n in (obs, feed):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: top.get_subscription_count() >= 1 and wob.get_subscription_count() >= 1, 20.0)
        wob.publish(M.weight_on_bit(M.header(0), 20000.0 * obs.params.g))
        speed, torque = log.surface_speed_measured, log.drive_torque_measured
        for k in range(log.t.size):
            t_ns = int(round(log.t[k] * 1e9))
            had = obs.rx.received
            top.publish(M.surface_joint_state(M.header(t_ns), 0.0, float(speed[k]), float(torque[k])))
            # each taken before the next: the executor takes one callback a wait, its timers' among them
            spin_until(ex, lambda had=had: obs.rx.received > had, 1.0)
        assert obs.rx.received >= log.t.size - 5, obs.rx.received  # the first few may precede the match
        obs._status()
        plant, setting, w = obs.advisor.point
        assert isinstance(plant, StringPlant) and plant.drive == "soft" and plant.geometry == scn.geometry
        assert setting == pytest.approx(2.0, rel=0.1) and w == pytest.approx(20000.0)
        assert obs.advisor.maps_started == 1 and obs.advisor.map.plant == plant
    finally:
        obs.close()
        ex.shutdown()
        for n in (obs, feed):
            n.destroy_node()


def test_an_unknown_advice_drive_is_refused_with_its_name(ctx):
    """``advice_drive`` is read-only: a value the advice has no model for stops the node at its start, naming it
    (the entry point prints the line and exits 2); the default is the stiff control."""
    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_observer.ros.observer_params import OBSERVER_PARAMS
    from drillstring_sim.errors import DrillstringError

    assert OBSERVER_PARAMS.default("advice_drive") == "stiff"
    with pytest.raises(DrillstringError, match="advice_drive must be one of stiff, soft, got 'softspeed'"):
        ObserverNode(context=ctx, parameter_overrides=[Parameter("advice_drive", value="softspeed")])
