"""The estimators a whole-log analysis can run, by name, and the smoother each one builds."""

from __future__ import annotations

from enum import Enum

from drillstring_observer.core.estimation import ObserverDesign, ObserverOptions
from drillstring_observer.core.smoothing.rts import RtsSmoother
from drillstring_observer.core.smoothing.stick import StickAwareSmoother
from drillstring_sim.core.params import DrillStringParams


class Estimator(str, Enum):
    """``auto`` (the default: the stick/slip-aware estimate where ``choice`` keeps it, the linear
    RTS one elsewhere), ``smoother`` (stick/slip-aware everywhere), ``rts`` (the linear
    Rauch–Tung–Striebel smoother) or ``filter`` (the causal Kalman filter, equal to the live node)."""

    AUTO = "auto"
    SMOOTHER = "smoother"
    RTS = "rts"
    FILTER = "filter"

    @property
    def label(self) -> str:
        """How the figure's title and the console name it."""
        return _LABELS[self]

    @property
    def stick_aware(self) -> bool:
        return self in (Estimator.AUTO, Estimator.SMOOTHER)


_LABELS = {
    Estimator.AUTO: "auto smoother",
    Estimator.SMOOTHER: "stick/slip-aware smoother",
    Estimator.RTS: "RTS smoother",
    Estimator.FILTER: "causal filter",
}
ESTIMATORS = tuple(e.value for e in Estimator)


def make_smoother(
    estimator: Estimator | str,
    design: ObserverDesign,
    params: DrillStringParams,
    opts: ObserverOptions,
    fine_grid: int = 1,
) -> RtsSmoother | StickAwareSmoother:
    """The smoother named by ``estimator`` (``rts``, ``smoother`` or ``auto``), fed like ``RtsSmoother``."""
    estimator = Estimator(estimator)
    rts = RtsSmoother(design, params, opts)
    if estimator is Estimator.RTS:
        return rts
    return StickAwareSmoother(rts, params, choose=estimator is Estimator.AUTO, fine_max=fine_grid)
