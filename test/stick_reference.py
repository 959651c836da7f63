"""Per-sample reference of the stick/slip-aware passes (the straightforward loops the
vectorised ``core/stick_passes.py`` must equal)."""

from __future__ import annotations

import numpy as np


def _update(x, P, z, H, R):
    """Batched Kalman update: x (B, n), P (B, n, n), z (B, m), H (m, n), R (m, m)."""
    S = H @ P @ H.T + R
    PHt = P @ H.T
    K = np.linalg.solve(S, np.swapaxes(PHt, 1, 2))  # (B, m, n) = Kᵀ
    nu = z - x @ H.T
    x = x + np.einsum("bmn,bm->bn", K, nu)
    P = P - np.swapaxes(K, 1, 2) @ np.swapaxes(PHt, 1, 2)
    return x, 0.5 * (P + np.swapaxes(P, 1, 2)), nu, S


def _loglik(nu, S):
    sol = np.linalg.solve(S, nu[..., None])[..., 0]
    return -0.5 * (np.einsum("bm,bm->b", nu, sol) + np.linalg.slogdet(S)[1])


def filter_pass(M, x0, P0, u, y, modes, bumps, store=True, meas=None):
    """The time-varying filter over samples 1..N−1 from (x0, P0) at sample 0, batched over
    B candidate mode sequences: x0 (B, n), P0 (B, n, n), u (N,), y (N, ny) scaled states,
    modes/bumps (B, N) bool; u (B, N) and y (B, N, ny) per candidate. Returns (filtered x, P, predicted x, P when
    ``store``; loglik (B,))."""
    B, N = modes.shape
    x, P = x0.copy(), P0.copy()
    ll = np.zeros(B)
    out = (
        (np.empty((N, B, M.n)), np.empty((N, B, M.n, M.n)), np.empty((N, B, M.n)), np.empty((N, B, M.n, M.n)))
        if store
        else None
    )
    if store:
        out[0][0], out[1][0], out[2][0], out[3][0] = x, P, x, P
    Q0, Q1 = M.Q
    for k in range(1, N):
        x = x @ M.Phi.T + (M.Ga * u[:, k - 1, None] + M.Gb * u[:, k, None])
        m = modes[:, k]
        Q = np.where(m[:, None, None], Q1, Q0) + bumps[:, k, None, None] * M.bump
        P = M.Phi @ P @ M.Phi.T + Q
        if store:
            out[2][k], out[3][k] = x, P
        if meas is None or meas[k]:  # a sample without the real measurement: prediction only
            x, P, nu, S = _update(x, P, y[:, k], M.C, M.R)
            ll += _loglik(nu, S)
        if m.any():
            xs, Ps, _, _ = _update(x[m], P[m], np.zeros((int(m.sum()), 2)), M.Hp, M.Rp)
            x[m], P[m] = xs, Ps
        if store:
            out[0][k], out[1][k] = x, P
    return out, ll


def rts_pass(M, xf, Pf, xp, Pp):
    """The time-varying RTS backward pass (B = 1): smoothed states (N, n), scaled."""
    xf, Pf, xp, Pp = xf[:, 0], Pf[:, 0], xp[:, 0], Pp[:, 0]
    A = np.swapaxes(np.linalg.solve(Pp[1:], M.Phi @ Pf[:-1]), 1, 2)  # Aᵀ = Pp⁻¹·Φ·Pf
    xs = np.empty_like(xf)
    xs[-1] = xf[-1]
    for k in range(xf.shape[0] - 2, -1, -1):
        xs[k] = xf[k] + A[k] @ (xs[k + 1] - xp[k + 1])
    return xs


def bumps(st: np.ndarray) -> np.ndarray:
    """The samples with a Tob variance bump: each stick entry and each breakaway, (B, N)."""
    b = np.zeros_like(st)
    b[:, 1:] = st[:, 1:] != st[:, :-1]
    return b


def window_loglik(M, P0, modes, x0, u, y, meas=None):
    """Log-likelihood (E, C) of the real measurements of E windows (x0 (E, n), u (E, W),
    y (E, W, ny)) under C candidate mode patterns (C, W), all from the filtered covariance
    P0 at the window start: the per-sample filter, loops over shifts and steps; ``meas``
    (W,) bool: the rows with the real measurement (default all)."""
    C, W = modes.shape
    E = x0.shape[0]
    ll = np.zeros((E, C))
    bumps = np.zeros_like(modes)
    bumps[:, 1:] = modes[:, 1:] != modes[:, :-1]
    for c in range(C):
        x, P = x0.copy(), np.repeat(P0[None], E, axis=0)
        for k in range(1, W):
            x = x @ M.Phi.T + (M.Ga * u[:, k - 1, None] + M.Gb * u[:, k, None])
            P = M.Phi @ P @ M.Phi.T + M.Q[int(modes[c, k])] + bumps[c, k] * M.bump
            if meas is None or meas[k]:
                x, P, nu, S = _update(x, P, y[:, k], M.C, M.R)
                ll[:, c] += _loglik(nu, S)
            if modes[c, k]:
                x, P, _, _ = _update(x, P, np.zeros((E, 2)), M.Hp, M.Rp)
    return ll
