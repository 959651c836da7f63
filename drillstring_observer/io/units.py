"""Units, in one place: what a log may state (to SI) and what a person reads (``--units``).

**Input**: the one table of units a log may state, to SI: value_SI = value × scale + offset.
Rig exports name their units in many spellings (``c/s``, ``RPM``, ``kN.m``, ``ft-lb``,
``klbf``); ``conversion`` normalises the spelling and looks the unit up for the quantity
a signal is (rotation, torque, current, voltage, force). A unit the table does not know
is one ``ConfigError`` line naming the column (or topic) and the unit.

**Output**: ``--units si|field`` for the console, CSVs and the figure. Inside everything is SI
(rad/s, N·m, kg, seconds); the outputs convert at the edge: ``si`` keeps rad/s and N·m, ``field``
gives rpm, kN·m and tonnes. Times are seconds from the log start; a log stamped in wall-clock time
(first stamp past ``WALL_CLOCK_S``) also gets ISO 8601 UTC times, and in field units its times are
given as UTC time of day. CSV headers carry their unit as a suffix (``bit_speed_est_rpm``,
``torque_on_bit_est_kN_m``, ``time_s``): one style in every CSV.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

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
    "length": {"m": 1.0, "ft": 0.3048, "km": 1e3},
}
SI_UNIT = {
    "rotation": "rad/s",
    "torque": "N·m",
    "current": "A",
    "voltage": "V",
    "force": "N",
    "time": "s",
    "length": "m",
}
QUANTITY = {
    "surface_speed": "rotation",
    "bit_speed": "rotation",
    "surface_torque": "torque",
    "torque_on_bit": "torque",
    "motor_current": "current",
    "motor_voltage": "voltage",
    "weight_on_bit": "force",
    "surface_torque_min": "torque",
    "surface_torque_max": "torque",
    "surface_speed_min": "rotation",
    "surface_speed_max": "rotation",
    "bit_speed_min": "rotation",
    "bit_speed_max": "rotation",
    "bit_speed_pp": "rotation",
    "bit_depth": "length",
    "hole_depth": "length",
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
    "feet": "ft",
    "f": "ft",
    "meter": "m",
    "metre": "m",
    "meters": "m",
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


WALL_CLOCK_S = 1e9  # a first stamp past this (2001-09-09) is wall-clock time, not time from a start
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
UNIT_SYSTEMS = ("si", "field")


@dataclass(frozen=True)
class OutputUnits:
    """How numbers are shown: ``system`` is ``si`` or ``field``."""

    system: str = "si"

    def __post_init__(self) -> None:
        if self.system not in UNIT_SYSTEMS:
            raise ConfigError(f"units must be one of {', '.join(UNIT_SYSTEMS)}, got {self.system!r}")

    @property
    def field(self) -> bool:
        return self.system == "field"

    @property
    def speed_scale(self) -> float:
        """rad/s -> the shown speed unit."""
        return RAD_S_TO_RPM if self.field else 1.0

    @property
    def speed_unit(self) -> str:
        return "rpm" if self.field else "rad/s"

    @property
    def torque_scale(self) -> float:
        """N·m -> the shown torque unit."""
        return 1e-3 if self.field else 1.0

    @property
    def torque_unit(self) -> str:
        return "kN·m" if self.field else "N·m"

    @property
    def mass_scale(self) -> float:
        return 1e-3 if self.field else 1.0

    @property
    def mass_unit(self) -> str:
        return "t" if self.field else "kg"

    def column(self, name: str, quantity: str) -> str:
        """A CSV header with its unit suffix: quantity is speed, torque, mass or time."""
        unit = {"speed": self.speed_unit, "torque": self.torque_unit, "mass": self.mass_unit, "time": "s"}[quantity]
        return f"{name}_{unit.replace('/', '_').replace('·', '_')}"


SI = OutputUnits("si")
FIELD = OutputUnits("field")


def is_wall_clock(t0: float | None) -> bool:
    """Whether a log starting at ``t0`` [s] is stamped in wall-clock (epoch) time."""
    return t0 is not None and math.isfinite(t0) and t0 > WALL_CLOCK_S


def iso_utc(t: float) -> str:
    """Epoch seconds as ISO 8601 UTC with milliseconds (``2026-03-01T12:00:00.125Z``); empty for NaN."""
    if t is None or not math.isfinite(t):
        return ""
    ms = round(t * 1000.0)
    dt = datetime.fromtimestamp(ms // 1000, tz=UTC)
    return dt.strftime("%Y-%m-%dT%H:%M:%S") + f".{ms % 1000:03d}Z"


def iso_utc_array(t: np.ndarray) -> np.ndarray:
    """Epoch seconds (N,) as ISO 8601 UTC strings with milliseconds, vectorised."""
    ms = np.round(np.asarray(t, dtype=float) * 1000.0).astype("int64").astype("datetime64[ms]")
    return np.char.add(np.datetime_as_string(ms, unit="ms"), "Z")


def time_of_day(t: float) -> str:
    """Epoch seconds as UTC time of day, ``HH:MM:SS.s``."""
    if t is None or not math.isfinite(t):
        return "-"
    dt = datetime.fromtimestamp(t, tz=UTC)
    return dt.strftime("%H:%M:%S") + f".{int((t % 1) * 10):01d}"
