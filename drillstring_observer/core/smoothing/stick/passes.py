"""Vectorised passes of the stick/slip-aware smoother (``stick_smoother``): a time-varying
Kalman filter and RTS pass over a mode sequence, with no per-sample Python.

**Covariances, per run of one mode.** Within a run of mode m the model is linear and
time-invariant (Φ, Q_m, H_m, R_m), so the Riccati difference equation of the predicted
covariance has the closed-form solution around its steady state P̄_m (DARE):

    P⁻_a+j = P̄_m + Δ_j,   Δ_j = F̄ʲ·Δ_0·(I + W_j·Δ_0)⁻¹·F̄ʲᵀ,
    F̄ = Φ − K̄·H,   K̄ = Φ·P̄·Hᵀ·S̄⁻¹,   S̄ = H·P̄·Hᵀ + R,   W_j = Σ_{i<j} F̄ⁱᵀ·Hᵀ·S̄⁻¹·H·F̄ⁱ,

with Δ_0 = Φ·P_a−1·Φᵀ + Q_m + bump − P̄_m at the run's first sample a (the bump: the Tob
variance added at each stick entry and breakaway). F̄ʲ and W_j are tabulated once per mode
up to the j where F̄ʲ < 1e-13 (Δ_j = 0 after it); only the filtered covariance at the end
of each run is chained run by run (a few per stick-slip cycle), every sample's P⁻, S, K and
filtered P are then computed at once (batched linear algebra).

**States.** The filter x_k = (I − K_k·H_k)·(Φ·x_k−1 + g_k) + K_k·z_k (g_k = Γa·u_k−1 + Γb·u_k,
pseudo-measurements of value 0) and the RTS pass x̂s_k = A_k·x̂s_k+1 + (x_k − A_k·x⁻_k+1),
A_k = P_k·Φᵀ·(P⁻_k+1)⁻¹, are affine recursions x_k = F_k·x_k−1 + b_k with time-varying F_k:
the lower block-bidiagonal system x_k − F_k·x_k−1 = b_k, banded (bandwidth 2n − 1), solved
by BLAS's banded triangular solve (``affine_scan``: the forward substitution in compiled
code, O(N·n²), in chunks of 4096 samples; 3-4x cheaper than a blocked scan's batched n × n products and as exact as
the per-sample recursion). The RTS pass stores its gains A with the run schedules.

**Reuse of run schedules** (``Schedules``). A run's covariances are a function of its mode,
its length, whether it starts at an edge (bump) and Δ_0 only, and the stick-slip cycle
repeats: a run whose Δ_0 is within ``reuse_tol``·max|P̄_m| (default 1e-9) of a stored run's
of the same mode and edge type, at least as long, copies the first samples of its P⁻, P, K_y, S, (I − K·H)·(Γa, Γb), F
and, once a final pass has
computed them, the RTS gains A instead of computing them (the Riccati
map contracts, so the schedules differ by no more than that; the estimates by < 1e-8 of each
state's range, ``test_reused_run_schedules_equal_computed_ones``). The table is kept on the
model for every window and pass of a log, bounded (64 MB, the oldest
dropped first: ``stick_schedules``). The runs do not
converge to the steady state within a run at these tolerances (sliding runs of ~2.5 s, stuck
runs of ~0.8 s at 100 Hz against Δ_j ≤ 1e-9·P̄ after 2-3 s sliding and > 10 s stuck for the
torque variant), so the steady-state gain alone would not make the pass affine-time-invariant.

**Small solves.** The batched n × n solves (n ≤ 6) are Gaussian elimination vectorised over
the batch (``_solve``), 2-10x cheaper than LAPACK called per matrix.
"""

from __future__ import annotations

import math
from typing import Any
from weakref import WeakKeyDictionary

import numpy as np
from scipy.linalg import solve_discrete_are
from scipy.linalg.blas import dtbsv as _dtbsv
from scipy.linalg.lapack import dgesv as _dgesv

