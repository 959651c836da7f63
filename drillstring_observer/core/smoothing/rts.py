"""The fixed-interval Rauch–Tung–Striebel smoother over a log (the third face of the
observer, next to streaming ``step`` and batch ``run``): estimates that use the samples
after each instant as well as those before it. Kalman design only.

Forward pass: the batch Kalman filter (``BatchObserver``: the same estimates as the live
node), x̂_k|k, with the steady-state covariances of the interval that ends at each sample:
for a sample reached over the interval h (the nominal period, or an off-nominal interval
on the filter's grid), P_k|k = Pf(h), P_k+1|k = Pp(h') from the DARE of the discretised
model for h (``kalman_steady``). On a uniform log every covariance is the steady state,
so the filter is the steady-state Kalman filter; only where intervals differ do they vary.

Backward pass (per segment: a gap longer than the timeout starts a new one, as in the
filter), from x̂s_N−1 = x̂_N−1|N−1:

    A_k   = Pf(h_k) · Φ(h_k+1)ᵀ · Pp(h_k+1)⁻¹
    x̂s_k = x̂_k|k + A_k · (x̂s_k+1 − Φ(h_k+1)·x̂_k|k − Γ1·u_k − Γ2·(u_k+1 − u_k))

with h_k the interval that ends at sample k. On a run where h_k = h_k+1 the gain is
constant and the recursion is linear and time-invariant: x̂s_k = A·x̂s_k+1 + b_k, run
backwards with a first-order recursion per mode on the modal form of A (``linear_run.run_real``: the drive and
the output as real matrix products in cache-sized blocks, 2-8x cheaper than the filter's
complex products, equal to them to ~1e-15 of each state's range), as the filter runs
forwards; a segment of uniform intervals goes straight to one run, without gathering rows.
Rows skipped by the filter (NaN, duplicates, ...) stay NaN.

Streaming (``RtsSmoother.feed``): the backward pass of every chunk starts at the newest
sample and runs over the samples held back; the rows older than ``lag`` seconds behind
the newest are final and handed out. The influence of the end condition decays like
ρ(A)^m after m samples: the default lag is the time for ρ^m ≤ 1e-10 (so chunked equals
whole to ~1e-10 relative), bounded to [1, 600] s. Memory: the lag plus one chunk.
"""

from __future__ import annotations

import math
from typing import cast
from weakref import WeakKeyDictionary

import numpy as np

from drillstring_observer.core.estimation import (
    BatchObserver,
    DiscreteObserver,
    ObserverDesign,
    ObserverOptions,
    kalman_steady,
    off_nominal_array,
    run_real,
)
from drillstring_sim.core.params import DrillStringParams

LAG_TOL = 1e-10
LAG_RANGE = (1.0, 600.0)  # s

_STEADY: WeakKeyDictionary[DiscreteObserver, tuple] = WeakKeyDictionary()
_BACK: WeakKeyDictionary[DiscreteObserver, dict] = WeakKeyDictionary()


def steady(design: ObserverDesign, dt: float) -> tuple:
    """(Φ, (Γ1, Γ2), L, Pp, Pf) of the Kalman design for ``dt``, cached with its recursion."""
    obs = design.discrete(dt)
    hit = _STEADY.get(obs)
    if hit is None:
        hit = _STEADY[obs] = kalman_steady(design, obs.dt)
    return hit


def rts_gain(design: ObserverDesign, dt_in: float, dt_out: float) -> np.ndarray:
    """A = Pf(dt_in)·Φ(dt_out)ᵀ·Pp(dt_out)⁻¹ (n × n), computed in scaled coordinates."""
    s = design.system.state_scale
    Pf = steady(design, dt_in)[4] / np.outer(s, s)
    Phi, _, _, Pp, _ = steady(design, dt_out)
    Phis = Phi / s[:, None] * s[None, :]
    As = np.linalg.solve(Pp / np.outer(s, s), Phis @ Pf).T
    return As * s[:, None] / s[None, :]


