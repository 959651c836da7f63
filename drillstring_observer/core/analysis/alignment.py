"""Aligning signals sampled at their own times on one base signal's time base (numbers only).

Linear interpolation for continuous signals, last-value hold for the motor voltage (a
drive holds its command); a signal farther than its gap limit from a base sample is
missing (NaN) there. ``Aligner`` does it as a log is read, chunk by chunk, with the same
values as ``align`` over the whole arrays. Times are integer nanoseconds.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from drillstring_observer.core.analysis.signals import Signals
from drillstring_observer.core.lowrate import RECORDER_SIGNALS
from drillstring_sim.errors import BagError

SIGNAL_FIELDS = (
    "surface_speed",
    "motor_current",
    "motor_voltage",
    "surface_torque",
    "bit_speed_measured",
    "bit_speed_true",
    "torque_on_bit_true",
    "weight_on_bit",
    "torque_on_bit",
    *RECORDER_SIGNALS,
)
FIELD_OF = {
    "surface_speed": "surface_speed",
    "motor_current": "motor_current",
    "motor_voltage": "motor_voltage",
    "surface_torque": "surface_torque",
    "bit_speed": "bit_speed_measured",
    "bit_speed_true": "bit_speed_true",
    "torque_on_bit_true": "torque_on_bit_true",
    "weight_on_bit": "weight_on_bit",
    "torque_on_bit": "torque_on_bit",
    **{name: name for name in RECORDER_SIGNALS},
}  # signal name -> Signals field
BACKLOG = 4  # chunks of base samples held while waiting for a lagging signal, at most

_EMPTY_T = np.zeros(0, dtype=np.int64)
_EMPTY_V = np.zeros(0)


def align(tb: np.ndarray, t: np.ndarray, v: np.ndarray, method: str, max_gap_ns: int) -> np.ndarray:
    """Values of (t, v) (t sorted) at the base times tb; NaN where the signal has no
    sample within the gap limit: max(max_gap, 2.5 × its median interval)."""
    good = np.isfinite(v)
    t, v = t[good], v[good]
    if t.size == 0:
        return np.full(tb.size, np.nan)
    limit = max(max_gap_ns, int(2.5 * np.median(np.diff(t)))) if t.size > 1 else max_gap_ns
    return align_sorted(tb, t, v, method, limit)


def align_sorted(tb: np.ndarray, t: np.ndarray, v: np.ndarray, method: str, limit: int) -> np.ndarray:
    """``align`` on finite, sorted samples with a given gap limit (ns)."""
    if t.size == 0:
        return np.full(tb.size, np.nan)
    i = np.searchsorted(t, tb, side="right")  # t[i-1] <= tb < t[i]
    has_prev = i > 0
    prev = np.where(has_prev, t[np.maximum(i - 1, 0)], 0)
    if method == "hold":
        out = np.where(has_prev, v[np.maximum(i - 1, 0)], np.nan)
        ok = has_prev & (tb - prev <= limit)
        return np.where(ok, out, np.nan)
    has_next = i < t.size
    nxt = np.where(has_next, t[np.minimum(i, t.size - 1)], 0)
    out = np.interp(tb.astype(float), t.astype(float), v)
    exact = has_prev & (prev == tb)
    ok = exact | (has_prev & has_next & (nxt - prev <= limit))
    return np.where(ok, out, np.nan)


def concat_signals(chunks: list[Signals]) -> Signals:
    """One Signals of consecutive chunks (a field None in the first is None in all)."""
    out: dict[str, Any] = {}
    for name in ("t_ns", *SIGNAL_FIELDS):
        parts = [getattr(c, name) for c in chunks]
        out[name] = None if parts[0] is None else np.concatenate(parts)
    return Signals(**out)


class Track:
    """One signal other than the base, kept sorted by time from just before the base
    samples still to be aligned: its finite samples, and its gap limit."""

    def __init__(self, name: str, max_gap_ns: int) -> None:
        self.name = name
        self.method = "hold" if name == "motor_voltage" else "linear"
        self.max_gap = max_gap_ns
        self.limit: int | None = None
        self.t = _EMPTY_T
        self.v = _EMPTY_V
        self.done = 0  # base time up to which values were handed out

    def add(self, t: np.ndarray, v: np.ndarray) -> int:
        """Take new samples; returns how many came before base times already handed out."""
        good = np.isfinite(v)
        t, v = t[good], v[good]
        if not t.size:
            return 0
        late = int(np.sum(t < self.done)) if self.done else 0
        t = np.concatenate([self.t, t])
        v = np.concatenate([self.v, v])
        if t.size > 1 and np.any(np.diff(t) < 0):
            order = np.argsort(t, kind="stable")
            t, v = t[order], v[order]
        self.t, self.v = t, v
        if self.limit is None and t.size > 1:
            # 2.5 x the median interval of the first samples (a rig's logger rate does not drift)
            self.limit = max(self.max_gap, int(2.5 * np.median(np.diff(t[:100_001]))))
        return late

    @property
    def horizon(self) -> int:
        """Base times below this have their next sample here already."""
        return int(self.t[-1]) if self.t.size else np.iinfo(np.int64).min

    def values(self, tb: np.ndarray) -> np.ndarray:
        out = align_sorted(tb, self.t, self.v, self.method, self.max_gap if self.limit is None else self.limit)
        self.advance(tb)
        return out

    def advance(self, tb: np.ndarray) -> None:
        """The base samples up to tb are aligned: drop what no later one can need."""
        if tb.size:
            self.done = max(self.done, int(tb.max()))
            keep_from = max(
                int(np.searchsorted(self.t, self.done - 2 * (self.limit or self.max_gap), side="left")) - 1, 0
            )
            if keep_from > 0:
                self.t, self.v = self.t[keep_from:], self.v[keep_from:]


class Aligner:
    """Aligns the other signals on the base signal's samples as the log is read and hands
    out chunks of ``size`` base samples: a base sample is aligned once every other signal
    has a sample after it (or the log has ended), or when more than ``BACKLOG`` chunks wait
    (a lagging signal is then missing there, as it would be beyond its gap limit).

    ``check(values)`` sees the first values of every signal that has finite ones (a unit
    check that may raise); ``missing`` is the error when the log ends without a base sample.
    It counts the ``late_samples`` it dropped and its own time (``align_s``)."""

    def __init__(
        self,
        base: str,
        has: set[str],
        max_gap_ns: int,
        size: int,
        check: Callable[[dict[str, np.ndarray]], None],
        missing: str,
    ) -> None:
        self.base = base
        self.size = size
        self.late_samples = 0
        self.align_s = 0.0
        self.check = check
        self.missing = missing
        self.tracks = {n: Track(n, max_gap_ns) for n in sorted(has) if n != base}
        self.t = _EMPTY_T
        self.v = _EMPTY_V
        # values decoded from the base's own messages (same topic, same stamps): taken as they are
        self.direct: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.unchecked = set(has)
        self.seen_base = False
        self.last_base = np.iinfo(np.int64).min

    def add(self, batch: dict[str, tuple[np.ndarray, np.ndarray]], final: bool = False) -> Iterator[Signals]:
        """Take a batch of per-signal (times, values) in log order; yield the chunks ready
        (all that is left when ``final``)."""
        tb, vb = batch.pop(self.base, (_EMPTY_T, _EMPTY_V))
        self.seen_base |= tb.size > 0
        if final and not self.seen_base:
            raise BagError(self.missing)
        for name, tr in self.tracks.items():
            t, v = batch.get(name, (_EMPTY_T, _EMPTY_V))
            same = t.size == tb.size and tb.size > 0 and np.array_equal(t, tb)
            dv, dm = self.direct.get(name, (_EMPTY_V, np.zeros(0, dtype=bool)))
            self.direct[name] = (
                np.concatenate([dv, v if same else np.full(tb.size, np.nan)]),
                np.concatenate([dm, np.full(tb.size, same)]),
            )
            self.late_samples += tr.add(t, v)
        self.t = np.concatenate([self.t, tb])
        self.v = np.concatenate([self.v, vb])
        if tb.size:
            self.last_base = max(self.last_base, int(tb.max()))
        # a signal much denser than the base (or going on after it): hand out what is ready
        # early, and keep only what base samples still to come can need
        big = any(tr.t.size > BACKLOG * self.size for tr in self.tracks.values())
        if big and not self.t.size:
            for tr in self.tracks.values():
                tr.advance(np.array([self.last_base]))
        while self.t.size:
            if final:
                n = min(self.t.size, self.size)
            else:
                ready = self._ready(big)
                if ready is None:
                    return
                n = ready
                big = big and n == self.size  # the early hand-out of a short chunk: once per batch
            yield self._emit(n)

    def _ready(self, big: bool) -> int | None:
        """How many base samples to hand out now, or None to wait for more of the log."""
        horizon = min(
            (tr.horizon for name, tr in self.tracks.items() if not self.direct[name][1][: self.size].all()),
            default=np.iinfo(np.int64).max,
        )
        ready = self.t[: self.size] < horizon
        k = ready.size if ready.all() else int(np.argmax(~ready))  # ready prefix
        if k == self.size:
            return k
        if big and k:
            return k
        if self.t.size > BACKLOG * self.size:
            return self.size
        return None

    def _emit(self, n: int) -> Signals:
        t0 = time.perf_counter()
        sig = self._align(n)
        self.align_s += time.perf_counter() - t0
        return sig

    def _align(self, n: int) -> Signals:
        tb, vb = self.t[:n], self.v[:n]
        self.t, self.v = self.t[n:], self.v[n:]
        out = {self.base: vb}
        for name, tr in self.tracks.items():
            dv, dm = self.direct[name]
            self.direct[name] = (dv[n:], dm[n:])
            dv, dm = dv[:n], dm[:n]
            if dm.all():
                out[name] = dv
                tr.advance(tb)
            else:
                out[name] = np.where(dm, dv, tr.values(tb))
        if self.unchecked:
            self.check({k: v for k, v in out.items() if k in self.unchecked})
            self.unchecked -= {k for k, v in out.items() if np.isfinite(v).any()}
        fields = {FIELD_OF[k]: v for k, v in out.items()}
        if self.base != "surface_speed":
            fields["surface_speed"] = np.full(n, np.nan)
        return Signals(t_ns=tb, **fields)
