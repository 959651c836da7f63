"""What the detector reports: events, cycles, window statistics (SI units, times in s).

The reported names are the dataclass fields: ``report_fields(Event)`` gives the names
(summary keys, CSV columns, diagnostic keys can be derived from them) and
``report_values(event)`` the values by name, in field order.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Event:
    time: float
    kind: str  # start | change | clear
    severity: str
    ssi: float
    period: float
    stick_fraction: float
    min_bit_speed: float
    max_bit_speed: float
    episode_start: float  # when this stick-slip episode started
    state: str = ""  # the rig's state then (rig_state.STATES; "" where not known: the detector alone)


@dataclass(frozen=True)
class Cycle:
    start: float
    period: float
    min_bit_speed: float
    max_bit_speed: float


@dataclass(frozen=True)
class WindowStats:
    time: float  # end of the block
    ssi: float
    stick_fraction: float
    period: float
    min_bit_speed: float
    max_bit_speed: float
    mean_bit_speed: float
    mean_surface_speed: float
    severity: str  # the judged class (judge.py): what events report
    duration: float  # of the block (s): the time this severity stands for
    cycle_severity: str = "none"  # the class of this window alone (one period: the per-cycle SSI's)


@dataclass
class DetectorResult:
    stuck: np.ndarray  # (N,) bool, per sample (hysteresis state)
    phases: list[tuple[float, float]]  # confirmed stick phases (start, end)
    cycles: list[Cycle]
    events: list[Event]
    stats: list[WindowStats]


def report_fields(
    record: type[Event] | type[Cycle] | type[WindowStats] | Event | Cycle | WindowStats,
) -> tuple[str, ...]:
    """The reported names of a record type (or record), in field order."""
    return tuple(f.name for f in dataclasses.fields(record))


def report_values(record: Event | Cycle | WindowStats) -> dict[str, object]:
    """{field name: value} of one record, in field order (a shallow ``asdict``)."""
    return {f.name: getattr(record, f.name) for f in dataclasses.fields(record)}
