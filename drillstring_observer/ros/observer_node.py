"""The live observer node ``drillstring_observer`` (ROS adapter around the core).

Pairs the surface joint state and the motor power messages by header stamp, runs the
streaming observer and detector of the core, publishes the estimates and stick-slip
events, and its health on ``/diagnostics`` at 1 Hz (wall clock, so a stalled input is
reported STALE even when ``/clock`` stops too).
"""

from __future__ import annotations

import math
import time
from collections import Counter, deque

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import BatteryState, JointState
from std_msgs.msg import Header

from drillstring_observer.core.advice import Advice
from drillstring_observer.core.detection import SEVERITIES, DetectorConfig, Event, StreamingDetector
from drillstring_observer.core.estimation import (
    KalmanTuning,
    ObserverOptions,
    StreamingObserver,
    design_observer,
    parse_poles,
)
from drillstring_observer.io.outputs import event_message, event_values
from drillstring_observer.ros.advisor import Advisor
from drillstring_observer.ros.lagged_output import LaggedOutput, check_lag
from drillstring_observer.ros.observer_health import ObserverHealth, observer_status
from drillstring_observer.ros.observer_params import DETECTOR_PARAMS, KALMAN_PARAMS, NODE_NAME, OBSERVER_PARAMS
from drillstring_sim.errors import ConfigError, DrillstringError
from drillstring_sim.io import topics as T
from drillstring_sim.io.config import load_params
from drillstring_sim.ros import messages as M
from drillstring_sim.ros.qos import LATCHED, LATCHED_LAST, RELIABLE, sensor_qos

PARAMS = OBSERVER_PARAMS
STATE_DOC = "position[] holds, in order: twist ϕ [rad], top speed Ωt [rad/s], bit speed Ωb [rad/s], current i [A] (current variant only), torque-on-bit Tob [N·m]"


