"""The live observer node ``drillstring_observer`` (ROS adapter around the core).

Pairs the surface joint state and the motor power messages by header stamp, runs the
streaming observer and detector of the core, publishes the estimates and stick-slip
events, and its health on ``/diagnostics`` at 1 Hz (wall clock, so a stalled input is
reported STALE even when ``/clock`` stops too).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import BatteryState, JointState
from std_msgs.msg import Header

from drillstring_observer.core.advice import Advice
from drillstring_observer.core.advice.plant import SPEED_DRIVES, plant_for
from drillstring_observer.core.advice.point import OperatingPoint
from drillstring_observer.core.detection import SEVERITIES, Event
from drillstring_observer.core.live import LiveChain, LiveConfig, LiveSample, StampPairer
from drillstring_observer.io.outputs import event_message, event_values
from drillstring_observer.ros.advisor import Advisor
from drillstring_observer.ros.lagged_output import LaggedOutput
from drillstring_observer.ros.observer_health import ObserverHealth, observer_status
from drillstring_observer.ros.observer_params import NODE_NAME, OBSERVER_PARAMS
from drillstring_observer.ros.wave_output import WaveOutput
from drillstring_sim.errors import DrillstringError
from drillstring_sim.io import topics as T
from drillstring_sim.io.config import load_geometry, load_params
from drillstring_sim.ros import messages as M
from drillstring_sim.ros.qos import LATCHED, LATCHED_LAST, RELIABLE, sensor_qos

PARAMS = OBSERVER_PARAMS
STATE_DOC = (
    "position[] holds, in order: twist ϕ [rad], top speed Ωt [rad/s], bit speed Ωb [rad/s], current i [A] "
    "(current variant only), torque-on-bit Tob [N·m]"
)


@dataclass
class Reception:
    """What the node received: messages of both topics, and when (monotonic s) the newest of any
    topic and of the power topic came (None: nothing yet)."""

    received: int = 0
    last_rx: float | None = None
    last_power: float | None = None


class Publishers:
    """The node's publishers, one per output topic."""

    def __init__(self, node: Node) -> None:
        self.bit = node.create_publisher(JointState, T.ESTIMATE_BIT, RELIABLE)
        self.smoothed = node.create_publisher(JointState, T.ESTIMATE_BIT_SMOOTHED, RELIABLE)  # used when lag > 0
        self.wave = node.create_publisher(JointState, T.ESTIMATE_BIT_WAVE, RELIABLE)  # used on a long string
        self.state = node.create_publisher(JointState, T.ESTIMATE_STATE, RELIABLE)
        self.events = node.create_publisher(DiagnosticArray, T.STICK_SLIP, LATCHED)
        self.status = node.create_publisher(JointState, T.STICK_SLIP_STATUS, LATCHED_LAST)
        self.diag = node.create_publisher(DiagnosticArray, T.DIAGNOSTICS, RELIABLE)


