"""The one table of units a log may state, to SI: value_SI = value × scale + offset.

Rig exports name their units in many spellings (``c/s``, ``RPM``, ``kN.m``, ``ft-lb``,
``klbf``); ``conversion`` normalises the spelling and looks the unit up for the quantity
a signal is (rotation, torque, current, voltage, force). A unit the table does not know
is one ``ConfigError`` line naming the column (or topic) and the unit.
"""

from __future__ import annotations

import math

from drillstring_sim.errors import ConfigError

G = 9.80665  # m/s² (standard gravity: kg and tonnes of hook load as a force)
LBF = 4.4482216152605  # N
FT_LBF = 1.3558179483314004  # N·m

UNITS: dict[str, dict[str, float]] = {
    # quantity: {normalised unit: scale to SI}
    "rotation": {
        "rad/s": 1.0,
        "rpm": 2 * math.pi / 60,
        "r/min": 2 * math.pi / 60,
        "rev/min": 2 * math.pi / 60,
        "c/s": 2 * math.pi,
        "hz": 2 * math.pi,
        "rps": 2 * math.pi,
        "deg/s": math.pi / 180,
    },
    "torque": {"n.m": 1.0, "kn.m": 1e3, "ft.lbf": FT_LBF, "kft.lbf": 1e3 * FT_LBF},
    "current": {"a": 1.0, "ka": 1e3, "ma": 1e-3},
    "voltage": {"v": 1.0, "kv": 1e3},
    "force": {"n": 1.0, "kn": 1e3, "kg": G, "kgf": G, "t": 1e3 * G, "tonne": 1e3 * G, "lbf": LBF, "klbf": 1e3 * LBF},
    "time": {"s": 1.0, "ms": 1e-3},
}
SI = {"rotation": "rad/s", "torque": "N·m", "current": "A", "voltage": "V", "force": "N", "time": "s"}
QUANTITY = {
    "surface_speed": "rotation",
    "bit_speed": "rotation",
    "surface_torque": "torque",
    "torque_on_bit": "torque",
    "motor_current": "current",
    "motor_voltage": "voltage",
    "weight_on_bit": "force",
}
_ALIASES = {
    "nm": "n.m",
    "n-m": "n.m",
    "knm": "kn.m",
    "kn-m": "kn.m",
    "ft-lb": "ft.lbf",
    "ft.lb": "ft.lbf",
    "ftlb": "ft.lbf",
    "ft-lbf": "ft.lbf",
    "lbf.ft": "ft.lbf",
    "kft-lb": "kft.lbf",
    "kft.lb": "kft.lbf",
    "kft-lbf": "kft.lbf",
    "kftlb": "kft.lbf",
    "rad/sec": "rad/s",
    "radps": "rad/s",
    "1/s": "hz",
    "cps": "c/s",
    "rev/s": "rps",
    "r/s": "rps",
    "amp": "a",
    "amps": "a",
    "volt": "v",
    "volts": "v",
    "ton": "tonne",
    "tonnes": "tonne",
    "kip": "klbf",
    "kips": "klbf",
    "sec": "s",
    "msec": "ms",
}


def normalise(unit: str) -> str:
    """The table's spelling of a unit: lower case, no spaces, ``·``/``-``/``*`` as ``.``."""
    u = unit.strip().lower().replace(" ", "").replace("*", ".").replace("·", ".")
    return _ALIASES.get(u, u)


def conversion(signal: str, unit: str, where: str) -> float:
    """The scale from ``unit`` to SI for ``signal`` (a name of ``QUANTITY`` or ``time``);
    ``where`` names the column or topic in the error when the unit is not known."""
    quantity = QUANTITY.get(signal, signal)
    table = UNITS[quantity]
    u = normalise(unit)
    if u not in table:
        raise ConfigError(
            f"{where}: unit {unit!r} is not a {quantity} unit this reader knows "
            f"(known: {', '.join(table)}; or give scale:)"
        )
    return table[u]
