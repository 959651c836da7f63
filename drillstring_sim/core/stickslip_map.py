"""Stick-slip over the driller's inputs: one exact simulation per (voltage, WOB) point (numbers only).

Each point runs the hybrid simulator for ``duration`` seconds from rest, or from a developed
stick-slip state (``start="stick-slip"``: first ``pre`` seconds at the grid's lowest voltage, where
the string sticks, then the point's voltage), and takes its statistics from the second half of the
run, so spin-up and transients do not count: the SSI of the bit speed, the stuck share, the
stick-slip period (median interval between stick entries) and the class of the SSI bands (README,
"Severity": severe = SSI >= 1 with stops, mild = SSI >= 0.5, none). The system is bistable near
the boundary (from rest, stick-slip at 15 t ends near 205.5 V; from stick-slip it can need more), so
both starts are offered.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drillstring_sim.core.distributed import DcMotor, SpeedControl, StringScenario, simulate_string
from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.params import DrillStringParams

SEVERITIES = ("none", "mild", "severe")


@dataclass(frozen=True)
class MapPoint:
    voltage: float  # V
    wob: float  # kg
    start: str  # rest | stick-slip
    surface_speed: float  # rad/s, mean over the second half
    ssi: float
    stick_fraction: float
    period: float  # s, NaN without stick-slip
    severity: str
    set_speed: float = math.nan  # rad/s, a speed-controlled drive's set point (then voltage is NaN)

    @property
    def setting(self) -> float:
        """The driller's input of this point: the voltage, or a speed drive's set point."""
        return self.set_speed if math.isnan(self.voltage) else self.voltage


def voltage_for_speed(params: DrillStringParams, speed: float, wob_kg: float) -> float:
    """The DC drive voltage whose steady rotation is ``speed`` rad/s at this WOB (the inverse of
    ``model.steady_slip_speed``: K·i = (Ct + Cb)·Ω + Tob and v = r·i + K·Ω)."""
    p = params
    tob = p.cutting_torque + p.dynamic_friction_torque(wob_kg)
    return (speed * (p.K**2 / p.r + p.Ct + p.Cb) + tob) * p.r / p.K


def classify(ssi: float, stick_fraction: float, mild: float = 0.5, severe: float = 1.0) -> str:
    if ssi >= severe and stick_fraction > 0:
        return "severe"
    return "mild" if ssi >= mild else "none"


_STARTS: dict[tuple, HybridSimulator] = {}  # developed stick-slip states, one per (params, voltage, WOB, pre, step)


def _stick_slip_start(
    params: DrillStringParams, pre_voltage: float, wob: float, pre: float, step: float
) -> HybridSimulator:
    """A copy of the state after ``pre`` s at (pre_voltage, wob): every point of a WOB row starts from
    it, so a process computes it once per row (the same numbers as running it each time)."""
    key = (params, pre_voltage, wob, pre, step)
    if key not in _STARTS:
        if len(_STARTS) > 64:
            _STARTS.clear()
        sim = HybridSimulator(params, pre_voltage, wob, step=step)
        sim.advance(pre)
        _STARTS[key] = sim
    return copy.deepcopy(_STARTS[key])


def simulate_point(
    params: DrillStringParams,
    voltage: float,
    wob: float,
    duration: float = 60.0,
    start: str = "rest",
    pre_voltage: float | None = None,
    pre: float = 30.0,
    rate: float = 100.0,
    step: float = 1e-3,
) -> MapPoint:
    """One point of the map: the statistics of the second half of a ``duration`` s run."""
    if start == "stick-slip" and pre_voltage is not None:
        sim = _stick_slip_start(params, pre_voltage, wob, pre, step)
        sim.set_voltage(voltage)
    else:
        sim = HybridSimulator(params, voltage, wob, step=step)
    t0 = sim.t
    times = t0 + np.arange(1, int(round(duration * rate)) + 1) / rate
    s = sim.advance(times[-1], times)
    return _point(s.t >= t0 + duration / 2, s.t, s.bit_speed, s.stuck, s.top_speed, voltage, wob, start)


def _point(half, t, bit_speed, stuck_all, top_speed, voltage, wob, start, set_speed=math.nan) -> MapPoint:
    """The statistics of the samples ``half`` holds (the second half of a run)."""
    wb, stuck, t = bit_speed[half], stuck_all[half], t[half]
    mean = float(np.mean(wb))
    ssi = float((wb.max() - wb.min()) / (2.0 * max(mean, 1e-3)))
    entries = t[1:][stuck[1:] & ~stuck[:-1]]
    period = float(np.median(np.diff(entries))) if entries.size >= 3 else math.nan
    frac = float(np.mean(stuck))
    surface = float(np.mean(top_speed[half]))
    return MapPoint(voltage, wob, start, surface, ssi, frac, period, classify(ssi, frac), set_speed)


def simulate_string_point(
    scenario: StringScenario, setting: float, wob: float, duration: float, rate: float = 100.0
) -> MapPoint:
    """One point of a long string's map (issue 23): the distributed string of ``scenario`` (its geometry, law,
    wall friction and kind of drive) from rest at ``setting`` (a speed drive's set point [rad/s] with its gains,
    or the DC motor's voltage [V]) and ``wob`` [kg]; the statistics of the second half, as ``simulate_point``."""
    drive = scenario.drive
    if isinstance(drive, SpeedControl):
        drive, voltage, set_speed = dataclasses.replace(drive, speed=((0.0, setting),)), math.nan, setting
    else:
        drive, voltage, set_speed = DcMotor(((0.0, setting),)), setting, math.nan
    run = scenario.replace(drive=drive, weight_on_bit=((0.0, wob),), duration=duration, seed=scenario.seed)
    log = simulate_string(run, rate)
    half = log.t >= duration / 2
    return _point(half, log.t, log.bit_speed, log.stuck, log.top_speed, voltage, wob, "rest", set_speed)


def grid(lo: float, hi: float, n: int) -> np.ndarray:
    return np.linspace(lo, hi, n) if n > 1 else np.array([lo])


def boundary(points: list[MapPoint], wob: float, start: str | None = None) -> tuple[float, float] | None:
    """The settings (voltages, or a speed drive's set points) between which stick (stuck share > 0) ends at
    this WOB (of the runs from ``start``, or all when None): (last with stops, first without), None when the
    row does not cross."""
    row = sorted((p for p in points if p.wob == wob and start in (None, p.start)), key=lambda p: p.setting)
    for a, b in zip(row, row[1:]):
        if a.stick_fraction > 0 and b.stick_fraction == 0:
            return a.setting, b.setting
    return None
