"""The observer node's second, delayed estimate (ROS adapter around ``core.fixed_lag``).

With the parameter ``lag`` > 0 s every filtered sample also goes to the fixed-lag smoother;
the smoothed bit state comes out ``lag`` seconds of samples later and is published on
``/drillstring/estimate/bit_smoothed`` as the live estimate is (``["bit"]``: position φt − ϕ̂s,
velocity Ω̂b, effort T̂ob), stamped with the time of the sample it is an estimate for. A filter
re-initialisation (gap, time jump) flushes the held samples, smoothed over what there is.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from drillstring_observer.core.estimation import StreamingObserver
from drillstring_observer.core.smoothing import FixedLagSmoother
from drillstring_sim.errors import DrillstringError
from drillstring_sim.ros import messages as M


class LaggedOutput:
    """Feeds the fixed-lag smoother from the node's filter and publishes what comes out."""

    def __init__(self, publisher, observer: StreamingObserver, lag: float, logger=None) -> None:
        self.pub = publisher
        self.observer = observer
        self.lag = lag
        self.logger = logger
        self.core = FixedLagSmoother(observer.design, lag) if lag > 0.0 else None
        self.top_angles: deque[tuple[int, float]] = deque()  # (stamp, φt) of the rows held
        self.bit = observer.design.system.state_names.index("bit_speed")
        self.published = 0
        self.errors = 0

    def push(self, t_ns: int, u: float, z: np.ndarray, top_angle: float) -> None:
        """The filter's estimate z for sample (t_ns, u); publishes the smoothed samples now due."""
        if self.core is None:
            return
        self.top_angles.append((t_ns, top_angle))
        try:
            rows = self.core.follow(self.observer, t_ns, u, z)
        except (DrillstringError, ValueError, np.linalg.LinAlgError) as err:
            self.errors += 1
            if self.logger is not None:
                self.logger.error(f"smoothed estimate dropped at {t_ns * 1e-9:.3f} s: {err}", throttle_duration_sec=5.0)
            self.core = FixedLagSmoother(self.observer.design, self.lag)
            self.top_angles.clear()
            return
        for t, xs in rows:
            while self.top_angles[0][0] != t:
                self.top_angles.popleft()
            angle = self.top_angles.popleft()[1]
            if np.all(np.isfinite(xs)):
                self.pub.publish(
                    M.bit_joint_state(M.header(t), angle - float(xs[0]), float(xs[self.bit]), float(xs[-1]))
                )
                self.published += 1
