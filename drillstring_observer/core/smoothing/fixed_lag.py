"""The fixed-lag smoother: the live face of the RTS smoother (``smoother``). Kalman design only.

For each filtered sample x̂_k|k of the streaming filter it waits until the newest sample is
``lag`` seconds later, then runs the RTS backward pass of ``smoother`` over the window
[k, newest] from x̂s_newest = x̂_newest|newest and hands out x̂s_k: the estimate for time
t_k, published ``lag`` later. It is the fixed-interval smoother of the log cut at the newest
sample, so it equals ``RtsSmoother`` over that window (to rounding), and tends to the full
smoother as the lag grows (the end condition fades like ρ(A)^m after m samples).

On a window whose intervals are all the nominal period the backward recursion of
``smoother.backward_observer`` (x̂s_j = A·x̂s_j+1 + G0·w_j + G1·w_j+1, w = (u, x̂_j|j)) is
linear and time-invariant, so it is unrolled once into one matrix C (n × (m+1)(1+n)):

    x̂s_k = Σ_{j=0..m} C_j · w_k+j,   C_j = A^j·G0·[j<m] + A^(j−1)·G1·[j≥1] + A^m·[0 I]·[j=m]

one product per sample: ``follow`` costs ~16-20 µs per sample at 0.5 or 1 s and 100 Hz, next to the filter's
~27 µs (``bench/fixed_lag.py``; CPU time on a loaded 2-core VM). In a window with off-nominal
intervals (a dropped sample, a burst) each uniform run between them is one such product (C of
the run's length, cached) from the run's end value, and the rows next to an off-nominal
interval are one backward step each; several rows due at once, or a window with more than
``MAX_STEPS`` off-nominal intervals, go through ``smoother.smooth_segment`` in one pass. A
sample that starts a new filter segment (a reset: gap, time jump) first flushes the held
rows of the old one, smoothed over what there is of it.

Memory: the samples of one lag (plus one: the predecessor of the next row out, whose
interval the smoother's gain needs), at most ``max_rows`` (default 4·lag/period + 16: a
burst of short intervals hands rows out earlier than the lag rather than grow).
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np

from drillstring_observer.core.estimation import ObserverDesign, ObserverOptions, StreamingObserver
from drillstring_observer.core.smoothing.rts import backward_observer, smooth_segment
from drillstring_sim.errors import ConfigError


def unrolled(design: ObserverDesign, dt: float, m: int) -> np.ndarray:
    """C (n × (m+1)(1+n)): x̂s_k = C · [w_k, …, w_k+m] (rows of w = (u, x̂|), flattened) for m
    intervals of ``dt`` s after k, from the backward step of ``smoother.backward_observer``."""
    obs = backward_observer(design, dt, dt)
    A, G0, G1 = obs.F, obs.G0, obs.G1
    n = A.shape[0]
    end = np.hstack([np.zeros((n, 1)), np.eye(n)])  # w -> x̂|
    blocks = []
    power = np.eye(n)  # A^j
    prev = None  # A^(j-1)
    for j in range(m + 1):
        c = np.zeros_like(G0)
        if j < m:
            c += power @ G0
        if j >= 1:
            c += prev @ G1
        if j == m:
            c += power @ end
        blocks.append(c)
        prev, power = power, power @ A
    return np.hstack(blocks)


MAX_STEPS = 8  # off-nominal intervals in a window beyond which smooth_segment's vectorised pass is cheaper


class _Rows:
    """The rows a ``FixedLagSmoother`` holds: stamps, the interval ending at each row (s; NaN at a
    segment's first row), whether it was off-nominal, and (u, x̂|); kept rows [head, end), rows
    [next, end) not handed out yet, ``irregular`` the last row reached over an off-nominal interval."""

    def __init__(self, n: int, cap: int) -> None:
        self.t = np.zeros(cap, np.int64)
        self.h = np.zeros(cap)
        self.off = np.zeros(cap, bool)
        self.w = np.zeros((cap, 1 + n))
        self.flat = self.w.reshape(-1)  # the same rows, flattened: a window is one slice
        self.head = self.next = self.end = 0
        self.irregular = -1  # -1: none kept


class FixedLagSmoother:
    """Filtered samples in (``push``), smoothed ones out ``lag`` seconds later, in order."""

    def __init__(self, design: ObserverDesign, lag: float, max_rows: int | None = None) -> None:
        if design.design != "kalman":
            raise ValueError(f"the fixed-lag smoother needs the kalman design, got {design.design!r}")
        if not (math.isfinite(lag) and lag >= 0.0):
            raise ValueError(f"lag must be >= 0 s, got {lag!r}")
        self.design = design
        self.lag = lag
        self.lag_ns = int(round(lag * 1e9))
        self.max_rows = max_rows
        self.nominal: float | None = None  # s: the first interval (as the filter learns it)
        self._unrolled: dict[int, np.ndarray] = {}  # window rows -> C
        self._alloc(64)
        self.fast = self.mixed = self.slow = (
            0  # rows handed out: one unrolled product / runs and steps / smooth_segment
        )
        self._resets = 0  # of the observer that ``follow`` follows
        self._t_prev: int | None = None

    def _alloc(self, cap: int) -> None:
        self.rows = _Rows(self.design.system.n, cap)

    @property
    def held(self) -> int:
        """Rows waiting to be handed out."""
        return self.rows.end - self.rows.next

    def push(self, t_ns: int, u: float, z: np.ndarray, interval: float | None) -> list[tuple[int, np.ndarray]]:
        """Add the filter's estimate z (n,) for stamp ``t_ns`` with input ``u``, reached over
        ``interval`` s (the interval the filter used; None: z starts a new segment). Returns
        the rows now due, [(stamp ns, smoothed state (n,))], oldest first."""
        out = self.flush() if interval is None else []
        if interval is not None and self.nominal is None:
            self.nominal = interval
            if self.max_rows is None:
                self.max_rows = 4 * int(math.ceil(self.lag / interval)) + 16
        self._append(t_ns, u, z, interval)
        tol = 0 if self.nominal is None else int(self.nominal * 5e8)
        due = self.rows.next
        limit = self.rows.end - (self.max_rows or 1 << 30)
        while due < self.rows.end and (self.rows.t[due] <= t_ns - self.lag_ns + tol or due < limit):
            due += 1
        if due > self.rows.next:
            out.extend(self._emit(due))
        return out

    def follow(self, observer: StreamingObserver, t_ns: int, u: float, z: np.ndarray) -> list[tuple[int, np.ndarray]]:
        """``push`` the estimate z that ``observer.step`` just returned for (t_ns, u): the
        interval it used, or a new segment when it re-initialised (any count in ``resets``)."""
        resets = observer.resets.total()
        interval = None
        if resets == self._resets and self._t_prev is not None:
            interval = observer.period((t_ns - self._t_prev) * 1e-9)
        self._resets, self._t_prev = resets, t_ns
        return self.push(t_ns, u, z, interval)

    def flush(self) -> list[tuple[int, np.ndarray]]:
        """Every held row, smoothed over the samples there are (a segment's or the stream's end)."""
        out = self._emit(self.rows.end) if self.rows.end > self.rows.next else []
        self.rows.head = self.rows.next = self.rows.end = 0
        self.rows.irregular = -1
        return out

    def _append(self, t_ns: int, u: float, z: np.ndarray, interval: float | None) -> None:
        if self.rows.end == self.rows.t.size:  # move the kept rows to the front (no overlap), or grow
            head, nxt, size = self.rows.head, self.rows.next, self.rows.end - self.rows.head
            old = (self.rows.t[head:], self.rows.h[head:], self.rows.off[head:], self.rows.w[head:])
            irregular = self.rows.irregular - head if self.rows.irregular >= head else -1
            if size * 2 > self.rows.t.size:
                self._alloc(self.rows.t.size * 2)
            self.rows.t[:size], self.rows.h[:size], self.rows.off[:size], self.rows.w[:size] = old
            self.rows.head, self.rows.next, self.rows.end, self.rows.irregular = 0, nxt - head, size, irregular
        i = self.rows.end
        self.rows.t[i] = t_ns
        self.rows.h[i] = math.nan if interval is None else interval
        self.rows.off[i] = interval is not None and interval != self.nominal
        if self.rows.off[i]:
            self.rows.irregular = i
        self.rows.w[i, 0] = u
        self.rows.w[i, 1:] = z
        self.rows.end += 1

    def _emit(self, due: int) -> list[tuple[int, np.ndarray]]:
        """Smoothed states of rows [next, due) over the window up to the newest row."""
        a, b = self.rows.next, self.rows.end
        if due == a + 1 and self.nominal is not None and np.count_nonzero(self.rows.off[a:b]) <= MAX_STEPS:
            rows = [(int(self.rows.t[a]), self._window(a, b))]
        else:  # several rows at once (a flush), or many off-nominal intervals (a burst): one pass over the window
            start = (
                a - 1 if a > self.rows.head and math.isfinite(self.rows.h[a]) else a
            )  # the predecessor sets the gain's Pf
            xs = smooth_segment(
                self.design, self.rows.h[start + 1 : b], self.rows.w[start:b, 0], self.rows.w[start:b, 1:]
            )
            rows = [(int(self.rows.t[k]), xs[k - start]) for k in range(a, due)]
            self.slow += len(rows)
        self.rows.next = due
        self.rows.head = due - 1
        return rows

    def _window(self, a: int, b: int) -> np.ndarray:
        """x̂s of row a over rows [a, b): each uniform run by its unrolled matrix, the rows whose
        intervals in or out are off-nominal by one backward step of ``backward_observer``."""
        if self.rows.irregular < a:
            self.fast += 1
            return self._run(a, b, None)
        self.mixed += 1
        off = np.flatnonzero(self.rows.off[a:b]) + a  # rows reached over an off-nominal interval
        j, x = b - 1, None  # x̂s_j (None: x̂_j|j, the end condition)
        while j > a:
            below = off[off <= j]
            s = int(below[-1]) + 1 if below.size else a  # rows s..j: a uniform run
            if s < j:
                x, j = self._run(s, j + 1, x), s
            if j > a:
                kin = (
                    self.rows.h[j - 1] if math.isfinite(self.rows.h[j - 1]) else self.rows.h[j]
                )  # a segment's first row: as smooth_segment
                obs = backward_observer(self.design, float(kin), float(self.rows.h[j]))
                end = self.rows.w[j, 1:] if x is None else x
                x = obs.F @ end + obs.G0 @ self.rows.w[j - 1] + obs.G1 @ self.rows.w[j]
                j -= 1
        return self.rows.w[a, 1:].copy() if x is None else x

    def _run(self, s: int, e: int, x: np.ndarray | None) -> np.ndarray:
        """x̂s of row s from rows [s, e) over nominal intervals, x̂s_e−1 = x (None: x̂_e−1|e−1)."""
        c = self._unrolled.get(e - s)
        if c is None:
            c = self._unrolled[e - s] = unrolled(self.design, cast(float, self.nominal), e - s - 1)
        nw = self.rows.w.shape[1]
        v = self.rows.flat[s * nw : e * nw]
        if x is not None:
            v = v.copy()
            v[nw * (e - s - 1) + 1 :] = x
        return c @ v


def fixed_lag_run(
    design: ObserverDesign,
    params,
    t_ns: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    lag: float,
    options: ObserverOptions | None = None,
) -> np.ndarray:
    """The live node's two estimates over a log, sample by sample: the streaming filter and
    this smoother behind it; the smoothed states (N, n) at their own stamps' rows (NaN where
    the filter skipped a sample), the last ``lag`` seconds flushed at the end of the log."""
    obs = StreamingObserver(design, params, options)
    fl = FixedLagSmoother(design, lag)
    row: dict[int, int] = {}  # stamp ns -> its row
    out = np.full((t_ns.size, design.system.n), np.nan)

    def take(rows):
        for t, xs in rows:
            out[row.pop(t)] = xs

    for k in range(t_ns.size):
        t, uk = int(t_ns[k]), float(u[k])
        z = obs.step(t, uk, y[k])
        if z is not None:
            row[t] = k
            take(fl.follow(obs, t, uk, z))
    take(fl.flush())
    return out


def check_lag(lag: float, design: str) -> None:
    """Refuse a lag the fixed-lag smoother cannot serve (ConfigError naming the parameter): it
    needs the Kalman design's covariances."""
    if lag > 0.0 and design != "kalman":
        raise ConfigError(
            f"lag {lag:g} s needs design 'kalman' (the smoother uses its covariances), got design {design!r}"
        )