class ObserverNode(Node):
    # window statistics the node keeps: it reads only the newest (a block's, every 1/8 period or 32 samples),
    # and a detector that kept them all grew by ~30 a second at 1 kHz, ~500 MB a day
    KEPT_STATS = 4096

    def __init__(
        self,
        design: str = PARAMS.default("design"),
        poles: str = PARAMS.default("poles"),
        variant: str = PARAMS.default("variant"),
        params_file: str = PARAMS.default("params_file"),
        **kwargs,
    ) -> None:
        super().__init__(NODE_NAME, **kwargs)
        PARAMS.declare(self, {"design": design, "poles": poles, "variant": variant, "params_file": params_file})
        self.health = ObserverHealth()
        self.pub_smoothed = self.create_publisher(JointState, T.ESTIMATE_BIT_SMOOTHED, RELIABLE)  # used when lag > 0
        self._build(self._values({}))
        self.skipped: Counter[str] = Counter()
        self.unpaired = 0
        self.received = 0
        self.published = 0
        self._last_rx: float | None = None
        self._last_power: float | None = None
        self._last_stamp: int | None = None
        self._pending_top: deque = deque()
        self._pending_power: deque = deque()
        self.pub_bit = self.create_publisher(JointState, T.ESTIMATE_BIT, RELIABLE)
        self.pub_state = self.create_publisher(JointState, T.ESTIMATE_STATE, RELIABLE)
        self.pub_events = self.create_publisher(DiagnosticArray, T.STICK_SLIP, LATCHED)
        self.pub_status = self.create_publisher(JointState, T.STICK_SLIP_STATUS, LATCHED_LAST)
        self.pub_diag = self.create_publisher(DiagnosticArray, T.DIAGNOSTICS, RELIABLE)
        qos = sensor_qos(bool(self.get_parameter("reliable_input").value))
        self.sub_top = self.create_subscription(
            JointState, self.get_parameter("joint_states_topic").value, self._on_top, qos
        )
        self.sub_power = self.create_subscription(
            BatteryState, self.get_parameter("power_topic").value, self._on_power, qos
        )
        self.sub_wob = self.create_subscription(WrenchStamped, T.WEIGHT_ON_BIT, self._on_wob, qos)
        self.advisor = Advisor()
        self._voltage = self._wob = math.nan  # the operating point the advice is for (V, kg)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.diag_timer = self.create_timer(1.0, self._diagnostics, clock=self._wall)
        self.status_timer = self.create_timer(1.0, self._status, clock=self._wall)
        self.get_logger().info(f"observer {self.design.label} ({self.variant}) ready")

    # ------------------------------------------------------------------ configuration
    def _values(self, changes: dict) -> dict:
        names = (
            "design",
            "poles",
            "variant",
            "params_file",
            "sensor_timeout",
            "sample_period",
            "lag",
            *KALMAN_PARAMS,
            *DETECTOR_PARAMS,
        )
        vals = {n: self.get_parameter(n).value for n in names}
        vals.update(changes)
        return vals

    def _make(self, v: dict):
        """Core objects from parameter values; raises DrillstringError with the reason."""
        if v["variant"] not in ("current", "torque"):
            raise ConfigError(f"variant must be 'current' or 'torque', got {v['variant']!r}")
        params = load_params(v["params_file"] or None)
        parse_poles(v["poles"], 5 if v["variant"] == "current" else 4)  # refuse a bad pole list even while unused
        check_lag(float(v["lag"]), v["design"])
        tuning = KalmanTuning(**{n: float(v[n]) or None for n in KALMAN_PARAMS})  # 0: the rig's default
        design = design_observer(params, v["design"], v["poles"], v["variant"], tuning)
        det_cfg = DetectorConfig(**{n: float(v[n]) for n in DETECTOR_PARAMS}, timeout=float(v["sensor_timeout"]))
        opts = ObserverOptions(sample_period=float(v["sample_period"]) or None, timeout=float(v["sensor_timeout"]))
        return params, design, det_cfg, opts

    def _build(self, v: dict) -> None:
        params, design, det_cfg, opts = self._make(v)
        self.params, self.design, self.variant = params, design, v["variant"]
        self.observer = StreamingObserver(design, params, opts, warm=True)
        self.lagged = LaggedOutput(self.pub_smoothed, self.observer, float(v["lag"]), self.get_logger())
        self.detector = StreamingDetector(det_cfg)
        self._n_events = 0
        self.sensor_timeout = float(v["sensor_timeout"])
        self.pair_tolerance_ns = int(self.get_parameter("pair_tolerance").value * 1e9)
        self.health.new_estimator()

    def _validate(self, params) -> SetParametersResult:
        res = PARAMS.validate(params)
        if not res.successful:
            return res
        try:
            self._make(self._values({p.name: p.value for p in params}))
        except (DrillstringError, ValueError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply(self, params) -> None:
        names = {p.name for p in params}
        if names - {"pair_tolerance"}:
            self._build(self._values({}))
            self.get_logger().info(
                f"reconfigured ({', '.join(sorted(names))}): observer {self.design.label} ({self.variant}), state re-initialised"
            )
        self.pair_tolerance_ns = int(self.get_parameter("pair_tolerance").value * 1e9)

    # ------------------------------------------------------------------ input
    def _on_top(self, msg: JointState) -> None:
        t = M.stamp_ns(msg.header.stamp)
        self._received("surface", t)
        try:
            idx = list(msg.name).index(T.TOP_JOINT) if msg.name else 0
            speed = float(msg.velocity[idx])
            self.health.saw_joint_state(msg, idx, self._last_rx)
            torque = float(msg.effort[idx]) if self.variant == "torque" else math.nan
            top_angle = float(msg.position[idx]) if len(msg.position) > idx else math.nan
        except ValueError:
            self.skipped["unknown_joint"] += 1
            return
        except (IndexError, TypeError):
            self.skipped["bad_joint_state"] += 1
            return
        if self.variant == "torque":
            self._process(t, torque, (speed,), top_angle, speed)
            return
        self._pair(self._pending_top, self._pending_power, (t, speed, top_angle), top=True)

    def close(self) -> None:
        """Stop the advisor's background work (the process helpers call it before destroy)."""
        self.advisor.close()

    def _on_wob(self, msg: WrenchStamped) -> None:
        self._wob = float(msg.wrench.force.z) / self.params.g

    def _on_power(self, msg: BatteryState) -> None:
        if self.variant == "torque":
            return
        self._received("power", M.stamp_ns(msg.header.stamp))
        self._last_power = self._last_rx
        self._voltage = float(msg.voltage)
        self._pair(
            self._pending_power,
            self._pending_top,
            (M.stamp_ns(msg.header.stamp), float(msg.voltage), float(msg.current)),
            top=False,
        )

    def _pair(self, mine: deque, other: deque, item: tuple, top: bool) -> None:
        t = item[0]
        while other and other[0][0] < t - self.pair_tolerance_ns:
            other.popleft()
            self.unpaired += 1
        if other and abs(other[0][0] - t) <= self.pair_tolerance_ns:
            partner = other.popleft()
            js, pw = (item, partner) if top else (partner, item)
            self._process(js[0], pw[1], (js[1], pw[2]), js[2], js[1])
            return
        mine.append(item)
        while len(mine) > 1000:
            mine.popleft()
            self.unpaired += 1

    def _received(self, topic: str, stamp_ns: int) -> None:
        now = time.monotonic()
        self.received += 1  # messages, both topics
        self._last_rx = now
        self.health.rates.add(topic, now, stamp_ns)

    # ------------------------------------------------------------------ core
    def _process(self, t_ns: int, u: float, y: tuple, top_angle: float, speed: float) -> None:
        try:
            z = self.observer.step(t_ns, u, y)
        except (DrillstringError, ValueError, np.linalg.LinAlgError) as err:
            self.skipped["design_error"] += 1
            self.get_logger().error(f"sample at {t_ns * 1e-9:.3f} s not estimated: {err}", throttle_duration_sec=5.0)
            return
        self._last_stamp = t_ns
        if z is None:
            return
        if not np.all(np.isfinite(z)):  # cannot happen with finite input; never publish it
            self.skipped["nonfinite_estimate"] += 1
            self.observer.reset()
            return
        self.health.innovation(self.observer, t_ns, u, y, z)
        names = self.design.system.state_names
        hdr = M.header(t_ns)
        wb, tob, twist = float(z[names.index("bit_speed")]), float(z[-1]), float(z[0])
        self.pub_bit.publish(M.bit_joint_state(hdr, top_angle - twist, wb, tob))
        self.lagged.push(t_ns, u, z, top_angle)
        if self.pub_state.get_subscription_count():  # the full state is for debugging: skip it unheard
            self.pub_state.publish(JointState(header=hdr, name=list(names), position=[float(v) for v in z]))
        self.published += 1
        self.detector.step(t_ns, wb, speed)
        self._publish_events()

    def _publish_events(self) -> None:
        """The detector's new events on /drillstring/stick_slip (with the advice while stick-slip
        lasts), and on the console."""
        new = self.detector.events[self._n_events :]
        self._n_events = len(self.detector.events)
        if not new:
            return
        advice = self.advisor.current()
        status = [event_status(e, advice if e.severity != "none" else None) for e in new]
        self.pub_events.publish(DiagnosticArray(header=M.header(int(round(new[-1].time * 1e9))), status=status))
        for e in new:
            tail = f"; advice: {advice.text()}" if advice is not None and e.severity != "none" else ""
            self.get_logger().info(event_message(e)[1] + f" at {e.time:.1f} s{tail}")

    def _status(self) -> None:
        """The stick-slip status at 1 Hz of wall time (numbers Foxglove can plot; NaN while unknown)."""
        self.detector.flush()  # the detector gathers a few samples before it looks at them
        if len(self.detector.stats) > 2 * self.KEPT_STATS:
            del self.detector.stats[: -self.KEPT_STATS]  # in place: the detector appends to this list
        if self.variant == "current" and self.get_parameter("advice").value:
            self.advisor.update(self.params, self._voltage, self._wob)  # computed ahead, in the background
        self._publish_events()
        st = self.detector.latest
        nan = math.nan
        values = (
            (nan, nan, nan, nan, nan)
            if st is None
            else (st.ssi, st.stick_fraction, st.period, st.min_bit_speed, st.max_bit_speed)
        )
        level = float(SEVERITIES.index(self.detector.severity))
        t_ns = int(round(st.time * 1e9)) if st is not None else (self._last_stamp or 0)
        adv = self.advisor.current()
        extra = (
            (nan, nan) if adv is None or self.detector.severity == "none" else (adv.motor_voltage, adv.weight_on_bit)
        )
        self.pub_status.publish(
            JointState(header=M.header(t_ns), name=list(T.STATUS_FIELDS), position=[*map(float, values), level, *extra])
        )

    # ------------------------------------------------------------------ health
    def _diagnostics(self) -> None:
        """The node's health on /diagnostics (``observer_health``)."""
        st = observer_status(self, self.health, f"{NODE_NAME}: observer")
        self.pub_diag.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()), status=[st]))


def event_status(e: Event, advice: Advice | None = None) -> DiagnosticStatus:
    """One stick-slip event as a DiagnosticStatus: OK cleared, WARN mild, ERROR severe; with the
    advice's keys (``advice_motor_voltage``, ``advice_surface_speed``, ``advice_weight_on_bit``,
    ``advice``) when there is one."""
    level, msg = event_message(e)
    values = {**event_values(e), **(advice.values() if advice is not None else {})}
    return DiagnosticStatus(
        level=(DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR)[level],
        name=f"{NODE_NAME}: stick-slip",
        message=msg,
        hardware_id="drill_string",
        values=[KeyValue(key=k, value=v) for k, v in values.items()],
    )
