"""A log's signals on one time base (SI units, NaN = missing), and what the observer takes from them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillstring_observer.core.estimation import Variant


@dataclass
class Signals:
    """Aligned signals on one time base (the surface speed's); SI units, NaN = missing."""

    t_ns: np.ndarray
    surface_speed: np.ndarray
    motor_current: np.ndarray | None = None
    motor_voltage: np.ndarray | None = None
    surface_torque: np.ndarray | None = None
    bit_speed_measured: np.ndarray | None = None
    bit_speed_true: np.ndarray | None = None
    torque_on_bit_true: np.ndarray | None = None
    weight_on_bit: np.ndarray | None = None  # N, measured (a rig's hook-load-derived WOB)
    torque_on_bit: np.ndarray | None = None  # N·m, measured downhole
    # a rig recorder's channels (issue 25): per-interval extremes, depths, a downhole tool's stick-slip figures
    surface_torque_min: np.ndarray | None = None  # N·m, the interval's least (``surface_torque`` its average)
    surface_torque_max: np.ndarray | None = None
    surface_speed_min: np.ndarray | None = None  # rad/s
    surface_speed_max: np.ndarray | None = None
    bit_depth: np.ndarray | None = None  # m, measured depth
    hole_depth: np.ndarray | None = None  # m
    bit_speed_min: np.ndarray | None = None  # rad/s, the downhole tool's interval least (``bit_speed_measured``: mean)
    bit_speed_max: np.ndarray | None = None
    bit_speed_pp: np.ndarray | None = None  # rad/s, the downhole tool's peak-to-peak speed

    @property
    def t(self) -> np.ndarray:
        return self.t_ns * 1e-9

    def concat(self, other: Signals) -> Signals:
        """These samples followed by ``other``'s (the same signals present in both)."""
        fields: dict[str, Any] = {
            k: (None if v is None else np.concatenate((v, getattr(other, k)))) for k, v in vars(self).items()
        }
        return Signals(**fields)

    def select(self, rows) -> Signals:
        """The same signals at some samples (a slice gives views, a mask copies)."""
        fields: dict[str, Any] = {k: (None if v is None else v[rows]) for k, v in vars(self).items()}
        return Signals(**fields)

    def median_period(self) -> float:
        if self.t_ns.size < 2:
            return math.nan
        return float(np.median(np.diff(self.t_ns))) * 1e-9

    def observer_io(self, variant: Variant | str) -> tuple[np.ndarray, np.ndarray]:
        """The observer's input u (N,) and outputs y (N, ny) for ``variant``: motor voltage and
        (surface speed, motor current), or surface torque and surface speed."""
        if Variant(variant) is Variant.CURRENT:
            assert self.motor_voltage is not None and self.motor_current is not None
            return self.motor_voltage, np.column_stack([self.surface_speed, self.motor_current])
        assert self.surface_torque is not None
        return self.surface_torque, self.surface_speed[:, None]


def choose_variant(sig: Signals, wanted: str) -> Variant | None:
    """The observer variant the log allows: ``wanted`` if it has its signals, or with ``auto``
    current when it has current and voltage, else torque; None when it has neither."""
    has_current = sig.motor_current is not None and sig.motor_voltage is not None
    has_torque = sig.surface_torque is not None
    if wanted == "current":
        return Variant.CURRENT if has_current else None
    if wanted == "torque":
        return Variant.TORQUE if has_torque else None
    return Variant.CURRENT if has_current else (Variant.TORQUE if has_torque else None)
