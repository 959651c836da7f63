"""The observer node's wave-relation estimate for a long string (ROS adapter around ``core.live.wave_feed``).

When the node's ``params_file`` gives the string's ``geometry:`` and its torsional travel time τ is more than
``wave.LUMPED_SHARE`` of its period (``wave.choose_estimator``, the analysis's rule), every sample also goes to the
core's ``WaveFeed`` (in the ``LiveChain``, whose stick-slip detector then runs on it); its estimate of the bit speed
and torque-on-bit comes out ``lag`` seconds later (τ plus the smoothing's half-widths, fixed from the first
periods' noise; handed over in batches of ``wave_feed.BATCH_S`` of stream time) and is published on
``/drillstring/estimate/bit_wave`` (``["bit"]``: velocity Ω̂b, effort T̂ob, position NaN), stamped with the stamp
of the sample it is an estimate for. A stamp gap longer than the sensor timeout, or a jump back, starts a new
estimator: the relation needs a uniform time base.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from drillstring_observer.core.live import WaveFeed, WaveRow
from drillstring_sim.ros import messages as M


class WaveOutput:
    """Publishes the rows of the chain's ``WaveFeed`` (``publish`` after each sample)."""

    def __init__(self, publisher, feed: WaveFeed, logger=None) -> None:
        self.pub, self.feed, self.logger = publisher, feed, logger
        self.published = 0
        self.lag_logged = False

    @property
    def lag(self) -> float:
        """The estimate's delay [s] (NaN until the smoothing is fixed)."""
        return self.feed.lag

    def publish(self, rows: Iterable[WaveRow]) -> None:
        for r in rows:
            self.pub.publish(M.bit_joint_state(M.header(r.t_ns), math.nan, r.bit_speed, r.torque_on_bit))
            self.published += 1
        if not self.lag_logged and math.isfinite(self.lag) and self.logger is not None:
            self.logger.info(
                f"wave relation on {self.pub.topic_name}: {self.lag:.2f} s behind the newest sample; the stick-slip "
                "detector runs on it"
            )
            self.lag_logged = True
