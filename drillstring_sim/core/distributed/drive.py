"""The top drive of the distributed string: the paper's DC motor (eq. 4-6) or a PI speed controller.

``DcMotor``: the armature voltage follows a schedule; r, l, Km and n come from ``DrillStringParams``
(K = n·Km at the string), the motor's inertia and damping are the geometry's Jm and Cm on the top node.

``SpeedControl``: the drive torque at the string is T = kp·(Ωref − Ω0) + ki·∫(Ωref − Ω0) dt, Ω0 the top
node's speed. Two tunings from the string (where the paper is silent; the shape of SoftSpeed/SoftTorque-type
systems, Kyllingstad & Nessjøen):

* ``stiff_control``: kp = 20·Z, ki = kp·ω1 (ω1 the string's lowest natural frequency with a held top): the
  top is nearly a speed source and reflects torsional waves almost wholly (reflection (kp−Z)/(kp+Z) ≈ 0.9);
* ``soft_control``: kp = Z (the pipe's impedance: a wave reaching the top is absorbed, not reflected) and
  ki = J0·ω1² (J0 the top node's inertia, Jm and half an element), which puts the drive's own resonance (J0 on the
  integral "spring") at ω1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drillstring_sim.core.distributed.string import StringModel, impedance
from drillstring_sim.errors import ParameterError

Schedule = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class DcMotor:
    """The paper's DC motor driven by a voltage schedule ((time s, volts), ...)."""

    voltage: Schedule = ((0.0, 125.0),)
    name: str = "dc-motor"


@dataclass(frozen=True)
class SpeedControl:
    """PI speed control of the top: setpoint schedule ((time s, rad/s), ...), kp [N·m·s/rad], ki [N·m/rad]."""

    speed: Schedule
    kp: float
    ki: float
    name: str = "speed-pi"

    def __post_init__(self) -> None:
        for name in ("kp", "ki"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"{name} must be >= 0, got {v!r}")


def stiff_control(model: StringModel, speed: Schedule) -> SpeedControl:
    """A stiff speed controller for ``model`` (module docstring)."""
    z = impedance(model.geometry)
    w1 = float(model.natural_frequencies(1)[0])
    return SpeedControl(speed, 20.0 * z, 20.0 * z * w1, "stiff-pi")


def soft_control(model: StringModel, speed: Schedule) -> SpeedControl:
    """An impedance-matched ("soft") speed controller for ``model`` (module docstring)."""
    z = impedance(model.geometry)
    w1 = float(model.natural_frequencies(1)[0])
    return SpeedControl(speed, z, float(model.J[0]) * w1**2, "soft-pi")
