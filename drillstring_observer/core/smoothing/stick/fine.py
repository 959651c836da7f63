"""The finer internal grid of the stick/slip-aware pass at low rates (``stick_smoother`` step 5).

On the sample grid an edge (stick entry, breakaway) can only sit on a sample, and at 10 Hz
the bit crosses the stuck threshold by 2-3 threshold widths between two samples: the
pseudo-measurements land on samples where the bit already slides. When the sample interval
h is coarser than ``fine_fraction``·T̄ (T̄ the stick-slip period found on the sample grid),
the pass runs on h_f = h/m, m = min(``fine_max``, ceil(h / (``fine_fraction``·T̄))):

- the input on the fine grid as the model has it between samples: held (voltage) or linear
  between the samples (measured surface torque, first-order hold);
- the real measurements only at the samples (every m-th fine row; ``meas`` True there), R
  the sample grid's (the torque variant's R at 10 Hz carries the model error of its rate);
- the linear smoother's estimate linearly interpolated onto the fine grid for the stuck mask
  and the start state; the pseudo-measurements at every stuck fine row;
- Φ, Q of the Kalman model over h_f (the continuous intensities unchanged), the edges moved
  by the refinement in fine rows (its windows' likelihoods over the real samples only);
- the pass's estimate taken back at the samples.

The sample grid (m = 1) is kept where it resolves the edges: where the edge jump J of the
linear estimate (``estimator_choice.edge_jump``) is within the variant's limit (1.8 current),
the regime where the pass on the samples already works (``grid_steps``), and where
h ≤ ``fine_fraction``·T̄. So 100 Hz (J ≤ 1.6 on every rig here), 50 and 20 Hz on Table 1's rig and
10 Hz on the deep well keep their estimates; 10 Hz on Table 1's rig (J 2.0-3.4) runs at m = 6.
(Without the J condition, m = 5 on the lab rig at 100 Hz, 2-3 at 50-20 Hz on Table 1's rig.)

Cost: the covariances of the rows between samples are chained row by row where stuck (the
pseudo-measurements' 2 × 2 update in closed form, ``missing_rows``) and from tables where sliding;
the measured rows are runs of one row (no schedule reuse: ``reuse_tol`` 0 on the fine model).
12.6 s per hour of 10 Hz log on top of the RTS smoother at m = 6 (current variant, one thread;
0.39 s on the sample grid): ``bench/smoother.py --quick --rate 10``. A lifted model (one step per
sample interval, m rows inside) would put it back in the closed-form runs of ``stick_passes``; not built.
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.smoothing.choice import edge_jump, jump_limit
from drillstring_observer.core.smoothing.stick.model import StickModel, filled


def fine_steps(h: float, period: float, cfg) -> int:
    """m: the fine rows per sample interval h [s] for stick-slip period ``period`` [s]
    (1: run on the sample grid)."""
    if not (np.isfinite(period) and period > 0 and h > 0) or cfg.fine_max <= 1:
        return 1
    return int(min(cfg.fine_max, max(1, math.ceil(h / (cfg.fine_fraction * period) - 1e-9))))


def grid_steps(design, h: float, bit: np.ndarray, surface: np.ndarray, stuck: np.ndarray, period: float, cfg) -> int:
    """m for a stretch: ``fine_steps`` where the samples do not resolve its edges (the edge jump
    J of ``estimator_choice`` over the variant's limit), else 1 (bit, surface (N,) rad/s: the
    linear estimate's bit speed and the measured surface speed; stuck (N,) the stuck mask)."""
    m = fine_steps(h, period, cfg)
    if m > 1 and not edge_jump(bit, surface, stuck, cfg.speed_fraction) > jump_limit(design):
        return 1
    return m


def fine_grid(u: np.ndarray, y: np.ndarray, xs_lin: np.ndarray, meas: np.ndarray | None, m: int, foh: bool):
    """(u, y, xs_lin, meas) on the fine grid of ``m`` rows per interval: (N−1)·m + 1 rows,
    sample k at row k·m; y 0 and meas False off the samples; u held or (``foh``) linear;
    xs_lin linear (its non-finite rows filled first)."""
    N = u.size
    Nf = (N - 1) * m + 1
    tf = np.arange(Nf) / m
    k = np.arange(N)
    uu = filled(u)
    uf = np.interp(tf, k, uu) if foh else uu[np.minimum(np.arange(Nf) // m, N - 1)]
    xl = filled(xs_lin)
    xf = np.column_stack([np.interp(tf, k, c) for c in xl.T])
    yf = np.zeros((Nf, y.shape[1]))
    yf[::m] = y
    mf = np.zeros(Nf, bool)
    mf[::m] = True if meas is None else np.asarray(meas, bool)
    yf[~mf] = 0.0
    return uf, yf, xf, mf


def fine_model(M, design, params, h: float, cfg, m: int):
    """The ``StickModel`` over h/m for the coarse model M (same scaling, the coarse R), cached on M."""
    hit = M.fine.get(m)
    if hit is None:
        hit = M.fine[m] = StickModel.build(design, params, h / m, cfg, M.mean_speed, M.mean_tob)
        hit.R = M.R
        hit.Rall = hit.Rall.copy()
        hit.Rall[: M.ny, : M.ny] = M.R
        hit.every = m
        hit.reuse_tol = 0.0  # its runs are one row or the rows between two samples: a lookup costs more than it saves
    return hit


def missing_rows(M, P, x: int, y: int, modes, bump: bool, Pp, Pf, K, Sy) -> np.ndarray:
    """``stick_passes._missing_run`` for the rows between the samples of a fine grid (``stick_fine``: most
    rows): the pseudo-measurements' 2 × 2 innovation covariance inverted in closed form."""
    Phi, PhiT, Hp, HpT, Rp, Q = M.Phi, M.Phi.T, M.Hp, M.Hp.T, M.Rp, M.Q
    ny = M.ny
    Sy[x:y] = np.eye(ny)
    if not modes[x:y].any():  # sliding: predictions only, P_x+j = Φʲ⁺¹·P·Φʲ⁺¹ᵀ + Σ_i≤j Φⁱ·Q·Φⁱᵀ (+ Φʲ·bump·Φʲᵀ)
        Fj, Qj, Bj = _prediction_tables(M, y - x)
        Pp[x:y] = Fj[1:] @ P @ np.swapaxes(Fj[1:], 1, 2) + Qj + (Bj if bump else 0.0)
        Pf[x:y] = Pp[x:y]
        return Pf[y - 1]
    for k, m in enumerate(modes[x:y].tolist(), start=x):
        P = Phi @ P @ PhiT + Q[m] + (M.bump if bump and k == x else 0.0)
        Pp[k] = P
        if m:
            PHt = P @ HpT
            S = Hp @ PHt + Rp
            Si = np.array([[S[1, 1], -S[0, 1]], [-S[1, 0], S[0, 0]]]) / (S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0])
            Kk = PHt @ Si
            P = P - Kk @ PHt.T
            P = 0.5 * (P + P.T)
            K[k, :, ny:] = Kk
        Pf[k] = P
    return P


def _prediction_tables(M, L: int):
    """(Φʲ for j = 0..L, Σ_i≤j Φⁱ·Q_slide·Φⁱᵀ and Φʲ·bump·Φʲᵀ for j = 0..L−1), cached on the model."""
    hit = M.__dict__.setdefault("_pred_tables", {}).get(L)
    if hit is None:
        n = M.n
        powers = [np.eye(n)]
        for _ in range(L):
            powers.append(M.Phi @ powers[-1])
        F = np.array(powers)
        FQ = F[:L] @ M.Q[0] @ np.swapaxes(F[:L], 1, 2)
        hit = M._pred_tables[L] = (F, np.cumsum(FQ, axis=0), F[:L] @ M.bump @ np.swapaxes(F[:L], 1, 2))
    return hit
