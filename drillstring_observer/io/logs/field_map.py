"""The field map: where each signal sits in a log (a bag's topic and field path, or a
table's column) and its unit, from a YAML file or our own topic table (file adapter).

A signal's SI value is ``raw × scale + offset``: ``unit:`` (or, for a column, the unit the
file states) gives the scale from the unit table (``unit_table``); ``scale``/``offset``
given in the map override it. A table log (CSV, WITSML, LAS) has a ``time:`` index column.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

from drillstring_observer.core.lowrate import RECORDER_SIGNALS
from drillstring_observer.io.units import QUANTITY, SI_UNIT, conversion
from drillstring_sim.errors import ConfigError
from drillstring_sim.io import topics as T
from drillstring_sim.io.config import check_keys, load_yaml

SIGNALS = (
    "surface_speed",
    "surface_torque",
    "motor_current",
    "motor_voltage",
    "bit_speed",
    "weight_on_bit",
    "torque_on_bit",
    *RECORDER_SIGNALS,
)
SIGNAL_KEYS = ("topic", "field", "column", "unit", "scale", "offset", "null", "average")
TIME_KEYS = ("column", "date", "unit")
FLEET_KEYS = ("path_pattern",)  # the map's `fleet:` section (drillstring_fleet)
TIME_UNITS = ("s", "ms", "iso8601")
_FIELD_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[\d+\])?)*$")
_PIECE_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


@dataclass(frozen=True)
class SignalSpec:
    """One mapped signal: its value is ``field of topic × scale + offset`` (SI), NaN where
    the raw value is one of ``null``."""

    name: str
    topic: str | None
    field: str | None
    scale: float = 1.0
    offset: float = 0.0
    null: tuple[float, ...] = ()
    column: str | int | None = None  # a table's column: its name, or its 0-based index
    unit: str | None = None  # as the map states it (None: the file's own, or SI)
    scaled: bool = False  # scale or offset given in the map: they override any unit
    average: float = 0.0  # s: the channel is an average over this interval (a recorder's 1 s or 3 s mean); 0: raw

    def where(self) -> str:
        """What names the signal's place in errors: ``column SURF_RPM`` or ``topic /x field data``."""
        return f"column {self.column}" if self.column is not None else f"{self.topic} {self.field}"

    def resolved(self, file_unit: str | None, label) -> SignalSpec:
        """This spec with the scale of its unit (the map's, else ``file_unit``); the map's
        own scale/offset win; no unit at all: SI as it is."""
        unit = self.unit or file_unit
        if self.scaled or not unit:
            return self
        scale = conversion(self.name, unit, f"{label}: signal {self.name} ({self.where()})")
        return dataclasses.replace(self, scale=scale, unit=unit)

    def path(self) -> list[str | int]:
        """The field as attribute names and indexes: ``velocity[0]`` → ['velocity', 0]."""
        parts: list[str | int] = []
        for piece in self.field.split("."):
            m = _PIECE_RE.match(piece)
            assert m is not None
            parts.append(m.group(1))
            if m.group(2) is not None:
                parts.append(int(m.group(2)))
        return parts


@dataclass(frozen=True)
class TimeIndex:
    """A table's time index: a column (name or 0-based index) of seconds, milliseconds or
    ISO 8601 (``unit`` None: from the file), or a date column and a time-of-day column."""

    column: str | int
    unit: str | None = None  # s | ms | iso8601
    date: str | int | None = None


@dataclass(frozen=True)
class FieldMap:
    time: str  # header | log | index (a table's time column: ``index``)
    signals: dict[str, SignalSpec]
    strict: bool = True  # every mapped topic must be in the log
    index: TimeIndex | None = None
    path_pattern: str | None = None  # fleet.path_pattern: where a log's rig and well are in its path

    def average(self, name: str) -> float:
        """The averaging interval [s] the map states for a signal (0: raw samples, or not mapped)."""
        spec = self.signals.get(name)
        return spec.average if spec is not None else 0.0

    @property
    def tabular(self) -> bool:
        """The map names columns of a table (CSV, WITSML, LAS), not topics of a bag."""
        return self.index is not None