class ObserverNode(Node):
    """Messages in, ``LiveSample``s to the core's ``LiveChain``, estimates and events out. Its
    configuration is one ``LiveConfig`` of the parameter table's values; a parameter set builds
    a new chain (the state re-initialised), refused whole when the core refuses it."""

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
        self.pubs = Publishers(self)
        self.rx = Reception()
        self.msg_skipped: Counter[str] = Counter()  # messages that were not a sample (unknown joint, bad layout)
        self.pairer = StampPairer(self._tolerance_ns())
        self.published = 0  # estimates published
        self._build(self._values({}))
        qos = sensor_qos(bool(self.get_parameter("reliable_input").value))
        self.subs = (
            self.create_subscription(JointState, self.get_parameter("joint_states_topic").value, self._on_top, qos),
            self.create_subscription(BatteryState, self.get_parameter("power_topic").value, self._on_power, qos),
            self.create_subscription(WrenchStamped, T.WEIGHT_ON_BIT, self._on_wob, qos),
        )
        self.advisor = Advisor()
        self.point = OperatingPoint.for_string(self.chain.geometry)  # what the advice is for (core.advice.point)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.ticks = (
            self.create_timer(1.0, self._diagnostics, clock=wall),
            self.create_timer(1.0, self._status, clock=wall),
        )
        self.get_logger().info(f"observer {self.design.label} ({self.variant}) ready")

    def hot_subscriptions(self) -> tuple:
        """The inputs, taken by the process's lean loop (``drillstring_sim/ros/hot_loop.py``)."""
        return self.subs

    # ------------------------------------------------------------------ what the health report reads
    @property
    def variant(self) -> str:
        return self.chain.cfg.variant.value

    @property
    def design(self):
        return self.chain.design

    @property
    def observer(self):
        return self.chain.observer

    @property
    def detector(self):
        return self.chain.detector

    @property
    def params(self):
        return self.chain.params

    @property
    def sensor_timeout(self) -> float:
        return self.chain.cfg.sensor_timeout

    @property
    def skipped(self) -> Counter[str]:
        return self.msg_skipped + self.chain.skipped

    @property
    def unpaired(self) -> int:
        return self.pairer.unpaired

    @property
    def received(self) -> int:
        return self.rx.received

    # ------------------------------------------------------------------ configuration
    def _values(self, changes: dict) -> dict:
        """Every parameter's value by the table's names, with ``changes`` over them."""
        vals = {n: self.get_parameter(n).value for n in PARAMS.specs}
        vals.update(changes)
        return vals

    def _make(self, v: dict) -> LiveChain:
        """The chain of parameter values; raises DrillstringError with the reason."""
        cfg = LiveConfig.from_values(v)
        if v["advice_drive"] not in SPEED_DRIVES:
            raise DrillstringError(f"advice_drive must be one of {', '.join(SPEED_DRIVES)}, got {v['advice_drive']!r}")
        path = v["params_file"] or None
        return LiveChain(load_params(path), cfg, load_geometry(path))

    def _build(self, v: dict) -> None:
        self.chain = self._make(v)
        self.lagged = LaggedOutput(self.pubs.smoothed, self.chain.observer, self.chain.cfg.lag, self.get_logger())
        self.wave = self._wave()
        self.health.new_estimator()

    def _wave(self) -> WaveOutput | None:
        """The wave relation's output when the parameters file's string is long (``wave.chosen_string``, the
        analysis's rule): the chain's detector then runs on it too."""
        feed = self.chain.input.wave
        if feed is None:
            return None
        self.get_logger().info(
            f"long string: {self.chain.input.why}; the wave relation's estimate on {T.ESTIMATE_BIT_WAVE}, "
            "and the stick-slip detector, status and events on it (its lag late)"
        )
        return WaveOutput(self.pubs.wave, feed, self.get_logger())

    def _tolerance_ns(self) -> int:
        return int(self.get_parameter("pair_tolerance").value * 1e9)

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
                f"reconfigured ({', '.join(sorted(names))}): observer {self.design.label} ({self.variant}), "
                "state re-initialised"
            )
        self.pairer.tolerance_ns = self._tolerance_ns()

    # ------------------------------------------------------------------ input
    def _on_top(self, msg: JointState) -> None:
        t = M.stamp_ns(msg.header.stamp)
        self._received("surface", t)
        torque_variant = self.variant == "torque"
        try:
            idx = list(msg.name).index(T.TOP_JOINT) if msg.name else 0
            speed = float(msg.velocity[idx])
            self.health.saw_joint_state(msg, idx, self.rx.last_rx)
            torque = float(msg.effort[idx]) if torque_variant else math.nan
            top_angle = float(msg.position[idx]) if len(msg.position) > idx else math.nan
        except ValueError:
            self.msg_skipped["unknown_joint"] += 1
            return
        except (IndexError, TypeError):
            self.msg_skipped["bad_joint_state"] += 1
            return
        if torque_variant:
            self.point.top_speed(t, speed)  # a speed-controlled drive's set point, for the advice
            self._process(LiveSample(t, torque, (speed,), top_angle, speed))
            return
        sample = self.pairer.top(t, speed, top_angle)
        if sample is not None:
            self._process(sample)

    def close(self) -> None:
        """Stop the advisor's background work (the process helpers call it before destroy)."""
        self.advisor.close()

    def _on_wob(self, msg: WrenchStamped) -> None:
        self.point.wob = float(msg.wrench.force.z) / self.params.g
        self.chain.wob = self.point.wob

    def _on_power(self, msg: BatteryState) -> None:
        if self.variant == "torque":
            return
        t = M.stamp_ns(msg.header.stamp)
        self._received("power", t)
        self.rx.last_power = self.rx.last_rx
        self.point.voltage = float(msg.voltage)
        sample = self.pairer.power(t, float(msg.voltage), float(msg.current))
        if sample is not None:
            self._process(sample)

    def _received(self, topic: str, stamp_ns: int) -> None:
        now = time.monotonic()
        self.rx.received += 1  # messages, both topics
        self.rx.last_rx = now
        self.health.rates.add(topic, now, stamp_ns)

    # ------------------------------------------------------------------ core
    def _process(self, s: LiveSample) -> None:
        z = self.chain.step(s)
        if self.wave is not None:
            self.wave.publish(self.chain.input.rows)
        if z is None:
            if self.chain.error is not None:
                self.get_logger().error(self.chain.error, throttle_duration_sec=5.0)
            return
        self.health.innovation(self.chain.observer, s.t_ns, s.u, s.y, z)
        names = self.design.system.state_names
        hdr = M.header(s.t_ns)
        wb, tob, twist = float(z[self.chain.bit]), float(z[-1]), float(z[0])
        self.pubs.bit.publish(M.bit_joint_state(hdr, s.top_angle - twist, wb, tob))
        self.lagged.push(s.t_ns, s.u, z, s.top_angle)
        if self.pubs.state.get_subscription_count():  # the full state is for debugging: skip it unheard
            self.pubs.state.publish(JointState(header=hdr, name=list(names), position=[float(v) for v in z]))
        self.published += 1
        self._publish_events()

    def _publish_events(self) -> None:
        """The detector's new events on /drillstring/stick_slip (with the advice while stick-slip
        lasts), and on the console."""
        new = self.chain.new_events()
        if not new:
            return
        advice = self.advisor.current()
        status = [event_status(e, advice if e.severity != "none" else None) for e in new]
        self.pubs.events.publish(DiagnosticArray(header=M.header(int(round(new[-1].time * 1e9))), status=status))
        for e in new:
            tail = f"; advice: {advice.text()}" if advice is not None and e.severity != "none" else ""
            self.get_logger().info(event_message(e)[1] + f" at {e.time:.1f} s{tail}")

    def _advise(self) -> None:
        """The operating point to the advisor, which computes ahead, in the background, on the plant
        (``core.advice.plant``): the DC motor's voltage (current variant), or with the torque variant the
        ``advice_drive`` speed control's set point (the mean top speed) on a long string's distributed model; the
        torque variant without a long string's geometry has no plant, so no advice."""
        drive = "dc-motor" if self.variant == "current" else self.get_parameter("advice_drive").value
        plant = plant_for(self.params, self.chain.geometry, drive=drive)
        if plant is not None:
            self.advisor.update(plant, self.point.setting(plant.unit), self.point.wob)

    def _status(self) -> None:
        """The stick-slip status at 1 Hz of wall time (numbers Foxglove can plot; NaN while unknown)."""
        det = self.detector
        det.flush()  # the detector gathers a few samples before it looks at them
        if self.get_parameter("advice").value:
            self._advise()
        self._publish_events()
        st = det.latest
        nan = math.nan
        values = (
            (nan, nan, nan, nan, nan)
            if st is None
            else (st.ssi, st.stick_fraction, st.period, st.min_bit_speed, st.max_bit_speed)
        )
        level = float(SEVERITIES.index(det.severity))
        t_ns = int(round(st.time * 1e9)) if st is not None else (self.chain.last_stamp or 0)
        adv = self.advisor.current()
        shown = adv is not None and det.severity != "none"
        extra = (adv.motor_voltage, adv.weight_on_bit) if shown else (nan, nan)
        cycle = nan if st is None else float(SEVERITIES.index(st.cycle_severity))
        source = self.chain.input  # what the detector runs on: 0 lumped, 1 wave (its lag late)
        extra = (*extra, cycle, float(self.chain.rig.current), float(source.kind == "wave"), source.lag)
        extra = (*extra, adv.surface_speed if shown else nan)
        self.pubs.status.publish(
            JointState(header=M.header(t_ns), name=list(T.STATUS_FIELDS), position=[*map(float, values), level, *extra])
        )

    # ------------------------------------------------------------------ health
    def _diagnostics(self) -> None:
        """The node's health on /diagnostics (``observer_health``)."""
        st = observer_status(self, self.health, f"{NODE_NAME}: observer")
        self.pubs.diag.publish(DiagnosticArray(header=Header(stamp=self.get_clock().now().to_msg()), status=[st]))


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
