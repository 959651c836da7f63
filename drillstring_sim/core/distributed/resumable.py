"""The distributed string as a simulator that stops, is copied and goes on: the advice's plant on a long string.

The advice to the driller (in the observer's package) develops stick-slip at the operating point, copies the state
at points of one cycle and runs each copy on with the drive's voltage or the WOB changed; ``HybridSimulator``
does that for the two-inertia model. ``StringSimulator`` is the same interface on the distributed string
(``StringStepper``) under the paper's DC motor or a PI speed control: ``t``, ``set_voltage`` (the drive's
command: volts, or the speed control's set point in rad/s, as ``StringStepper.step`` takes it), ``set_wob``,
``advance(t_stop, times)`` giving the bit's samples at ``times``; ``copy.deepcopy`` of one goes on on its own.

The step is the stepper's (``max_step``: ½ of an element's travel time, at most ``limit``); a sample time is
read at the first step at or after it. ``steady_speed`` is the speed of steady rotation of the whole string at a
voltage and WOB (the lumped model's ``steady_slip_speed`` with the string's total damping and wall friction).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from drillstring_sim.core.bit_rock import slip_torque
from drillstring_sim.core.distributed.drive import DcMotor, SpeedControl
from drillstring_sim.core.distributed.stepper import StringStepper, max_step
from drillstring_sim.core.distributed.string import StringModel
from drillstring_sim.core.params import DrillStringParams


class StringSamples(NamedTuple):
    t: np.ndarray  # s
    top_speed: np.ndarray  # rad/s
    bit_speed: np.ndarray  # rad/s
    stuck: np.ndarray  # bool


class StringSimulator:
    """The string of ``model`` from rest at ``wob`` [kg] under ``drive`` (its gains; the DC motor by default) with
    the command ``voltage`` (volts, or a speed control's set point in rad/s; the drive's own schedule unused)."""

    def __init__(
        self,
        model: StringModel,
        params: DrillStringParams,
        voltage: float,
        wob: float,
        limit: float = 1e-3,
        drive: DcMotor | SpeedControl | None = None,
    ) -> None:
        drive = drive or DcMotor(((0.0, float(voltage)),))
        self.stepper = StringStepper(model, params, drive, max_step(model, limit))
        self.voltage, self.wob = float(voltage), float(wob)
        self.steps = 0

    @property
    def t(self) -> float:
        return self.steps * self.stepper.h

    def set_voltage(self, voltage: float) -> None:
        self.voltage = float(voltage)

    def set_wob(self, wob_kg: float) -> None:
        self.wob = float(wob_kg)

    def advance(self, t_stop: float, sample_times: np.ndarray | None = None) -> StringSamples:
        """Step to ``t_stop``; the top's and bit's speeds and the bit's state at ``sample_times`` (in (t, t_stop])."""
        st, h = self.stepper, self.stepper.h
        ts = np.zeros(0) if sample_times is None else np.asarray(sample_times, dtype=float)
        at = np.ceil(ts / h - 1e-9).astype(np.int64)  # the step each sample is read at
        out = np.zeros((3, ts.size))
        stuck = np.zeros(ts.size, dtype=bool)
        last = int(math.ceil(t_stop / h - 1e-9))
        j = int(np.searchsorted(at, self.steps, side="right"))
        while self.steps < last:
            st.step(self.voltage, self.wob)
            self.steps += 1
            while j < at.size and at[j] <= self.steps:
                out[:, j] = st.omega[0], st.omega[-1], 0.0
                stuck[j] = st.stuck
                j += 1
        return StringSamples(ts, out[0], out[1], stuck)


def steady_speed(model: StringModel, params: DrillStringParams, voltage: float, wob: float) -> float:
    """The speed [rad/s] of the whole string turning steadily at ``voltage`` [V] and ``wob`` [kg]: K·i = Σc·Ω +
    Σf + Tslip and v = r·i + K·Ω (the bit's slip torque at speed; a Stribeck drop spent)."""
    p = params
    tob = float(slip_torque(p, wob))
    return (p.K * voltage / p.r - tob - float(np.sum(model.f))) / (p.K**2 / p.r + float(np.sum(model.c)))
