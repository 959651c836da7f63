"""The advice map (issue 14, part 3): the stick-slip boundary over WOB computed ahead, read without
simulating; the advisor computes it in a worker process and restarts it only when it must."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_observer.core.advice.advice import AdviceConfig
from drillstring_observer.core.advice.stick_map import (
    AdviceMap,
    BoundaryRow,
    MapConfig,
    boundary_row,
    hint_for,
    row_order,
    wob_grid,
)
from drillstring_sim.core.params import DrillStringParams

P = DrillStringParams()
CFG = AdviceConfig()
FAST = AdviceConfig(duration=20.0, pre=20.0, tolerance=0.01, phases=2)  # fewer and shorter runs, for the tests


def synthetic(v_of_wob, mcfg: MapConfig | None = None, wob: float = 15000.0) -> AdviceMap:
    m = AdviceMap.empty(P, wob, mcfg or MapConfig(), CFG)
    for i, w in enumerate(m.wobs):
        m = m.with_row(i, BoundaryRow(w, 125.0, v_of_wob(w)))
    return m


@pytest.mark.parametrize("mcfg", [MapConfig(), MapConfig(0.8, 1.1, 3), MapConfig(0.9, 1.0, 2), MapConfig(1.0, 1.3, 3)])
def test_the_grid_holds_the_wob_in_force_and_the_order_starts_there(mcfg):
    w = wob_grid(12345.0, mcfg)
    assert w.size == mcfg.rows and np.all(np.diff(w) > 0) and 12345.0 in w
    assert np.isclose(w[0], mcfg.low * 12345.0) and np.isclose(w[-1], mcfg.high * 12345.0)
    order = row_order(w, 12345.0)
    assert sorted(order) == list(range(w.size)) and w[order[0]] == 12345.0
    below = [i for i in order if w[i] < 12345.0]
    assert order[1 : 1 + len(below)] == sorted(below, reverse=True)  # downwards first: the WOB advice lies there


def test_bad_map_config_names_the_field():
    with pytest.raises(ValueError, match="low"):
        MapConfig(low=1.2)
    with pytest.raises(ValueError, match="rows"):
        MapConfig(0.5, 1.5, 2)


def test_advice_read_off_a_linear_boundary_is_exact_with_the_margin():
    m = synthetic(lambda w: 0.0137 * w)  # V* proportional to WOB, as the model's nearly is
    a = m.advice(125.0, 14000.0)  # between rows: interpolated
    assert math.isclose(a.motor_voltage, 0.0137 * 14000.0 * 1.03, rel_tol=1e-9)
    assert math.isclose(a.weight_on_bit, 125.0 / 0.0137 * 0.97, rel_tol=1e-9)
    assert a.surface_speed > 0 and "rpm" in a.text() and "t" in a.text()
    assert m.advice(125.0, 30000.0) is None  # outside the range
    assert m.advice(300.0, 14000.0).weight_on_bit == pytest.approx(14000.0 * 0.97)  # no stick-slip by the map


def test_a_map_answers_once_the_rows_it_needs_are_in():
    full = synthetic(lambda w: 0.0137 * w)
    m = AdviceMap.empty(P, 15000.0, MapConfig(), CFG)
    order = row_order(np.asarray(m.wobs), 15000.0)
    answers = []
    for i in order:
        answers.append(m.advice(125.0, 15000.0))
        m = m.with_row(i, full.rows[i])
    first = next(k for k, a in enumerate(answers) if a is not None)
    # the WOB in force, then downwards past where V* falls below 125 V (9.1 t): 15, 12.4, 9.75, 7.1 t
    assert first == 4 and answers[-1] == full.advice(125.0, 15000.0) and m.complete


def test_no_stick_slip_end_within_range_gives_nan_not_a_guess():
    m = synthetic(lambda w: math.inf if w > 10000 else 0.02 * w)
    a = m.advice(100.0, 15000.0)
    assert math.isnan(a.motor_voltage) and math.isnan(a.surface_speed)
    assert a.weight_on_bit == pytest.approx(5000.0 * 0.97)  # the first row at or below 100 V
    assert math.isnan(synthetic(lambda w: 0.05 * w).advice(10.0, 15000.0).weight_on_bit)  # none in range
    assert "no change" in synthetic(lambda w: math.inf).advice(10.0, 15000.0).text()
    none = synthetic(lambda w: 0.0).advice(125.0, 15000.0)  # no stick-slip start found: no voltage to give
    assert math.isnan(none.motor_voltage) and math.isnan(none.surface_speed)


def test_the_hint_follows_the_line_of_the_computed_rows():
    wobs = (5000.0, 10000.0, 15000.0)
    assert hint_for(wobs, {2: 205.0}, 1) == pytest.approx(205.0 * 10 / 15)
    assert hint_for(wobs, {2: 205.0, 1: 140.0}, 0) == pytest.approx(75.0)
    assert hint_for(wobs, {}, 0) is None


def test_interpolated_advice_agrees_with_the_boundary_computed_there():
    """Rows at 9 and 11 t from a stick-slip start at 125 V; read at 10 t, the map's boundary is
    within 2 % of the one computed at 10 t itself (the boundary is nearly a line in WOB)."""
    m = AdviceMap.empty(P, 11000.0, MapConfig(9000 / 11000, 1.0, 2), FAST)
    for i, w in enumerate(m.wobs):
        m = m.with_row(i, boundary_row(P, w, 125.0, FAST))
    direct = boundary_row(P, 10000.0, 125.0, FAST, hint=m._v_at(10000.0))
    assert 125.0 < direct.voltage < 160.0 and direct.start_voltage <= 125.0
    assert m.advice(125.0, 10000.0).motor_voltage == pytest.approx(direct.voltage * 1.03, rel=0.02)
