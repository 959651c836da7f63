"""The rig's state beside the stick-slip class: is the string turning, is the bit on bottom.

Stick-slip classes mean something only while the string rotates: a stopped rig is neither clear nor
stuck. From the signals a log has, per sample:

* ``not rotating``: the surface speed below ``min_surface_speed`` (the detector's: below it there is
  no class), until it is back above twice that (hysteresis: a speed at the limit does not chatter);
* ``stalled``: not rotating while the top drive pushes (the motor current, or the surface torque,
  at least half the largest seen so far while rotating): a stalled top drive, where the data shows it;
* ``on bottom`` / ``off bottom``: rotating, with WOB mapped: on bottom from ``on_bottom`` (25 %) of the
  largest WOB seen so far (held two samples in a row: a single-sample spike does not raise it), off bottom below
  ``off_bottom`` (15 %) of it; the threshold thus follows the
  rig's own scale (a lab rig's 60 kg, a field string's 15 t), not a constant;
* ``rotating``: rotating, without a WOB to tell on from off bottom.

Running maxima and hysteresis carry over from chunk to chunk: any chunking gives the same states.
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.detection.phases import hysteresis

STATES = ("not rotating", "stalled", "rotating", "off bottom", "on bottom")
NOT_ROTATING, STALLED, ROTATING, OFF_BOTTOM, ON_BOTTOM = range(len(STATES))
ROTATING_STATES = (ROTATING, OFF_BOTTOM, ON_BOTTOM)
UNKNOWN = -1  # no surface speed seen yet


class RigState:
    """Per-sample rig states of a stream fed in chunks (``feed``); ``current`` the last one."""

    def __init__(
        self, min_surface_speed: float = 0.3, on_bottom: float = 0.25, off_bottom: float = 0.15, stall: float = 0.5
    ) -> None:
        self.min_speed, self.on, self.off, self.stall = min_surface_speed, on_bottom, off_bottom, stall
        self.rotating = self.bottom = self.stalled = False
        self.wob_ref = self.effort_ref = 0.0
        self.wob_last = math.nan  # the last WOB sample: the reference rises only on two in a row (no spike)
        self.current = NOT_ROTATING
        self.has_wob = False
        self.seen = False  # a surface speed was seen: before it the state is unknown (UNKNOWN, counted nowhere)

    def feed(self, surface_speed: np.ndarray, wob: np.ndarray | None = None, effort: np.ndarray | None = None):
        """The states (int8 codes of ``STATES``) of the next samples: surface speed (rad/s), WOB (any unit)
        and the drive's effort (|motor current| or |surface torque|), NaN where missing."""
        s = np.abs(np.asarray(surface_speed, dtype=float))
        n = s.size
        rot = hysteresis(s >= 2.0 * self.min_speed, s < self.min_speed, self.rotating)  # a NaN keeps the state
        out = np.where(rot, ROTATING, NOT_ROTATING).astype(np.int8)
        if n:
            self.rotating = bool(rot[-1])
        if wob is not None and np.isfinite(wob).any():
            w = np.asarray(wob, dtype=float)
            held = np.minimum(w, np.concatenate(([self.wob_last], w[:-1])))  # NaN unless both are known
            ref = np.fmax.accumulate(np.concatenate(([self.wob_ref], np.where(np.isfinite(held), held, 0.0))))[1:]
            self.wob_ref = float(ref[-1]) if n else self.wob_ref
            self.wob_last = float(w[-1]) if n else self.wob_last
            on = hysteresis(w >= self.on * ref, ~(w >= self.off * ref) & np.isfinite(w), self.bottom)
            if n:
                self.bottom = bool(on[-1])
            known = rot.copy()  # from the first WOB on (as ``step`` has it)
            if not self.has_wob:
                known[: int(np.argmax(np.isfinite(w)))] = False
            self.has_wob = True
            out[known] = np.where(on[known], ON_BOTTOM, OFF_BOTTOM)
        elif self.has_wob:
            out[rot] = ON_BOTTOM if self.bottom else OFF_BOTTOM
        if effort is not None:
            e = np.abs(np.asarray(effort, dtype=float))
            seen = np.where(rot & np.isfinite(e), e, 0.0)
            ref = np.fmax.accumulate(np.concatenate(([self.effort_ref], seen)))[1:]
            self.effort_ref = float(ref[-1]) if n else self.effort_ref
            big = (e >= self.stall * ref) & (ref > 0)
            st = hysteresis(big & ~rot, ~(e >= 0.6 * self.stall * ref) | rot, self.stalled)
            if n:
                self.stalled = bool(st[-1])
            out[st & ~rot] = STALLED
        if n:
            self.current = int(out[-1])
        if not self.seen:  # before the first surface speed nothing is known (a log of the bit speed alone)
            fin = np.isfinite(s)
            first = int(np.argmax(fin)) if fin.any() else n
            out[:first] = UNKNOWN
            self.seen = first < n
            if n:
                self.current = int(out[-1])
        return out

    def step(self, speed: float, wob: float = math.nan, effort: float | None = None) -> int:
        """The state of one more sample (the live node's): what ``feed`` gives for it."""
        s = abs(speed)
        if s < self.min_speed:
            self.rotating = False
        elif s >= 2.0 * self.min_speed:
            self.rotating = True
        rot = self.rotating
        code = ROTATING if rot else NOT_ROTATING
        if wob == wob:
            self.has_wob = True
            held = min(wob, self.wob_last) if self.wob_last == self.wob_last else math.nan
            self.wob_ref = ref = held if held > self.wob_ref else self.wob_ref
            if not wob >= self.off * ref:
                self.bottom = False
            elif wob >= self.on * ref:
                self.bottom = True
        if wob is not None:
            self.wob_last = wob
        if rot and self.has_wob:
            code = ON_BOTTOM if self.bottom else OFF_BOTTOM
        if effort is not None:
            e = abs(effort)
            if rot and e == e and e > self.effort_ref:
                self.effort_ref = e
            ref = self.effort_ref
            if rot or not e >= 0.6 * self.stall * ref:
                self.stalled = False
            elif e >= self.stall * ref and ref > 0:
                self.stalled = True
            if self.stalled:
                code = STALLED
        self.seen = self.seen or s == s
        self.current = code if self.seen else UNKNOWN
        return self.current


def state_name(code: int) -> str:
    return STATES[code] if 0 <= code < len(STATES) else ""


def durations(t_ns: np.ndarray, t_prev: int | None, gap_ns: int) -> np.ndarray:
    """Seconds each sample stands for: the interval since the one before (``t_prev`` before the first),
    none across a gap longer than ``gap_ns`` (no data there) or for a stream's first sample."""
    t = np.asarray(t_ns, dtype=np.int64)
    prev = np.concatenate(([t[0] if t_prev is None else t_prev], t[:-1])) if t.size else t
    d = (t - prev).astype(float)
    d[(d < 0) | (d > gap_ns)] = 0.0
    return d * 1e-9


def time_in(codes: np.ndarray, dur: np.ndarray) -> list[float]:
    """Seconds spent in each state (``STATES`` order)."""
    return [float(math.fsum(dur[codes == k])) for k in range(len(STATES))]
