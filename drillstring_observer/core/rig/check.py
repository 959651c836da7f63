"""The fit checked against the log: the fitted rig simulated at the log's operating point, and the
figures a driller reads compared (numbers only).

The figures, measured the same way on the log and on the simulation (from the stick phases a
detector found on each):

* period: the median interval between the starts of consecutive stick phases [s];
* SSI: (median of the cycles' largest bit speed − median of their smallest) / (2 · mean bit speed);
* stuck share: the stick phases' share of the time from the first stick to the last;
* slide duration: the median time from the end of a stick phase to the start of the next [s] (its scale
  is the string fit's half-period π·sqrt(Jb/k); the slide lasts longer, the top turning on meanwhile);
* slip torque: the median |TOB| of the sliding samples (as the law's fit takes them) [N·m];
* breakaway torque: the median of the stick phases' largest |TOB| [N·m].

The operating point is the log's: its median motor voltage when the log has one, else the voltage
that gives the log's mean surface speed in the rig's steady state (v = r·i + K·Ω, K·i = Ct·Ω + Cb·Ω̄b +
mean TOB), corrected once from the simulation's own mean surface speed; and its mean WOB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring_observer.core.rig.calibration import CalibrationConfig, breakaway_points, sliding_points
from drillstring_sim.core.distributed import DcMotor, StringScenario, simulate_string, stiff_control
from drillstring_sim.core.params import DrillStringParams, Geometry
from drillstring_sim.core.scenarios import Scenario, simulate

LIMITS = {
    "period": 0.15,
    "ssi": 0.15,
    "stuck_share": math.nan,
    "slide_duration": math.nan,
    "slip_torque": 0.10,
    "breakaway_torque": 0.10,
}
FIGURES = tuple(LIMITS)
UNITS = {
    "period": "s",
    "ssi": "",
    "stuck_share": "",
    "slide_duration": "s",
    "slip_torque": "N·m",
    "breakaway_torque": "N·m",
}
SETTLE_PERIODS = 10  # the simulation's start from rest, left out
RUN_PERIODS = 40  # then this many periods compared


@dataclass(frozen=True)
class Figures:
    period: float
    ssi: float
    stuck_share: float
    slide_duration: float
    slip_torque: float
    breakaway_torque: float

    def get(self, name: str) -> float:
        return float(getattr(self, name))


def figures(t, bit, tob, wob_kg, surface, phases: list[tuple[float, float]]) -> Figures:
    """The figures of a log (arrays (N,) SI, t in s, WOB in kg) from its stick phases [s]."""
    nan = math.nan
    if len(phases) < 3:
        return Figures(nan, nan, nan, nan, nan, nan)
    starts = np.array([a for a, _ in phases])
    period = float(np.median(np.diff(starts)))
    hi, lo = [], []
    for a, b in zip(starts[:-1], starts[1:]):
        seg = bit[(t >= a) & (t < b)]
        if seg.size and np.isfinite(seg).any():
            hi.append(np.nanmax(seg))
            lo.append(np.nanmin(seg))
    span = (t >= starts[0]) & (t <= phases[-1][1])
    mean_bit = float(np.nanmean(bit[span]))
    ssi = (float(np.median(hi)) - float(np.median(lo))) / (2.0 * mean_bit) if hi and mean_bit > 0 else nan
    stuck = sum(b - a for a, b in phases) / max(phases[-1][1] - phases[0][0], 1e-300)
    slide = float(np.median(starts[1:] - np.array([b for _, b in phases[:-1]])))
    _, sliding = sliding_points(t, bit, tob, wob_kg, surface, phases, period, CalibrationConfig())
    _, peaks = breakaway_points(t, tob, wob_kg, phases)
    return Figures(
        period,
        ssi,
        float(stuck),
        slide,
        float(np.median(np.abs(sliding))) if sliding.size else nan,
        float(np.median(peaks)) if peaks.size else nan,
    )


def steady_voltage(params: DrillStringParams, surface: float, bit: float, tob: float) -> float:
    """The voltage whose steady state turns the top at mean speed ``surface`` with the bit at mean
    ``bit`` [rad/s] against a mean torque-on-bit ``tob`` [N·m]."""
    current = (params.Ct * surface + params.Cb * bit + tob) / params.K
    return params.r * current + params.K * surface


@dataclass(frozen=True)
class OperatingPoint:
    voltage: float  # V
    wob: float  # kg
    surface_speed: float  # rad/s, the log's mean
    source: str  # where the voltage came from


def simulate_at(params: DrillStringParams, op: OperatingPoint, period: float, rate: float):
    """(t, bit speed, TOB, WOB, top speed) of ``params`` at ``op``, the start from rest left out; the
    sampling at least 200 samples a period (and no more than the log's ``rate``)."""
    rate = min(rate, max(200.0 / period, 1.0)) if math.isfinite(rate) else 200.0 / period
    duration = (SETTLE_PERIODS + RUN_PERIODS) * period
    sc = Scenario(duration=duration, voltage=((0.0, op.voltage),), weight_on_bit=((0.0, op.wob),), parameters=params)
    tr = simulate(sc, rate=rate)
    keep = tr.t >= SETTLE_PERIODS * period
    s = tr.truth
    return tr.t[keep], s.bit_speed[keep], s.tob[keep], s.wob[keep], s.top_speed[keep]


STRING_RUN_PERIODS = 15  # periods compared on a distributed string (its simulation runs at ~15x real time)


def simulate_string_at(
    geometry: Geometry, params: DrillStringParams, op: OperatingPoint, period: float, dc: bool
) -> tuple[np.ndarray, ...]:
    """``simulate_at`` on the distributed string of ``geometry`` (a long string, issue 23) with the fitted law:
    the paper's DC motor at the log's voltage (``dc``), else a stiff speed control at the log's mean surface speed
    (a rig's top drive holds its set point); 100 samples a period at most 100 Hz."""
    duration = (SETTLE_PERIODS + STRING_RUN_PERIODS) * period
    model_drive = DcMotor(((0.0, op.voltage),)) if dc else None
    scn = StringScenario("check", geometry, model_drive or DcMotor(), params=params, weight_on_bit=((0.0, op.wob),))
    if model_drive is None:
        scn = scn.replace(drive=stiff_control(scn.model(), ((0.0, op.surface_speed),)))
    log = simulate_string(scn.replace(duration=duration), rate=min(100.0, 100.0 / period))
    keep = log.t >= SETTLE_PERIODS * period
    return log.t[keep], log.bit_speed[keep], log.tob[keep], log.wob[keep], log.top_speed[keep]


def corrected_voltage(params: DrillStringParams, op: OperatingPoint, simulated_surface: float) -> float:
    """One Newton step on the voltage from the simulation's mean surface speed: dv/dΩ of the steady state."""
    slope = params.K + params.r * (params.Ct + params.Cb) / params.K
    return op.voltage + slope * (op.surface_speed - simulated_surface)


@dataclass(frozen=True)
class Row:
    name: str
    log: float
    sim: float
    limit: float  # relative; NaN: reported, no limit

    @property
    def rel(self) -> float:
        return self.sim / self.log - 1.0 if self.log else math.nan

    @property
    def ok(self) -> bool:
        return math.isnan(self.limit) or abs(self.rel) <= self.limit

    def text(self) -> str:
        unit = f" {UNITS[self.name]}" if UNITS[self.name] else ""
        limit = f" (limit ±{100 * self.limit:.0f} %)" if math.isfinite(self.limit) else ""
        flag = "" if self.ok else "  OUTSIDE"
        return (
            f"{self.name.replace('_', ' ')}: log {self.log:.4g}{unit}, fitted rig {self.sim:.4g}{unit}, "
            f"{100 * self.rel:+.1f} %{limit}{flag}"
        )


def compare(log: Figures, sim: Figures) -> list[Row]:
    return [Row(n, log.get(n), sim.get(n), LIMITS[n]) for n in FIGURES]
