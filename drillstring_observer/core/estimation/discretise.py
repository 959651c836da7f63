"""Exact discretisation of the augmented model for one sample period, and the filter form
every gain design ends in:  ẑ_k = F·ẑ_{k−1} + G1·w_{k−1} + G0·w_k  with w = (u, y)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from drillstring_observer.core.estimation.augmented import AugmentedSystem


@dataclass(frozen=True, eq=False)
class DiscreteObserver:
    """ẑ_k = F·ẑ_{k−1} + G1·w_{k−1} + G0·w_k for one sample period ``dt``.

    Compared and hashed by identity (``eq=False``): the arrays have no value hash, and the
    batch runners cache their modal and Schur forms per object (weak keys)."""

    dt: float
    F: np.ndarray
    G1: np.ndarray
    G0: np.ndarray


def _foh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation for an input linear between samples (first-order hold).

    x_k = Φ·x_{k−1} + Γ1·u_{k−1} + Γ2·(u_k − u_{k−1}) with Γ1 = ∫₀ᵀ e^{As} ds·B and
    Γ2 = (1/T)·∫₀ᵀ e^{As}·(T − s) ds·B.
    """
    n, m = A.shape[0], B.shape[1]
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A * dt
    M[:n, n : n + m] = B * dt
    M[n : n + m, n + m :] = np.eye(m)
    E = expm(M)
    return E[:n, :n], E[:n, n : n + m], E[:n, n + m :]


VAN_LOAN_SPAN = 32.0  # max |Re λ(A)|·dt up to which one Van Loan exponential is accurate (it fails near 45)


def van_loan(A: np.ndarray, Qc: np.ndarray, dt: float) -> np.ndarray:
    """Discrete process-noise covariance of ẋ = A·x + w, E[w·wᵀ] = Qc·δ, over ``dt`` (Van Loan).

    The exponential of [[−A, Qc], [0, Aᵀ]]·dt holds e^{+|λ|·dt} beside e^{−|λ|·dt}: past
    |Re λ|·dt ≈ 45 (a lab motor's r/l = 2000 rad/s at 20 Hz) the product cancels to garbage,
    an indefinite Qd. Beyond ``VAN_LOAN_SPAN`` it is taken over dt/2^m (|Re λ|·dt/2^m ≤ 16)
    and doubled m times: Q(2h) = Φ(h)·Q(h)·Φ(h)ᵀ + Q(h), Φ(2h) = Φ(h)², sums of positive terms."""
    span = float(np.max(np.abs(np.linalg.eigvals(A).real), initial=0.0)) * dt
    if span > VAN_LOAN_SPAN:
        m = math.ceil(math.log2(span / 16.0))
        Q, Phi = van_loan(A, Qc, dt / 2**m), expm(A * (dt / 2**m))
        for _ in range(m):
            Q, Phi = Phi @ Q @ Phi.T + Q, Phi @ Phi
        return 0.5 * (Q + Q.T)
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = Qc
    M[n:, n:] = A.T
    E = expm(M * dt)
    Phi = E[n:, n:].T
    Q = Phi @ E[:n, n:]
    return 0.5 * (Q + Q.T)


def input_foh(system: AugmentedSystem) -> bool:
    """Measured surface torque is continuous: linear between samples. Voltage is held."""
    return system.input_name == "surface_torque"


def scaled_discrete(system: AugmentedSystem, dt: float):
    """(S, Φ, (Γ1, Γ2), Φ scaled, Cz scaled) of the augmented model over ``dt`` (s);
    Γ2 = 0 for a held input."""
    S = np.diag(system.state_scale)
    Phi, Gam1, Gam2 = _foh(system.Az, system.Bz, dt)
    if not input_foh(system):
        Gam2 = np.zeros_like(Gam2)
    Phis = np.linalg.solve(S, Phi @ S)
    Cs = (system.Cz @ S) / system.output_scale[:, None]
    return S, Phi, (Gam1, Gam2), Phis, Cs


def filter_form(
    system: AugmentedSystem, L: np.ndarray, Phi: np.ndarray, Gam: tuple[np.ndarray, np.ndarray], dt: float
) -> DiscreteObserver:
    """Predict with the exact discretised model, correct with the current sample: ẑ_k|k."""
    n = system.n
    IKC = np.eye(n) - L @ system.Cz
    Gam1, Gam2 = Gam
    G1 = np.hstack([IKC @ (Gam1 - Gam2), np.zeros((n, system.ny))])
    G0 = np.hstack([IKC @ Gam2, L])
    return DiscreteObserver(dt, IKC @ Phi, G1, G0)