from drillstring_observer.core.smoothing.stick.fine import missing_rows
from drillstring_observer.core.smoothing.stick.schedules import Schedules, schedules  # noqa: F401 (Schedules: re-exported)

TABLE_TOL = 1e-13
TABLE_MAX = 20000


def _mv(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Batched matrix-vector products A (..., n, m) · x (..., m) -> (..., n) (einsum on large
    batches, ~2.5x faster there than matmul's stacked products; matmul on small ones)."""
    if A.size > 4096:
        return np.einsum("...ij,...j->...i", A, x)
    return (A @ x[..., None])[..., 0]


def _rmul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A (..., n, m) · B (m, p) for one constant B, as one matrix product over the batch
    (numpy's stacked products call BLAS per matrix)."""
    return (np.ascontiguousarray(A).reshape(-1, A.shape[-1]) @ B).reshape(*A.shape[:-1], B.shape[-1])


def _solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A⁻¹·B for batches of small matrices A (K, n, n), B (K, n, m): Gaussian elimination
    vectorised over the batch (the batch on the last axis; LAPACK per matrix costs more than
    the arithmetic at n ≤ 6). Without pivoting: the matrices here are covariances or I + W·Δ;
    a batch entry with a pivot below 1e-10 × its column goes to ``np.linalg.solve``."""
    n = A.shape[-1]
    if n == 1:
        return B / A
    if A.shape[0] < 256:  # a small batch: LAPACK's per-call cost is lower than the elimination's
        return np.linalg.solve(A, B)
    a = np.moveaxis(A, 0, -1).copy()  # (n, n, K)
    b = np.moveaxis(B, 0, -1).copy()  # (n, m, K)
    bad = np.zeros(A.shape[0], bool)
    for k in range(n):
        piv = a[k, k]
        bad |= np.abs(piv) <= 1e-10 * np.max(np.abs(a[k:, k]), axis=0)
        f = a[k + 1 :, k] / np.where(piv == 0.0, 1.0, piv)
        a[k + 1 :, k + 1 :] -= f[:, None] * a[k, None, k + 1 :]
        b[k + 1 :] -= f[:, None] * b[k, None]
    for k in range(n - 1, -1, -1):
        if k < n - 1:
            b[k] -= np.sum(a[k, k + 1 :, None] * b[k + 1 :], axis=0)
        b[k] /= np.where(a[k, k] == 0.0, 1.0, a[k, k])
    x = np.moveaxis(b, -1, 0)
    if bad.any():
        x[bad] = np.linalg.solve(A[bad], B[bad])
    return x


def _gesv(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A⁻¹·B for one small matrix A (LAPACK gesv without ``np.linalg.solve``'s overhead)."""
    x, info = _dgesv(A, B)[2:]
    return x if info == 0 else np.linalg.solve(A, B)  # singular: np.linalg raises its LinAlgError


def _rsolve(B: np.ndarray, A: np.ndarray) -> np.ndarray:
    """B·A⁻¹ for batches B (K, m, n), A (K, n, n)."""
    return np.swapaxes(_solve(np.swapaxes(A, 1, 2), np.swapaxes(B, 1, 2)), 1, 2)


def affine_scan(F: np.ndarray, b: np.ndarray, x0: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """x_k = F_k·x_k−1 + b_k for k = 0..N−1 from x_−1 = x0: F (N, n, n), b (N, n); (N, n).
    The recursion is the lower block-bidiagonal system x_k − F_k·x_k−1 = b_k (unit diagonal,
    bandwidth 2n − 1), solved by BLAS's banded triangular solve (``dtbsv``: the forward
    substitution, sample by sample, in compiled code), ``chunk`` samples at a time (the band
    stays in cache; each chunk starts from the last state of the one before)."""
    N, n = b.shape
    kd = 2 * n - 1
    out = np.empty((N, n))
    band = np.zeros((min(chunk, N), n, kd + 1))  # A[c + d, c] at [c // n, c % n, d]: the lower band
    x = np.asarray(x0, float)
    for a in range(0, N, chunk):
        m = min(chunk, N - a)
        for j in range(n):  # row (k, i), column (k − 1, j): d = n + i − j
            band[: m - 1, j, n - j : 2 * n - j] = -F[a + 1 : a + m, :, j]
        rhs = np.array(b[a : a + m], dtype=float).reshape(-1)
        rhs[:n] += F[a] @ x
        out[a : a + m] = _dtbsv(kd, band[:m].reshape(m * n, kd + 1).T, rhs, lower=1, diag=1).reshape(m, n)
        x = out[a + m - 1]
    return out


class ModeRiccati:
    """The steady state and the closed-form transient tables of one mode (Φ, Q, H, R)."""

    def __init__(self, Phi: np.ndarray, Q: np.ndarray, H: np.ndarray, R: np.ndarray) -> None:
        n = Phi.shape[0]
        self.Pbar = solve_discrete_are(Phi.T, H.T, Q, R)
        self.Pbar = 0.5 * (self.Pbar + self.Pbar.T)
        S = H @ self.Pbar @ H.T + R
        Kbar = Phi @ self.Pbar @ H.T @ np.linalg.inv(S)
        Fb = Phi - Kbar @ H
        G = H.T @ np.linalg.solve(S, H)
        rho = float(np.max(np.abs(np.linalg.eigvals(Fb))))
        L = (
            TABLE_MAX
            if rho >= 1.0
            else int(min(TABLE_MAX, max(2, math.log(TABLE_TOL) / math.log(max(rho, 1e-300)) + 2)))
        )
        B = max(2, int(math.ceil(math.sqrt(L))))
        Fps, Ws = [np.eye(n)], [np.zeros((n, n))]
        for _ in range(B - 1):  # j < B by the recursion, then j = i·B + r from the blocks
            Ws.append(Ws[-1] + Fps[-1].T @ G @ Fps[-1])
            Fps.append(Fb @ Fps[-1])
        Fp, W = np.array(Fps), np.array(Ws)
        FB, WB = Fb @ Fp[-1], W[-1] + Fp[-1].T @ G @ Fp[-1]  # Fb^B, W_B
        Fis, Wis = [np.eye(n)], [np.zeros((n, n))]
        for _ in range(-(-L // B) - 1):
            Wis.append(Wis[-1] + Fis[-1].T @ WB @ Fis[-1])
            Fis.append(FB @ Fis[-1])
        Fi, Wi = np.array(Fis), np.array(Wis)  # Fb^(iB), W_iB
        self.Fp = (Fp[None] @ Fi[:, None]).reshape(-1, n, n)  # Fb^r · Fb^(iB)
        self.W = (Wi[:, None] + np.swapaxes(Fi, 1, 2)[:, None] @ W[None] @ Fi[:, None]).reshape(-1, n, n)
        self.L = len(self.Fp)  # Δ_j = 0 from j = L on
        self.scale = float(np.max(np.abs(self.Pbar)))

    def filtered_at(self, j: int, D0: np.ndarray, H: np.ndarray, R: np.ndarray) -> np.ndarray:
        """The filtered covariance at sample j of one run (Δ_0 = D0, n × n): ``delta`` and
        ``filtered_gain`` for a single matrix, without the batched machinery (LAPACK's gesv
        called directly: a third of ``np.linalg.solve``'s cost on matrices this small)."""
        if j >= self.L:
            P = self.Pbar.copy()
        elif (
            j == 0
        ):  # Δ_0 itself (F̄⁰ = I, W_0 = 0; the same numbers, without the solve: runs of one row on a fine grid)
            P = self.Pbar + D0
        else:
            Fp = self.Fp[j]
            P = self.Pbar + Fp @ _gesv((np.eye(D0.shape[0]) + self.W[j] @ D0).T, D0.T).T @ Fp.T
        PHt = P @ H.T
        Pf = P - PHt @ _gesv(H @ PHt + R, PHt.T)
        return 0.5 * (Pf + Pf.T)

    def delta(self, j: np.ndarray, D0: np.ndarray) -> np.ndarray:
        """Δ_j for samples j (K,) of runs with Δ_0 = D0 (K, n, n)."""
        jj = np.minimum(j, self.L - 1)
        Fp, W = self.Fp[jj], self.W[jj]
        n = D0.shape[-1]
        X = _rsolve(D0, np.eye(n) + W @ D0)
        out = Fp @ X @ np.swapaxes(Fp, 1, 2)
        out[j >= self.L] = 0.0
        return out


_RIC: WeakKeyDictionary = WeakKeyDictionary()


def riccatis(M) -> tuple[ModeRiccati, ModeRiccati]:
    """The (slide, stuck) mode tables of a ``StickModel``, cached on it."""
    hit = _RIC.get(M)
    if hit is None:
        hit = _RIC[M] = (ModeRiccati(M.Phi, M.Q[0], M.C, M.R), ModeRiccati(M.Phi, M.Q[1], M.Hall, M.Rall))
    return hit


def filtered_gain(P: np.ndarray, H: np.ndarray, R: np.ndarray):
    """Batched update of predicted covariances P (K, n, n): (filtered P, gain K, S)."""
    PHt = P @ H.T
    S = H @ PHt + R
    K = _rsolve(PHt, S)
    Pf = P - K @ np.swapaxes(PHt, 1, 2)
    return 0.5 * (Pf + np.swapaxes(Pf, 1, 2)), K, S


def _missing_run(M, P, x: int, y: int, modes, bump: bool, Pp, Pf, K, Sy) -> np.ndarray:
    """A run of samples without the real measurement, sample by sample (they are few: skipped
    samples): prediction, and the pseudo-measurements when stuck. Returns the last filtered P."""
    ny = M.ny
    if getattr(M, "every", 1) > 1:
        return missing_rows(M, P, x, y, modes, bump, Pp, Pf, K, Sy)
    for k in range(x, y):
        P = M.Phi @ P @ M.Phi.T + M.Q[int(modes[k])] + (M.bump if bump and k == x else 0.0)
        Pp[k] = P
        if modes[k]:
            P, Kk, _ = filtered_gain(P[None], M.Hp, M.Rp)
            P = P[0]
            K[k, :, ny:] = Kk[0]
        Pf[k], Sy[k] = P, np.eye(ny)
    return P


def _chain(M, P0, modes, meas, a, b, Pp, Pf, K, Sy):
    """The filtered covariance chained run by run: Δ_0 of each run (R, n, n), and the stored
    schedule each run reuses (None: to compute)."""
    ric, sch = riccatis(M), schedules(M)
    D0 = np.zeros((a.size, M.n, M.n))
    found: list = [None] * a.size
    P = P0
    ml, ok = modes.tolist(), meas.tolist()
    for r, (x, y) in enumerate(zip(a.tolist(), b.tolist())):
        m = int(ml[x])
        bump = ml[x] != ml[x - 1]
        if not ok[x]:
            P = _missing_run(M, P, x, y, modes, bump, Pp, Pf, K, Sy)
            continue
        R_ = ric[m]
        D0[r] = M.Phi @ P @ M.Phi.T + M.Q[m] + (M.bump if bump else 0.0) - R_.Pbar
        found[r] = sch.find((m, bump, y - x), D0[r], R_.scale) if sch.tol > 0.0 else None
        if found[r] is not None:
            P = found[r][2][y - 1 - x]
            continue
        P = R_.filtered_at(y - 1 - x, D0[r], *((M.Hall, M.Rall) if m else (M.C, M.R)))
    return D0, found


def covariances(M, P0: np.ndarray, modes: np.ndarray, meas: np.ndarray, gains: bool = False):
    """Predicted P⁻ and filtered P (N, n, n) per sample of the mode sequence ``modes`` (N,)
    bool; sample 0 is the start (P = P0, no update); ``meas`` (N,) bool: the real measurement
    is there. Then the gains of the real measurements K_y (N, n, ny) (the pseudo-measurements
    are 0: their gains do not reach the states), S of the real measurements (N, ny, ny), the
    input gains (I − K·H)·(Γa, Γb) (N, n, 2), the state transition F = (I − K·H)·Φ (N, n, n)
    and, if ``gains``, the RTS gains A_k = P_k·Φᵀ·(P⁻_k+1)⁻¹ (N, n, n; the last row 0), else
    None. Runs whose schedule was computed before (``Schedules``: a stored run at least as
    long, from the same Δ_0) copy it (their A too, once a final pass has computed it)."""
    N, n, ny = modes.size, M.n, M.ny
    ric, sch = riccatis(M), schedules(M)
    edge = np.flatnonzero((modes[1:] != modes[:-1]) | (meas[1:] != meas[:-1])) + 1
    a = np.concatenate(([1], edge))
    b = np.append(edge, N)
    a, b = a[a < b], b[a < b]
    out = (
        np.empty((N, n, n)),
        np.empty((N, n, n)),
        np.zeros((N, n, ny)),
        np.empty((N, ny, ny)),
        np.empty((N, n, 2)),
        np.empty((N, n, n)),
    )
    Pp, Pf, Ky, Sy, G, F = out
    K = np.zeros((N, n, ny + 2))  # all gains, of the samples computed here
    Pp[0] = Pf[0] = P0
    Sy[0] = np.eye(ny)
    D0, found = _chain(M, P0, modes, meas, a, b, Pp, Pf, K, Sy)
    reused = np.array([f is not None for f in found], bool)
    run = np.repeat(np.arange(a.size), b - a)
    j = np.arange(1, N) - np.repeat(a, b - a)
    todo = meas[1:] & ~reused[run]
    for m, H, R in ((False, M.C, M.R), (True, M.Hall, M.Rall)):
        sel = np.flatnonzero((modes[1:] == m) & todo)
        if sel.size:
            Pp[sel + 1] = ric[m].Pbar + ric[m].delta(j[sel], D0[run[sel]])
            Pf[sel + 1], Kk, S = filtered_gain(Pp[sel + 1], H, R)
            K[sel + 1, :, : Kk.shape[2]] = Kk
            Sy[sel + 1] = S[:, :ny, :ny]
    calc = np.concatenate(([0], np.flatnonzero(~meas[1:] | todo) + 1))  # the transitions to compute
    Hc = np.zeros((calc.size, ny + 2, n))
    Hc[meas[calc], :ny] = M.C
    Hc[modes[calc] & (calc > 0), ny:] = M.Hp
    IKH = np.eye(n) - K[calc] @ Hc
    F[calc] = _rmul(IKH, M.Phi)
    G[calc] = _rmul(IKH, np.column_stack((M.Ga, M.Gb)))
    Ky[calc] = K[calc, :, :ny]
    for r, (x, y) in enumerate(zip(a.tolist(), b.tolist())):
        if found[r] is not None:
            for dst, src in zip(out, found[r][1:]):
                dst[x:y] = src[: y - x]
    A: Any = _rts_gains(M, Pf, Pp, a, b, found) if gains else None  # (an array wherever it is indexed)
    if sch.tol > 0.0:
        for r, (x, y) in enumerate(zip(a.tolist(), b.tolist())):
            if found[r] is None and meas[x]:
                key = (int(modes[x]), bool(modes[x] != modes[x - 1]), y - x)
                rts = (A[x:y].copy(), np.array(y - 1 - x)) if gains else (np.empty((y - x, n, n)), np.array(0))
                sch.add(key, (D0[r], *(arr[x:y].copy() for arr in out), *rts))
    return (*out, A)


def _rts_gains(M, Pf, Pp, a, b, found) -> np.ndarray:
    """A_k = P_k·Φᵀ·(P⁻_k+1)⁻¹ (N, n, n), the last row 0: copied inside the runs whose stored
    schedule has them, computed elsewhere (and then stored on the schedules that lacked them)."""
    N, n = Pf.shape[:2]
    A = np.zeros((N, n, n))
    need = np.ones(N - 1, bool)
    late = []
    for r, (x, y) in enumerate(zip(a.tolist(), b.tolist())):
        if found[r] is None or y - x < 2:
            continue
        if found[r][-1] >= y - 1 - x:  # A inside the run (its last sample's A needs the next run's P⁻)
            A[x : y - 1] = found[r][-2][: y - 1 - x]
            need[x : y - 1] = False
        else:
            late.append((x, y, found[r]))
    k = np.flatnonzero(need)
    A[k] = _rsolve(_rmul(Pf[k], M.Phi.T), Pp[k + 1])
    for x, y, entry in late:  # the entry's A now valid on its first y − 1 − x rows
        entry[-2][: y - 1 - x] = A[x : y - 1]
        entry[-1][()] = max(int(entry[-1]), y - 1 - x)
    return A


def filter_states(
    M,
    x0: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    Pf0: np.ndarray,
    modes: np.ndarray,
    meas: np.ndarray | None = None,
    loglik: bool = True,
    gains: bool = False,
):
    """The time-varying filter over a segment (scaled states): (x filtered, P filtered,
    x predicted, P predicted, loglik of the real measurements, None unless ``loglik``), and
    with ``gains`` the RTS gains (``covariances``) for ``rts_states`` as a sixth item;
    sample 0 = (x0, Pf0); ``meas`` (N,) bool: the samples with the real measurement
    (default all; y is not read where it is False)."""
    N, n = modes.size, M.n
    meas = np.ones(N, bool) if meas is None else np.asarray(meas, bool)
    Pp, Pf, Ky, Sy, G, F, A = covariances(M, Pf0, modes, meas, gains)
    y = np.where(meas[:, None], y, 0.0)
    uu = np.column_stack((u[:-1], u[1:]))  # (u_k−1, u_k) of step k
    bvec = _mv(G[1:], uu) + _mv(Ky[1:], y[1:])
    xf = np.empty((N, n))
    xf[0] = x0
    xf[1:] = affine_scan(F[1:], bvec, x0)
    xp = np.empty_like(xf)
    xp[0] = x0
    xp[1:] = xf[:-1] @ M.Phi.T + M.Ga * u[:-1, None] + M.Gb * u[1:, None]
    ll = None
    if loglik:
        k = np.flatnonzero(meas[1:]) + 1
        nu = y[k] - xp[k] @ M.C.T
        sol = np.linalg.solve(Sy[k], nu[..., None])[..., 0]
        ll = -0.5 * float(np.sum(np.einsum("km,km->k", nu, sol)) + np.sum(np.linalg.slogdet(Sy[k])[1]))
    return (xf, Pf, xp, Pp, ll, A) if gains else (xf, Pf, xp, Pp, ll)


def rts_states(
    M, xf: np.ndarray, Pf: np.ndarray, xp: np.ndarray, Pp: np.ndarray, A: np.ndarray | None = None
) -> np.ndarray:
    """The time-varying RTS pass (N, n) from the filter's states and covariances (and its
    gains A from ``filter_states(..., gains=True)``, computed here if not given)."""
    A = _rsolve(_rmul(Pf[:-1], M.Phi.T), Pp[1:]) if A is None else A[:-1]  # A = P·Φᵀ·P⁻⁻¹
    bvec = xf[:-1] - _mv(A, xp[1:])
    xs = np.empty_like(xf)
    xs[-1] = xf[-1]
    xs[:-1] = affine_scan(A[::-1], bvec[::-1], xf[-1])[::-1]
    return xs
