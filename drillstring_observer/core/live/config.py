"""The live observer's configuration: one validated value built from the node's parameter values
(the names are the parameter table's; the Kalman and detector ones are the core's own lists)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from drillstring_observer.core.detection import SETTABLE, DetectorConfig
from drillstring_observer.core.estimation import KalmanTuning, ObserverOptions, Variant, parse_poles
from drillstring_observer.core.smoothing import check_lag
from drillstring_sim.errors import ConfigError

KALMAN_PARAMS = ("speed_std", "current_std", "torque_std", "tob_walk")  # the node's Kalman noise parameters
DETECTOR_PARAMS = tuple(SETTABLE)  # the detector's settable constants, one parameter each


@dataclass(frozen=True)
class LiveConfig:
    """What the live chain runs: the gain design, its poles, the variant, the Kalman tuning (a noise
    left 0 takes the rig's default), the detector, the nominal sample period (None: learnt), the
    sensor timeout [s] (stale input, and a stamp gap that re-initialises) and the fixed-lag
    smoother's lag [s] (0: off)."""

    design: str = "kalman"
    poles: str = "paper"
    variant: Variant = Variant.CURRENT
    tuning: KalmanTuning = field(default_factory=KalmanTuning)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    sample_period: float | None = None
    sensor_timeout: float = 1.0
    lag: float = 0.0

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> LiveConfig:
        """The configuration of parameter values by name; ConfigError (or the core's own error)
        naming the value that cannot be served. A bad pole list is refused even while unused."""
        if v["variant"] not in ("current", "torque"):
            raise ConfigError(f"variant must be 'current' or 'torque', got {v['variant']!r}")
        variant = Variant(v["variant"])
        parse_poles(str(v["poles"]), 5 if variant is Variant.CURRENT else 4)
        check_lag(float(v["lag"]), str(v["design"]))
        timeout = float(v["sensor_timeout"])
        detector: dict[str, Any] = {n: float(v[n]) for n in DETECTOR_PARAMS}
        return cls(
            design=str(v["design"]),
            poles=str(v["poles"]),
            variant=variant,
            tuning=KalmanTuning(**{n: float(v[n]) or None for n in KALMAN_PARAMS}),  # 0: the rig's default
            detector=DetectorConfig(**detector, timeout=timeout),
            sample_period=float(v["sample_period"]) or None,
            sensor_timeout=timeout,
            lag=float(v["lag"]),
        )

    @property
    def options(self) -> ObserverOptions:
        return ObserverOptions(sample_period=self.sample_period, timeout=self.sensor_timeout)
