"""The unit table: every unit a rig export states, to SI, and one line for one it does not know."""

from __future__ import annotations

import math

import pytest

from drillstring_observer.io.units import conversion
from drillstring_sim.errors import ConfigError


@pytest.mark.parametrize(
    ("signal", "unit", "si"),
    [
        ("surface_speed", "rpm", 2 * math.pi / 60),
        ("surface_speed", "RPM", 2 * math.pi / 60),
        ("surface_speed", "c/s", 2 * math.pi),
        ("bit_speed", "Hz", 2 * math.pi),
        ("bit_speed", "rad/s", 1.0),
        ("surface_torque", "N.m", 1.0),
        ("surface_torque", "N·m", 1.0),
        ("surface_torque", "kN.m", 1000.0),
        ("surface_torque", "ft.lbf", 1.3558179483314004),
        ("torque_on_bit", "ft-lb", 1.3558179483314004),
        ("surface_torque", "kft.lbf", 1355.8179483314004),
        ("motor_current", "A", 1.0),
        ("motor_current", "kA", 1000.0),
        ("weight_on_bit", "N", 1.0),
        ("weight_on_bit", "kN", 1000.0),
        ("weight_on_bit", "kg", 9.80665),
        ("weight_on_bit", "t", 9806.65),
        ("weight_on_bit", "klbf", 4448.2216152605),
        ("time", "ms", 1e-3),
        ("time", "s", 1.0),
    ],
)
def test_units_to_si(signal, unit, si):
    assert conversion(signal, unit, "col") == pytest.approx(si, rel=1e-12)


def test_hz_is_cycles_per_second():
    assert conversion("surface_speed", "Hz", "x") == conversion("surface_speed", "c/s", "x")
    assert 60 * conversion("surface_speed", "rpm", "x") == pytest.approx(conversion("surface_speed", "c/s", "x"))


@pytest.mark.parametrize(
    ("signal", "unit"),
    [("surface_speed", "furlong/s"), ("surface_torque", "kN"), ("weight_on_bit", "N.m"), ("motor_current", "V")],
)
def test_unknown_unit_is_one_line_naming_column_and_unit(signal, unit):
    with pytest.raises(ConfigError, match=rf"^column SURF: unit '{unit}' is not a \w+ unit") as err:
        conversion(signal, unit, "column SURF")
    assert "\n" not in str(err.value)
