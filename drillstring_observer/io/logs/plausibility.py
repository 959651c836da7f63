"""The unit plausibility check of mapped signals: warnings, and a refusal only where the
unit is not stated.

A signal's unit is *stated* when the map gives ``unit:`` or ``scale:``/``offset:``, when the
file states it (a units row, a WITSML ``unitList``, a LAS curve unit) or when the signal
comes from our own topic table (SI by definition). A median magnitude that is implausible
in SI (a surface speed above what a rig turns, a torque in kN·m) is:

- where the unit is stated: a warning naming the signal; the analysis goes on. A laboratory
  rig (torques of 1-5 N·m, speeds up to 200 rpm ≈ 21 rad/s) is real and must not be refused;
- where it is not stated: one error line naming the signal and the ``unit:`` that fixes it
  (stating the unit, even ``unit: rad/s``, is the override: it turns the error into a warning).

A signal with no unit and no scale at all also gets a warning that SI is assumed.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from drillstring_observer.io.logs.field_map import SignalSpec
from drillstring_observer.io.units import QUANTITY, SI_UNIT
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.errors import BagError

RIG_MAX_SPEED = 30.0  # rad/s (~290 rpm): a median surface or bit speed above this is probably rpm
UNIT_LIMITS = {
    # signal: (upper plausible median |value| in SI, what it probably is, the fix)
    "surface_speed": (RIG_MAX_SPEED, "probably rpm", "unit: rpm"),
    "bit_speed": (RIG_MAX_SPEED, "probably rpm", "unit: rpm"),
    "surface_torque": (2e5, "probably not N·m", "unit: ft.lbf or the file's unit"),
    "torque_on_bit": (2e5, "probably not N·m", "unit: ft.lbf or the file's unit"),
    "motor_current": (1e5, "probably not A", "the file's unit"),
    "motor_voltage": (1e4, "probably not V", "the file's unit"),
}
MIN_SURFACE_TORQUE = 20.0  # N·m: a median below this is small for the paper's string (kN·m? or a laboratory rig)


def small_torque(stiffness: float) -> float:
    """The median surface torque below which a rig of this torsional stiffness (N·m/rad) is suspected of a
    unit error: ``MIN_SURFACE_TORQUE`` on the paper's string, in proportion on another (the torque of the same
    twist): 0.42 N·m on the lab rig of config/lab_rig.yaml, whose 5 N·m are then no surprise."""
    return MIN_SURFACE_TORQUE * stiffness / DrillStringParams().k


def stated(spec: SignalSpec) -> bool:
    """The signal's unit is known: from the map (unit, scale/offset), the file or our topic table."""
    return spec.unit is not None or spec.scaled


def _name(spec: SignalSpec) -> str:
    return (
        f"signal {spec.name} ({spec.where()}, " + (f"unit {spec.unit}" if spec.unit else f"scale {spec.scale:g}") + ")"
    )


def assumed_si(path: Path | str, specs: Mapping[str, SignalSpec]) -> list[str]:
    """One warning per signal with no unit and no scale: SI is assumed."""
    out = []
    for name, spec in specs.items():
        if name in QUANTITY and not stated(spec):
            out.append(
                f"{path}: signal {name} ({spec.where()}) has no unit and no scale: "
                f"SI ({SI_UNIT[QUANTITY[name]]}) assumed (give unit: in the map)"
            )
    return out


def check_units(
    path: Path | str,
    specs: Mapping[str, SignalSpec],
    values: dict[str, np.ndarray],
    min_torque: float = MIN_SURFACE_TORQUE,
) -> list[str]:
    """Warnings for values whose magnitude is implausible in SI; raises ``BagError`` when the
    unit is not stated and the values cannot be SI (an unconverted rpm). ``values`` maps signal
    names to arrays (NaN where missing); ``specs`` are the signals as resolved for the log;
    ``min_torque`` the rig's small surface torque (``small_torque``: its own scale when known)."""
    warnings = []
    for name, v in values.items():
        spec = specs.get(name)
        if spec is None or v is None or not np.isfinite(v).any():
            continue
        med = float(np.nanmedian(np.abs(v)))
        if name in UNIT_LIMITS and med > UNIT_LIMITS[name][0]:
            limit, probably, fix = UNIT_LIMITS[name]
            unit = SI_UNIT[QUANTITY[name]]
            text = f"{path}: {_name(spec)}: median |value| {med:.4g} {unit} is above {limit:g} {unit}: {probably}"
            if not stated(spec):
                raise BagError(f"{text} (state the unit: {fix}; unit: {unit} keeps the values and warns)")
            warnings.append(f"{text}; analysed as stated")
        elif name == "surface_torque" and 0 < med < min_torque:
            warnings.append(
                f"{path}: {_name(spec)}: median |value| {med:.3g} N·m is small for a drill string "
                "(a laboratory rig? kN·m needs unit: kN.m)"
            )
    return warnings
