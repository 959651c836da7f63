"""The base rig a calibration starts from (``--params FILE`` or ``--rig PRESET``), where each of its
keys came from, and the refusal to fit a log against a rig of another scale (the default's)."""

from __future__ import annotations

import math

import numpy as np

from drillstring_sim.core.params import DrillStringParams, field_names
from drillstring_sim.core.scenarios import presets
from drillstring_sim.errors import ConfigError

DEFAULT = "default (Table 1-2)"
SCALE_FACTOR = 10.0  # the log's torques this many times the default rig's (or 1/this): another rig
GEOMETRY_KEYS = ("Jt", "Jb", "Ct", "Cb", "k")


def rig_names() -> list[str]:
    """The presets whose parameters differ, by the first scenario name that uses them (``table``: Table 1-2)."""
    names = ["table"]
    seen = [DrillStringParams()]
    for name, sc in presets().items():
        if sc.parameters not in seen:
            seen.append(sc.parameters)
            names.append(name)
    return names


def load_base(params_path: str | None, rig: str | None) -> tuple[DrillStringParams, dict[str, str], str | None]:
    """(base parameters, {key: where it came from}, what the user named: None for the default)."""
    from drillstring_sim.io.config import load_params
    from drillstring_sim.io.yaml_spec import load_yaml

    if params_path and rig:
        raise ConfigError(f"--params {params_path} and --rig {rig}: give one base rig, not two")
    if rig:
        params = DrillStringParams() if rig == "table" else presets()[rig].parameters
        return params, {k: f"from the {rig} preset" for k in field_names()}, f"the {rig} preset"
    if not params_path:
        return DrillStringParams(), {k: DEFAULT for k in field_names()}, None
    params = load_params(params_path)
    data = load_yaml(params_path) or {}
    if isinstance(data, dict) and set(data) == {"parameters"}:
        data = data["parameters"]
    keys = set(data) if isinstance(data, dict) else set()
    if "geometry" in keys:
        keys |= set(GEOMETRY_KEYS)
    return params, {k: (f"from --params {params_path}" if k in keys else DEFAULT) for k in field_names()}, params_path


def torque_scale(sig, params: DrillStringParams) -> tuple[float, str]:
    """The log's typical torque [N·m] and what it was read from (NaN: the log has none)."""
    for values, what, factor in (
        (sig.torque_on_bit, "torque-on-bit", 1.0),
        (sig.surface_torque, "surface torque", 1.0),
        (sig.motor_current, "motor current × the default K", params.K),
    ):
        if values is not None and np.isfinite(values).any():
            return float(np.nanmedian(np.abs(values))) * factor, what
    return math.nan, ""


def refuse_other_scale(log: str, sig, wob_kg: float) -> None:
    """Without a base rig: a log whose torques are ``SCALE_FACTOR`` times off the default rig's slip torque
    at the log's WOB is another rig; fitting it into the default's drive and string would mix scales."""
    default = DrillStringParams()
    torque, what = torque_scale(sig, default)
    expect = default.cutting_torque + default.dynamic_friction_torque(wob_kg)
    if not (math.isfinite(torque) and torque > 0):
        return
    ratio = torque / expect
    if ratio > SCALE_FACTOR or ratio < 1.0 / SCALE_FACTOR:
        raise ConfigError(
            f"{log}: its {what} ({torque:.3g} N·m) is {ratio:.3g} times the default rig's slip torque at its WOB "
            f"({expect:.3g} N·m): another rig's scale; give its parameters as the base (--params FILE, or --rig "
            f"{'/'.join(rig_names()[1:])}) rather than fitting it into the default rig"
        )