def backward_observer(design: ObserverDesign, dt_in: float, dt_out: float) -> DiscreteObserver:
    """The backward step x̂s_k = A·x̂s_k+1 + b_k in the filter form of ``linear_run``:
    reversed time, w_j = (u_k, x̂_k|k), so F = A, G0 = [−A(Γ1−Γ2), I − AΦ], G1 = [−AΓ2, 0]."""
    fwd = design.discrete(dt_out)
    table = _BACK.setdefault(fwd, {})
    key = int(round(dt_in * 1e6))
    hit = table.get(key)
    if hit is None:
        Phi, (G1, G2), _, _, _ = steady(design, dt_out)
        A = rts_gain(design, dt_in, dt_out)
        n = A.shape[0]
        g0 = np.hstack([-A @ (G1 - G2), np.eye(n) - A @ Phi])
        g1 = np.hstack([-A @ G2, np.zeros((n, n))])
        hit = table[key] = DiscreteObserver(fwd.dt, A, g1, g0)
    return hit


def snapped_intervals(tv: np.ndarray, nominal: float, jitter: float) -> np.ndarray:
    """The interval (s) the filter uses between consecutive stamps of a segment (N−1,):
    the nominal period within ``jitter``, else the off-nominal grid (as ``BatchObserver``)."""
    dts = np.diff(tv) * 1e-9
    snap = np.abs(dts - nominal) <= jitter * nominal
    used = np.where(snap, nominal, dts)
    if not snap.all():
        used[~snap] = off_nominal_array(dts[~snap], nominal)
    return used


