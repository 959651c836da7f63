"""The stick/slip-aware smoother: the RTS smoother told when the bit is stuck.

A Tob random walk is a poor model of a stick-slip cycle: while the bit is stuck its speed
is exactly zero and the torque-on-bit equals the string's torque, and at breakaway Tob
jumps. On a segment of uniform interval h (state x = (ϕ, Ωt, Ωb[, i], Tob), SI):

1. **Stuck intervals** from the linear RTS smoother's bit speed Ω̂b: stuck where
   Ω̂b < ``speed_fraction``·Ω̄t (Ω̄t the segment's mean surface speed); the stick-slip
   period T̄ is the median interval between the starts of those runs, and runs shorter than
   ``min_fraction``·T̄ are dropped (sliding runs as short are merged into the stuck ones).
2. **A time-varying Kalman filter** on the exact discretisation (Φ, Γ1, Γ2 of the Kalman
   design for h) with, per sample k of mode m_k ∈ {slide, stuck}:

   - Q_k = Qd(h) with the Tob walk intensity ``slide_walk``·q (sliding) or ``stuck_walk``·q
     (stuck), q the tuning's ``tob_walk``; plus σ_J² on Tob at the first sample of each stuck
     run and at the first sample after it (stick entry, breakaway), σ_J = ``jump_fraction``
     × the mean |T̂ob| of the linear pass;
   - the real measurements y_k = C·x_k + v_k, R = the tuning's;
   - at stuck samples two pseudo-measurements of value 0: Ωb = 0 (std ``pseudo_fraction``·Ω̄t)
     and Tob − k·ϕ + Cb·Ωb = 0 (std ``pseudo_fraction``·mean |T̂ob|);

   predict  x⁻_k = Φ·x_k−1 + (Γ1 − Γ2)·u_k−1 + Γ2·u_k,  P⁻_k = Φ·P_k−1·Φᵀ + Q_k;
   update   K_k = P⁻_k·H_kᵀ·(H_k·P⁻_k·H_kᵀ + R_k)⁻¹,  x_k = x⁻_k + K_k·(z_k − H_k·x⁻_k),
            P_k = (I − K_k·H_k)·P⁻_k.
3. **A time-varying RTS backward pass**: A_k = P_k·Φᵀ·(P⁻_k+1)⁻¹,
   x̂s_k = x_k + A_k·(x̂s_k+1 − x⁻_k+1).
4. **Edge refinement**: each edge (stick entry, breakaway) is moved to the candidate within
   ±D = ``shift_fraction``·T̄/h samples with the highest log-likelihood of the real
   measurements, −½·Σ(νᵀS⁻¹ν + log det S) over the 4D+2 samples around it, the filter
   restarted at the window's start from the current pass's state; then steps 2-3 again;
   the refinement is repeated ``refinements`` times.
5. **A finer internal grid at low rates** (``stick_fine``): where the samples do not resolve
   the edges (the edge jump J of ``estimator_choice`` over its limit) and h > ``fine_fraction``·T̄,
   steps 1-4 run on h/m, m = min(``fine_max``, ceil(h / (``fine_fraction``·T̄))) (T̄ found on
   the sample grid; m 6 at 10 Hz on Table 1's rig, 1 at 100 Hz), the input as the model holds it, the real
   measurements only at the samples, the linear estimate interpolated onto the fine rows for
   the stuck mask, so an edge can fall between samples; the estimate is taken back at the
   samples. Opt-in (``fine_max`` 1 by default; ``--fine-grid M`` sets it): on the current
   variant at 10 Hz it gains (0.038 against RTS 0.044 rad/s) at ~12 s per hour of log; on the
   torque variant it was no better (``bench/RESULTS.md``).

Vectorised (``stick_passes``): within a run of one mode the model is linear time-invariant,
so the covariances of each run come from the closed-form solution of its Riccati equation
around the mode's steady state (tables per mode, only the run ends chained), runs from a start
Δ_0 met before reuse the stored schedule (``stick_schedules``), and the state recursions of
steps 2-3 are banded triangular solves (BLAS ``dtbsv``); the passes equal the per-sample
recursions to ~1e-12 (``test/stick_reference.py``). In step 4 (``stick_refine``) the
covariance schedule of each shift is computed once per edge type from the edges' mean filtered
covariance at the window start of the log's first window (the stick-slip cycle repeats, so the
covariance there barely differs between cycles), with the window's whitened innovations as a
linear map of its start state, inputs and outputs; the likelihoods of all edges × shifts are
then one matrix product. Segments with irregular intervals, NaNs or without stick-slip keep
the linear smoother's estimate.

Parameters (``StickConfig``, fractions scale them to the rig): ``speed_fraction`` 0.05,
``min_fraction`` 0.04, ``slide_walk`` 0.3, ``stuck_walk`` 30, ``jump_fraction`` 0.3,
``pseudo_fraction`` 1e-3, ``shift_fraction`` 0.06, ``refinements`` 1, ``fine_fraction`` 0.005,
``fine_max`` 1 (the sample grid); tuned on voltage-step
seed 1 at 100 Hz, current variant (``bench/smoother.py`` reports the other sets). The torque
variant's defaults (``default_config``): ``slide_walk`` 0.01 and ``shift_fraction`` 0.1 at
100 Hz and finer (tuned on voltage-step seed 1, torque variant, 100 Hz), moving log-linearly
in the interval to the common defaults at 10 Hz. ``reuse_tol`` 1e-9: a run reuses a stored
covariance schedule whose Δ_0 is this close (× max|P̄|; 0: every run computed; ``stick_passes``).
Cost: ``bench/smoother.py`` and ``bench/RESULTS.md`` ("Stick/slip pass cost": 1.6 s (current) /
1.8 s (torque) per hour of 100 Hz log on top of the RTS smoother, one thread; the issue's ≤ 3 s;
on the fine grid 12.6 s per hour of 10 Hz log, current variant: ``stick_fine``).
"""

