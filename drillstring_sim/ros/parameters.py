"""A node's ROS parameters as one declarative table (ROS adapter code).

Each parameter is one ``ParamSpec`` (name, type, default, range, read-only, unit,
description); a ``ParamTable`` of them declares the parameters on a node (descriptors
with ranges and read-only), validates the values at start (``ConfigError``: one line,
exit code 2) and on every set (``SetParametersResult`` with a reason), and renders the
README's table, so the code, the descriptors and the documentation cannot drift apart.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter

from drillstring_sim.errors import ConfigError

_TYPE_NAMES = {float: "double", int: "integer", str: "string", bool: "bool"}
_TABLES: list[ParamTable] = []  # every table imported in this process (a wildcard ``/**`` file may serve several nodes)
_FOREIGN_PREFIXES = ("qos_overrides.",)  # rclpy's own per-topic overrides, declared when a publisher is made


def _number(v) -> str:
    """A number as the README writes it: 1e7 rather than 10000000.0, 0.001, 100."""
    if isinstance(v, int) and not isinstance(v, bool):
        return str(v)
    return f"{v:.6g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


@dataclass(frozen=True)
class ParamSpec:
    """One parameter. ``default`` None: given when the node is made (``default_doc`` says
    where from); ``range`` [lo, hi] inclusive, numbers only; ``range_doc`` for the others."""

    name: str
    type: type
    default: object
    description: str
    unit: str = ""
    range: tuple[float, float] | None = None
    read_only: bool = False
    default_doc: str | None = None
    range_doc: str = ""

    def descriptor(self) -> ParameterDescriptor:
        text = f"{self.description} [{self.unit}]" if self.unit else self.description
        desc = ParameterDescriptor(description=text, read_only=self.read_only)
        if self.range is not None and self.type is float:
            desc.floating_point_range = [
                FloatingPointRange(from_value=float(self.range[0]), to_value=float(self.range[1]), step=0.0)
            ]
        elif self.range is not None and self.type is int:
            desc.integer_range = [IntegerRange(from_value=int(self.range[0]), to_value=int(self.range[1]), step=1)]
        return desc

    def problem(self, value) -> str | None:
        """Why ``value`` is refused (None: accepted). Non-finite numbers are always refused."""
        if self.range is None:
            return None
        lo, hi = self.range
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
            or not lo <= value <= hi
        ):
            return f"{self.name} must be in [{lo}, {hi}], got {value!r}"
        return None

    def row(self) -> str:
        """This parameter as a row of the README's markdown table."""
        if self.default_doc is not None:
            default = self.default_doc
        elif isinstance(self.default, bool):
            default = f"`{str(self.default).lower()}`"
        elif isinstance(self.default, str):
            default = f'`"{self.default}"`' if not self.default else f"`{self.default}`"
        else:
            default = f"`{_number(self.default)}`"
        rng = f"{_number(self.range[0])} – {_number(self.range[1])}" if self.range is not None else self.range_doc
        run_time = "read-only" if self.read_only else "yes"
        return (
            f"| `{self.name}` | {_TYPE_NAMES[self.type]} | {default} | {rng} | {self.unit} | {run_time} | "
            f"{self.description} |"
        )


