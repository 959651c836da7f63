"""The hook for the whole-log analysis: a lumped smoother whose bit speed and torque on bit come from the wave relation.

``WaveSmoother`` wraps any smoother fed like ``RtsSmoother`` (``feed(t_ns, u, y)`` → the rows now final, oldest
first; ``finish()`` → the rest; ``last_reason``; ``filter``): the lumped smoother still runs (its other states,
its skip reasons, the credibility check and the counters stay what they were), and the rows it hands out are held
until the wave relation's estimate for them is final too (``lag`` s of later samples: τ plus the smoothing), then
handed out with the ``bit_speed`` and ``torque_on_bit`` columns replaced by the wave estimate: NaN within τ (and
the smoothing) of the log's ends, where the surface cannot tell the bit's speed (at t it needs the top's signals
from t − τ to t + τ; the lumped values there are the lumped model's error, 1-2 rad/s on a 3 km string).
``credibility()`` says whether the bit estimate handed out
turns backwards (``check``). ``make_wave_smoother`` builds it when ``choose_estimator`` says the string needs it,
and returns the lumped smoother unchanged otherwise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from drillstring_observer.core.wave.check import WaveCredibility, backward_limit, verdict
from drillstring_observer.core.wave.choice import EstimatorChoice, chosen_string
from drillstring_observer.core.wave.estimator import SETTLE_PERIODS, WaveString, estimate, lag_of, smoothing_width
from drillstring_sim.core.params import Geometry


class WaveSmoother:
    """``inner`` a smoother (module docstring) of a design with ``state_names``; ``variant`` "torque" (u is the
    drive torque at the string) or "current" (y = (Ωt, i), the drive torque K·i with ``K`` [N·m/A]); ``dt`` the
    nominal sample interval [s]."""

    def __init__(self, string: WaveString, inner, state_names, variant: str, K: float, dt: float) -> None:
        self.string, self.inner, self.variant, self.K, self.dt = string, inner, variant, float(K), float(dt)
        self.filter = inner.filter
        self.cols = (state_names.index("bit_speed"), state_names.index("torque_on_bit"))
        self.width: float | None = None
        self.inputs = np.zeros((3, 0))  # (time s, surface speed, drive torque) from the oldest one still needed
        self.pending = np.zeros((0, len(state_names)))  # the inner smoother's rows not yet handed out
        self.row_t = np.zeros(0)  # their times [s]
        self.fed_t = np.zeros(0)  # times of the inputs the inner smoother has not handed rows for yet
        self.check = np.zeros(4)  # σ, backward limit [rad/s]; wave values handed out, of them backwards

    def credibility(self) -> WaveCredibility:
        """Over the rows handed out so far: does the bit estimate turn backwards (``check.credibility``)?"""
        sigma, limit, total, back = self.check
        return verdict(back / total if total else float("nan"), sigma, limit)

    @property
    def last_reason(self) -> np.ndarray | None:
        """Why each sample of the last ``feed`` got no estimate: the inner smoother's (per sample fed, as its)."""
        return self.inner.last_reason

    @property
    def rows(self):
        """The inner smoother's ``rows`` (the stick/slip-aware one counts its rows there: ``stick_share``)."""
        return getattr(self.inner, "rows", None)

    @property
    def lag(self) -> float:
        """The delay [s] the wave estimate adds before a row is final (NaN before the first feed)."""
        return lag_of(self.string, self.width, self.dt) if self.width is not None else math.nan

    def _inputs(self, t_ns, u, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y = np.asarray(y, dtype=float).reshape(len(t_ns), -1)
        torque = self.K * y[:, 1] if self.variant == "current" else np.asarray(u, dtype=float).reshape(-1)
        return np.asarray(t_ns, dtype=np.int64) * 1e-9, y[:, 0], torque

    def _queue(self, z: np.ndarray) -> None:
        k = z.shape[0]
        self.pending = np.concatenate([self.pending, z])
        self.row_t = np.concatenate([self.row_t, self.fed_t[:k]])
        self.fed_t = self.fed_t[k:]

    def feed(self, t_ns, u, y) -> np.ndarray:
        t, speed, torque = self._inputs(t_ns, u, y)
        self.inputs = np.concatenate([self.inputs, np.vstack([t, speed, torque])], axis=1)
        if self.width is None and self.inputs.shape[1] * self.dt >= SETTLE_PERIODS * self.string.first_period:
            self._settle()
        self.fed_t = np.concatenate([self.fed_t, t])
        self._queue(self.inner.feed(t_ns, u, y))
        if self.width is None:  # rows held until the smoothing is fixed (``SETTLE_PERIODS`` of samples)
            return self._hand_out(-math.inf)
        return self._hand_out(self.inputs[0, -1] - self.lag - 2 * self.dt)

    def _settle(self) -> None:
        """Fix the smoothing (and the backward check's limit) from the samples so far."""
        speed, torque = self.inputs[1], self.inputs[2]
        self.width, sn, tn = smoothing_width(self.string, self.dt, speed, torque)
        mean = float(np.nanmean(np.abs(speed))) if np.isfinite(speed).any() else 0.0
        self.check[:2] = backward_limit(self.string, self.width, sn, tn, self.dt, mean)

    def finish(self) -> np.ndarray:
        if self.width is None:  # a log shorter than the settling: the smoothing from what there is
            self._settle()
        self._queue(self.inner.finish())
        return self._hand_out(math.inf)

    def _hand_out(self, until: float) -> np.ndarray:
        """The held rows up to time ``until``, their wave columns filled in; the inputs still needed kept."""
        k = int(np.searchsorted(self.row_t, until, side="right"))
        z, self.pending = self.pending[:k].copy(), self.pending[k:]
        times, self.row_t = self.row_t[:k], self.row_t[k:]
        t = self.inputs[0]
        if k and t.size > 2:
            est = estimate(self.string, t, self.inputs[1], self.inputs[2], self.width)
            idx = np.clip(np.searchsorted(t, times), 0, t.size - 1)
            for col, values in zip(self.cols, (est.bit_speed, est.torque_on_bit), strict=True):
                z[:, col] = values[idx]
            bit = est.bit_speed[idx][np.isfinite(est.bit_speed[idx])]
            self.check[2:] += (bit.size, np.count_nonzero(bit < -self.check[1]))
        if t.size and self.width is not None:
            pending = self.row_t if self.row_t.size else (self.fed_t if self.fed_t.size else t[-1:])
            self.inputs = self.inputs[:, t >= pending[0] - 3 * self.lag]
        return z


def make_wave_smoother(
    inner,
    geometry: Geometry | None,
    state_names,
    variant: str,
    K: float,
    dt: float,
    wall_friction: float | None = None,
) -> tuple[Any, EstimatorChoice]:
    """(the smoother to use, the choice): ``WaveSmoother`` around ``inner`` when ``choose_estimator`` says "wave"
    for this geometry at the rate 1/dt, else ``inner`` itself. ``choice.why`` is for the summary and the report."""
    string, choice = chosen_string(geometry, 1.0 / dt, wall_friction)
    if string is None:
        return inner, choice
    return WaveSmoother(string, inner, state_names, variant, K, dt), choice
