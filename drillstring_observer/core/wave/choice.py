"""Which estimator a string needs: the lumped two-inertia one, or the wave relation (``estimator``).

The lumped model assumes the bit answers the top at once. A torsional wave takes τ = Lp/c to go down the pipe;
against the stick-slip period P (or, unknown, the string's first natural period with a held top, from the
geometry) the lumped model is kept while τ ≤ ``LUMPED_SHARE``·P, 2 % of a period: the bit's answer is late by
7° of the cycle, and the two-inertia model's first mode (Jb = Jc + Jp/3) is the distributed one's to 1e-5 (the
error is r³/45 in (ωτ)², r = Jp/Jc = (ωτ)² there); the lumped estimators (the stick/slip-aware smoother, the
credibility check) need no lag. Beyond it the wave relation is used; it needs the
geometry (Z, τ): without one, the lumped model is all there is, and the choice says so. Live, the wave
estimate is a fixed-lag output, its lag τ plus the smoothing's half-widths (``lag_of``), stated.

Honest limits: with fewer than 2 samples per travel time the fronts are placed by interpolation between samples
(measured: 1 and 3 km strings hold their figures at 10 Hz, a tapered 2.5 km string falls to 11 % at 10 Hz, its
150 m of heavy-weight pipe a twentieth of a sample); modes above the smoothing's cut-off are not resolved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from drillstring_observer.core.wave.estimator import WaveString
from drillstring_sim.core.distributed.string import LUMPED_SHARE, first_period  # τ/period: lumped up to it
from drillstring_sim.core.params import Geometry


@dataclass(frozen=True)
class EstimatorChoice:
    """``kind`` "wave" or "lumped"; ``travel_time`` τ [s] (NaN without a geometry), ``period`` [s] the period it
    was judged against, ``lag`` [s] the minimum live lag (τ for the wave relation, 0 for lumped), ``why``."""

    kind: str
    travel_time: float
    period: float
    lag: float
    why: str


def choose_estimator(geometry: Geometry | None, period: float | None = None, rate: float | None = None):
    """The ``EstimatorChoice`` for a string (module docstring): ``period`` the stick-slip period if known [s],
    ``rate`` the log's sample rate [Hz]."""
    if geometry is None:
        return EstimatorChoice(
            "lumped", math.nan, period or math.nan, 0.0, "no string geometry: the wave relation needs Z and τ"
        )
    tau = geometry.Lp / math.sqrt(geometry.G / geometry.rho)
    judged = period if period and period > 0 else first_period(geometry)
    share = tau / judged
    if share <= LUMPED_SHARE:
        return EstimatorChoice("lumped", tau, judged, 0.0, f"τ {tau:.3g} s is {share:.1%} of the period {judged:.3g} s")
    why = f"τ {tau:.3g} s is {share:.1%} of the period {judged:.3g} s (> {LUMPED_SHARE:.0%})"
    if rate is not None and rate * tau < 2:
        why += f"; only {rate * tau:.1f} samples per travel time: wave fronts placed by interpolation"
    return EstimatorChoice("wave", tau, judged, tau, why)


def chosen_string(
    geometry: Geometry | None, rate: float | None = None, wall_friction: float | None = None
) -> tuple[WaveString | None, EstimatorChoice]:
    """(the string the wave relation runs on, the choice): ``WaveString.from_geometry`` when ``choose_estimator``
    says "wave", None when the lumped model is kept. The one rule of the analysis (``make_wave_smoother``) and of
    the live chain (``core.live``). ``wall_friction`` [N·m/m]: None, the geometry's; where it is not 0 the choice's
    ``why`` says so (it moves the torque on bit by its whole f'·L)."""
    choice = choose_estimator(geometry, None, rate)
    if choice.kind != "wave" or geometry is None:
        return None, choice
    wall = geometry.wall_friction if wall_friction is None else wall_friction
    string = WaveString.from_geometry(geometry, wall)
    if wall > 0:
        choice = replace(choice, why=f"{choice.why}; wall friction {wall:.3g} N·m/m ({string.wall_torque:.4g} N·m)")
    return string, choice
