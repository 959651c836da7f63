"""Field maps of table logs (column, unit, null, time index) and units on bag topics."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from drillstring_observer.core.analysis import Signals
from drillstring_observer.io.logs.field_map import TimeIndex, parse_map
from drillstring_sim.errors import ConfigError

TABLE = """
time: {column: Time, unit: s}
signals:
  surface_speed:  {column: SURF_RPM}
  surface_torque: {column: TORQUE_AVG, unit: kN.m}
  weight_on_bit:  {column: WOB_AVG, unit: klbf, null: -999.25}
  bit_speed:      {column: 4, unit: rpm, null: -999}
  torque_on_bit:  {column: DTOR, scale: 2.0}
"""


def test_table_map_columns_units_nulls_and_time():
    fm = parse_map(yaml.safe_load(TABLE), "m.yaml")
    assert fm.tabular and fm.index == TimeIndex("Time", "s")
    s = fm.signals
    assert s["bit_speed"].column == 4 and s["bit_speed"].null == (-999.0,)
    assert s["surface_speed"].column == "SURF_RPM" and s["surface_speed"].unit is None
    # the file's unit is used when the map has none; the map's wins over the file's
    assert s["surface_speed"].resolved("c/s", "f").scale == pytest.approx(2 * math.pi)
    assert s["surface_torque"].resolved("N.m", "f").scale == 1000.0
    assert s["weight_on_bit"].resolved(None, "f").scale == pytest.approx(4448.2216152605)
    # scale given: an override, whatever the file says
    assert s["torque_on_bit"].resolved("kN.m", "f").scale == 2.0
    assert s["surface_speed"].resolved(None, "f").scale == 1.0  # no unit at all: SI


def test_bag_topic_takes_unit():
    fm = parse_map(
        {
            "signals": {
                "surface_speed": {"topic": "/rpm", "field": "data", "unit": "rpm"},
                "weight_on_bit": {"topic": "/wob", "field": "data", "unit": "t"},
            }
        },
        "m",
    )
    assert fm.signals["surface_speed"].scale == pytest.approx(math.pi / 30)
    assert fm.signals["weight_on_bit"].scale == pytest.approx(9806.65)
    assert not fm.tabular


def test_date_and_time_columns():
    fm = parse_map({"time": {"date": "DATE", "column": "TIME"}, "signals": {"surface_speed": {"column": 2}}}, "m")
    assert fm.index == TimeIndex("TIME", None, "DATE")


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (
            {"signals": {"surface_speed": {"topic": "/a", "field": "data", "unit": "furlong"}}},
            r"m.yaml: signal surface_speed \(/a data\): unit .furlong.",
        ),
        ({"time": {"column": "T"}, "signals": {"surface_speed": {"topic": "/a", "field": "data"}}}, "names columns"),
        ({"signals": {"surface_speed": {"column": "S"}}}, "needs the time index"),
        (
            {"time": {"column": "T", "unit": "h"}, "signals": {"surface_speed": {"column": "S"}}},
            "unit must be one of s, ms, iso8601",
        ),
        ({"time": {"column": "T"}, "signals": {"surface_speed": {"column": -1}}}, "0-based index"),
        ({"time": {"column": "T"}, "signals": {"surface_speed": {"column": "S", "topic": "/a"}}}, "not both"),
    ],
)
def test_bad_table_maps(data, match):
    with pytest.raises(ConfigError, match=match):
        parse_map(data, "m.yaml")


def test_signals_have_measured_wob_and_tob():
    s = Signals(t_ns=np.arange(3), surface_speed=np.ones(3))
    assert s.weight_on_bit is None and s.torque_on_bit is None
    s2 = Signals(t_ns=np.arange(3), surface_speed=np.ones(3), weight_on_bit=np.full(3, 1e5), torque_on_bit=np.zeros(3))
    assert s2.concat(s2).weight_on_bit.size == 6
