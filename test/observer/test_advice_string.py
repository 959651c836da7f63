"""The advice on a long string (issue 23): the distributed string as the advice's plant, chosen from the geometry
as the estimators choose, and a boundary that ends the stick-slip on the string it was computed for."""

from __future__ import annotations

import copy
import math
import pickle
from dataclasses import replace

import numpy as np
import pytest

from drillstring_observer.core.advice import AdviceConfig, AdviceMap, MapConfig, boundary_row
from drillstring_observer.core.advice.advice import advice_of, advise, states_in_cycle, sticks_after
from drillstring_observer.core.advice.plant import LumpedPlant, StringPlant, plant_for
from drillstring_observer.core.advice.point import OperatingPoint
from drillstring_sim.core.distributed.drive import DcMotor, stiff_control
from drillstring_sim.core.distributed.presets import rig_geometry
from drillstring_sim.core.distributed.run import StringScenario, simulate_string
from drillstring_sim.core.distributed.string import first_period
from drillstring_sim.core.params import DrillStringParams, from_geometry

P = DrillStringParams()
KM1 = rig_geometry(1000.0)  # config/rig_geometry.yaml's string: τ 0.31 s, first period 4.35 s


def test_a_long_string_is_advised_on_its_distributed_model_a_short_one_on_the_two_inertia_model():
    assert isinstance(plant_for(P, KM1), StringPlant)
    assert isinstance(plant_for(P, None), LumpedPlant)
    short = replace(KM1, Lp=30.0)  # τ 0.01 s against a period of ~1 s: lumped
    assert isinstance(plant_for(P, short), LumpedPlant)
    # the run lengths follow the string's period, never below the config's
    cfg = StringPlant(P, rig_geometry(3000.0)).timing(AdviceConfig())
    assert cfg.pre == pytest.approx(8 * first_period(rig_geometry(3000.0))) and cfg.duration > 90.0
    assert StringPlant(P, KM1).timing(AdviceConfig(pre=60.0, duration=80.0)).duration == 80.0
    # the geometry's wall friction [N·m/m] is the plant's, over the pipe's length
    walled = plant_for(P, replace(KM1, wall_friction=1.5), drive="soft")
    assert walled.drive == "soft" and walled.model.f.sum() == pytest.approx(1.5 * KM1.Lp * 39 / 40)
    assert plant_for(P, KM1).model.f.sum() == 0.0


def test_the_string_simulator_is_the_distributed_string_and_a_copy_goes_on_alone():
    plant = StringPlant(P, KM1, elements=10)
    sim = plant.simulator(60.0, 20000.0, 1e-3)
    times = np.arange(1, 1001) / 100.0
    s = sim.advance(times[-1], times)
    ref = simulate_string(
        StringScenario("ref", KM1, DcMotor(((0.0, 60.0),)), P, ((0.0, 20000.0),), duration=10.0, elements=10)
    )
    np.testing.assert_allclose(s.bit_speed, ref.bit_speed[1:], atol=1e-9)
    np.testing.assert_array_equal(s.stuck, ref.stuck[1:])
    assert s.stuck.any() and not s.stuck.all()  # 60 V at 20 t: stick-slip
    twin = copy.deepcopy(sim)
    twin.set_voltage(400.0)
    more = times[-1] + times
    a, b = sim.advance(more[-1], more), twin.advance(more[-1], more)
    assert sim.t == twin.t == pytest.approx(20.0)
    assert not np.allclose(a.top_speed, b.top_speed)  # the copy's change did not reach the original


def test_steady_speed_is_the_strings_steady_rotation():
    plant = StringPlant(P, KM1, elements=10)
    sim = plant.simulator(400.0, 5000.0, 1e-3)
    times = 20.0 + np.arange(1, 871) / 100.0  # two first-mode periods: the torsional swing is slow to die out
    s = sim.advance(times[-1], times)
    assert not s.stuck.any()
    assert float(np.mean(s.bit_speed)) == pytest.approx(plant.steady_speed(400.0, 5000.0), rel=0.01)


def test_the_map_reads_its_speeds_off_the_plant():
    plant = StringPlant(P, KM1)
    m = AdviceMap.empty(plant, 20000.0, MapConfig(rows=3, low=0.5, high=1.0), AdviceConfig())
    assert m.plant == StringPlant(P, KM1) and m.plant != LumpedPlant(from_geometry(KM1))
    back = pickle.loads(pickle.dumps(m.plant))  # as the advisor's worker process gets it
    assert back == m.plant and np.array_equal(back.model.J, m.plant.model.J)


def test_on_the_string_a_stop_is_seen_below_the_boundary_and_none_far_above():
    """The mechanics on the string, cheaply: a 500 m string (first period 2.9 s) in 6 elements, one phase, the
    runs as long as the string's period asks (the boundary itself: the slow test below)."""
    plant = StringPlant(P, rig_geometry(500.0), elements=6)
    cfg = plant.timing(AdviceConfig(phases=1, pre=1.0, duration=1.0))
    assert 20.0 < cfg.pre < 30.0
    starts = states_in_cycle(plant, 40.0, 20000.0, cfg)
    assert len(starts) == 1 and starts[0].t == pytest.approx(cfg.pre, abs=0.01)
    assert sticks_after(starts, 60.0, 20000.0, cfg)
    assert not sticks_after(starts, 400.0, 20000.0, cfg)


