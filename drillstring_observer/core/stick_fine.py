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

m = 1 (the sample grid) where h ≤ ``fine_fraction``·T̄ (100 Hz on every rig here).
"""

from __future__ import annotations

import math

import numpy as np


def fine_steps(h: float, period: float, cfg) -> int:
    """m: the fine rows per sample interval h [s] for stick-slip period ``period`` [s]
    (1: run on the sample grid)."""
    if not (np.isfinite(period) and period > 0 and h > 0) or cfg.fine_max <= 1:
        return 1
    return int(min(cfg.fine_max, max(1, math.ceil(h / (cfg.fine_fraction * period) - 1e-9))))


def fine_grid(u: np.ndarray, y: np.ndarray, xs_lin: np.ndarray, meas: np.ndarray | None, m: int, foh: bool):
    """(u, y, xs_lin, meas) on the fine grid of ``m`` rows per interval: (N−1)·m + 1 rows,
    sample k at row k·m; y 0 and meas False off the samples; u held or (``foh``) linear;
    xs_lin linear (its non-finite rows filled first)."""
    from drillstring_observer.core.stick_smoother import filled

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
    from drillstring_observer.core.stick_smoother import StickModel

    hit = M.fine.get(m)
    if hit is None:
        hit = M.fine[m] = StickModel(design, params, h / m, cfg, M.mean_speed, M.mean_tob)
        hit.R = M.R
        hit.Rall = hit.Rall.copy()
        hit.Rall[: M.ny, : M.ny] = M.R
        hit.every = m
    return hit
