"""The live chain: the streaming observer and detector of one configuration, fed ``LiveSample``s;
what it estimates, skips and detects (the node publishes it).

The detector runs on the estimate the analysis would choose for the rig's string (``wave.chosen_string`` of its
geometry, as ``analysis`` does offline): the lumped (two-inertia) estimate of each sample as it comes (a short
string, or no geometry), or the wave relation's (``wave_feed``), its stated lag (≥ τ) late and stamped with the
samples' own stamps: on a long string the lumped bit speed is wrong by 100-400 % of the mean speed."""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import Counter, deque
from dataclasses import replace
from enum import Enum

import numpy as np

from drillstring_observer.core.detection import Event, StreamingDetector
from drillstring_observer.core.detection.rig_state import RigState, state_name
from drillstring_observer.core.estimation import StreamingObserver, design_observer
from drillstring_observer.core.live.config import LiveConfig
from drillstring_observer.core.live.pairing import LiveSample
from drillstring_observer.core.live.wave_feed import DetectorFeed
from drillstring_sim.core.params import DrillStringParams, Geometry
from drillstring_sim.errors import DrillstringError


class Skip(str, Enum):
    """Why a live sample gave no estimate (the node's ``skipped`` counts, on /diagnostics)."""

    DESIGN_ERROR = "design_error"  # the observer refused the sample (its error is logged)
    NONFINITE = "nonfinite_estimate"  # cannot happen with finite input; never published, state reset


class LiveChain:
    """The observer (warm: its off-nominal recursions computed ahead) and the detector of ``cfg``
    on the rig ``params``. ``step`` gives the estimate of a sample (None while the observer
    settles or skips it, with ``skipped`` counting why); ``new_events`` the events not yet handed out, with
    the rig's state at their time (``rig``: the analysis's rig states, fed every sample; ``wob`` the
    latest weight on bit the node has heard, NaN before any); ``input`` what the detector runs on (module
    docstring; ``geometry`` the rig's string, None: the lumped estimate); ``geometry`` kept for the advice's plant)."""

    def __init__(self, params: DrillStringParams, cfg: LiveConfig, geometry: Geometry | None = None) -> None:
        self.params, self.cfg = params, cfg
        self.design = design_observer(params, cfg.design, cfg.poles, cfg.variant, cfg.tuning)
        self.observer = StreamingObserver(self.design, params, cfg.options, warm=True)
        self.detector = StreamingDetector(cfg.detector)
        self.input = DetectorFeed.of(geometry, cfg.variant.value, params.K, cfg.sensor_timeout)
        self.geometry = geometry
        self.bit = self.design.system.state_names.index("bit_speed")
        self.skipped: Counter[str] = Counter()
        self.last_stamp: int | None = None  # of the newest sample the observer took
        self._handed = 0
        self.rig = RigState(cfg.detector.min_surface_speed)
        self.wob = math.nan
        self._changes: deque[tuple[int, int]] = deque(maxlen=1024)  # (stamp, state) where the state changed

    def step(self, s: LiveSample) -> np.ndarray | None:
        """The estimate z of sample ``s`` (None when there is none); raises nothing for a bad
        sample: a refused one is counted and ``error`` says why."""
        self.error: str | None = None
        effort = s.y[1] if len(s.y) > 1 else s.u  # the motor current, or the surface torque
        code = self.rig.step(s.speed, self.wob, effort)
        if not self._changes or self._changes[-1][1] != code:
            self._changes.append((s.t_ns, code))
        for row in self.input.push(s):  # a long string: the wave estimate of the samples now final
            self.detector.step(row.t_ns, row.bit_speed, row.surface_speed)
        try:
            z = self.observer.step(s.t_ns, s.u, s.y)
        except (DrillstringError, ValueError, np.linalg.LinAlgError) as err:
            self.skipped[Skip.DESIGN_ERROR.value] += 1
            self.error = f"sample at {s.t_ns * 1e-9:.3f} s not estimated: {err}"
            return None
        self.last_stamp = s.t_ns
        if z is None:
            return None
        if not np.all(np.isfinite(z)):
            self.skipped[Skip.NONFINITE.value] += 1
            self.observer.reset()
            return None
        if self.input.wave is None:
            self.detector.step(s.t_ns, float(z[self.bit]), s.speed)
        return z

    def new_events(self) -> list[Event]:
        """The detector's events since the last call."""
        new = self.detector.events[self._handed :]
        self._handed = len(self.detector.events)
        stamps = [t for t, _ in self._changes]
        out = []
        for e in new:
            k = bisect_right(stamps, int(round(e.time * 1e9))) - 1
            out.append(replace(e, state=state_name(self._changes[k][1]) if k >= 0 else ""))
        return out
