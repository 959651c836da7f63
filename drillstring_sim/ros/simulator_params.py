"""The parameters of the ``drillstring_simulator`` node: one table that declares,
validates and documents them (README, "Simulator parameters")."""

from __future__ import annotations

from drillstring_sim.core.scenarios import MAX_VOLTAGE, MAX_WOB
from drillstring_sim.ros.parameters import ParamSpec, ParamTable

NODE_NAME = "drillstring_simulator"
SCENARIO = "scenario's"

SIMULATOR_PARAMS = ParamTable(
    NODE_NAME,
    [
        ParamSpec(
            "scenario",
            str,
            "voltage-step",
            "preset name or scenario YAML (read at start)",
            read_only=True,
            range_doc="preset or YAML path",
        ),
        ParamSpec("publish_rate", float, 100.0, "output rate", "Hz", (1.0, 10000.0), read_only=True),
        ParamSpec("step", float, 1e-3, "internal event-search step", "s", (1e-5, 0.1), read_only=True),
        ParamSpec(
            "real_time_factor",
            float,
            1.0,
            "simulated s per wall s; 0 = as fast as possible. One sample a timer tick at "
            "most: a process that falls behind slows the simulated clock down instead of publishing a backlog",
            "",
            (0.0, 1000.0),
        ),
        ParamSpec("duration", float, 0.0, "stop after this simulated time; 0 = run forever", "s", (0.0, 1e7)),
        ParamSpec(
            "motor_voltage",
            float,
            None,
            "DC drive armature voltage (a set overrides the scenario's schedule from then on; the scenarios' range)",
            "V",
            (-MAX_VOLTAGE, MAX_VOLTAGE),
            default_doc=SCENARIO,
        ),
        ParamSpec(
            "weight_on_bit",
            float,
            None,
            "weight on bit (a set overrides the scenario's schedule; at least the perturbation's amplitude)",
            "kg",
            (0.0, MAX_WOB),
            default_doc=SCENARIO,
        ),
        ParamSpec(
            "damping_top",
            float,
            None,
            "viscous damping at the top Ct",
            "N·m·s/rad",
            (0.0, 10000.0),
            default_doc=SCENARIO,
        ),
        ParamSpec(
            "damping_bottom",
            float,
            None,
            "viscous damping at the bit Cb",
            "N·m·s/rad",
            (0.0, 10000.0),
            default_doc=SCENARIO,
        ),
        ParamSpec(
            "noise_surface_speed", float, None, "surface speed noise std", "rad/s", (0.0, 10.0), default_doc=SCENARIO
        ),
        ParamSpec(
            "noise_motor_current", float, None, "motor current noise std", "A", (0.0, 1000.0), default_doc=SCENARIO
        ),
        ParamSpec(
            "seed",
            int,
            None,
            "noise seed: the same seed gives the noise of the offline simulator (one stream per sensor)",
            "",
            (0, 2**31 - 1),
            read_only=True,
            default_doc=SCENARIO,
        ),
    ],
)