@pytest.mark.slow
def test_the_strings_boundary_ends_its_stick_slip_where_the_two_inertia_models_is_far_off():
    """At 20 t on the 1 km string: the boundary plus the margin, applied from stick-slip at points of the cycle
    other than the advisor's, ends the stops on the string, and 20 % less does not from at least one of them;
    the two-inertia model of the same geometry asks for over 20 % more."""
    row = boundary_row(StringPlant(P, KM1), 20000.0, 40.0)
    lumped = boundary_row(LumpedPlant(from_geometry(KM1, r=P.r, l=P.l, Km=P.Km, n=P.n)), 20000.0, 40.0)
    assert lumped.voltage > 1.2 * row.voltage

    def stops(to: float, at: float) -> bool:
        drive = DcMotor(((0.0, 40.0), (at, to)))
        log = simulate_string(StringScenario("check", KM1, drive, P, ((0.0, 20000.0),), at + 60.0, 40))
        return bool(log.stuck[log.t > at + 30.0].any())

    switches = (40.0, 41.7, 43.4, 45.1)
    assert not any(stops(1.03 * row.voltage, at) for at in switches)
    assert any(stops(0.8 * row.voltage, at) for at in switches)


# ---------------------------------------------------------------------- a speed-controlled top drive


def test_a_speed_controlled_drive_is_advised_in_surface_speed():
    plant = plant_for(P, KM1, drive="stiff")
    assert isinstance(plant, StringPlant) and plant.unit == "rad/s" and plant.control is not None
    assert plant_for(P, None, drive="stiff") is None  # the two-inertia model has the DC motor only
    assert plant.steady_speed(4.0, 20000.0) == 4.0  # a PI holds its set point
    cfg = plant.timing(AdviceConfig())
    assert cfg.max_voltage == AdviceConfig().max_speed  # the setting's ceiling is the drive's top speed
    a = advice_of(plant, 2.0, 20000.0, 4.5, 15000.0)
    assert math.isnan(a.motor_voltage) and a.surface_speed == 4.5
    assert a.text() == "raise surface speed to 43 rpm or lower WOB to 15.0 t"
    with pytest.raises(ValueError, match="drive"):
        StringPlant(P, KM1, drive="vfd")


def test_the_set_point_is_the_mean_top_speed_over_two_first_periods():
    point = OperatingPoint.for_string(KM1)
    assert point.window == pytest.approx(2 * first_period(KM1))
    t = np.arange(0, 60.0, 0.01)
    swing = 3.0 + 2.5 * np.sin(2 * np.pi * t / 4.4)  # stick-slip-like swing about a set point of 3 rad/s
    early = t < point.window
    for tk, v in zip(t[early], swing[early]):
        point.top_speed(int(round(tk * 1e9)), float(v))
    assert math.isnan(point.setting("rad/s"))  # not a window's worth yet
    for tk, v in zip(t[~early], swing[~early]):
        point.top_speed(int(round(tk * 1e9)), float(v))
    assert point.setting("rad/s") == pytest.approx(3.0, rel=0.1)
    point.voltage = 120.0
    assert point.setting("V") == 120.0
    point.top_speed(int(30e9), 9.0)  # out of order: passed over
    assert point.setting("rad/s") == pytest.approx(3.0, rel=0.1)


def test_under_speed_control_a_slow_set_point_sticks_and_a_fast_one_does_not():
    plant = StringPlant(P, rig_geometry(500.0), elements=6, drive="stiff")
    cfg = plant.timing(AdviceConfig(phases=1, pre=1.0, duration=1.0))
    starts = states_in_cycle(plant, 1.0, 20000.0, cfg)
    assert len(starts) == 1
    assert sticks_after(starts, 1.0, 20000.0, cfg)
    assert not sticks_after(starts, 15.0, 20000.0, cfg)


@pytest.mark.slow
def test_under_speed_control_the_advised_speed_ends_the_stick_slip():
    """1 km, stiff PI, 20 t, stick-slip developed at 2 rad/s: the boundary lies where the map from rest puts it or
    above (bistable: 3-5 rad/s from rest, test_stickslip_map_string); the advice applied from four points of the
    cycle other than the advisor's ends the stops."""
    plant = StringPlant(P, KM1, drive="stiff")
    a = advise(plant, 2.0, 20000.0)
    assert 3.0 < a.surface_speed < 8.0 and math.isnan(a.motor_voltage)
    for at in (40.0, 41.1, 42.2, 43.3):
        drive = stiff_control(plant.model, ((0.0, 2.0), (at, a.surface_speed)))
        log = simulate_string(StringScenario("check", KM1, drive, P, ((0.0, 20000.0),), at + 60.0, 40))
        assert not log.stuck[log.t > at + 30.0].any(), at