from __future__ import annotations

from dataclasses import replace
from functools import partial
from typing import cast

import numpy as np

from drillstring_observer.core.estimation import ObserverDesign
from drillstring_observer.core.smoothing.choice import Choice, choose
from drillstring_observer.core.smoothing.rts import steady
from drillstring_observer.core.smoothing.stick.fine import fine_grid, fine_model, grid_steps
from drillstring_observer.core.smoothing.stick.model import (
    StickConfig,
    StickModel,
    default_config,
    filled,
    stick_model,
    stuck_mask,
)
from drillstring_observer.core.smoothing.stick.passes import filter_states, rts_states
from drillstring_observer.core.smoothing.stick.refine import refine_edges
from drillstring_sim.core.params import DrillStringParams


def stick_smooth_segment(
    design: ObserverDesign,
    params: DrillStringParams,
    h: float,
    u: np.ndarray,
    y: np.ndarray,
    xs_lin: np.ndarray,
    P0: np.ndarray,
    cfg: StickConfig,
    model: StickModel | None = None,
    meas: np.ndarray | None = None,
) -> np.ndarray:
    """The stick/slip-aware estimate (N, n) of a uniform segment (interval h [s]) from its
    inputs u (N,), outputs y (N, ny), the linear smoother's states xs_lin (N, n) and the
    filtered covariance P0 (n × n, SI) at its first sample; xs_lin itself without stick-slip.
    ``model``: a ``StickModel`` for h to reuse (its covariance tables are cached on it);
    ``meas`` (N,) bool: the samples with the real measurement (default all; the first must
    have it; the bit speed of the others is interpolated for the stuck intervals)."""
    ib = design.system.state_names.index("bit_speed")
    st, period = stuck_mask(filled(xs_lin[:, ib]), filled(y[:, 0]), h, cfg)
    if not np.isfinite(period) or not st.any():
        return xs_lin
    s = design.system.state_scale
    M = model or stick_model(design, params, h, cfg, u, filled(y), filled(xs_lin))
    x0, P0 = xs_lin[0] / s, P0 / np.outer(s, s)
    m = grid_steps(design, h, filled(xs_lin[:, ib]), filled(y[:, 0]), st, period, cfg)
    if m > 1:  # a finer internal grid: measurements only at the samples (``stick_fine``)
        uf, yf, xl, mf = fine_grid(u, y, xs_lin, meas, m, design.input_foh)
        surf = np.interp(np.arange(xl.shape[0]) / m, np.arange(u.size), filled(y[:, 0]))
        st, period = stuck_mask(xl[:, ib], surf, h / m, cfg)
        if np.isfinite(period) and st.any():
            Mf = fine_model(M, design, params, h, cfg, m)
            return _pass(Mf, x0, uf, yf, P0, st, int(round(cfg.shift_fraction * period * m / h)), mf, cfg)[::m] * s
        return xs_lin
    return _pass(M, x0, u, y, P0, st, int(round(cfg.shift_fraction * period / h)), meas, cfg) * s


