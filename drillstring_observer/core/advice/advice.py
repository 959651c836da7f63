"""Advice to the driller: the smallest change of surface speed, or of WOB, that ends the stick-slip.

Section 5 of the paper: drillers end stick-slip by raising the surface speed or lowering the weight
on bit. How much depends on the rig's own law, so the answer comes from the exact simulator with the
rig's parameters (the calibrated ones when given): from a developed stick-slip state at the current
operating point (``pre`` seconds there), the input is changed and the run goes on for ``duration``
seconds; the bit still stopping in its second half means the change is not enough. The boundary is
found by bisection to ``tolerance`` (the system is bistable: from stick-slip it can need more than
from rest, and stick-slip is where the driller is), and the advice adds ``margin`` beyond it.

Every run is a few hundred milliseconds; an advisor computes its answers ahead, in the background,
for the WOB and parameters in force (``drillstring_observer.ros`` does), so advice never waits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring_observer.core.advice.plant import Plant, as_plant
from drillstring_sim.core.params import DrillStringParams

RPM = 60.0 / (2.0 * math.pi)
EXTEND = 3  # further runs of ``pre`` seconds that ``states_in_cycle`` makes to see 3 stops


@dataclass(frozen=True)
class AdviceConfig:
    duration: float = 40.0  # s after the change
    pre: float = 30.0  # s of stick-slip at the operating point first
    margin: float = 0.03  # beyond the boundary (fraction)
    tolerance: float = 0.005  # of the boundary (fraction)
    max_voltage: float = 1000.0  # V
    max_speed: float = 25.0  # rad/s (240 rpm): a speed-controlled top drive's highest set point (plant.timing)
    step: float = 1e-3  # s, the simulator's event-search step
    phases: int = 4  # switch points over one stick-slip cycle


@dataclass(frozen=True)
class Advice:
    voltage: float  # V, the current drive voltage
    wob: float  # kg, the current WOB
    motor_voltage: float  # V to leave stick-slip (NaN: none within max_voltage)
    surface_speed: float  # rad/s of steady rotation at that voltage
    weight_on_bit: float  # kg to leave stick-slip at the current voltage (NaN: none above 0)

    def text(self) -> str:
        """A line for the HMI."""
        parts = []
        if math.isfinite(self.motor_voltage):
            parts.append(f"raise surface speed to {self.surface_speed * RPM:.0f} rpm ({self.motor_voltage:.0f} V)")
        elif math.isfinite(self.surface_speed):  # a speed-controlled drive: the set point is the advice
            parts.append(f"raise surface speed to {self.surface_speed * RPM:.0f} rpm")
        if math.isfinite(self.weight_on_bit):
            parts.append(f"lower WOB to {self.weight_on_bit / 1000:.1f} t")
        return " or ".join(parts) if parts else "no change of surface speed or WOB within range ends the stick-slip"

    def values(self) -> dict[str, str]:
        """The keys an event carries."""
        return {
            "advice_surface_speed": f"{self.surface_speed:.3f}",
            "advice_motor_voltage": f"{self.motor_voltage:.1f}",
            "advice_weight_on_bit": f"{self.weight_on_bit:.0f}",
            "advice": self.text(),
        }


def states_in_cycle(plant: Plant | DrillStringParams, voltage: float, wob: float, cfg: AdviceConfig) -> list:
    """Simulators of ``plant`` (``core.advice.plant``) in developed stick-slip at (voltage, wob), at ``phases``
    points spread over one stick-slip cycle (a change of input acts differently in a stop and in a slip): one run
    of ``pre`` seconds, copied at each point as it goes on through the next cycle. Where the bit stopped in that
    run but fewer than 3 times (a stick-slip cycle longer than a third of ``pre``: a long string at low speed),
    the run goes on, ``pre`` seconds at a time, up to ``EXTEND`` times, until 3 stops give the period."""
    import copy

    probe = as_plant(plant).simulator(voltage, wob, cfg.step)
    ts: list[np.ndarray] = []
    stuck: list[np.ndarray] = []
    t_end = 0.0
    for _ in range(1 + EXTEND):
        times = t_end + np.arange(1, int(cfg.pre * 100) + 1) / 100.0
        s = probe.advance(times[-1], times)
        ts.append(s.t)
        stuck.append(s.stuck)
        t_end = float(times[-1])
        t, st = np.concatenate(ts), np.concatenate(stuck)
        entries = t[1:][st[1:] & ~st[:-1]]
        if entries.size >= 3 or entries.size == 0:
            break
    period = float(np.median(np.diff(entries[-4:]))) if entries.size >= 3 else 0.0
    out = []
    for k in range(cfg.phases if period > 0 else 1):
        if k:
            probe.advance(t_end + k * period / cfg.phases)
        out.append(copy.deepcopy(probe))
    return out


def sticks_after(starts: list, to_voltage: float, to_wob: float, cfg: AdviceConfig) -> bool:
    """From each developed stick-slip state, the input changed to (to_voltage, to_wob): does the bit
    still stop in the second half of any of the runs after the change? (A run that stops ends
    there, so an answer yes costs less than a no.)"""
    import copy

    for start in starts:
        sim = copy.deepcopy(start)
        sim.set_voltage(to_voltage)
        sim.set_wob(to_wob)
        t_half = sim.t + cfg.duration / 2
        sim.advance(t_half)
        for k in range(4):  # the second half in quarters, 100 Hz
            times = t_half + cfg.duration / 8 * k + np.arange(1, int(cfg.duration * 12.5) + 1) / 100.0
            if sim.advance(times[-1], times).stuck.any():
                return True
    return False


def bisect_boundary(stops, lo: float, hi: float, tol: float) -> float:
    """The smallest x in [lo, hi] with stops(x) False (stops(lo) True, stops(hi) False)."""
    while hi - lo > tol * max(abs(hi), 1e-9):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stops(mid) else (lo, mid)
    return hi


def advise(plant: Plant | DrillStringParams, voltage: float, wob: float, cfg: AdviceConfig | None = None) -> Advice:
    """The smallest voltage rise and the smallest WOB cut that leave stick-slip, with the margin, on ``plant``
    (``core.advice.plant``: the two-inertia model of a ``DrillStringParams``, or a long string's)."""
    plant = as_plant(plant)
    cfg = plant.timing(cfg or AdviceConfig())
    starts = states_in_cycle(plant, voltage, wob, cfg)
    v_need = math.nan
    hi = voltage
    while hi < cfg.max_voltage:
        hi = min(cfg.max_voltage, hi * 1.25 + 1.0)
        if not sticks_after(starts, hi, wob, cfg):
            v_need = bisect_boundary(lambda v: sticks_after(starts, v, wob, cfg), voltage, hi, cfg.tolerance)
            break
    w_need = math.nan
    if not sticks_after(starts, voltage, 0.0, cfg):
        # the largest WOB without stops: bisect on "stops at w" over [0, wob]
        lo, hi_w = 0.0, wob
        while hi_w - lo > cfg.tolerance * wob:
            mid = 0.5 * (lo + hi_w)
            lo, hi_w = (lo, mid) if sticks_after(starts, voltage, mid, cfg) else (mid, hi_w)
        w_need = lo
    v_adv = min(cfg.max_voltage, v_need * (1 + cfg.margin)) if math.isfinite(v_need) else math.nan
    w_adv = w_need * (1 - cfg.margin) if math.isfinite(w_need) else math.nan
    return advice_of(plant, voltage, wob, v_adv, w_adv)


def advice_of(plant: Plant, setting: float, wob: float, to_setting: float, to_wob: float) -> Advice:
    """The ``Advice`` at (``setting``, ``wob``) to go to ``to_setting`` (NaN: none) or ``to_wob`` on ``plant``: a
    DC motor's settings are its voltages; a speed control's are surface speeds (the voltages then NaN)."""
    speed = plant.steady_speed(to_setting, wob) if math.isfinite(to_setting) else math.nan
    if plant.unit == "V":
        return Advice(setting, wob, to_setting, speed, to_wob)
    return Advice(math.nan, wob, math.nan, speed, to_wob)
