"""The distributed torsional string: n lumped pipe elements from the geometry, the collars at the end, the paper's
bit-rock law and a DC motor or PI speed-controlled top drive (see ``string``, ``drive``, ``stepper``)."""

from __future__ import annotations

from drillstring_sim.core.distributed.drive import DcMotor, SpeedControl, soft_control, stiff_control
from drillstring_sim.core.distributed.presets import BENCH_NOISE, rig_geometry, string_preset, string_presets
from drillstring_sim.core.distributed.run import StringLog, StringScenario, simulate_string
from drillstring_sim.core.distributed.stepper import StringStepper, max_step
from drillstring_sim.core.distributed.string import (
    StringModel,
    analytic_frequencies,
    build_string,
    collar_inertia,
    impedance,
    pipe_inertia,
    travel_time,
    wave_speed,
)

__all__ = [
    "BENCH_NOISE",
    "DcMotor",
    "SpeedControl",
    "StringLog",
    "StringModel",
    "StringScenario",
    "StringStepper",
    "analytic_frequencies",
    "build_string",
    "collar_inertia",
    "impedance",
    "max_step",
    "pipe_inertia",
    "rig_geometry",
    "simulate_string",
    "soft_control",
    "stiff_control",
    "string_preset",
    "string_presets",
    "travel_time",
    "wave_speed",
]
