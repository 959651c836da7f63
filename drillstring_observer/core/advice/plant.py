"""What the advice simulates: the two-inertia model, or the distributed string of a long one (issue 23).

A plant makes the simulator the advice runs (``simulator(voltage, wob, step)``: ``t``, ``set_voltage``,
``set_wob``, ``advance``, copyable), gives the speed of steady rotation at a voltage (``steady_speed``) and the
run lengths (``timing``). ``plant_for`` chooses as the estimators do (``core.wave.choice``): the distributed
string where the torque's travel time τ is over ``LUMPED_SHARE`` of the string's first period, the two-inertia
model otherwise or without a geometry.

On the distributed string the runs scale with the string's first natural period P1 (a 3 km string's is 8 s, the
paper's rig's stick-slip 3.4 s): stick-slip developed for 8·P1, the run after a change 12·P1 (at least the
config's), so every string gets as many cycles as the paper's rig does in its 30 s and 40 s; the string has
``elements`` elements, 40 by default: the count beyond which the simulator's bit speed no longer changes
(``test_distributed_string``). Fewer move the boundary: at 1 km and 20 t 190 V with 10 elements, 194 V with 20,
203 V with 40, more than the advice's 3 % margin. A row of the map takes about a minute of one core at 1 km.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from drillstring_sim.core.distributed.resumable import StringSimulator, steady_speed
from drillstring_sim.core.distributed.string import LUMPED_SHARE, StringModel, build_string, first_period, travel_time
from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.model import steady_slip_speed
from drillstring_sim.core.params import DrillStringParams, Geometry

PRE_PERIODS, RUN_PERIODS = 8.0, 12.0  # first periods of stick-slip before a change, and of the run after it


@dataclass(frozen=True)
class LumpedPlant:
    """The paper's two-inertia model with ``params``."""

    params: DrillStringParams
    name: str = "two-inertia"

    def simulator(self, voltage: float, wob: float, step: float):
        return HybridSimulator(self.params, voltage, wob, step=step)

    def steady_speed(self, voltage: float, wob: float) -> float:
        return steady_slip_speed(self.params, voltage, wob)

    def timing(self, cfg):
        """The ``AdviceConfig`` ``cfg`` as it is: its run lengths are the paper rig's."""
        return cfg


@dataclass(frozen=True)
class StringPlant:
    """The distributed string of ``geometry`` (``elements`` elements, ``wall_friction`` N·m per m of pipe) under the
    paper's DC motor with ``params``' drive and bit-rock law."""

    params: DrillStringParams
    geometry: Geometry
    elements: int = 40
    wall_friction: float = 0.0
    name: str = "distributed string"
    model: StringModel = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "model", build_string(self.geometry, self.elements, self.wall_friction))

    def simulator(self, voltage: float, wob: float, step: float) -> StringSimulator:
        return StringSimulator(self.model, self.params, voltage, wob, limit=step)

    def steady_speed(self, voltage: float, wob: float) -> float:
        return steady_speed(self.model, self.params, voltage, wob)

    def timing(self, cfg):
        """The ``AdviceConfig`` ``cfg`` with its run lengths at least the string's (module docstring)."""
        p1 = first_period(self.geometry)
        return replace(cfg, pre=max(cfg.pre, PRE_PERIODS * p1), duration=max(cfg.duration, RUN_PERIODS * p1))


Plant = LumpedPlant | StringPlant


def as_plant(plant: Plant | DrillStringParams) -> Plant:
    """A plant for the advice: a ``DrillStringParams`` is the two-inertia model with them."""
    return LumpedPlant(plant) if isinstance(plant, DrillStringParams) else plant


def plant_for(params: DrillStringParams, geometry: Geometry | None, wall_friction: float = 0.0) -> Plant:
    """The distributed string where τ is over ``LUMPED_SHARE`` of the first period, else the two-inertia model."""
    if geometry is None or travel_time(geometry) <= LUMPED_SHARE * first_period(geometry):
        return LumpedPlant(params)
    return StringPlant(params, geometry, wall_friction=wall_friction)