def _pass(M: StickModel, x0, u, y, P0, st, D: int, meas, cfg: StickConfig) -> np.ndarray:
    """Steps 2-4 on one grid (scaled states): refine the edges of ``st``, then filter and RTS."""
    for _ in range(cfg.refinements):
        xf, Pf, _, _, _ = filter_states(M, x0, u, y, P0, st, meas, loglik=False)
        st = refine_edges(M, st, xf, Pf, u, y, D, meas)
    xf, Pf, xp, Pp, _, A = filter_states(M, x0, u, y, P0, st, meas, loglik=False, gains=True)
    return rts_states(M, xf, Pf, xp, Pp, A)


class StickAwareSmoother:
    """The stick/slip-aware pass over a log fed in chunks, on top of an ``RtsSmoother``:
    the linear smoother's final rows are gathered into windows of ``window`` s, each run
    with ``overlap`` s of lead-in and of look-ahead whose estimates are discarded. A window
    with skipped samples or irregular intervals keeps the linear estimate."""

    def __init__(
        self,
        rts,
        params: DrillStringParams,
        cfg: StickConfig | None = None,
        window: float = 120.0,
        overlap: float = 10.0,
        choose: bool = False,
        fine_max: int = 1,
    ) -> None:
        self.rts, self.params, self.cfg = (
            rts,
            params,
            cfg,
        )  # None: default_config (with ``fine_max``) at the first window
        self.fine_max = fine_max
        self.filter = rts.filter
        self.window, self.overlap = window, overlap
        self.queue: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (t, u, y) fed, not yet out of rts
        self.buf: tuple[np.ndarray, ...] | None = None  # (t, u, y, z_lin) out of rts, not yet out of this pass
        self.lead = 0  # rows at the head of buf already handed out
        self.model: StickModel | None = None
        self.choose = choose  # auto: the pass only where estimator_choice says so
        self.choices: list[Choice] = []  # a Choice per stretch
        self.rows = [0, 0]  # rows handed out with the stick/slip-aware estimate, rows handed out

    @property
    def last_reason(self) -> np.ndarray | None:
        """Why each sample of the last ``feed`` got no estimate (0: it did)."""
        return self.rts.last_reason

    def feed(self, t_ns, u, y) -> np.ndarray:
        self.queue.append(
            (np.asarray(t_ns, np.int64), np.asarray(u, float), np.asarray(y, float).reshape(len(t_ns), -1))
        )
        return self._push(self.rts.feed(t_ns, u, y), final=False)

    def finish(self) -> np.ndarray:
        return self._push(self.rts.finish(), final=True)

    def _push(self, z: np.ndarray, final: bool) -> np.ndarray:
        t, u, y = (np.concatenate(a) for a in zip(*self.queue))
        k = z.shape[0]
        self.queue = [(t[k:], u[k:], y[k:])]
        new = (t[:k], u[:k], y[:k], z)
        self.buf = new if self.buf is None else tuple(np.concatenate(p) for p in zip(self.buf, new))
        nom = self.filter.helper.nominal
        span = int((self.window + 2 * self.overlap) * 1e9)
        outs = [np.zeros((0, z.shape[1]))]
        while True:  # one window of at most window + 2·overlap at a time: bounded memory
            t = self.buf[0]
            if t.size == 0 or nom is None or (not final and t[-1] - t[0] < span):
                return np.concatenate([*outs, self._rest()] if final else outs)
            last = final and t[-1] - t[0] <= span
            end = t.size if last else int(np.searchsorted(t, t[0] + span, side="right"))
            tw, uw, yw, zw = (a[:end] for a in self.buf)
            zs = self._window(tw, uw, yw, zw, nom)
            if last:
                self.buf = tuple(a[end:] for a in self.buf)
                outs.append(self._count(zs, self.lead, None))
                self.lead = 0
                continue
            cut = int(np.searchsorted(t[:end], t[end - 1] - int(self.overlap * 1e9)))
            outs.append(self._count(zs, self.lead, cut))
            keep = int(np.searchsorted(t, t[cut - 1] - int(self.overlap * 1e9)))
            self.lead = cut - keep
            self.buf = tuple(a[keep:] for a in self.buf)

    def _count(self, zs: np.ndarray, a: int, b: int | None) -> np.ndarray:
        """The rows a:b of a window, handed out and counted in ``rows``."""
        self.rows = [
            self.rows[0] + int(self.window_kept[a:b].sum()),
            self.rows[1] + int(np.isfinite(zs[a:b]).all(axis=1).sum()),
        ]
        return zs[a:b]

    def _rest(self) -> np.ndarray:
        buf = cast(tuple[np.ndarray, ...], self.buf)  # (_push made it)
        out = buf[3][self.lead :]
        self.rows[1] += int(np.isfinite(out).all(axis=1).sum())
        self.buf = tuple(a[:0] for a in buf)
        self.lead = 0
        return out

    def _window(self, t, u, y, z, nom) -> np.ndarray:
        """The pass over each stretch of the window with estimates at uniform intervals (the
        linear estimate kept elsewhere: skipped samples, gaps, off-nominal intervals)."""
        ok = np.isfinite(z).all(axis=1) & np.isfinite(u) & np.isfinite(y).all(axis=1)  # estimated and measured
        cuts = np.flatnonzero(np.abs(np.diff(t) * 1e-9 - nom) > self.rts.opts.jitter * nom) + 1
        out = z.copy()
        kept = self.window_kept = np.zeros(t.size, bool)  # rows with the stick/slip-aware estimate
        d = self.rts.design
        ib = d.system.state_names.index("bit_speed")
        if self.cfg is None:
            self.cfg = replace(default_config(d, nom), fine_max=self.fine_max)
        for a, b in zip(np.r_[0, cuts].tolist(), np.r_[cuts, t.size].tolist()):
            good = np.flatnonzero(ok[a:b])
            if good.size < 10:
                continue
            sl = slice(a + int(good[0]), b)  # from its first estimated sample
            uf = filled(u[sl])
            if self.model is None:  # scaled to the first stretch; its covariance tables serve every window
                if not np.isfinite(stuck_mask(filled(z[sl, ib]), filled(y[sl, 0]), nom, self.cfg)[1]):
                    continue
                self.model = stick_model(d, self.params, nom, self.cfg, uf, filled(y[sl]), filled(z[sl]))
            zl, surf = z[sl], filled(y[sl, 0])
            run = partial(
                stick_smooth_segment,
                d,
                self.params,
                nom,
                uf,
                y[sl],
                zl,
                steady(d, nom)[4],
                self.cfg,
                self.model,
                ok[sl],
            )
            st, period = stuck_mask(filled(zl[:, ib]), surf, nom, self.cfg)
            m = grid_steps(d, nom, filled(zl[:, ib]), surf, st, period, self.cfg)
            pick, zs = choose(zl, run, st, surf, self.cfg.speed_fraction, d, self.choose, m)
            self.choices.append(pick)  # the one place the choice is made (core/estimator_choice.py)
            if not pick.stick:
                continue
            out[sl] = np.where(ok[sl, None], zs, z[sl])  # rows the filter skipped stay without an estimate
            kept[sl] = ok[sl]
        return out
