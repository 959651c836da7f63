"""A distributed-string scenario and its simulation from rest, sampled at a given rate.

The log a rig would record: the top's speed Ω0, the drive torque at the string (K·i for the DC motor,
the controller's output for a speed drive; ``current`` = that torque / K in both), the torque the pipe
carries at its top (what a torque sub under the top drive reads), with white sensor noise on the speed
and the current (``SensorNoise``); and the truth: bit speed, torque on bit, the stuck state.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from drillstring_sim.core.distributed.drive import DcMotor, SpeedControl
from drillstring_sim.core.distributed.stepper import StringStepper, max_step
from drillstring_sim.core.distributed.string import StringModel, build_string
from drillstring_sim.core.params import DrillStringParams, Geometry
from drillstring_sim.core.scenarios import Schedule, SensorNoise, add_noise, noise_streams, value_at
from drillstring_sim.errors import ParameterError


@dataclass(frozen=True)
class StringScenario:
    """A set-up of the distributed string. ``params`` gives the bit-rock law (eq. 7-10) and the motor's
    r, l, Km, n; its Jt, Jb, Ct, Cb, k are not used (the geometry gives the string). ``drive`` a
    ``DcMotor`` or a ``SpeedControl``; WOB schedule in kg; ``wall_friction`` in N·m per m of pipe (None: the
    geometry's own)."""

    name: str
    geometry: Geometry
    drive: DcMotor | SpeedControl
    params: DrillStringParams = field(default_factory=DrillStringParams)
    weight_on_bit: Schedule = ((0.0, 15000.0),)
    duration: float = 120.0
    elements: int = 40
    wall_friction: float | None = None  # N·m per m of pipe; None: the geometry's
    stribeck: float = 0.0  # rad/s: the bit's velocity weakening (``StringStepper``); 0 = the paper's law
    wall_weakening: tuple[float, float] = (0.0, 1.0)  # the wall friction's static excess and Stribeck speed [rad/s]
    noise: SensorNoise = field(default_factory=SensorNoise)
    seed: int = 1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ParameterError(f"duration must be > 0 s, got {self.duration!r}")

    def model(self) -> StringModel:
        return build_string(self.geometry, self.elements, self.wall_friction)

    def replace(self, **changes) -> StringScenario:
        return dataclasses.replace(self, **changes)


@dataclass
class StringLog:
    """A simulated run at ``rate`` Hz: times t [s] and (N,) arrays; ``*_measured`` carry the sensor noise."""

    scenario: StringScenario
    rate: float
    t: np.ndarray
    top_speed: np.ndarray
    bit_speed: np.ndarray
    drive_torque: np.ndarray
    pipe_top_torque: np.ndarray
    current: np.ndarray
    tob: np.ndarray
    stuck: np.ndarray
    wob: np.ndarray
    command: np.ndarray
    surface_speed_measured: np.ndarray
    current_measured: np.ndarray
    energy: dict = field(default_factory=dict)

    @property
    def drive_torque_measured(self) -> np.ndarray:
        """The drive torque from the measured current, K·i [N·m]."""
        return self.scenario.params.K * self.current_measured


FIELDS = ("top_speed", "bit_speed", "drive_torque", "pipe_top_torque", "current", "tob", "stuck", "wob", "command")


def _record(st: StringStepper, out: dict, j: int, wob: float, command: float) -> None:
    for name, v in (
        ("top_speed", st.omega[0]),
        ("bit_speed", st.omega[-1]),
        ("drive_torque", st.drive_torque),
        ("pipe_top_torque", st.spring_torques()[0]),
        ("current", st.current),
        ("tob", st.tob),
        ("stuck", st.stuck),
        ("wob", wob),
        ("command", command),
    ):
        out[name][j] = v


def simulate_string(scn: StringScenario, rate: float = 100.0, step: float | None = None) -> StringLog:
    """The scenario from rest (all speeds 0, the bit stuck) sampled at k/rate, k = 0 .. duration·rate."""
    model = scn.model()
    if not (rate > 0 and math.isfinite(rate)):
        raise ParameterError(f"rate must be > 0 Hz, got {rate!r}")
    sub = max(1, math.ceil(1.0 / (rate * (step or max_step(model)))))
    h = 1.0 / (rate * sub)
    st = StringStepper(model, scn.params, scn.drive, h, scn.stribeck, scn.wall_weakening)
    n = int(math.floor(scn.duration * rate + 1e-9)) + 1
    t = np.arange(n) / rate
    out = {name: np.zeros(n, dtype=bool if name == "stuck" else float) for name in FIELDS}
    sched = scn.drive.voltage if isinstance(scn.drive, DcMotor) else scn.drive.speed
    e0 = st.energy()
    _record(st, out, 0, value_at(scn.weight_on_bit, 0.0), value_at(sched, 0.0))
    for j in range(1, n):
        t0 = t[j - 1]
        wob, command = value_at(scn.weight_on_bit, t0), value_at(sched, t0)
        for _ in range(sub):
            st.step(command, wob)
        _record(st, out, j, wob, command)
    speed_m, current_m = add_noise(scn.noise, noise_streams(scn.seed), out["top_speed"], out["current"])
    energy = {
        "work_in": st.flows.work_in,
        "viscous": st.flows.viscous,
        "friction": st.flows.friction,
        "stored": st.energy() - e0,
        "step": h,
    }
    return StringLog(scn, rate, t, **out, surface_speed_measured=speed_m, current_measured=current_m, energy=energy)