def smooth_segment(
    design: ObserverDesign, used: np.ndarray, u: np.ndarray, xf: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """The backward pass over one segment: intervals ``used`` (N−1,) s, inputs u (N,),
    filtered states xf (N, n); the smoothed states (N, n), into ``out`` when given."""
    N = xf.shape[0]
    if out is None:
        out = np.empty_like(xf)
    out[-1] = xf[-1]
    if N < 2:
        return out
    kout = np.round(used * 1e6).astype(np.int64)  # interval k -> k+1
    kin = np.concatenate((kout[:1], kout[:-1]))  # interval ending at k
    change = np.flatnonzero((np.diff(kin) != 0) | (np.diff(kout) != 0)) + 1
    starts = np.concatenate(([0], change)).tolist()
    ends = np.append(change, N - 1).tolist()
    scale = design.system.state_scale
    for ga, gb in zip(reversed(starts), reversed(ends)):
        obs = backward_observer(design, kin[ga] * 1e-6, kout[ga] * 1e-6)
        run_real(obs, scale, out[gb], u[ga : gb + 1][::-1], xf[ga : gb + 1][::-1], out=out[ga:gb][::-1])
    return out


def smooth_uniform(design: ObserverDesign, h: float, u: np.ndarray, xf: np.ndarray) -> np.ndarray:
    """``smooth_segment`` of a segment whose intervals are all ``h``: one backward run."""
    out = np.empty_like(xf)
    out[-1] = xf[-1]
    if xf.shape[0] > 1:
        obs = backward_observer(design, h, h)
        run_real(obs, design.system.state_scale, out[-1], u[::-1], xf[::-1], out=out[:-1][::-1])
    return out


def default_lag(design: ObserverDesign, nominal: float) -> float:
    """Seconds of samples the backward pass needs behind a chunk's end: ρ(A)^m ≤ LAG_TOL."""
    rho = float(np.max(np.abs(np.linalg.eigvals(rts_gain(design, nominal, nominal)))))
    lag = nominal * math.log(LAG_TOL) / math.log(rho) if 0.0 < rho < 1.0 else LAG_RANGE[1]
    return min(max(lag, LAG_RANGE[0]), LAG_RANGE[1])


class RtsSmoother:
    """The RTS smoother over a log fed in chunks. ``feed`` returns the smoothed states of
    the oldest rows held back (in input order, NaN where the filter skipped a sample);
    ``finish`` those of the rest. Rows out = rows in, in order, whatever the chunking."""

    def __init__(
        self,
        design: ObserverDesign,
        params: DrillStringParams,
        options: ObserverOptions | None = None,
        lag: float | None = None,
    ) -> None:
        self.design = design
        self.filter = BatchObserver(design, params, options)
        self.opts = self.filter.opts
        self.lag = lag
        n = design.system.n
        self.t = np.zeros(0, np.int64)
        self.u = np.zeros(0)
        self.xf = np.zeros((0, n))
        self.start = np.zeros(0, bool)
        self.prev_t: int | None = None  # last accepted stamp

    def feed(self, t_ns: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Smoothed states (M, n) of the next M rows: stamps (N,) ns, input (N,), outputs (N, ny)."""
        t_ns = np.asarray(t_ns, dtype=np.int64)
        res = self.filter.feed(t_ns, u, y)
        self.last_reason = res.reason  # why each of these samples got no estimate (0: it did)
        acc = res.accepted
        start = np.zeros(t_ns.size, bool)
        ta = t_ns[acc]
        if ta.size:
            prev = np.concatenate(([self.prev_t if self.prev_t is not None else ta[0]], ta[:-1]))
            s = np.abs(ta - prev) > int(self.opts.timeout * 1e9)
            if self.prev_t is None:
                s[0] = True
            start[np.flatnonzero(acc)[s]] = True
            self.prev_t = int(ta[-1])
        self.t = np.concatenate((self.t, t_ns))
        self.u = np.concatenate((self.u, np.asarray(u, dtype=float)))
        self.xf = np.concatenate((self.xf, res.z))
        self.start = np.concatenate((self.start, start))
        if self.lag is None and self.filter.helper.nominal is not None:
            self.lag = default_lag(self.design, self.filter.helper.nominal)
        return self._emit(final=False)

    def finish(self) -> np.ndarray:
        """Smoothed states of every row still held back."""
        return self._emit(final=True)

    def _emit(self, final: bool) -> np.ndarray:
        fin = np.isfinite(self.xf[:, 0])
        every = bool(fin.all())
        acc = np.arange(fin.size) if every else np.flatnonzero(fin)
        if acc.size == 0:
            cut = self.t.size if final or self.prev_t is None else 0
            return self._take(cut, np.full((cut, self.xf.shape[1]), np.nan))
        seg = np.flatnonzero(self.start[acc])
        if seg.size == 0 or seg[0] != 0:
            seg = np.concatenate(([0], seg))
        if final:
            cut = self.t.size
        elif self.lag is None:
            cut = 0
        else:
            last = acc[seg[-1] :]
            late = np.flatnonzero(self.t[last] > self.t[acc[-1]] - int(self.lag * 1e9))
            cut = int(last[late[0]])
        if every and seg.size == 1:  # one segment, every row estimated: no gathering, no NaN fill
            return self._take(cut, self._segment(slice(0, fin.size))[:cut])
        z = np.full((cut, self.xf.shape[1]), np.nan)
        for a, b in zip(seg.tolist(), np.append(seg[1:], acc.size).tolist()):
            rows = acc[a:b]
            if rows[0] >= cut:
                break
            xs = self._segment(slice(rows[0], rows[-1] + 1) if rows[-1] - rows[0] == b - a - 1 else rows)
            keep = rows < cut
            z[rows[keep]] = xs[keep]
        return self._take(cut, z)

    def _segment(self, rows: slice | np.ndarray) -> np.ndarray:
        """The smoothed states of one segment's rows (a slice when they are contiguous)."""
        t, u, xf = self.t[rows], self.u[rows], self.xf[rows]
        nom = cast(float, self.filter.helper.nominal)  # (set by the filter's first interval)
        steps = np.diff(t)
        if steps.size and steps.min() == steps.max() and abs(steps[0] * 1e-9 - nom) <= self.opts.jitter * nom:
            return smooth_uniform(self.design, nom, u, xf)  # every interval the nominal one
        return smooth_segment(self.design, snapped_intervals(t, nom, self.opts.jitter), u, xf)

    def _take(self, cut: int, z: np.ndarray) -> np.ndarray:
        self.t, self.u, self.xf, self.start = self.t[cut:], self.u[cut:], self.xf[cut:], self.start[cut:]
        return z
