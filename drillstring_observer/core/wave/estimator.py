"""The bit's speed and torque from the top's speed and torque through the wave relation (``relation``), offline
over a whole log and live as a fixed-lag output; a tapered string (heavy-weight pipe between the drill pipe and the
collars) is marched section by section.

Every constant comes from the string's geometry (``WaveString.from_geometry``: the Appendix's formulas and the
pipe's Z, τ, β) and from the log itself (the noise of the two signals, hence the smoothing width): nothing is
fitted to a run. The torque at the top of the pipe is the drive torque less the drive's inertia and damping,
T0 = Td − Jm·Ω̇0 − Cm·Ω0 (Td = K·i for the motor-current variant, the surface torque for the torque variant,
both at the string), and the torque on bit is what reaches the collars less theirs, Tob = T(L) − Jc·Ω̇b − Cc·Ωb.

A Coulomb friction of the pipe on the wall, if known (``wall_friction``, e.g. from the off-bottom torque), is taken
off the torque on bit as the constant f'·Lp against the rotation: with every section of the pipe turning that is
exact and leaves the bit speed alone (d and u change by ∓γτ, their sum not). Marching it as the local −sign(Ω)
is ill-posed: where the pipe stops the up-going wave, marched against time, grows as exp(γ·τ/creep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring_observer.core.wave.relation import choose_width, convolve, gaussian, march, noise_level
from drillstring_sim.core.params import Geometry

NOISE_TARGET = 0.02  # the bit-speed noise the smoothing is chosen for, as a share of the mean surface speed
MIN_TARGET = 0.02  # rad/s: the same, floor (a string at rest)
MAX_BLUR = 0.02  # the widest smoothing kernel (its standard deviation), as a share of the first natural period
HIGHEST_MODE = 8.0  # the log's dominant period is looked for down to the first period / this (not the drive's modes)
SETTLE_PERIODS = 4.0  # a live estimator fixes its smoothing after this many first periods of samples (a log from
# rest shows its stick-slip period only after the start-up: at 2, a 3 km string's start-up read as a 2 s period)


@dataclass(frozen=True)
class WaveString:
    """The pipe as the wave relation sees it: impedance Z [N·m·s/rad], travel time τ [s], damping rate β [1/s],
    the drive's inertia Jm [kg·m²] and damping Cm [N·m·s/rad], the collars' Jc [kg·m²] and Cc [N·m·s/rad]."""

    impedance: float
    travel_time: float
    beta: float
    drive_inertia: float
    drive_damping: float
    bha_inertia: float
    bha_damping: float
    wall_torque: float = 0.0  # N·m: a known Coulomb wall friction over the whole pipe, f'·Lp
    below: tuple[tuple[float, float, float], ...] = ()  # (Z, τ, β) of sections below the drill pipe, top down

    @property
    def total_travel_time(self) -> float:
        """τ from the top to the collars, through every section [s]."""
        return self.travel_time + sum(tau for _, tau, _ in self.below)

    @property
    def first_period(self) -> float:
        """The string's first natural period with a held top [s]: x·tan x = Jpipe/Jc, x = ω·τ (the sections' inertia
        Z·τ added to the pipe's, as if uniform)."""
        pipe = self.impedance * self.travel_time + sum(z * tau for z, tau, _ in self.below)
        ratio = pipe / self.bha_inertia
        from scipy.optimize import brentq  # here: scipy.optimize is 0.2 s of every tool's start

        x = brentq(lambda v: v * math.tan(v) - ratio, 1e-12, math.pi / 2 - 1e-12)
        return 2.0 * math.pi * self.total_travel_time / x

    @staticmethod
    def from_geometry(g: Geometry, wall_friction: float | None = None) -> WaveString:
        """From the geometry (the Appendix's formulas); ``wall_friction`` [N·m per m of pipe]: a Coulomb friction
        along the pipe if known (the off-bottom rotating torque, less the drive's, over the pipe's length; None:
        the geometry's ``wall_friction``); the
        geometry's ``sections`` (between the pipe and the collars) are marched after the pipe."""
        below = tuple(segment(g, s.R, s.r, s.L) for s in g.sections)
        length = g.Lp + sum(s.L for s in g.sections)
        z, tau, beta = segment(g, g.Rp, g.rp, g.Lp)
        jc = 0.5 * g.rho * math.pi * (g.Rc**4 - g.rc**4) * g.Lc
        cc = 120.0 * g.eta * g.Rh**2 * g.Rc**2 / (g.Rh**2 - g.Rc**2) * g.Lc
        wall = g.wall_friction if wall_friction is None else wall_friction
        return WaveString(z, tau, beta, g.Jm, g.Cm, jc, cc, wall * length, below)


def segment(g: Geometry, R: float, r: float, L: float) -> tuple[float, float, float]:
    """(Z, τ, β) of a tubular of outer and inner radius R, r and length L [m] in ``g``'s hole, steel and mud."""
    polar = math.pi * (R**4 - r**4) / 2.0
    c = math.sqrt(g.G / g.rho)
    z = polar * math.sqrt(g.G * g.rho)
    per_metre = 120.0 * g.eta * g.Rh**2 * R**2 / (g.Rh**2 - R**2)  # the Appendix's Cp / Lp
    return z, L / c, per_metre * c / (2.0 * z)


@dataclass
class WaveEstimate:
    """Per-sample estimates (NaN where the log does not reach τ + the kernel either side), the kernel width
    [samples] and the noise levels read from the log, and the lag [s] a live output needs."""

    bit_speed: np.ndarray
    torque_on_bit: np.ndarray
    width: float
    speed_noise: float
    torque_noise: float
    lag: float