def default_map() -> FieldMap:
    """Our own topic table (what drillstring_sim and the recorder write)."""
    si = {
        "surface_speed": "rad/s",
        "surface_torque": "N.m",
        "motor_current": "A",
        "motor_voltage": "V",
        "weight_on_bit": "N",
        "bit_speed": "rad/s",
        "torque_on_bit": "N.m",
        "bit_speed_true": "rad/s",
        "torque_on_bit_true": "N.m",
        **{name: SI_UNIT[QUANTITY[name]] for name in RECORDER_SIGNALS},
    }
    where = {
        "surface_speed": (T.SURFACE_JOINT_STATES, "velocity[0]"),
        "surface_torque": (T.SURFACE_JOINT_STATES, "effort[0]"),
        "motor_current": (T.MOTOR_POWER, "current"),
        "motor_voltage": (T.MOTOR_POWER, "voltage"),
        "bit_speed_true": (T.TRUTH_BIT, "velocity[0]"),
        "torque_on_bit_true": (T.TRUTH_BIT, "effort[0]"),
        "weight_on_bit": (T.WEIGHT_ON_BIT, "wrench.force.z"),  # N
        "bit_speed": (T.DOWNHOLE_BIT, "velocity[0]"),  # measured downhole (an imported rig export's MWD)
        "torque_on_bit": (T.DOWNHOLE_BIT, "effort[0]"),
        "surface_speed_min": (T.SURFACE_INTERVAL, "velocity[0]"),
        "surface_speed_max": (T.SURFACE_INTERVAL, "velocity[1]"),
        "surface_torque_min": (T.SURFACE_INTERVAL, "effort[0]"),
        "surface_torque_max": (T.SURFACE_INTERVAL, "effort[1]"),
        "bit_depth": (T.DEPTH, "position[0]"),
        "hole_depth": (T.DEPTH, "position[1]"),
        "bit_speed_min": (T.DOWNHOLE_BIT_INTERVAL, "velocity[0]"),
        "bit_speed_max": (T.DOWNHOLE_BIT_INTERVAL, "velocity[1]"),
        "bit_speed_pp": (T.DOWNHOLE_BIT_INTERVAL, "velocity[2]"),
    }
    # our topics are SI by definition: the units are stated
    s = {name: SignalSpec(name, topic, field, unit=si[name]) for name, (topic, field) in where.items()}
    return FieldMap("header", s, strict=False)


