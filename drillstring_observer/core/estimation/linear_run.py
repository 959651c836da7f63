"""The observer recursion z_k = F·z_{k−1} + G1·w_{k−1} + G0·w_k over arrays (the batch path).

Solved with one first-order recursion per mode (``first_order``) on the modal form of F (eigenvectors of the
scaled, balanced F; one first-order complex recursion per conjugate pair), in cache-sized blocks,
without full-length temporaries beyond the output: ~7 M samples/s on one core, equal to
``StreamingObserver.step`` to ~1e-13. When the eigenvectors are ill-conditioned
(cond > 1e6) it falls back to the Schur (unitary, triangular) form, back substituted
mode by mode.

``run_real`` is the same recursion with the modal drive and output as real matrix products
((Re; Im) stacked per mode) in blocks of 8192 samples: 2-8x faster, equal to ~1e-15, not bit
for bit; the RTS smoother's backward pass uses it, the batch filter keeps ``run_linear`` (its
estimates stay those of the live node, bit for bit).

``first_order`` is y_n = λ·y_{n−1} + x_n as the unit lower-bidiagonal solve it is (BLAS ``ztbsv``, band 1): the
arithmetic of ``scipy.signal.lfilter([1], [1, −λ], x, zi=[λ·y_{−1}])`` bit for bit (``test/test_start_up.py``), 20 %
faster on these complex modes, and without importing scipy.signal, whose import (with the scipy.stats it pulls
in) was 0.5 s of every tool's and node's 2.4 s start (``bench/JOURNAL.md``, 2026-12-24).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar
from weakref import WeakKeyDictionary

import numpy as np
from scipy.linalg import matrix_balance, schur
from scipy.linalg.blas import ztbsv

from drillstring_observer.core.estimation.discretise import DiscreteObserver

T = TypeVar("T")


def _per_observer(cache: WeakKeyDictionary, obs: DiscreteObserver, make: Callable[[DiscreteObserver], T]) -> T:
    """``make(obs)`` computed once per discrete observer; the entry lives as long as the
    observer does (its design's cache keeps it)."""
    hit = cache.get(obs)
    if hit is None:
        hit = cache[obs] = make(obs)
    return hit


def _schur_form(obs: DiscreteObserver, scale: np.ndarray):
    """Complex Schur form of the scaled, balanced F: (T, Q, full scale)."""
    Fs = obs.F * (1.0 / scale)[:, None] * scale[None, :]
    Fb, (sca, _) = matrix_balance(Fs, permute=False, separate=True)
    T, Q = schur(Fb, output="complex")
    return T, Q, scale * sca


_SCHUR: WeakKeyDictionary[DiscreteObserver, tuple] = WeakKeyDictionary()


def first_order(lam: complex, x: np.ndarray, y0: complex) -> np.ndarray:
    """y_n = lam·y_{n−1} + x_n for n = 0..N−1 with y_{−1} = y0 (complex, a new array; module docstring)."""
    b = np.array(x, dtype=complex)
    if b.size == 0:
        return b
    b[0] += lam * y0
    band = np.empty((2, b.size), complex, order="F")  # lower band storage: the unit diagonal is not read
    band[1] = -lam
    return ztbsv(1, band, b, lower=1, diag=1, overwrite_x=1)


class _Modal:
    """Eigen-decomposition of the scaled, balanced F with conjugate pairs kept once:
    z_k = S·(Vr·q_r + 2·Re(Vc·q_c)), each mode a first-order recursion (``first_order``)."""

    def __init__(self, obs: DiscreteObserver, scale: np.ndarray) -> None:
        Fs = obs.F * (1.0 / scale)[:, None] * scale[None, :]
        Fb, (sca, _) = matrix_balance(Fs, permute=False, separate=True)
        lam, V = np.linalg.eig(Fb)  # F is real: complex eigenvalues come in exact conjugate pairs
        self.ok = bool(np.linalg.cond(V) < 1e6)
        keep = np.flatnonzero(lam.imag >= 0.0)  # each pair once (its partner is the conjugate)
        self.lam = lam[keep]
        factor = np.where(self.lam.imag > 0, 2.0, 1.0)
        full = scale * sca
        self.Vi = np.linalg.inv(V)[keep] / full[None, :]
        self.M1 = self.Vi @ obs.G1
        self.M0 = self.Vi @ obs.G0
        self.has0 = bool(np.any(obs.G0))
        self.out = V[:, keep] * full[:, None] * factor[None, :]


_MODAL: WeakKeyDictionary[DiscreteObserver, _Modal] = WeakKeyDictionary()
_BLOCK = 1 << 18


def run_linear(
    obs: DiscreteObserver,
    scale: np.ndarray,
    z0: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """z_k for k = 1..N−1 of z_k = F z_{k−1} + G1 w_{k−1} + G0 w_k, z_0 = z0, w_k = (u_k, y_k);
    u (N,), y (N, ny); written into ``out`` (N−1, nz) when given.

    Modal form (conjugate pairs once) in blocks that stay in cache: per block one complex
    product for the modal drive, one ``first_order`` recursion per mode, one product back;
    the Schur form when F's eigenvectors are ill-conditioned."""
    mod = _per_observer(_MODAL, obs, lambda o: _Modal(o, scale))
    n = u.shape[0] - 1
    if out is None:
        out = np.empty((n, z0.size))
    if not mod.ok:
        out[:] = _run_linear_schur(obs, scale, z0, np.column_stack([u, y]))
        return out
    q0 = mod.Vi @ z0
    M1u, M1y = mod.M1[:, 0].copy(), mod.M1[:, 1:].copy()  # (m,), (m, ny)
    M0u, M0y = mod.M0[:, 0].copy(), mod.M0[:, 1:].copy()
    outT = mod.out.T.copy()  # (m, nz) complex, conjugate factor included
    lam = mod.lam
    # blocks of G1, G0 that are zero (the y part of G1 of a Kalman filter, of an RTS pass) are skipped
    use = [bool(np.any(a)) for a in (M1y, M1u, M0y, M0u)]
    use[2:] = [mod.has0 and f for f in use[2:]]
    for lo in range(0, n, _BLOCK):
        hi = min(n, lo + _BLOCK)
        c = np.zeros((lam.size, hi - lo), complex)  # (m, block), rows contiguous
        if use[0]:
            c += M1y @ y[lo:hi].T
        if use[1]:
            c += M1u[:, None] * u[lo:hi][None, :]
        if use[2]:
            c += M0y @ y[lo + 1 : hi + 1].T
        if use[3]:
            c += M0u[:, None] * u[lo + 1 : hi + 1][None, :]
        q = np.empty_like(c)
        for j in range(lam.size):
            q[j] = first_order(lam[j], c[j], q0[j])
        out[lo:hi] = (q.T @ outT).real
        q0 = q[:, -1].copy()
    return out


class _RealModal:
    """The modal matrices of ``_Modal`` stacked as real ones, (Re; Im) per mode, so the
    drive and the output are real matrix products (no complex copies of the data)."""

    def __init__(self, mod: _Modal) -> None:
        def stack(M: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(np.concatenate([M.real, M.imag]).reshape(2 * M.shape[0], -1))

        self.m = mod.lam.size
        self.parts = [
            (k, stack(M[:, sl]))
            for k, (M, sl) in enumerate(
                ((mod.M1, slice(1, None)), (mod.M1, slice(0, 1)), (mod.M0, slice(1, None)), (mod.M0, slice(0, 1)))
            )
            if np.any(M[:, sl]) and (k < 2 or mod.has0)
        ]
        self.out = np.ascontiguousarray(np.vstack([mod.out.T.real, -mod.out.T.imag]))  # (2m, nz)


_REAL: WeakKeyDictionary[DiscreteObserver, _RealModal] = WeakKeyDictionary()
_REAL_BLOCK = 1 << 13


def run_real(
    obs: DiscreteObserver,
    scale: np.ndarray,
    z0: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """``run_linear`` with real matrix products for the drive and the output, in blocks that
    stay in cache (the smoother's backward pass; equal to ``run_linear`` to rounding, not
    bitwise: the batch filter keeps ``run_linear``)."""
    mod = _per_observer(_MODAL, obs, lambda o: _Modal(o, scale))
    if not mod.ok:
        return run_linear(obs, scale, z0, u, y, out)
    rm = _per_observer(_REAL, obs, lambda o: _RealModal(mod))
    n, m = u.shape[0] - 1, rm.m
    if out is None:
        out = np.empty((n, z0.size))
    q0 = (mod.Vi @ z0).astype(complex)  # complex even when every eigenvalue is real
    lam = mod.lam
    c = np.empty((m, min(n, _REAL_BLOCK)), complex)
    qq = np.empty((2 * m, c.shape[1]))
    for lo in range(0, n, _REAL_BLOCK):
        hi = min(n, lo + _REAL_BLOCK)
        d: Any = None  # the parts' terms summed (an array once the first is added)
        for k, M in rm.parts:
            a = lo + (k >= 2)
            term = M @ y[a : a + hi - lo].T if k % 2 == 0 else M * u[a : a + hi - lo][None, :]
            d = term if d is None else d + term
        cb = c[:, : hi - lo]
        cb.real, cb.imag = d[:m], d[m:]
        for j in range(m):
            q = first_order(lam[j], cb[j], q0[j])
            qq[j, : hi - lo], qq[m + j, : hi - lo] = q.real, q.imag
            q0[j] = q[-1]
        np.matmul(qq[:, : hi - lo].T, rm.out, out=out[lo:hi])
    return out


def _run_linear_schur(obs: DiscreteObserver, scale: np.ndarray, z0: np.ndarray, w: np.ndarray) -> np.ndarray:
    """z_k for k = 1..N−1 of z_k = F z_{k−1} + G1 w_{k−1} + G0 w_k, z_0 = z0; w (N, nw).

    Solved in scaled coordinates (z / scale) on the Schur form, mode by mode (``first_order``).
    """
    T, Q, scale = _per_observer(_SCHUR, obs, lambda o: _schur_form(o, scale))
    n = T.shape[0]
    inv = 1.0 / scale
    drive = w[:-1] @ (obs.G1 * inv[:, None]).T
    if np.any(obs.G0):
        drive += w[1:] @ (obs.G0 * inv[:, None]).T
    c = drive @ Q.conj()  # rows: Qᴴ·b_k
    q0 = Q.conj().T @ (z0 * inv)
    q = np.empty_like(c)
    for j in range(n - 1, -1, -1):
        x = c[:, j].copy()
        for m in range(j + 1, n):
            if T[j, m] != 0:
                x[0] += T[j, m] * q0[m]
                x[1:] += T[j, m] * q[:-1, m]
        q[:, j] = first_order(T[j, j], x, q0[j])
    return (q @ Q.T).real * scale
