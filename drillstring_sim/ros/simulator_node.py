"""The live simulator node ``drillstring_simulator`` (ROS adapter around the core).

Publishes the topic table at ``publish_rate`` stamped with simulated time, and
``/clock`` like Gazebo, so consumers run with ``use_sim_time:=true``. The driller's
controls (``motor_voltage``, ``weight_on_bit``, damping) are parameters changeable at
run time; an invalid value is refused with a reason and the node keeps running. The
parameters are the table of ``simulator_params``.

Pacing: the timer ticks once per sample of wall time (the sample period ÷
``real_time_factor``), between ``MIN_TICK`` and 10 ms, and each tick publishes the samples due by
the wall clock × ``real_time_factor``, but at most what a tick can carry: ``burst`` samples. In a
graph sharing one executor (the demo's simulator, observer and recorder; the in-process tests)
that is one: an executor takes one message per subscription per wait, so a tick that publishes
more than one sample fills its subscribers' queues faster than they are taken once the process
falls behind (a whole backlog in one go, up to 500 samples × 5 topics, did before), and a gap
across an input step makes an observer's estimate swing. A node in a process of its own
(``drillstring_sim``, ``own_process``) ticks at most every ``TICK_FLOOR`` and carries twice a
tick's samples (10 at 1 kHz): a timer tick costs rclpy's executor about 0.5 ms on the 2-core rig
computer, so one tick a sample at 1 kHz took half a core before a sample was simulated
(``bench/live_chain.py``), and its subscribers in their processes take what is queued at once
(``hot_loop.py``). Capped at ``burst``, a process that falls behind slows the simulated clock down instead:
the wall-clock schedule starts again from the next sample (no sample is skipped; simulated time
lags the wall clock × factor). ``real_time_factor`` 0 (as fast as possible) ticks every
``MIN_TICK`` with one sample. ``/clock`` is published once a tick, with the newest sample's
time (100-200 Hz: what a ``use_sim_time`` consumer needs).

Noise: the measured surface speed and motor current draw from ``noise_streams(seed)``,
stream 0 and stream 1, one draw per sample: the same seed gives, sample for sample, the
noise of the offline simulator (``simulate``), which draws the same streams in arrays.
"""

from __future__ import annotations

import math
import time

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import BatteryState, JointState

from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.samples import Samples
from drillstring_sim.core.scenarios import SensorNoise, noise_streams, value_at
from drillstring_sim.errors import ConfigError, DrillstringError
from drillstring_sim.io import topics as T
from drillstring_sim.io.config import load_scenario
from drillstring_sim.ros import messages as M
from drillstring_sim.ros.qos import RELIABLE
from drillstring_sim.ros.simulator_params import NODE_NAME, SIMULATOR_PARAMS

PARAMS = SIMULATOR_PARAMS
MIN_TICK = 1e-4  # s, the timer period when publishing as fast as possible
TICK_FLOOR = 0.005  # s, the shortest timer period when paced (see Pacing)