class ParamTable:
    """The parameters of one node, in declaration order."""

    def __init__(self, node_name: str, specs: Iterable[ParamSpec]) -> None:
        self.node_name = node_name
        self.specs = {s.name: s for s in specs}
        _TABLES.append(self)

    def __getitem__(self, name: str) -> ParamSpec:
        return self.specs[name]

    def __iter__(self):
        return iter(self.specs.values())

    def default(self, name: str):
        return self.specs[name].default

    # ------------------------------------------------------------------ declaring
    def declare(
        self, node: Node, defaults: Mapping[str, object] | None = None, only: Iterable[str] | None = None
    ) -> dict:
        """Declare the parameters (``only`` these, else every one not yet declared) with the
        spec's default or ``defaults[name]``, then check the start values (overrides from
        the command line or a params file included). Returns {name: value}; a bad value
        raises ``ConfigError`` naming the parameter. An integer is taken for a double (start
        value or set). Once every parameter of the table is declared, an override (``-p`` or
        ``--params-file``) that no node of the process knows is refused with a did-you-mean."""
        defaults = dict(defaults or {})
        names = list(only) if only is not None else [n for n in self.specs if not node.has_parameter(n)]
        values = {}
        for name in names:
            spec = self.specs[name]
            values[name] = _declare(node, spec, defaults.get(name, spec.default))
        for name in names:
            reason = self.specs[name].problem(values[name])
            if reason is not None:
                raise ConfigError(reason)
        if names and all(node.has_parameter(n) for n in self.specs):
            self.refuse_unknown(node)
            node.add_pre_set_parameters_callback(self.coerce)
        return values

    def refuse_unknown(self, node: Node) -> None:
        """``ConfigError`` for an override of ``node`` that is not one of its parameters, nor
        of another node of this process (a ``/**`` section shared by the nodes of one launch)."""
        known = {n for t in _TABLES for n in t.specs}
        for name in node._parameter_overrides:  # rclpy keeps the overrides that apply to this node here only
            if node.has_parameter(name) or name in known or name.startswith(_FOREIGN_PREFIXES):
                continue
            close = difflib.get_close_matches(name, list(self.specs), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(self.specs)})"
            raise ConfigError(f"unknown parameter {name!r} of {self.node_name} (from -p or --params-file){hint}")

    def coerce(self, params: list[Parameter]) -> list[Parameter]:
        """The pre-set step: an integer set to a double parameter (``ros2 param set ... 250``) becomes a double."""
        return [_as_double(p) if self._is_double(p.name) else p for p in params]

    def _is_double(self, name: str) -> bool:
        spec = self.specs.get(name)
        return spec is not None and spec.type is float

    # ------------------------------------------------------------------ setting
    def validate(self, params) -> SetParametersResult:
        """The on-set check: read-only parameters and values out of range are refused with a reason."""
        for p in params:
            spec = self.specs.get(p.name)
            if spec is None:
                continue
            if spec.read_only:
                return SetParametersResult(successful=False, reason=f"{p.name} is read-only at run time")
            reason = spec.problem(p.value)
            if reason is not None:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ documenting
    def markdown(self) -> str:
        """The README's table of these parameters, between its markers."""
        rows = [
            f"<!-- params:{self.node_name} -->",
            "| parameter | type | default | range | unit | run time | description |",
            "|---|---|---|---|---|---|---|",
            *(s.row() for s in self),
            "<!-- /params -->",
        ]
        return "\n".join(rows)


def _declare(node: Node, spec: ParamSpec, default):
    """Declare one parameter with its descriptor; the value it ends up with (override or default)."""
    if spec.type is float and isinstance(default, (int, float)) and not isinstance(default, bool):
        default = float(default)  # an int (or a numpy float) given for a double parameter
    over = node._parameter_overrides.get(spec.name)
    if spec.type is float and over is not None:
        node._parameter_overrides[spec.name] = _as_double(over)  # -p motor_voltage:=250
    try:
        return node.declare_parameter(spec.name, default, spec.descriptor()).value
    except InvalidParameterTypeException as err:
        kind = type(default).__name__
        raise ConfigError(
            f"parameter {spec.name}: expected a {kind} like {default!r} ({str(err).splitlines()[0]})"
        ) from None
    except InvalidParameterValueException as err:
        lim = f" [{spec.range[0]}, {spec.range[1]}]" if spec.range is not None else ""
        raise ConfigError(
            f"parameter {spec.name}: value out of range{lim}: {str(err).split('Reason: ')[-1].splitlines()[0]}"
        ) from None
    except ParameterException as err:
        raise ConfigError(f"parameter {spec.name}: {err}") from None


def _as_double(p: Parameter) -> Parameter:
    """An integer parameter value as a double (other types unchanged: their type check stays)."""
    if p.type_ == Parameter.Type.INTEGER:
        return Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
    return p
