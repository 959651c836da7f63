"""The parameters of the ``drillstring_observer`` node: one table that declares,
validates and documents them (README, "Observer parameters"). The Kalman and detector
defaults are those of the core's ``DetectorConfig``; a Kalman noise parameter left at 0 takes
the core's default for the rig (``KalmanTuning.for_rig``: Table 1's values on Table 1's rig)."""

from __future__ import annotations

from drillstring_observer.core.advice.plant import SPEED_DRIVES
from drillstring_observer.core.detection import SETTABLE, DetectorConfig
from drillstring_observer.core.estimation import POLE_PRESETS, TABLE1_TUNING, TUNING_SCALING, Variant, design_names
from drillstring_sim.io import topics as T
from drillstring_sim.ros.parameters import ParamSpec, ParamTable

NODE_NAME = "drillstring_observer"
_DET = DetectorConfig()


def _kalman(name: str, unit: str, hi: float, what: str) -> ParamSpec:
    scale, power = TUNING_SCALING[name]
    rig = f"Table 1's {TABLE1_TUNING[name]:g}" + (
        f" × the rig's {scale} scale{'²' if power == 2 else ''} over Table 1's" if power else ""
    )
    return ParamSpec(name, float, 0.0, f"Kalman design: {what}; 0 = the rig's default ({rig})", unit, (0.0, hi))


def _detector(name: str, unit: str, lo: float, hi: float, what: str) -> ParamSpec:
    return ParamSpec(name, float, float(getattr(_DET, name)), f"detector: {what}", unit, (lo, hi))


def _choices(names) -> str:
    return ", ".join(f"`{n}`" for n in names)


def _presets() -> str:
    return ", ".join(f"`{k}` ({' '.join(f'{p:g}' for p in v)})" for k, v in POLE_PRESETS.items())


OBSERVER_PARAMS = ParamTable(
    NODE_NAME,
    [
        ParamSpec("design", str, "kalman", "gain design (the registered designs)", range_doc=_choices(design_names())),
        ParamSpec(
            "poles", str, "paper", f"pole set of the `poles` design: {_presets()} or a list p1,p2,... (rad/s, negative)"
        ),
        ParamSpec(
            "variant",
            str,
            "current",
            "`current` (voltage in; speed, current out) or `torque` (surface torque in; speed out)",
            range_doc=_choices(v.value for v in Variant),
        ),
        ParamSpec(
            "params_file",
            str,
            "",
            "rig parameters YAML (fields of `DrillStringParams` and/or `geometry:`); empty = Table 1-2",
        ),
        ParamSpec(
            "joint_states_topic", str, T.SURFACE_JOINT_STATES, "surface sensor_msgs/JointState topic", read_only=True
        ),
        ParamSpec("power_topic", str, T.MOTOR_POWER, "motor sensor_msgs/BatteryState topic", read_only=True),
        ParamSpec(
            "advice",
            bool,
            False,
            "compute the advice that ends stick-slip (exact simulations in a worker process: "
            "CPU the estimation shares on a small machine)",
            read_only=True,
        ),
        ParamSpec(
            "advice_drive",
            str,
            "stiff",
            "with `variant` `torque` on a long string: the speed control the advice simulates, `stiff` (the top a "
            "near speed source) or `soft` (its gain matched to the pipe's impedance, a SoftSpeed-type system)",
            range_doc=_choices(SPEED_DRIVES),
            read_only=True,
        ),
        ParamSpec(
            "reliable_input",
            bool,
            False,
            "subscribe reliable (default best effort: matches any publisher)",
            read_only=True,
        ),
        ParamSpec(
            "pair_tolerance",
            float,
            0.0005,
            "joint state and power are paired by header stamp within this",
            "s",
            (0.0, 1.0),
        ),
        ParamSpec(
            "sensor_timeout",
            float,
            1.0,
            "STALE after this long (wall) without input; a stamp gap this long re-initialises",
            "s",
            (0.01, 3600.0),
        ),
        ParamSpec(
            "sample_period",
            float,
            0.0,
            "nominal sample period, 0 = learn from the first interval; intervals within 5 % use its recursion",
            "s",
            (0.0, 10.0),
        ),
        ParamSpec(
            "lag",
            float,
            0.0,
            f"fixed-lag smoother (kalman design): a second bit estimate on `{T.ESTIMATE_BIT_SMOOTHED}`, "
            "published this late and stamped with the time it is for; 0 = off. Within 1.3x of the whole-log "
            "smoother's error "
            "from 0.5 s (current variant, 100 and 10 Hz), 1 s (torque, 100 Hz), 1.5 s (torque, 10 Hz); ~20 µs per "
            "sample",
            "s",
            (0.0, 10.0),
        ),
        _kalman("speed_std", "rad/s", 1e3, "surface speed measurement std"),
        _kalman("current_std", "A", 1e5, "motor current measurement std"),
        _kalman("torque_std", "N·m", 1e7, "surface torque measurement std"),
        _kalman("tob_walk", "(N·m)²/s", 1e15, "torque-on-bit random-walk intensity"),
        *(_detector(name, unit, 0.0, hi, what) for name, (unit, what, hi) in SETTABLE.items()),
    ],
)
