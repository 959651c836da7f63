"""Estimators that know the travel time of torsional waves down the pipe (the wave relation), for strings whose
travel time is not small against their period; ``choose_estimator`` says when.

    ws = WaveString.from_geometry(geometry)                  # Z, τ, β, Jm, Jc ... from the Appendix's formulas
    est = estimate(ws, t, surface_speed, drive_torque)       # offline: the whole log (NaN within τ of its ends)
    credibility(ws, est, dt, mean_surface_speed)             # does the estimate turn backwards (a wrong length)?
    live = LiveWaveEstimator(ws, dt); live.feed(t, Ω, T)     # live: final ``live.lag`` (≥ τ) behind the newest
    sm, choice = make_wave_smoother(smoother, geometry, ...) # the analysis hook: a lumped smoother, bit columns wave

The drive torque is at the string: K·i (motor current) or the surface torque; the drive's inertia is taken off.
"""

from __future__ import annotations

from drillstring_observer.core.wave.check import WaveCredibility, credibility
from drillstring_observer.core.wave.choice import (
    LUMPED_SHARE,
    EstimatorChoice,
    choose_estimator,
    chosen_string,
    first_period,
)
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
    "chosen_string",
    "credibility",
    "estimate",
    "first_period",
    "lag_of",
    "make_wave_smoother",
]
