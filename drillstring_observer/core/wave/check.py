"""Whether a wave estimate is credible: a bit in stick-slip stops, it does not turn backwards.

The paper's law and the simulator hold a stuck bit at zero (a real bit may spin back a little after a hard slip,
which this check would count against the estimate). A travel time that is off puts the reflections at the wrong
time and the estimate swings below zero around each stop. The share of the estimated samples below
−max(3σ, 5 % of the mean surface speed) (σ the noise the relation itself predicts, ``relation.bit_noise``;
5 %: the detector's stop threshold, above the simulator's own lumped-chain ringing), measured on 60 s of the
presets (seed 1, the house noise) with the pipe's length told off by a factor:

    told ×      0.90    0.95    1.00    1.05    1.10
    1 km        0.0 %   0.0 %   0.2 %   16 %    30 %
    3 km        3.0 %   1.4 %   0.1 %   21 %    37 %
    5 km        0.0 %   0.7 %   0.6 %   17 %    36 %
    3 km DC     2.8 %   3.5 %   0.8 %   25 %    41 %
    tapered     7.3 %   5.1 %   0.0 %   14 %    17 %

so the estimate is credible up to ``BACKWARD_LIMIT`` = 2 %: a pipe told too long by 5 % is always caught, one
told 10 % too short is caught on 3 km and the tapered string but not on 1 and 5 km (the estimate then follows the
surface more closely and stays positive; its error is 10-12 % there). Fitting τ to the log by the negative part
was tried and fails the same way: the objective falls towards τ → 0, where the estimate is the surface speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring_observer.core.wave.estimator import WaveEstimate, WaveString
from drillstring_observer.core.wave.relation import bit_noise

BACKWARD_SIGMAS = 3.0  # below −this many predicted noise σ a sample counts as turning backwards
BACKWARD_FLOOR = 0.05  # ... and below −this share of the mean surface speed (the detector's stop threshold)
BACKWARD_LIMIT = 0.02  # the share of such samples up to which the estimate is credible


@dataclass(frozen=True)
class WaveCredibility:
    """``credible``; ``backward_share`` of the estimated samples below −3σ; ``noise`` σ [rad/s]; ``why``."""

    credible: bool
    backward_share: float
    noise: float
    why: str


def backward_limit(string: WaveString, est_width: float, speed_noise: float, torque_noise: float, dt: float, mean):
    """(σ, the limit below −which a sample turns backwards) [rad/s]: σ the relation's predicted noise."""
    sigma = bit_noise(est_width, speed_noise, torque_noise, string.drive_inertia, string.impedance, dt)
    return sigma, max(BACKWARD_SIGMAS * sigma, BACKWARD_FLOOR * abs(mean))


def verdict(share: float, sigma: float, limit: float) -> WaveCredibility:
    """The ``WaveCredibility`` of an estimate with ``share`` of its samples below −``limit``."""
    if not share <= BACKWARD_LIMIT:
        why = (
            f"the bit speed estimate turns backwards on {share:.1%} of the samples (> {BACKWARD_LIMIT:.0%} below "
            f"-{limit:.3g} rad/s): the pipe's travel time (its length) or impedance is likely off"
        )
        return WaveCredibility(False, share, sigma, why)
    return WaveCredibility(True, share, sigma, f"backward share {share:.2%} <= {BACKWARD_LIMIT:.0%}")


def credibility(string: WaveString, est: WaveEstimate, dt: float, mean_surface_speed: float) -> WaveCredibility:
    """The check (module docstring) of an estimate made with ``string`` from a log sampled every ``dt`` s whose
    mean surface speed is ``mean_surface_speed`` [rad/s]."""
    sigma, limit = backward_limit(string, est.width, est.speed_noise, est.torque_noise, dt, mean_surface_speed)
    bit = est.bit_speed[np.isfinite(est.bit_speed)]
    share = float(np.mean(bit < -limit)) if bit.size else float("nan")
    return verdict(share, sigma, limit)
