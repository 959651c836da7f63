"""The observer over arrays (a log, whole or in chunks): ``BatchObserver`` and ``run``.

The same rules as ``StreamingObserver.step`` (``classify`` decides which samples are
used and where a segment restarts, exactly as ``step`` would), with the recursion over
each run of equal intervals solved by ``linear_run`` instead of sample by sample.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import cast

import numpy as np

from drillstring_observer.core.estimation.design import ObserverDesign
from drillstring_observer.core.estimation.linear_run import run_linear
from drillstring_observer.core.estimation.observer import (
    MIN_INTERVAL_NS,
    ObserverOptions,
    StreamingObserver,
    initial_state,
    off_nominal_array,
    quantise_us,
    variant_of,
)
from drillstring_sim.core.params import DrillStringParams

# why a sample got no estimate: ``BatchResult.reason`` holds indexes into this tuple
SKIP_REASONS = ("", "nonfinite", "out_of_range", "duplicate", "out_of_order")
NONFINITE, OUT_OF_RANGE, DUPLICATE, OUT_OF_ORDER = 1, 2, 3, 4


@dataclass
class BatchResult:
    """Estimates for every input sample (NaN rows where a sample was skipped)."""

    z: np.ndarray  # (N, n)
    accepted: np.ndarray  # (N,) bool
    skipped: Counter
    resets: Counter
    state_names: tuple[str, ...]
    reason: np.ndarray | None = None  # (N,) int8: SKIP_REASONS index, 0 where the sample was used


_CHUNK = 1 << 20


def _steps(tv: np.ndarray) -> tuple[int, int]:
    """(smallest, largest) interval of the stamps, in chunks (no full-length diff array)."""
    lo_min, hi_max = np.iinfo(np.int64).max, np.iinfo(np.int64).min
    for lo in range(0, tv.size - 1, _CHUNK):
        d = np.diff(tv[lo : lo + _CHUNK + 1])
        lo_min, hi_max = min(lo_min, int(d.min())), max(hi_max, int(d.max()))
    return lo_min, hi_max


def _gaps(tv: np.ndarray, tmo: int) -> np.ndarray:
    """Indices i where tv[i+1] − tv[i] > tmo."""
    parts = [np.flatnonzero(np.diff(tv[lo : lo + _CHUNK + 1]) > tmo) + lo for lo in range(0, tv.size - 1, _CHUNK)]
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)


def _classify_each(
    t_ns: np.ndarray,
    idx: np.ndarray,
    tmo: int,
    accepted: np.ndarray,
    starts: np.ndarray,
    skipped: Counter,
    resets: Counter,
    reason: np.ndarray | None = None,
) -> None:
    """``classify`` sample by sample (stamps with duplicates or out of order); ``reason``
    (if given) gets DUPLICATE or OUT_OF_ORDER at the samples skipped."""
    prev = None
    for i, t in zip(idx.tolist(), t_ns[idx].tolist()):
        if prev is not None:
            dd = t - prev
            if 0 <= dd < MIN_INTERVAL_NS:
                skipped["duplicate"] += 1
                if reason is not None:
                    reason[i] = DUPLICATE
                continue
            if dd < 0 and -dd <= tmo:
                skipped["out_of_order"] += 1
                if reason is not None:
                    reason[i] = OUT_OF_ORDER
                continue
            if abs(dd) > tmo:
                resets["gap" if dd > 0 else "time_jump_back"] += 1
                starts[i] = True
        else:
            resets["start"] += 1
            starts[i] = True
        accepted[i] = True
        prev = t


def classify(
    t_ns: np.ndarray, ok: np.ndarray, timeout: float, reason: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, Counter, Counter]:
    """Which samples are used and which start a new segment, exactly as ``step`` decides
    (``reason``, if given, marks the samples skipped for their stamps)."""
    n = t_ns.size
    accepted = np.zeros(n, dtype=bool)
    starts = np.zeros(n, dtype=bool)
    skipped: Counter[str] = Counter()
    resets: Counter[str] = Counter()
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return accepted, starts, skipped, resets
    tv = t_ns if idx.size == n else t_ns[idx]
    tmo = int(timeout * 1e9)
    steps = _steps(tv)
    if steps[0] >= MIN_INTERVAL_NS:
        accepted[idx] = True
        starts[idx[0]] = True
        gap = _gaps(tv, tmo) + 1 if steps[1] > tmo else np.zeros(0, dtype=np.int64)
        starts[idx[gap]] = True
        resets["start"] += 1
        if gap.size:
            resets["gap"] += int(gap.size)
        return accepted, starts, skipped, resets
    _classify_each(t_ns, idx, tmo, accepted, starts, skipped, resets, reason)
    return accepted, starts, skipped, resets


class BatchObserver:
    """The batch observer over a log fed in chunks: the state, the nominal period and the
    counts carry from one chunk to the next, so any chunking gives the same estimates as
    one whole-array ``run`` (and as ``StreamingObserver.step``)."""

    def __init__(
        self, design: ObserverDesign, params: DrillStringParams, options: ObserverOptions | None = None
    ) -> None:
        self.design = design
        self.params = params
        self.opts = options or ObserverOptions()
        self.variant = variant_of(design)
        self.helper = StreamingObserver(design, params, ObserverOptions(sample_period=None, jitter=self.opts.jitter))
        self.helper.nominal = None if self.opts.sample_period is None else quantise_us(self.opts.sample_period)
        self.prev: tuple[int, float, np.ndarray, np.ndarray] | None = None  # last accepted (t, u, y, z)
        self.skipped: Counter[str] = Counter()
        self.resets: Counter[str] = Counter()
        self.accepted = 0

    def _usable(self, u: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Finite and plausible samples (the others counted as skipped), and the reason
        array (NONFINITE, OUT_OF_RANGE where not usable)."""
        finite = np.isfinite(u) & np.all(np.isfinite(y), axis=1)
        with np.errstate(invalid="ignore"):
            plausible = self.opts.limits.ok_array(self.variant, u, y)
        self.skipped["nonfinite"] += int(np.sum(~finite))
        self.skipped["out_of_range"] += int(np.sum(finite & ~plausible))
        reason = np.where(finite, np.where(plausible, 0, OUT_OF_RANGE), NONFINITE).astype(np.int8)
        return finite & plausible, reason

    def feed(self, t_ns: np.ndarray, u: np.ndarray, y: np.ndarray) -> BatchResult:
        """Estimates for the next samples: stamps (N,) int ns, input (N,), outputs (N, ny)."""
        design = self.design
        t_ns = np.asarray(t_ns, dtype=np.int64)
        u = np.asarray(u, dtype=float)
        y = np.asarray(y, dtype=float).reshape(t_ns.size, -1)
        n_new = t_ns.size
        ok, reason = self._usable(u, y)
        prev = self.prev
        if prev is not None:  # the last accepted sample leads the chunk: the recursion goes on from it
            t_ns = np.concatenate(([prev[0]], t_ns))
            u = np.concatenate(([prev[1]], u))
            y = np.concatenate((prev[2][None, :], y))
            ok = np.concatenate(([True], ok))
            reason = np.concatenate(([0], reason)).astype(np.int8)
        accepted, starts, skipped, resets = classify(t_ns, ok, self.opts.timeout, reason)
        if prev is not None:
            resets["start"] -= 1
            starts[0] = False
        self.skipped.update(skipped)
        self.resets.update(resets)
        idx = np.flatnonzero(accepted)
        names = design.system.state_names
        lead = 0 if prev is None else 1
        z = np.full((n_new, design.system.n), np.nan)
        acc_new = accepted[lead:]
        reason = reason[lead:]
        self.accepted += int(acc_new.sum())
        if idx.size == lead:
            return BatchResult(z, acc_new, +self.skipped, +self.resets, names, reason)
        everything = idx.size == t_ns.size
        uu = u if everything else u[idx]
        yy = y if everything else y[idx]
        tv = t_ns if everything else t_ns[idx]
        zz = self._estimate(tv, uu, yy, starts[idx])
        last = idx[-1]
        self.prev = (int(t_ns[last]), float(u[last]), y[last].copy(), zz[-1].copy())
        if everything and lead == 0:
            z = zz
        else:
            z[idx[lead:] - lead] = zz[lead:]
        return BatchResult(z, acc_new, +self.skipped, +self.resets, names, reason)

    def _estimate(self, tv: np.ndarray, uu: np.ndarray, yy: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Estimates of the accepted samples (stamps, inputs, outputs; segment starts), the
        first one the carried sample when a chunk goes on from the last."""
        design, params, prev = self.design, self.params, self.prev
        seg_start = np.flatnonzero(starts)
        if prev is not None and (seg_start.size == 0 or seg_start[0] != 0):
            seg_start = np.concatenate(([0], seg_start))
        seg_end = np.append(seg_start[1:], tv.size)
        zz = np.empty((tv.size, design.system.n))
        for a, b in zip(seg_start.tolist(), seg_end.tolist()):
            zz[a] = prev[3] if (a == 0 and prev is not None) else initial_state(design, params, uu[a], yy[a])
            if b - a >= 2:
                self._segment(tv[a:b], uu[a:b], yy[a:b], zz[a:b])
        return zz

    def _segment(self, tv: np.ndarray, uu: np.ndarray, yy: np.ndarray, zz: np.ndarray) -> None:
        """The recursion over one segment (no reset inside), from zz[0], into zz[1:]: one
        run per stretch of equal (snapped) intervals."""
        design, jitter = self.design, self.opts.jitter
        scale = design.system.state_scale
        helper = self.helper
        if helper.nominal is None:
            helper.period(float(tv[1] - tv[0]) * 1e-9)
        nom = cast(float, helper.nominal)  # (set just above if it was not)
        first = int(tv[1] - tv[0])
        if abs(first * 1e-9 - nom) <= jitter * nom and _steps(tv) == (first, first):  # uniform: one run
            run_linear(design.discrete(nom), scale, zz[0], uu, yy, out=zz[1:])
            return
        dts = np.diff(tv) * 1e-9
        snap = np.abs(dts - nom) <= jitter * nom
        used = np.where(snap, nom, dts)
        if not snap.all():
            used[~snap] = off_nominal_array(dts[~snap], nom)
        keys = np.round(used * 1e6).astype(np.int64)
        change = np.flatnonzero(np.diff(keys)) + 1
        run_starts = np.concatenate(([0], change))
        run_ends = np.append(change, keys.size)
        for ra, rb in zip(run_starts.tolist(), run_ends.tolist()):
            obs = design.discrete(float(used[ra]))
            run_linear(obs, scale, zz[ra], uu[ra : rb + 1], yy[ra : rb + 1], out=zz[ra + 1 : rb + 1])


def run(
    design: ObserverDesign,
    params: DrillStringParams,
    t_ns: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    options: ObserverOptions | None = None,
) -> BatchResult:
    """The observer over whole arrays: stamps (N,) int ns, input (N,), outputs (N, ny)."""
    return BatchObserver(design, params, options).feed(t_ns, u, y)
