"""Advice (issue 14, part 3): the smallest voltage rise or WOB cut that ends the stick-slip, and
applying it does end it, from any point of the cycle."""

from __future__ import annotations

import numpy as np

from drillstring_observer.core.advice.advice import AdviceConfig, advise
from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.params import DrillStringParams

P = DrillStringParams()


def stops_after(voltage, wob, to_voltage, to_wob, switch_at):
    sim = HybridSimulator(P, voltage, wob)
    sim.advance(switch_at)
    sim.set_voltage(to_voltage)
    sim.set_wob(to_wob)
    times = sim.t + 40.0 + np.arange(1, 2001) / 100.0
    return bool(sim.advance(times[-1], times).stuck.any())


def test_the_advice_ends_the_stick_slip_and_a_little_less_does_not():
    a = advise(P, 125.0, 15000.0, AdviceConfig())
    assert 200.0 < a.motor_voltage < 230.0 and 5000.0 < a.weight_on_bit < 12000.0
    assert "rpm" in a.text() and "V" in a.text() and "t" in a.text()
    assert set(a.values()) == {"advice_surface_speed", "advice_motor_voltage", "advice_weight_on_bit", "advice"}
    # switched at other points of the cycle than the advisor's: still no stick-slip
    for at in (33.3, 35.1, 36.7):
        assert not stops_after(125.0, 15000.0, a.motor_voltage, 15000.0, at)
        assert not stops_after(125.0, 15000.0, 125.0, a.weight_on_bit, at)
    assert stops_after(
        125.0, 15000.0, 0.9 * a.motor_voltage, 15000.0, 20.0
    )  # the voltage-step preset's 200 V: still sticks
