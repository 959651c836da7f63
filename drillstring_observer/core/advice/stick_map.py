"""The advice map: the stick-slip boundary over a WOB range, computed ahead (numbers only).

For the rig's parameters and a WOB range around the WOB in force (``MapConfig``: ``rows`` WOBs from
``low`` to ``high`` times it), each row is the smallest drive voltage that leaves stick-slip at that
WOB from a stick-slip start (``boundary_row``: the exact runs and the bisection of ``core.advice``,
switched at four points of a developed stick-slip cycle). A row's stick-slip is developed at the
voltage in force when the map is made, or, where the bit does not stop there, at the highest of
0.8, 0.64, ... times it where it does. Where stick-slip ends over voltage × WOB is one curve V*(WOB):
more WOB needs more speed, so the same curve read the other way gives the largest WOB at a voltage.

``AdviceMap.advice(voltage, wob)`` reads it without simulating: the voltage is V* interpolated at
the WOB in force plus the margin; the WOB is the largest WOB below the one in force where the
interpolated V* is at most the voltage in force, less the margin. Rows are computed one at a time,
the one at the WOB in force first, then downwards (where the WOB advice lies), then upwards; a map
answers as soon as the rows it needs are in (``None`` before).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from drillstring_observer.core.advice.advice import (
    Advice,
    AdviceConfig,
    advice_of,
    bisect_boundary,
    states_in_cycle,
    sticks_after,
)
from drillstring_observer.core.advice.plant import Plant, as_plant
from drillstring_sim.core.params import DrillStringParams


@dataclass(frozen=True)
class MapConfig:
    low: float = 0.3  # lowest WOB of the range, as a fraction of the WOB in force
    high: float = 1.3  # highest
    rows: int = 7  # WOBs over the range (the one in force among them)
    start_tries: int = 5  # voltages (x0.8 each) tried for a row's stick-slip start

    def __post_init__(self) -> None:
        if not 0 < self.low <= 1.0 <= self.high:
            raise ValueError(f"MapConfig needs 0 < low <= 1 <= high, got low={self.low}, high={self.high}")
        need = 3 if self.low < 1.0 < self.high else 2
        if self.rows < need:
            raise ValueError(f"MapConfig.rows must be >= {need} for low={self.low}, high={self.high}, got {self.rows}")


@dataclass(frozen=True)
class BoundaryRow:
    wob: float  # kg
    start_voltage: float  # V where the row's stick-slip was developed (NaN: none found)
    voltage: float  # V*, the smallest voltage leaving stick-slip (inf: none up to max_voltage; 0: no stick-slip)


def wob_grid(wob: float, mcfg: MapConfig) -> np.ndarray:
    """The map's WOBs [kg], ascending, the one in force exactly among them."""
    if mcfg.high == 1.0:
        return np.linspace(mcfg.low * wob, wob, mcfg.rows)
    n_below = max(2, round((mcfg.rows - 1) * (1 - mcfg.low) / (mcfg.high - mcfg.low)) + 1) if mcfg.low < 1 else 1
    n_below = min(n_below, mcfg.rows - 1)
    below = np.linspace(mcfg.low * wob, wob, n_below)
    above = np.linspace(wob, mcfg.high * wob, mcfg.rows - n_below + 1)[1:]
    return np.concatenate([below, above])


def row_order(wobs: np.ndarray, wob: float) -> list[int]:
    """Indices in the order to compute: the WOB in force, then downwards, then upwards."""
    i0 = int(np.argmin(np.abs(wobs - wob)))
    return [i0, *range(i0 - 1, -1, -1), *range(i0 + 1, wobs.size)]


def _start(plant: Plant, voltage: float, wob: float, cfg: AdviceConfig, tries: int, hint: float | None):
    """The developed stick-slip states for a row, and the voltage they were developed at: the
    voltage in force, or 0.85 times a hint below it (where the bit stops), then 0.8 times less each."""
    first = voltage if hint is None or not 0 < hint < voltage / 0.9 else min(voltage, 0.85 * hint)
    for k in range(tries):
        v = first * 0.8**k
        starts = states_in_cycle(plant, v, wob, cfg)
        if len(starts) > 1:  # a stick-slip period was found: the bit stops there
            return v, starts
    return math.nan, []


def boundary_row(
    plant: Plant | DrillStringParams,
    wob: float,
    voltage: float,
    cfg: AdviceConfig | None = None,
    hint: float | None = None,
    tries: int = 5,
) -> BoundaryRow:
    """The smallest voltage [V] leaving stick-slip at ``wob`` [kg] from a stick-slip start developed
    at ``voltage`` (or lower, see the module); ``hint`` is a guess of it (a neighbour row's); on ``plant``
    (``core.advice.plant``; a ``DrillStringParams`` is the two-inertia model), with its run lengths."""
    plant = as_plant(plant)
    cfg = plant.timing(cfg or AdviceConfig())
    v0, starts = _start(plant, voltage, wob, cfg, tries, hint)
    if not starts:
        return BoundaryRow(wob, math.nan, 0.0)

    def stops(v: float) -> bool:
        return sticks_after(starts, v, wob, cfg)

    lo, hi = _bracket(stops, v0, hint, cfg)
    if lo is None:
        return BoundaryRow(wob, v0, math.inf)
    return BoundaryRow(wob, v0, bisect_boundary(stops, lo, hi, cfg.tolerance) if hi > lo else hi)


