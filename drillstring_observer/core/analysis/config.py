"""What a whole-log analysis runs: the observer design, variant, estimator and detector settings."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from drillstring_observer.core.detection import DetectorConfig
from drillstring_observer.core.estimation import KalmanTuning
from drillstring_observer.core.lowrate import IndicatorConfig
from drillstring_observer.core.smoothing import ESTIMATORS, Estimator
from drillstring_observer.errors import ObserverDesignError
from drillstring_sim.core.params import Geometry


class DetectorInput(str, Enum):
    """The bit speed the detector runs on: the observer's estimate, the log's measured bit speed, or none."""

    ESTIMATE = "estimate"
    MEASURED = "measured"
    NONE = "none"


@dataclass
class AnalysisConfig:
    """What to run over a log: the observer design (a name of ``design_names()``), its
    pole set, the variant (``auto``, ``current`` or ``torque``), the Kalman tuning, the
    detector settings and the observer's gap timeout [s]. The detector runs on the
    estimated bit speed when the observer can run, else on a measured bit speed if the
    log has one. The estimator: an ``Estimator`` (or its name); ``poles`` is always the causal filter."""

    design: str = "kalman"
    poles: str = "paper"
    variant: str = "auto"  # auto: current when current+voltage exist, else torque
    tuning: KalmanTuning = field(default_factory=KalmanTuning)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    timeout: float = 1.0
    estimator: Estimator = Estimator.AUTO
    fine_grid: int = 1  # the stick/slip pass's fine rows per sample interval at low rates (1: off; ``stick/fine``)
    geometry: Geometry | None = None  # the string (``load_geometry``): the wave relation where its τ is long
    indicators: IndicatorConfig = field(default_factory=IndicatorConfig)  # the surface indicators (``core.lowrate``)

    def __post_init__(self) -> None:
        if self.estimator not in ESTIMATORS:
            raise ObserverDesignError(f"estimator must be {' or '.join(map(repr, ESTIMATORS))}, got {self.estimator!r}")
        self.estimator = Estimator(self.estimator)
        if not (isinstance(self.fine_grid, int) and 1 <= self.fine_grid <= 100):
            raise ObserverDesignError(f"fine grid must be an integer 1-100, got {self.fine_grid!r}")
        if self.variant not in ("auto", "current", "torque"):
            raise ObserverDesignError(f"variant must be 'auto', 'current' or 'torque', got {self.variant!r}")
