"""What the advice simulates: the two-inertia model, or the distributed string of a long one (issue 23).

A plant makes the simulator the advice runs (``simulator(setting, wob, step)``: ``t``, ``set_voltage``,
``set_wob``, ``advance``, copyable), gives the speed of steady rotation at a setting (``steady_speed``) and the
run lengths (``timing``). The *setting* is what the driller moves: the DC motor's voltage [V] (``unit`` "V"), or,
for a top drive under speed control, its set point [rad/s] (``unit`` "rad/s"). ``plant_for`` chooses as the
estimators do (``core.wave.choice``): the distributed string where the torque's travel time τ is over
``LUMPED_SHARE`` of the string's first period, the two-inertia model otherwise or without a geometry (which
has the DC motor only: a speed-controlled rig without a long string's geometry gets no plant, so no advice).

A speed-controlled drive is the stiff PI of ``drive.stiff_control`` (the top nearly a speed source, how most
top drives without a SoftSpeed-type system behave) or the impedance-matched ``soft`` one; its gains come from the
string, so the advice needs no drive tuning it cannot know; the setting's ceiling is ``AdviceConfig.max_speed``.

On the distributed string the runs scale with the string's first natural period P1 (a 3 km string's is 8 s, the
paper's rig's stick-slip 3.4 s): stick-slip developed for 8·P1, the run after a change 12·P1 (at least the
config's), so every string gets as many cycles as the paper's rig does in its 30 s and 40 s; the string has
``elements`` elements, 40 by default: the count beyond which the simulator's bit speed no longer changes
(``test_distributed_string``). Fewer move the boundary: at 1 km and 20 t 190 V with 10 elements, 194 V with 20,
203 V with 40, more than the advice's 3 % margin. A row of the map takes about a minute of one core at 1 km.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from drillstring_sim.core.distributed.drive import SpeedControl, soft_control, stiff_control
from drillstring_sim.core.distributed.resumable import StringSimulator, steady_speed
from drillstring_sim.core.distributed.string import LUMPED_SHARE, StringModel, build_string, first_period, travel_time
from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.model import steady_slip_speed
from drillstring_sim.core.params import DrillStringParams, Geometry

PRE_PERIODS, RUN_PERIODS = 8.0, 12.0  # first periods of stick-slip before a change, and of the run after it
SPEED_DRIVES = ("stiff", "soft")  # a speed-controlled top drive's tunings (module docstring)
DRIVES = ("dc-motor", *SPEED_DRIVES)  # a StringPlant's top drive


@dataclass(frozen=True)
class LumpedPlant:
    """The paper's two-inertia model with ``params``."""

    params: DrillStringParams

    @property
    def unit(self) -> str:
        return "V"

    def simulator(self, voltage: float, wob: float, step: float):
        return HybridSimulator(self.params, voltage, wob, step=step)

    def steady_speed(self, voltage: float, wob: float) -> float:
        return steady_slip_speed(self.params, voltage, wob)

    def timing(self, cfg):
        """The ``AdviceConfig`` ``cfg`` as it is: its run lengths are the paper rig's."""
        return cfg


@dataclass(frozen=True)
class StringPlant:
    """The distributed string of ``geometry`` (``elements`` elements, ``wall_friction`` N·m per m of pipe, None:
    the geometry's) with
    ``params``' bit-rock law under ``drive``: the paper's DC motor (``params``' r, l, Km, n), or a speed control,
    ``stiff`` or ``soft`` (module docstring)."""

    params: DrillStringParams
    geometry: Geometry
    elements: int = 40
    wall_friction: float | None = None
    drive: str = "dc-motor"
    model: StringModel = field(init=False, repr=False, compare=False)
    control: SpeedControl | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.drive not in DRIVES:
            raise ValueError(f"drive must be one of {', '.join(DRIVES)}, got {self.drive!r}")
        model = build_string(self.geometry, self.elements, self.wall_friction)
        tune = {"stiff": stiff_control, "soft": soft_control}.get(self.drive)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "control", tune(model, ((0.0, 0.0),)) if tune else None)

    @property
    def unit(self) -> str:
        return "V" if self.control is None else "rad/s"

    def simulator(self, setting: float, wob: float, step: float) -> StringSimulator:
        return StringSimulator(self.model, self.params, setting, wob, limit=step, drive=self.control)

    def steady_speed(self, setting: float, wob: float) -> float:
        """Steady rotation at ``setting``: the DC motor's balance, or a speed control's set point (its integral)."""
        return steady_speed(self.model, self.params, setting, wob) if self.control is None else float(setting)

    def timing(self, cfg):
        """The ``AdviceConfig`` ``cfg`` with its run lengths at least the string's (module docstring), and a speed
        control's ceiling ``max_speed`` as the setting's (``max_voltage``)."""
        p1 = first_period(self.geometry)
        cfg = replace(cfg, pre=max(cfg.pre, PRE_PERIODS * p1), duration=max(cfg.duration, RUN_PERIODS * p1))
        return cfg if self.control is None else replace(cfg, max_voltage=cfg.max_speed)


Plant = LumpedPlant | StringPlant


def as_plant(plant: Plant | DrillStringParams) -> Plant:
    """A plant for the advice: a ``DrillStringParams`` is the two-inertia model with them."""
    return LumpedPlant(plant) if isinstance(plant, DrillStringParams) else plant


def plant_for(
    params: DrillStringParams, geometry: Geometry | None, wall_friction: float | None = None, drive: str = "dc-motor"
) -> Plant | None:
    """The distributed string where τ is over ``LUMPED_SHARE`` of the first period, else the two-inertia model
    (the DC motor only: None for a speed-controlled ``drive`` there)."""
    if geometry is None or travel_time(geometry) <= LUMPED_SHARE * first_period(geometry):
        return LumpedPlant(params) if drive == "dc-motor" else None
    return StringPlant(params, geometry, wall_friction=wall_friction, drive=drive)
