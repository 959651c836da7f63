"""Which estimate to keep on a stretch of log: the stick/slip-aware one or the linear RTS one
(``--estimator auto``, the default of ``drillstring_analyze``, calibration and fleet).

The choice is made per stretch (each uniform stretch of each window of
``StickAwareSmoother``) from the log alone, no truth:

1. **Finite.** A stick/slip-aware estimate with a non-finite value where the linear one is
   finite is rejected (the lab rig at 10 Hz with Table 1's tuning overflowed).
2. **Edges resolved by the samples.** The pass puts its pseudo-measurements (Ωb = 0,
   Tob = k·ϕ − Cb·Ωb) on whole samples, so it needs the stick entries and breakaways to be
   resolved by the sampling. Their resolution is read from the linear estimate Ω̂b at the
   edges of the stuck mask the pass starts from (``stuck_mask``: Ω̂b < f·Ω̄t, f =
   ``speed_fraction``, Ω̄t the stretch's mean surface speed):

       J = mean over the edges e of |Ω̂b[e] − Ω̂b[e−1]| / (f·Ω̄t)

   the jump of the bit speed across an edge in one sample, in units of the stuck threshold.
   Where the pass runs on a finer grid of m rows per interval (``stick_fine``; current variant
   at low rates), J is per row of that grid, J/m: the jump of the linear estimate interpolated
   onto the fine rows, across which the pass places its edges.
   The stick/slip-aware estimate is kept when J ≤ ``JUMP_LIMITS`` (1.8 for the current
   variant, 2.15 for the torque variant): where the bit crosses about 2 threshold widths or
   more between two rows, the edge falls between them and the pass puts pseudo-measurements
   on rows where the bit already slides (README, "The observer").

The limits were placed on the sets of ``bench/smoother.py`` (``--accuracy``, ``--unseen``) and a
600 s voltage-step log: torque variant, between the largest J where the pass was better than the
linear smoother (2.08, perturbed-wob, 10 Hz; 2.07, wob-step, 10 Hz) and the smallest where it was
worse (2.22, voltage-step seed 2, 10 Hz); current variant, between 1.66 (deep-well-wob seed 1,
20 Hz: better) and 2.04 (a 140 s window of the 600 s voltage-step log at 10 Hz: worse). The
current variant's boundary is not sharp (deep-well-wob seed 1 at 10 Hz is better at J 2.46).
J is 0.04-0.8 at 50-100 Hz on Table 1's rig and the deep well, 1.4-1.7 on the deep well at
10-20 Hz and the lab rig at 100 Hz, 2.0-3.4 at 10 Hz on Table 1's rig and 21 on the lab rig
at 10 Hz. The limits are fitted on the rows they are reported on (``bench/RESULTS.md``).

What did not work: the log-likelihood of the real measurements under the stick model's
time-varying filter against the linear filter's over the same stretch prefers the stick
model on 23 of the 24 rows (by 0.01-0.6 per sample), also where its estimate is worse: the
one-step predictions of Ωt and i barely see the few samples at each edge that dominate the
RMS error, and it prefers the linear model on the one row where the stick pass gains most in
torque (deep-well-wob, current, 100 Hz).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

# the mean bit-speed jump across an edge, in stuck thresholds, up to which the pass is kept, per variant
JUMP_LIMITS = {"current": 1.8, "torque": 2.15}


def jump_limit(design) -> float:
    """The limit on J for an ``ObserverDesign``'s variant (torque: surface torque in)."""
    return JUMP_LIMITS["torque" if design.system.input_name == "surface_torque" else "current"]


@dataclass(frozen=True)
class Choice:
    """The choice on one stretch: ``stick`` True keeps the stick/slip-aware estimate;
    ``jump`` the edge jump J (NaN without edges); ``why`` a short reason."""

    stick: bool
    jump: float
    why: str
    steps: int = 1  # the pass's rows per sample interval (``stick_fine``); ``jump`` is per row of that grid


def edge_jump(bit: np.ndarray, surface: np.ndarray, stuck: np.ndarray, speed_fraction: float) -> float:
    """J: the mean |Ω̂b[e] − Ω̂b[e−1]| over the edges e of ``stuck`` (N,) bool, over the stuck
    threshold ``speed_fraction``·mean|Ωt| (bit, surface (N,) rad/s); NaN without edges."""
    edges = np.flatnonzero(stuck[1:] != stuck[:-1]) + 1
    thr = speed_fraction * float(np.mean(np.abs(surface)))
    if edges.size == 0 or not thr > 0:
        return float("nan")
    return float(np.mean(np.abs(bit[edges] - bit[edges - 1]))) / thr


def choose(
    z_lin: np.ndarray,
    stick_pass: Callable[[], np.ndarray],
    stuck: np.ndarray,
    surface: np.ndarray,
    speed_fraction: float,
    design,
    gate: bool = True,
    steps: int = 1,
) -> tuple[Choice, np.ndarray]:
    """(the choice, the estimate kept) for a stretch with the linear estimate z_lin (N, n) of
    ``design`` (an ``ObserverDesign``): ``stick_pass()`` gives its stick/slip-aware estimate
    (N, n; run only when the edges pass); ``stuck`` (N,) the pass's starting stuck mask,
    ``surface`` (N,) the measured surface speed (see the module docstring). ``gate`` False:
    the stick/slip-aware estimate wherever the pass found stick-slip (``--estimator smoother``);
    ``steps``: the pass's rows per sample interval (its finer grid, ``stick_fine``): J per row of it."""
    limit = jump_limit(design)
    jump = edge_jump(z_lin[:, design.system.state_names.index("bit_speed")], surface, stuck, speed_fraction) / steps
    grid = "samples" if steps == 1 else f"fine grid (h/{steps})"
    if gate and not np.isfinite(jump):
        return Choice(False, jump, "no edges", steps), z_lin
    if gate and jump > limit:
        return Choice(False, jump, f"edges not resolved by the {grid} (J {jump:.2f} > {limit:g})", steps), z_lin
    z = stick_pass()
    if z is z_lin:
        return Choice(False, jump, "no stick-slip found", steps), z_lin
    if gate and not np.isfinite(z[np.isfinite(z_lin)]).all():
        return Choice(False, jump, "non-finite stick/slip-aware estimate", steps), z_lin
    return Choice(
        True, jump, f"edges resolved by the {grid} (J {jump:.2f} <= {limit:g})" if gate else "not gated", steps
    ), z


def stick_share(smoother) -> float | None:
    """The share of the estimated rows a ``StickAwareSmoother`` gave the stick/slip-aware estimate
    (its ``rows``; None before any row, and for any other estimator)."""
    rows = getattr(smoother, "rows", None)
    return round(rows[0] / rows[1], 4) if rows is not None and rows[1] else None