def _bracket(stops, v0: float, hint: float | None, cfg: AdviceConfig, width: float = 0.025):
    """(lo, hi) with stops(lo) and not stops(hi), lo >= v0 (where the bit stops by construction):
    within ``width`` of a good hint (two runs), else by widening steps from v0; (None, None) when
    the bit still stops at max_voltage."""

    def wider(v: float) -> float:
        return min(cfg.max_voltage, v * 1.25 + 1.0)

    lo, hi = v0, wider(v0)
    if hint is not None and math.isfinite(hint) and hint * (1 + width) > v0:
        hi = min(cfg.max_voltage, hint * (1 + width))
        if not stops(hi):
            low = hint * (1 - width)
            if low > v0:
                lo, hi = (low, hi) if stops(low) else (v0, low)
            return lo, hi
        lo, hi = hi, wider(hi)
    while stops(hi):
        if hi >= cfg.max_voltage:
            return None, None
        lo, hi = hi, wider(hi)
    return lo, hi


def hint_for(wobs, done: dict[int, float], i: int) -> float | None:
    """A guess of row ``i``'s V* [V]: the line through the two computed rows nearest to it (the
    boundary is close to a line in WOB), or the one computed neighbour's scaled by the WOB."""
    near = sorted((k for k, v in done.items() if math.isfinite(v) and v > 0), key=lambda k: abs(k - i))[:2]
    if len(near) == 2:
        (a, b) = near
        return done[a] + (wobs[i] - wobs[a]) / (wobs[b] - wobs[a]) * (done[b] - done[a])
    return done[near[0]] * wobs[i] / wobs[near[0]] if near else None  # the torque on the bit grows with WOB


@dataclass(frozen=True)
class AdviceMap:
    """The boundary over a WOB range for one plant (``core.advice.plant``); rows are None until computed."""

    plant: Plant
    wobs: tuple[float, ...]  # kg, ascending
    rows: tuple[BoundaryRow | None, ...]
    margin: float = 0.03
    max_voltage: float = 1000.0

    @classmethod
    def empty(cls, plant: Plant | DrillStringParams, wob: float, mcfg: MapConfig, cfg: AdviceConfig) -> AdviceMap:
        wobs = tuple(float(w) for w in wob_grid(wob, mcfg))
        plant = as_plant(plant)
        return cls(plant, wobs, (None,) * len(wobs), cfg.margin, plant.timing(cfg).max_voltage)

    def with_row(self, i: int, row: BoundaryRow) -> AdviceMap:
        return replace(self, rows=self.rows[:i] + (row,) + self.rows[i + 1 :])

    @property
    def complete(self) -> bool:
        return all(r is not None for r in self.rows)

    def covers(self, wob: float) -> bool:
        return self.wobs[0] <= wob <= self.wobs[-1]

    def _v_at(self, wob: float) -> float | None:
        """V* interpolated at ``wob`` (None: its rows are not in yet)."""
        j = int(np.searchsorted(self.wobs, wob))
        if j < len(self.wobs) and self.wobs[j] == wob:
            row = self.rows[j]
            return None if row is None else row.voltage
        a, b = self.rows[j - 1], self.rows[j]
        if a is None or b is None:
            return None
        if not (math.isfinite(a.voltage) and math.isfinite(b.voltage)):
            return math.inf
        f = (wob - self.wobs[j - 1]) / (self.wobs[j] - self.wobs[j - 1])
        return a.voltage + f * (b.voltage - a.voltage)

    def _wob_below(self, voltage: float, wob: float, v_here: float) -> float | None:
        """The largest WOB <= ``wob`` whose V* is at most ``voltage`` (NaN: none in range)."""
        if v_here <= voltage:
            return wob
        w_a, v_a = wob, v_here
        for j in range(int(np.searchsorted(self.wobs, wob)) - 1, -1, -1):
            if self.wobs[j] >= wob:
                continue
            row = self.rows[j]
            if row is None:
                return None
            w_b, v_b = self.wobs[j], row.voltage
            if v_b <= voltage:
                return w_b if not math.isfinite(v_a) else w_b + (voltage - v_b) / (v_a - v_b) * (w_a - w_b)
            w_a, v_a = w_b, v_b
        return math.nan

    def advice(self, voltage: float, wob: float) -> Advice | None:
        """The advice at (voltage [V], wob [kg]) read from the map, or None while its rows are not in."""
        if not self.covers(wob):
            return None
        v_need = self._v_at(wob)
        if v_need is None:
            return None
        w_need = self._wob_below(voltage, wob, v_need)
        if w_need is None:
            return None
        # V* 0: no stick-slip start was found at this WOB, so the map has no voltage to give
        v_adv = min(self.max_voltage, v_need * (1 + self.margin)) if math.isfinite(v_need) and v_need > 0 else math.nan
        w_adv = w_need * (1 - self.margin) if math.isfinite(w_need) else math.nan
        return advice_of(self.plant, voltage, wob, v_adv, w_adv)
