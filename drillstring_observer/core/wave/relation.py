"""The wave relation: the pipe's state at the bit from the speed and torque at its top (d'Alembert).

In the pipe (torque T carried downwards, speed Ω, distributed mud damping c' per metre) the torsional waves

    d = ½(Ω + T/Z)   (travelling down at c = √(G/ρ))      u = ½(Ω − T/Z)   (travelling up)

obey (∂t + c·∂x)·d = −β·Ω and (∂t − c·∂x)·u = −β·Ω with β = c'·c/(2Z), Z = I·√(G·ρ) the pipe's impedance.
Known at the top (x = 0) for all times, they are marched down the pipe in steps Δx = c·δ:

    d(x+Δx, t) = d(x, t−δ) − β·δ·Ω(x, t−δ)        u(x+Δx, t) = u(x, t+δ) + β·δ·Ω(x, t+δ)

which for β = 0 is Kyllingstad & Nessjøen's relation Ω(L, t) = ½[Ω0(t−τ) + Ω0(t+τ)] + [T0(t−τ) − T0(t+τ)]/(2Z),
τ = L/c: the bit's speed at t needs the top's signals until t + τ (an exact estimate is delayed by τ). Whatever
hangs below the pipe (the collars, their reflections, the bit's stick-slip) is in the up-going wave that the
top measures: nothing about the bottom boundary is assumed. The time grid is refined to δ = τ/M ≤ the sample
interval, so τ need not be a whole number of samples.

Noise: the top's torque is the drive torque less the drive's own inertia and damping, T0 = Td − Jm·Ω̇0 − Cm·Ω0,
which needs the derivative of the measured speed. Both signals are smoothed with one Gaussian kernel (and its
derivative) whose width is chosen from the noise measured in the log (``noise_level``, ``choose_width``).
"""

from __future__ import annotations

import math

import numpy as np

SQRT_PI = math.sqrt(math.pi)


def gaussian(width: float) -> tuple[np.ndarray, np.ndarray]:
    """(w, dw): a unit-sum Gaussian of standard deviation ``width`` samples over ±4 widths, and the matching
    slope kernel (the Gaussian-weighted least-squares slope per sample: ``convolve(x, dw)`` gives dx/dk)."""
    half = max(1, int(math.ceil(4.0 * width)))
    k = np.arange(-half, half + 1, dtype=float)
    w = np.exp(-0.5 * (k / width) ** 2)
    w /= w.sum()
    dw = k * w / np.dot(k * k, w)
    return w, dw


def convolve(x: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Σj kernel[j]·x[i + j − half] (a centred correlation); NaN where the kernel reaches past the ends (all of a
    signal shorter than the kernel: numpy's "same" would give the kernel's length)."""
    if x.size < kernel.size:
        return np.full(x.size, np.nan)
    out = np.convolve(x, kernel[::-1], mode="same")
    half = kernel.size // 2
    out[:half] = np.nan
    out[out.size - half :] = np.nan
    return out


def noise_level(x: np.ndarray) -> float:
    """The RMS of white noise on a smooth signal, from its second differences (robustly: MAD)."""
    d2 = np.diff(x[np.isfinite(x)], 2)
    if d2.size < 8:
        return 0.0
    return 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)


def bit_noise(width: float, speed_noise: float, torque_noise: float, inertia: float, z: float, dt: float) -> float:
    """The RMS noise [rad/s] the relation puts on the bit speed with a kernel of ``width`` samples: half of the
    speed noise at t ± τ, the torque noise / 2Z and the inertia term Jm·Ω̇/2Z at both (independent) times."""
    g0 = 1.0 / (2.0 * SQRT_PI * width)  # Σ w² of the Gaussian
    g1 = 1.0 / (4.0 * SQRT_PI * width**3) / dt**2  # Σ dw² per s²
    var = (
        0.5 * speed_noise**2 * g0 + 0.5 * (torque_noise / z) ** 2 * g0 + 0.5 * (inertia / z) ** 2 * speed_noise**2 * g1
    )
    return math.sqrt(var)


def choose_width(target: float, speed_noise: float, torque_noise: float, inertia: float, z: float, dt: float) -> float:
    """The narrowest kernel (in samples, 1-200) whose ``bit_noise`` is at most ``target`` rad/s."""
    for width in np.geomspace(1.0, 200.0, 60):
        if bit_noise(width, speed_noise, torque_noise, inertia, z, dt) <= target:
            return float(width)
    return 200.0


def march(
    t: np.ndarray, omega: np.ndarray, torque: np.ndarray, z: float, tau: float, beta: float
) -> tuple[np.ndarray, np.ndarray]:
    """(Ω, T) at the pipe's bottom at the times t (uniform, s) from Ω, T at its top (module docstring); NaN
    within τ of the ends (and where the inputs are NaN)."""
    dt = float(t[1] - t[0])
    steps = max(1, int(math.ceil(tau / dt - 1e-9)))
    delta = tau / steps
    # the fine grid on whole multiples of δ: any stretch of a log (a live buffer) interpolates where the whole does
    tf = delta * np.arange(math.ceil(t[0] / delta - 1e-9), math.floor(t[-1] / delta + 1e-9) + 1)
    om = np.interp(tf, t, omega)
    tq = np.interp(tf, t, torque)
    d = 0.5 * (om + tq / z)
    u = 0.5 * (om - tq / z)
    loss = beta * delta
    for _ in range(steps):
        s = d + u
        d_new = np.full_like(d, np.nan)
        u_new = np.full_like(u, np.nan)
        d_new[1:] = d[:-1] - loss * s[:-1]
        u_new[:-1] = u[1:] + loss * s[1:]
        d, u = d_new, u_new
    bottom_speed = np.interp(t, tf, d + u, left=np.nan, right=np.nan)
    bottom_torque = np.interp(t, tf, z * (d - u), left=np.nan, right=np.nan)
    return bottom_speed, bottom_torque