class Pacing:
    """The wall-clock schedule: sample ``k0`` was due at ``t0_wall`` (monotonic s), and samples
    follow at the sample period ÷ ``rtf`` (0: as fast as possible)."""

    def __init__(self, rtf: float, tick_floor: float = MIN_TICK) -> None:
        self.rtf = rtf
        self.tick_floor = tick_floor  # the shortest timer period [s] when paced
        self.restart(0)

    def restart(self, k: int) -> None:
        """Sample ``k`` is due now."""
        self.t0_wall, self.k0 = time.monotonic(), k

    def due(self, k: int, period_ns: int) -> int:
        """Index of the last sample due now (wall clock × real-time factor); ``k`` the next one."""
        if self.rtf == 0.0:
            return k + 1
        elapsed = (time.monotonic() - self.t0_wall) * self.rtf
        return self.k0 + int(elapsed * 1e9 // period_ns)


class SimPublishers:
    """The publishers of the topic table and ``/clock``."""

    def __init__(self, node: Node) -> None:
        self.top = node.create_publisher(JointState, T.SURFACE_JOINT_STATES, RELIABLE)
        self.power = node.create_publisher(BatteryState, T.MOTOR_POWER, RELIABLE)
        self.wob = node.create_publisher(WrenchStamped, T.WEIGHT_ON_BIT, RELIABLE)
        self.truth = node.create_publisher(JointState, T.TRUTH_BIT, RELIABLE)
        self.clock = node.create_publisher(ClockMsg, T.CLOCK, RELIABLE)


class SimulatorNode(Node):
    def __init__(
        self,
        scenario: str = PARAMS.default("scenario"),
        publish_rate: float = PARAMS.default("publish_rate"),
        step: float = PARAMS.default("step"),
        duration: float = PARAMS.default("duration"),
        real_time_factor: float = PARAMS.default("real_time_factor"),
        exit_when_done: bool = False,
        paused: bool = False,
        own_process: bool = False,
        **kwargs,
    ) -> None:
        super().__init__(NODE_NAME, **kwargs)
        name = PARAMS.declare(self, {"scenario": scenario}, only=["scenario"])["scenario"]
        try:
            self.scenario = load_scenario(name)
        except DrillstringError as err:
            raise ConfigError(f"parameter scenario: {err}") from None
        sc = self.scenario
        p = sc.parameters
        v0, w0 = value_at(sc.voltage, 0.0), value_at(sc.weight_on_bit, 0.0)
        v = self._declare_controls(publish_rate, step, real_time_factor, duration, v0, w0)
        self.rate, self.step_s, self.duration = v["publish_rate"], v["step"], v["duration"]
        self.pacing = Pacing(v["real_time_factor"], TICK_FLOOR if own_process else MIN_TICK)
        volt, wob = v["motor_voltage"], v["weight_on_bit"]
        # the controls a parameter set (or a start value) holds; the others follow the scenario's schedule
        self.overridden = {name for name, given, sched in (("voltage", volt, v0), ("wob", wob, w0)) if given != sched}
        try:
            params = p.replace(Ct=v["damping_top"], Cb=v["damping_bottom"])
            self.sim = HybridSimulator(params, volt, wob, sc.wob_perturbation, step=self.step_s)
        except (DrillstringError, ValueError) as err:
            raise ConfigError(str(err)) from None
        self.noise = SensorNoise(v["noise_surface_speed"], v["noise_motor_current"])
        self.rngs = noise_streams(v["seed"])  # 0: surface speed, 1: motor current, as offline
        self.k = 0  # index of the next sample to publish
        self.pubs = SimPublishers(self)
        self.add_on_set_parameters_callback(self._validate)
        self.add_post_set_parameters_callback(self._apply)
        self.finished = False
        self.paused = paused
        self.exit_when_done = exit_when_done
        self.timer = self.create_timer(self._tick_period(), self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"scenario {sc.name}: publishing at {self.rate:g} Hz, real-time factor {self.rtf:g}, step {self.step_s:g} s"
        )

    def _declare_controls(
        self, publish_rate: float, step: float, real_time_factor: float, duration: float, v0: float, w0: float
    ) -> dict:
        """Declare the parameters after ``scenario``, defaulting to the arguments and the scenario's own
        values (v0, w0: its voltage and WOB at t = 0); their values."""
        sc = self.scenario
        p = sc.parameters
        return PARAMS.declare(
            self,
            {
                "publish_rate": publish_rate,
                "step": step,
                "real_time_factor": real_time_factor,
                "duration": duration,
                "motor_voltage": v0,
                "weight_on_bit": w0,
                "damping_top": p.Ct,
                "damping_bottom": p.Cb,
                "noise_surface_speed": sc.noise.surface_speed,
                "noise_motor_current": sc.noise.motor_current,
                "seed": int(sc.seed),
            },
        )

    @property
    def rtf(self) -> float:
        return self.pacing.rtf

    @property
    def period_ns(self) -> int:
        return int(round(1e9 / self.rate))

    # ------------------------------------------------------------------ parameters
    def _validate(self, params) -> SetParametersResult:
        res = PARAMS.validate(params)
        if not res.successful:
            return res
        new = {prm.name: prm.value for prm in params}
        if "weight_on_bit" in new:
            swing = sum(abs(h.amplitude) for h in self.scenario.wob_perturbation)
            if new["weight_on_bit"] < swing:
                return SetParametersResult(
                    successful=False, reason=f"weight_on_bit must be >= the perturbation amplitude {swing} kg"
                )
        return SetParametersResult(successful=True)

    def _apply(self, params) -> None:
        for prm in params:
            if prm.name == "motor_voltage":
                self.overridden.add("voltage")
                self.sim.set_voltage(prm.value)
            elif prm.name == "weight_on_bit":
                self.overridden.add("wob")
                self.sim.set_wob(prm.value)
            elif prm.name in ("damping_top", "damping_bottom"):
                field = "Ct" if prm.name == "damping_top" else "Cb"
                self.sim.set_params(self.sim.params.replace(**{field: float(prm.value)}))
            elif prm.name == "noise_surface_speed":
                self.noise = SensorNoise(float(prm.value), self.noise.motor_current)
            elif prm.name == "noise_motor_current":
                self.noise = SensorNoise(self.noise.surface_speed, float(prm.value))
            elif prm.name == "real_time_factor":
                self.pacing.rtf = float(prm.value)
                self.pacing.restart(self.k)
                self.timer.timer_period_ns = int(self._tick_period() * 1e9)
            elif prm.name == "duration":
                self.duration = float(prm.value)
            self.get_logger().info(f"{prm.name} set to {prm.value}")

    # ------------------------------------------------------------------ stepping
    def _tick_period(self) -> float:
        """The timer's period [s]: one sample of wall time, within [the pacing's tick floor, 10 ms]."""
        if self.rtf == 0.0:
            return MIN_TICK
        return min(0.01, max(self.pacing.tick_floor, 1.0 / (self.rate * self.rtf)))

    @property
    def burst(self) -> int:
        """Samples one tick publishes at most: twice a tick's worth of wall time (one when that is one)."""
        if self.rtf == 0.0:
            return 1
        per_tick = self._tick_period() * self.rate * self.rtf
        return 1 if per_tick <= 1.0 + 1e-9 else 2 * math.ceil(per_tick - 1e-9)

    def resume(self) -> None:
        """Start publishing (a node made with ``paused=True`` waits for its consumers)."""
        self.pacing.restart(self.k)
        self.paused = False

    def _tick(self) -> None:
        if self.finished or self.paused:
            return
        due, burst = self.pacing.due(self.k, self.period_ns), self.burst
        if due >= self.k + burst:  # behind, or as fast as possible: what a tick carries; the clock slows down
            due = self.k + burst - 1
            self.pacing.restart(due + 1)
        ks = np.arange(self.k, due + 1, dtype=np.int64)
        t_ns = ks * self.period_ns
        over = self.duration > 0 and t_ns.size > 0 and t_ns[-1] > self.duration * 1e9
        t_ns = t_ns[t_ns <= self.duration * 1e9] if over else t_ns
        if t_ns.size:
            samples = self._advance_batch(t_ns)
            for i, t in enumerate(t_ns.tolist()):
                self._publish(t, samples, i)
            self.k += t_ns.size
            self.pubs.clock.publish(ClockMsg(clock=M.header(int(t_ns[-1])).stamp))  # once a tick: the newest time
        if over:
            self.finished = True
            self.get_logger().info(f"simulated {self.duration:g} s: done")
            if self.exit_when_done:
                self.context.try_shutdown()

    def _schedule(self, t: float) -> None:
        sc = self.scenario
        if "voltage" not in self.overridden:
            self.sim.set_voltage(value_at(sc.voltage, t))
        if "wob" not in self.overridden:
            w = value_at(sc.weight_on_bit, t)
            if w != self.sim.wob:
                self.sim.set_wob(w)

    def _advance_batch(self, t_ns: np.ndarray) -> Samples:
        """The samples at ``t_ns`` (ascending, after the simulator's time) in one integration, the
        scenario's changes applied on the way; a sample at a change time sees the change, as it did
        when the node integrated one sample at a time."""
        t = t_ns * 1e-9
        parts, pos = [], 0
        if t[0] <= self.sim.t:  # the first sample, at the start: the state as it is
            self._schedule(float(t[0]))
            parts.append(self.sim.current())
            pos = 1
        for tc in self.scenario.change_times():
            if not self.sim.t < tc <= t[-1]:
                continue
            end = int(np.searchsorted(t, tc, side="left"))
            parts.append(self.sim.advance(tc, t[pos:end]))
            pos = end
            self._schedule(tc)
            if pos < t.size and t[pos] == tc:
                parts.append(self.sim.current())
                pos += 1
        if pos < t.size:
            parts.append(self.sim.advance(float(t[-1]), t[pos:]))
            self._schedule(float(t[-1]))
        return Samples.concat(parts)

    def _publish(self, t_ns: int, s: Samples, i: int) -> None:
        p, noise = self.sim.params, self.noise
        twist, wt, wb, cur = float(s.twist[i]), float(s.top_speed[i]), float(s.bit_speed[i]), float(s.current[i])
        top_angle, tob, wob = float(s.top_angle[i]), float(s.tob[i]), float(s.wob[i])
        speed_m = wt + (self.rngs[0].normal(0.0, noise.surface_speed) if noise.surface_speed > 0 else 0.0)
        cur_m = cur + (self.rngs[1].normal(0.0, noise.motor_current) if noise.motor_current > 0 else 0.0)
        hdr = M.header(t_ns)
        self.pubs.top.publish(M.surface_joint_state(hdr, top_angle, speed_m, p.K * cur_m))
        self.pubs.power.publish(M.motor_power(hdr, float(s.voltage[i]), cur_m, location="top_drive"))
        self.pubs.wob.publish(M.weight_on_bit(hdr, wob * p.g))
        self.pubs.truth.publish(M.bit_joint_state(M.header(t_ns, M.TRUTH_FRAME_ID), top_angle - twist, wb, tob))
