"""The plant: stick-slip behaviour of the paper's figures, step independence, energy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drillstring_sim.core.bit_rock import karnopp_torque
from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.model import linear_model, steady_slip_speed
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import Scenario, preset, simulate


def cycle_metrics(traj, t0: float):
    m = traj.t >= t0
    wb = traj.truth.bit_speed[m]
    stuck = traj.truth.stuck[m]
    t = traj.t[m]
    starts = t[1:][stuck[1:] & ~stuck[:-1]]
    period = float(np.mean(np.diff(starts))) if starts.size > 2 else float("nan")
    ssi = (wb.max() - wb.min()) / (2 * wb.mean())
    return ssi, period, float(stuck.mean())


def steady(v: float, wob: float, params=None, duration=120.0, rate=200.0):
    sc = Scenario(
        duration=duration, voltage=((0.0, v),), weight_on_bit=((0.0, wob),), parameters=params or DrillStringParams()
    )
    return cycle_metrics(simulate(sc, rate=rate), duration - 60.0)


def test_stick_slip_limit_cycle_at_125V_15t():
    ssi, period, stick = steady(125.0, 15000.0)
    assert ssi > 1.3  # the bit stops: well above 1
    assert 3.0 < period < 5.0
    assert stick > 0.3


def test_paper_strategies_reduce_stick_slip():
    base = steady(125.0, 15000.0)
    faster = steady(200.0, 15000.0)
    lighter = steady(125.0, 8000.0)
    damped = steady(125.0, 15000.0, DrillStringParams(Ct=63.54, Cb=56.85))
    assert faster[0] < base[0] and faster[2] < base[2]  # fig. 5: higher speed, less severe
    assert lighter[0] < 0.01 and lighter[2] == 0.0  # fig. 6: 8 t removes it
    assert damped[0] < base[0] and damped[2] < base[2]  # fig. 7: more damping reduces it


def test_stick_slip_disappears_between_200_and_225V():
    assert steady(200.0, 15000.0)[2] > 0.1
    assert steady(225.0, 15000.0)[2] == 0.0


@pytest.mark.parametrize("step", [1e-4, 5e-3])
def test_results_do_not_depend_on_the_step(step):
    ref = cycle_metrics(simulate(preset("voltage-step"), rate=1000.0, step=1e-3), 25.0)
    got = cycle_metrics(simulate(preset("voltage-step"), rate=1000.0, step=step), 25.0)
    for a, b in zip(ref, got):
        assert b == pytest.approx(a, rel=0.02)


def test_energy_balance_within_one_percent():
    traj = simulate(preset("voltage-step"), rate=1000.0)
    s, p = traj.truth, traj.scenario.parameters
    work = np.trapezoid(p.K * s.current * s.top_speed, s.t)
    dissipated = np.trapezoid(p.Ct * s.top_speed**2 + p.Cb * s.bit_speed**2 + s.tob * s.bit_speed, s.t)
    energy = 0.5 * p.k * s.twist**2 + 0.5 * p.Jt * s.top_speed**2 + 0.5 * p.Jb * s.bit_speed**2
    assert abs(work - dissipated - (energy[-1] - energy[0])) < 0.01 * work


def test_steady_rotation_matches_the_linear_equilibrium():
    p = DrillStringParams()
    sim = HybridSimulator(p, 300.0, 8000.0)
    out = sim.advance(200.0, np.array([200.0]))
    assert out.bit_speed[0] == pytest.approx(steady_slip_speed(p, 300.0, 8000.0), rel=1e-6)
    assert out.top_speed[0] == pytest.approx(out.bit_speed[0], rel=1e-6)


def test_bit_holds_while_torque_below_breakaway_and_tob_is_karnopp():
    traj = simulate(preset("voltage-step"), rate=1000.0)
    s, p = traj.truth, traj.scenario.parameters
    stuck = s.stuck
    assert np.all(s.bit_speed[stuck] == 0.0)
    hold = p.cutting_torque + p.static_friction_torque(15000.0)
    assert np.all(np.abs(s.tob[stuck]) <= hold + 1e-6)
    slide = ~stuck & (s.bit_speed > p.Dv)
    assert np.allclose(s.tob[slide], p.cutting_torque + p.dynamic_friction_torque(15000.0))
    te = p.k * s.twist - p.Cb * s.bit_speed
    assert np.allclose(karnopp_torque(p, s.bit_speed[stuck], te[stuck], 15000.0), s.tob[stuck])


def test_linear_matrices_are_equation_11():
    p = DrillStringParams()
    lm = linear_model(p)
    x = np.array([10.0, 3.0, 2.5, 150.0])
    v, tob = 125.0, 5000.0
    dx = lm.A @ x + lm.B[:, 0] * v + lm.E[:, 0] * tob
    expect = [
        x[1] - x[2],
        (-p.k * x[0] - p.Ct * x[1] + p.K * x[3]) / p.Jt,
        (p.k * x[0] - p.Cb * x[2] - tob) / p.Jb,
        (-p.K * x[1] - p.r * x[3] + v) / p.l,
    ]
    assert np.allclose(dx, expect)
    assert np.array_equal(lm.C, [[0, 1, 0, 0], [0, 0, 0, 1]])


def test_perturbed_wob_is_exact_and_bounded():
    sc = preset("perturbed-wob")
    traj = simulate(sc, rate=200.0)
    amp = sum(h.amplitude for h in sc.wob_perturbation)
    assert traj.truth.wob.max() <= 15000 + amp + 1e-6 and traj.truth.wob.min() >= 15000 - amp - 1e-6
    coarse = simulate(sc, rate=200.0, step=5e-3)
    assert np.allclose(coarse.truth.bit_speed, traj.truth.bit_speed, atol=1e-6)


def test_noise_on_measurements_only():
    sc = dataclasses.replace(
        preset("voltage-step"),
        noise=dataclasses.replace(preset("voltage-step").noise, surface_speed=0.01, motor_current=0.1),
    )
    traj = simulate(sc, rate=100.0)
    clean = simulate(preset("voltage-step"), rate=100.0)
    assert np.array_equal(traj.truth.bit_speed, clean.truth.bit_speed)
    assert np.std(traj.surface_speed - clean.truth.top_speed) == pytest.approx(0.01, rel=0.05)
    assert np.std(traj.motor_current - clean.truth.current) == pytest.approx(0.1, rel=0.05)
