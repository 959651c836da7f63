"""The observer node's wave-relation estimate for a long string (ROS adapter around ``core.wave``).

When the node's ``params_file`` gives the string's ``geometry:`` and its torsional travel time τ is more than
``wave.LUMPED_SHARE`` of its period (``wave.choose_estimator``), every sample also goes to the core's
``LiveWaveEstimator``; its estimate of the bit speed and torque-on-bit comes out ``lag`` seconds later (τ plus
the smoothing's half-widths, fixed from the first periods' noise) and is published on
``/drillstring/estimate/bit_wave`` (``["bit"]``: velocity Ω̂b, effort T̂ob, position NaN), stamped with the time
of the sample it is an estimate for. Samples are handed to the estimator in batches of ``BATCH_S`` of stream
time (its cost is one pass over a window of a few lags, not one per sample). A filter re-initialisation or a
stamp gap longer than the sensor timeout starts a new estimator: the relation needs a uniform time base.
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.live import LiveSample
from drillstring_observer.core.wave import LiveWaveEstimator, WaveString
from drillstring_sim.ros import messages as M

BATCH_S = 0.1  # s of stream time handed to the estimator at once


class WaveOutput:
    """Feeds ``LiveWaveEstimator`` from the node's samples (drive torque: the surface torque, or K·i) and
    publishes what comes out."""

    def __init__(self, publisher, string: WaveString, variant: str, K: float, gap_s: float, logger=None) -> None:
        self.pub, self.string, self.variant, self.K, self.gap_s = publisher, string, variant, float(K), gap_s
        self.logger = logger
        self.core: LiveWaveEstimator | None = None
        self.rows: list[tuple[float, float, float]] = []  # (t s, surface speed, drive torque) not yet handed over
        self.published = 0
        self.lag_logged = False
        self.t_last: float | None = None  # s, of the newest sample taken

    @property
    def lag(self) -> float:
        """The estimate's delay [s] (NaN until the smoothing is fixed)."""
        return self.core.lag if self.core is not None else math.nan

    def push(self, s: LiveSample) -> None:
        torque = s.u if self.variant == "torque" else self.K * s.y[1]
        t = s.t_ns * 1e-9
        if self.t_last is not None and (t <= self.t_last or t - self.t_last > self.gap_s):
            self.restart()
        self.t_last = t
        self.rows.append((t, s.speed, torque))
        if t - self.rows[0][0] >= BATCH_S:
            self._feed()

    def restart(self) -> None:
        """A new time base (a gap, a time jump, a re-initialised filter): what is held is dropped."""
        self.core, self.rows = None, []

    def _feed(self) -> None:
        t, speed, torque = (np.array(c) for c in zip(*self.rows))
        self.rows = []
        if self.core is None:
            if t.size < 2:
                return
            self.core = LiveWaveEstimator(self.string, float(np.median(np.diff(t))))
        times, bit, tob = self.core.feed(t, speed, torque)
        for tk, wb, tb in zip(times, bit, tob):
            if math.isfinite(wb) and math.isfinite(tb):
                self.pub.publish(M.bit_joint_state(M.header(int(round(tk * 1e9))), math.nan, float(wb), float(tb)))
                self.published += 1
        if not self.lag_logged and math.isfinite(self.lag) and self.logger is not None:
            self.logger.info(f"wave relation on {self.pub.topic_name}: {self.lag:.2f} s behind the newest sample")
            self.lag_logged = True
