"""Smoothing: estimates that use later samples (RTS, fixed-lag, the stick/slip-aware pass) and the choice among them."""

from __future__ import annotations

from drillstring_observer.core.smoothing.choice import stick_share
from drillstring_observer.core.smoothing.estimators import ESTIMATORS, Estimator, make_smoother
from drillstring_observer.core.smoothing.fixed_lag import FixedLagSmoother, check_lag
from drillstring_observer.core.smoothing.rts import RtsSmoother

__all__ = ["ESTIMATORS", "Estimator", "FixedLagSmoother", "RtsSmoother", "check_lag", "make_smoother", "stick_share"]