def parse_map(data, where: str) -> FieldMap:
    """A field map from its YAML content; every error names the signal and key."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a mapping with 'time' and 'signals'")
    check_keys(where, data, ("time", "signals", "fleet"))
    time_mode = data.get("time", "header")
    index = None
    if isinstance(time_mode, dict):
        index, time_mode = _parse_time(time_mode, f"{where}: time"), "index"
    elif time_mode not in ("header", "log"):
        raise ConfigError(
            f"{where}: time must be 'header' or 'log' (a bag) or {{column: ...}} (a table), got {time_mode!r}"
        )
    sigs = data.get("signals")
    if not isinstance(sigs, dict) or not sigs:
        raise ConfigError(f"{where}: signals: expected a mapping of signal name to {{topic, field}}")
    check_keys(f"{where}: signals", sigs, SIGNALS)
    out = {name: _parse_signal(name, spec, f"{where}: signals.{name}") for name, spec in sigs.items()}
    if "surface_speed" not in out and "bit_speed" not in out:
        raise ConfigError(f"{where}: signals needs surface_speed (or at least a measured bit_speed)")
    columns = [n for n, s in out.items() if s.column is not None]
    if index is not None and len(columns) != len(out):
        bad = next(n for n in out if n not in columns)
        raise ConfigError(f"{where}: signals.{bad}: a map with a time column names columns (column: ...), not topics")
    if index is None and columns:
        raise ConfigError(f"{where}: signals.{columns[0]}: a column needs the time index (time: {{column: ...}})")
    return FieldMap(time_mode, out, index=index, path_pattern=_parse_fleet(data.get("fleet"), f"{where}: fleet"))


def _parse_fleet(spec, w: str) -> str | None:
    """``fleet: {path_pattern: "{rig}/{well}/*.mcap"}``: the path template (checked here)."""
    if spec is None:
        return None
    if not isinstance(spec, dict):
        raise ConfigError(f'{w}: expected a mapping like {{path_pattern: "{{rig}}/{{well}}/*"}}, got {spec!r}')
    check_keys(w, spec, FLEET_KEYS)
    text = spec.get("path_pattern")
    if text is not None:
        path_template(text, f"{w}.path_pattern")
    return text


def _column(v, w: str) -> str | int:
    if isinstance(v, bool) or not isinstance(v, (str, int)) or v == "" or (isinstance(v, int) and v < 0):
        raise ConfigError(f"{w}: column must be a name or a 0-based index, got {v!r}")
    return v


def _parse_time(spec: dict, w: str) -> TimeIndex:
    check_keys(w, spec, TIME_KEYS)
    if "column" not in spec:
        raise ConfigError(f"{w}: needs column: (the time index column)")
    unit = spec.get("unit")
    if unit is not None and unit not in TIME_UNITS:
        raise ConfigError(f"{w}: unit must be one of {', '.join(TIME_UNITS)}, got {unit!r}")
    date = spec.get("date")
    return TimeIndex(_column(spec["column"], f"{w}.column"), unit, None if date is None else _column(date, f"{w}.date"))


def _parse_signal(name: str, spec, w: str) -> SignalSpec:
    if not isinstance(spec, dict):
        raise ConfigError(f"{w}: expected {{topic: ..., field: ...}}, got {spec!r}")
    # YAML reads a bare `null:` key as None: that is the missing-value marker
    spec = {("null" if k is None else k): v for k, v in spec.items()}
    check_keys(w, spec, SIGNAL_KEYS)
    topic, field = spec.get("topic"), spec.get("field")
    column = None if "column" not in spec else _column(spec["column"], f"{w}.column")
    if column is not None and (topic is not None or field is not None):
        raise ConfigError(f"{w}: give column (a table) or topic and field (a bag), not both")
    unit = spec.get("unit")
    if unit is not None and (not isinstance(unit, str) or not unit.strip()):
        raise ConfigError(f"{w}: unit must be a unit name like rpm or kN.m, got {unit!r}")
    if column is None and (not isinstance(topic, str) or not topic):
        raise ConfigError(f"{w}: topic must be a non-empty string, got {topic!r}")
    if column is None and (not isinstance(field, str) or not _FIELD_RE.match(field)):
        raise ConfigError(f"{w}: field must be a dotted path like twist.angular.z or velocity[0], got {field!r}")
    nums = {}
    for key, default in (("scale", 1.0), ("offset", 0.0)):
        v = spec.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{w}: {key} must be a finite number, got {v!r}")
        nums[key] = float(v)
    if nums["scale"] == 0.0:
        raise ConfigError(f"{w}: scale 0 makes every value 0")
    null = spec.get("null", ())
    null = null if isinstance(null, list) else ([] if null is None or null == () else [null])
    for v in null:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f"{w}: null must be a number or a list of numbers, got {v!r}")
    if topic is not None and not topic.startswith("/"):
        topic = "/" + topic
    scaled = "scale" in spec or "offset" in spec
    average = spec.get("average", 0.0)
    if (
        isinstance(average, bool)
        or not isinstance(average, (int, float))
        or not (math.isfinite(average) and average >= 0)
    ):
        raise ConfigError(f"{w}: average must be the averaging interval in seconds (>= 0), got {average!r}")
    out = SignalSpec(
        name,
        topic,
        field,
        nums["scale"],
        nums["offset"],
        tuple(float(v) for v in null),
        column,
        unit,
        scaled,
        float(average),
    )
    return out.resolved(None, w.split(": signals.")[0]) if column is None else out


def load_map(path: str | None) -> FieldMap:
    """The field map of a YAML file, or our own topic table when ``path`` is None."""
    if path is None:
        return default_map()
    return parse_map(load_yaml(path), str(path))


def extract(msg, path: list[str | int]):
    """The value at ``path`` (from ``SignalSpec.path``) of a deserialized message."""
    v = msg
    for p in path:
        if isinstance(p, int):
            v = v[p]
        else:
            v = getattr(v, p)
    return v


_TEMPLATE = re.compile(r"\{(rig|well)\}|\*\*/?|\*|\?|\{[^}]*\}")


def path_template(text, where: str = "fleet.path_pattern") -> re.Pattern:
    """The regex of a path template like ``{rig}/{well}/*.mcap``, matched against the end of
    a log's path (``/`` separated); ``where`` names it in an error."""
    if not isinstance(text, str) or not text.strip("/"):
        raise ConfigError(f'{where}: expected a path template like "{{rig}}/{{well}}/*.mcap", got {text!r}')
    out, pos, seen = [], 0, set()
    for m in _TEMPLATE.finditer(text):
        out.append(re.escape(text[pos : m.start()]))
        tok, name = m.group(0), m.group(1)
        if name:
            if name in seen:
                raise ConfigError(f"{where}: {{{name}}} appears twice in {text!r}")
            seen.add(name)
            out.append(f"(?P<{name}>[^/]+)")
        elif tok.startswith("**"):
            out.append("(?:[^/]*/)*" if tok.endswith("/") else ".*")
        elif tok in ("*", "?"):
            out.append("[^/]*" if tok == "*" else "[^/]")
        else:
            raise ConfigError(f"{where}: {tok} in {text!r}: the placeholders are {{rig}} and {{well}}")
        pos = m.end()
    out.append(re.escape(text[pos:]))
    if "rig" not in seen:
        raise ConfigError(f"{where}: {text!r} needs {{rig}} (and may have {{well}})")
    return re.compile("(?:^|/)" + "".join(out).lstrip("/") + "$")
