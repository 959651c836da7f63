"""The live observer's /diagnostics (issue 16): input rate in samples per second, waiting
(not STALE) before the first sample, the torque-only hint, and the credibility of the
estimate from its innovations. In-process, one executor, a fresh Context per test."""

from __future__ import annotations

import time

import pytest
from helpers import stamps, trajectory
from rclpy.parameter import Parameter
from ros_helpers import spin_until

pytestmark = pytest.mark.ros


class Feed:
    """An observer node and a feed node publishing surface joint states and motor power."""

    def __init__(self, ctx, sample_period: float = 0.0, **obs_kw) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import BatteryState, JointState

        from drillstring_observer.ros.observer_node import ObserverNode

        self.JointState, self.BatteryState = JointState, BatteryState
        over = [Parameter("reliable_input", value=True), Parameter("sample_period", value=sample_period)]
        self.obs = ObserverNode(context=ctx, parameter_overrides=over, **obs_kw)
        self.node = rclpy.create_node("feed", context=ctx)
        qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        self.pj = self.node.create_publisher(JointState, "/drillstring/surface/joint_states", qos)
        self.pp = self.node.create_publisher(BatteryState, "/drillstring/motor/power", qos)
        self.diag = []
        self.diag_at = []  # (the status's header stamp [s], status)
        self.first_sent: float | None = None  # time.time() of the first sample paced() sent
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.obs)
        self.ex.add_node(self.node)
        self.sent = 0
        assert spin_until(
            self.ex,
            lambda: (
                self.pj.get_subscription_count()
                and self.pp.get_subscription_count()
                and self.node.count_publishers("/diagnostics")
            ),
            60.0,
        )

    def _on_diag(self, m) -> None:
        ours = [s for s in m.status if s.name.endswith("observer")]
        self.diag.extend(ours)
        self.diag_at.extend((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, s) for s in ours)

    def send(self, t_ns: int, speed: float, current: float | None, volt: float = 125.0, torque: float = 0.0) -> None:
        from builtin_interfaces.msg import Time
        from std_msgs.msg import Header

        h = Header(stamp=Time(sec=int(t_ns // 10**9), nanosec=int(t_ns % 10**9)), frame_id="drillstring")
        self.pj.publish(
            self.JointState(header=h, name=["top_drive"], position=[0.0], velocity=[speed], effort=[torque])
        )
        self.sent += 1
        if current is not None:
            self.pp.publish(self.BatteryState(header=h, voltage=volt, current=current))
            self.sent += 1

    def drain(self, timeout: float = 60.0) -> None:
        assert spin_until(self.ex, lambda: self.obs.received >= self.sent, timeout), (self.obs.received, self.sent)

    def paced(self, seconds: float, rate: float, power: bool = True, torque: float = 0.0, until=None) -> bool:
        """Publish at ``rate`` Hz of wall time (stamps at the same rate), spinning between, for
        ``seconds`` or until ``until()`` holds (whether it did)."""
        traj = trajectory("voltage-step", rate=100.0)
        t0 = time.monotonic()
        k = 0
        while time.monotonic() - t0 < seconds:
            if until is not None and until():
                return True
            due = t0 + k / rate
            while time.monotonic() < due:
                self.ex.spin_once(timeout_sec=max(0.0, due - time.monotonic()))
            i = k % traj.t.size
            if self.first_sent is None:
                self.first_sent = time.time()
            self.send(
                int(round(k * 1e9 / rate)),
                float(traj.surface_speed[i]),
                float(traj.motor_current[i]) if power else None,
                torque=torque,
            )
            k += 1
        return until is None or until()

    def values(self, st) -> dict:
        return {kv.key: kv.value for kv in st.values}

    def close(self) -> None:
        self.ex.shutdown()
        self.obs.close()
        self.obs.destroy_node()
        self.node.destroy_node()


def test_input_rate_is_surface_samples_per_second(ctx):
    from drillstring_observer.ros.observer_health import RATE_WINDOW

    f = Feed(ctx, sample_period=0.05)
    streaming = []

    def two_while_streaming():
        # statuses whose rate window (RATE_WINDOW, the last second of wall time) lies wholly in the stream: the
        # first status after the start can count 7 arrivals of a stream that began 0.35 s before it (7 Hz)
        full = [s for t, s in f.diag_at if f.first_sent is not None and t >= f.first_sent + RATE_WINDOW + 0.05]
        streaming[:] = [
            v for v in map(f.values, full) if v["sample_rate_hz"] != "-" and float(v["last_sample_age_s"]) < 0.3
        ]
        return len(streaming) >= 2

    try:
        # 20 Hz of samples, a joint state and a power message each (slow enough for a loaded machine to keep up)
        assert f.paced(30.0, 20.0, until=two_while_streaming), [(s.message, f.values(s)) for s in f.diag[-2:]]
        for v in streaming[-2:]:
            assert float(v["sample_rate_hz"]) == pytest.approx(20.0, rel=0.01), v  # from the stamps
            assert 10.0 <= float(v["input_rate_hz"]) <= 26.0, v  # samples per second, not 40 messages per second
            assert (
                v["surface_rate_hz"] == v["input_rate_hz"]
                and abs(float(v["power_rate_hz"]) - float(v["input_rate_hz"])) <= 5
            ), v
    finally:
        f.close()


def test_waiting_for_input_is_ok_until_the_first_sample_then_stale_when_it_stops(ctx):
    from diagnostic_msgs.msg import DiagnosticStatus

    f = Feed(ctx)
    try:
        assert spin_until(f.ex, lambda: len(f.diag) >= 3, 60.0)  # > sensor_timeout (1 s) without input
        assert all(
            s.level == DiagnosticStatus.OK
            and s.message.startswith("waiting for input on /drillstring/surface/joint_states")
            for s in f.diag
        ), [(s.level, s.message) for s in f.diag]
        f.paced(1.0, 20.0)
        f.diag.clear()
        assert spin_until(f.ex, lambda: any(s.level == DiagnosticStatus.STALE for s in f.diag), 60.0)
        assert "no input for" in next(s for s in f.diag if s.level == DiagnosticStatus.STALE).message
    finally:
        f.close()


def test_torque_only_stream_into_current_observer_names_the_fix(ctx):
    from diagnostic_msgs.msg import DiagnosticStatus

    f = Feed(ctx, sample_period=0.05)
    try:
        assert f.paced(
            30.0, 20.0, power=False, torque=12000.0, until=lambda: any(s.level == DiagnosticStatus.WARN for s in f.diag)
        ), [(s.level, s.message) for s in f.diag]
        warn = [s for s in f.diag if s.level == DiagnosticStatus.WARN]
        msg = warn[-1].message
        assert "no motor power on /drillstring/motor/power" in msg
        assert "surface torque is arriving on /drillstring/surface/joint_states" in msg and "-p variant:=torque" in msg
    finally:
        f.close()


@pytest.mark.parametrize("design, level, credible", [("poles", "WARN", "no"), ("kalman", "OK", "yes")])
def test_live_credibility_of_a_noisy_stream(ctx, design, level, credible):
    from diagnostic_msgs.msg import DiagnosticStatus

    traj = trajectory("voltage-step", rate=100.0, noise=True)
    t = stamps(traj)
    f = Feed(ctx, design=design, sample_period=0.01)  # its designs made before the stream, not in its first callback
    try:
        for k in range(400):  # 4 s of samples: judged from ~1.2 s after the start (the filter's settling)
            f.send(int(t[k]), float(traj.surface_speed[k]), float(traj.motor_current[k]), float(traj.truth.voltage[k]))
            if k % 100 == 99:
                f.drain(120.0)
        f.drain(120.0)
        f.diag.clear()
        assert spin_until(
            f.ex, lambda: any(f.values(s).get("estimate_credible") in ("yes", "no") for s in f.diag), 30.0
        )
        st = next(s for s in f.diag if f.values(s).get("estimate_credible") in ("yes", "no"))
        v = f.values(st)
        assert st.level == getattr(DiagnosticStatus, level) and v["estimate_credible"] == credible, (
            st.level,
            st.message,
        )
        assert int(v["innovation_samples"]) >= 200 and float(v["innovation_model_std_current"]) > 0
        assert (float(v["innovation_nis"]) > float(v["innovation_nis_bound"])) is (credible == "no")
        if credible == "no":
            assert (
                st.message.startswith("estimate not credible: innovation RMS of the current") and "poles(" in st.message
            )
    finally:
        f.close()


def test_the_live_node_keeps_a_bounded_number_of_window_statistics(ctx):
    """A node runs for weeks: the detector's window statistics (one a block) are cut to the newest
    ``KEPT_STATS`` (the detector bounds them itself), and the status goes on reading the newest."""
    from drillstring_observer.core.live import LiveSample
    from drillstring_observer.ros.observer_node import ObserverNode

    obs = ObserverNode(context=ctx, parameter_overrides=[Parameter("sample_period", value=0.001)])
    obs.detector.KEPT_STATS = 16
    traj = trajectory("voltage-step", rate=100.0)
    try:
        for k in range(8000):  # 8 s at 1 kHz (the log's 6 s cycle and more): ~250 blocks, the list cut ~30 times
            i = k % traj.t.size
            speed = float(traj.surface_speed[i])
            obs._process(LiveSample(k * 1_000_000, 125.0, (speed, float(traj.motor_current[i])), 0.0, speed))
            if k % 1000 == 999:
                obs._status()
                assert len(obs.detector.stats) <= 2 * obs.detector.KEPT_STATS + 1000
        newest = obs.detector.stats[-1]
        obs._status()
        assert len(obs.detector.stats) <= 2 * obs.detector.KEPT_STATS and obs.detector.latest is obs.detector.stats[-1]
        assert obs.detector.stats[-1].time >= newest.time
    finally:
        obs.close()
        obs.destroy_node()
