"""Estimators that know the travel time of torsional waves down the pipe (the wave relation), for strings whose
travel time is not small against their period; ``choose_estimator`` says when."""

from __future__ import annotations

from drillstring_observer.core.wave.check import WaveCredibility, credibility
from drillstring_observer.core.wave.choice import LUMPED_SHARE, EstimatorChoice, choose_estimator, first_period
from drillstring_observer.core.wave.estimator import LiveWaveEstimator, WaveEstimate, WaveString, estimate, lag_of
from drillstring_observer.core.wave.smoother import WaveSmoother, make_wave_smoother

__all__ = [
    "LUMPED_SHARE",
    "EstimatorChoice",
    "LiveWaveEstimator",
    "WaveCredibility",
    "WaveEstimate",
    "WaveSmoother",
    "WaveString",
    "choose_estimator",
    "credibility",
    "estimate",
    "first_period",
    "lag_of",
    "make_wave_smoother",
]
