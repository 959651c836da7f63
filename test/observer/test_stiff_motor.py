"""A fast electrical pole (a small lab motor, r/l = 2000 rad/s) at low rates: the process noise
of the Kalman design stays a covariance and the default analysis runs (bench/robustness.py,
set ``stiff-lab``: before, Van Loan's exponential cancelled to an indefinite Qd of 1e17 at
20 Hz and the design failed at 10 Hz)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from drillstring_observer.core.analysis import AnalysisConfig, Signals, analyze
from drillstring_observer.core.estimation.augmented import augmented_system
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.discretise import van_loan
from drillstring_observer.core.estimation.gains import kalman_steady
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import Scenario, SensorNoise, simulate

STIFF_LAB = DrillStringParams(
    Jt=0.05,
    Jb=0.005,
    Ct=0.01,
    Cb=0.002,
    k=20.0,
    r=2.0,
    l=0.001,
    Km=0.2,
    n=2.0,
    epsilon=1e6,
    depth_of_cut=1e-4,
    mu_s=0.6,
    mu_d=0.35,
    Rbit=0.02,
)


def quadrature(A: np.ndarray, Qc: np.ndarray, dt: float, n: int = 4000) -> np.ndarray:
    """∫₀^dt e^{As}·Qc·e^{Aᵀs} ds by the midpoint rule on n steps (the exponentials decay: no cancellation)."""
    h = dt / n
    step, E = expm(A * h), expm(A * h / 2)
    out = np.zeros_like(Qc)
    for _ in range(n):
        out += E @ Qc @ E.T
        E = step @ E
    return out * h


@pytest.mark.parametrize("dt", [0.01, 0.05, 0.1, 0.2])
def test_process_noise_is_the_integral_at_any_period(dt):
    A = augmented_system(STIFF_LAB, "current").Az
    Qc = np.diag([0.0, 1e-7, 1.0, 0.0, 4.0])
    Q = van_loan(A, Qc, dt)
    ref = quadrature(A, Qc, dt)
    d = np.sqrt(np.diag(ref))
    assert np.max(np.abs(Q - ref) / np.outer(d, d)) < 1e-4
    assert np.linalg.eigvalsh(Q).min() >= -1e-12 * np.abs(Q).max()


def test_table1_process_noise_unchanged():
    """The doubling starts only past |Re λ|·dt = 32: Table 1's design (|Re λ| ≈ 1 rad/s) takes one exponential."""
    A = augmented_system(DrillStringParams(), "current").Az
    Qc = np.diag([0.0, 1e-7, 1.0, 0.0, 1e7])
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, Qc, A.T
    E = expm(M * 0.2)
    one = E[n:, n:].T @ E[:n, n:]
    assert np.array_equal(van_loan(A, Qc, 0.2), 0.5 * (one + one.T))


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.2])
def test_kalman_design_of_a_fast_motor_is_stable(dt):
    d = design_observer(STIFF_LAB, "kalman", "paper", "current")
    Phi, _, L, Pp, _ = kalman_steady(d, dt)
    assert np.linalg.eigvalsh(0.5 * (Pp + Pp.T)).min() > -1e-9 * np.abs(Pp).max()
    F = (np.eye(d.system.n) - L @ d.system.Cz) @ Phi
    assert np.max(np.abs(np.linalg.eigvals(F))) < 1.0


def test_default_analysis_of_a_fast_motor_at_20_hz():
    sc = Scenario(
        duration=20.0,
        voltage=((0.0, 8.0),),
        weight_on_bit=((0.0, 30.0),),
        parameters=STIFF_LAB,
        noise=SensorNoise(0.01, 0.1),
    )
    tr = simulate(sc, rate=20.0)
    sig = Signals(
        t_ns=np.round(tr.t * 1e9).astype(np.int64),
        surface_speed=tr.surface_speed,
        motor_current=tr.motor_current,
        motor_voltage=tr.truth.voltage,
    )
    res = analyze(sig, STIFF_LAB, AnalysisConfig())
    assert res.summary.observer.estimated
    m = tr.t > 5.0
    err = np.sqrt(np.mean((res.bit_speed_est[m] - tr.truth.bit_speed[m]) ** 2))
    assert err < 0.1 * np.mean(tr.truth.bit_speed[m])  # 0.13 rad/s of a 5.9 rad/s mean (9.4 rad/s before)