def smoothing_width(string: WaveString, dt: float, speed: np.ndarray, torque: np.ndarray) -> tuple[float, float, float]:
    """(kernel width in samples, speed noise rad/s, torque noise N·m) for a log: the narrowest Gaussian that holds
    the bit-speed noise to ``NOISE_TARGET`` of the mean surface speed, and never wider than ``MAX_BLUR`` of the
    string's first period or of the log's own dominant period (``dominant_period`` of the drive torque, looked for
    down to the first period / ``HIGHEST_MODE``, below the drives' own modes: stops once a second in a higher
    mode are blurred by a kernel the first period allows). The noise is read from second
    differences, which a drive's own fast mode near the Nyquist rate inflates (at 10 Hz the DC motor's 3 Hz
    electromechanical mode reads as noise): hence the caps."""
    sn, tn = noise_level(speed), noise_level(torque)
    mean = float(np.nanmean(np.abs(speed))) if np.isfinite(speed).any() else 0.0
    target = max(NOISE_TARGET * mean, MIN_TARGET)
    first = string.first_period
    widest = max(1.0, MAX_BLUR * min(first, dominant_period(torque, dt, first / HIGHEST_MODE)) / dt)
    return min(widest, choose_width(target, sn, tn, string.drive_inertia, string.impedance, dt)), sn, tn


def dominant_period(x: np.ndarray, dt: float, shortest: float = 0.0) -> float:
    """The period [s] of the largest spectral peak of x (Hann-windowed, mean removed) between 3 cycles per log and
    the shorter of ``shortest`` [s] and 4 samples; inf for a log too short or without a finite sample."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 64:
        return math.inf
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(x.size)))
    f = np.fft.rfftfreq(x.size, dt)
    band = (f >= 3.0 / (x.size * dt)) & (f <= 0.25 / dt) & (f * shortest <= 1.0)
    if not band.any():
        return math.inf
    return 1.0 / float(f[band][np.argmax(spec[band])])


def lag_of(string: WaveString, width: float, dt: float) -> float:
    """The delay [s] of an exact estimate: τ plus the two kernels' half-lengths (the top's torque, Tob's Ω̇b)."""
    half = max(1, int(math.ceil(4.0 * width)))
    return string.total_travel_time + 2 * half * dt


def estimate(
    string: WaveString, t: np.ndarray, speed: np.ndarray, drive_torque: np.ndarray, width: float | None = None
):
    """The ``WaveEstimate`` over a whole log: times t [s] (uniform), surface speed [rad/s], drive torque at the
    string [N·m]. ``width`` (samples) fixes the smoothing instead of choosing it from the log's noise."""
    t = np.asarray(t, dtype=float)
    speed = np.asarray(speed, dtype=float)
    drive_torque = np.asarray(drive_torque, dtype=float)
    dt = float(np.median(np.diff(t)))
    chosen, sn, tn = smoothing_width(string, dt, speed, drive_torque)
    width = chosen if width is None else width
    wall = string.wall_torque
    w, dw = gaussian(width)
    om = convolve(speed, w)
    top_torque = convolve(drive_torque, w) - string.drive_inertia * convolve(speed, dw) / dt - string.drive_damping * om
    bit, bottom = march(t, om, top_torque, string.impedance, string.travel_time, string.beta)
    for z, tau, beta in string.below:  # Ω and T are continuous at a joint: the next section starts from them
        bit, bottom = march(t, bit, bottom, z, tau, beta)
    accel = convolve(bit, dw) / dt
    tob = bottom - string.bha_inertia * accel - string.bha_damping * bit - wall * np.sign(np.nanmean(speed))
    return WaveEstimate(bit, tob, width, sn, tn, lag_of(string, width, dt))


class LiveWaveEstimator:
    """The wave estimate fed chunk by chunk: ``feed(t, speed, drive_torque)`` returns (times, bit speed, torque on
    bit) of the samples now final, ``lag`` s behind the newest sample: the offline estimate's values (the same
    kernel width, fixed from the noise of the first ``SETTLE_PERIODS`` first periods of samples, or given)."""

    def __init__(self, string: WaveString, dt: float, width: float | None = None) -> None:
        self.string, self.dt, self.width = string, float(dt), width
        self.t = np.zeros(0)
        self.speed = np.zeros(0)
        self.torque = np.zeros(0)
        self.emitted = -math.inf

    @property
    def lag(self) -> float:
        return lag_of(self.string, self.width, self.dt) if self.width is not None else math.nan

    def feed(self, t: np.ndarray, speed: np.ndarray, drive_torque: np.ndarray):
        self.t = np.concatenate([self.t, t])
        self.speed = np.concatenate([self.speed, speed])
        self.torque = np.concatenate([self.torque, drive_torque])
        if self.width is None and self.t.size * self.dt >= SETTLE_PERIODS * self.string.first_period:
            self.width = smoothing_width(self.string, self.dt, self.speed, self.torque)[0]
        if self.width is None or self.t.size < 3:  # held until the smoothing is fixed
            return np.zeros(0), np.zeros(0), np.zeros(0)
        est = estimate(self.string, self.t, self.speed, self.torque, self.width)
        lag = est.lag + 2 * self.dt
        out = (self.t > self.emitted) & (self.t <= self.t[-1] - lag)
        if out.any():
            self.emitted = float(self.t[out][-1])
        keep = self.t >= self.t[-1] - 3 * lag  # what the next outputs still depend on
        res = self.t[out], est.bit_speed[out], est.torque_on_bit[out]
        self.t, self.speed, self.torque = self.t[keep], self.speed[keep], self.torque[keep]
        return res
