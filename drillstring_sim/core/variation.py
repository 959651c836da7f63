"""Inputs that vary like a rig's: a random weight on bit and a static friction that changes from stop to stop.

A real string's stick-slip is not perfectly periodic: the WOB the driller holds wanders by ±10-15 % around
its set point as the bit drills on (the brake is let off in steps, the hole's friction changes), and the
rock at the bit, hence the static friction that a stuck bit must break, is not the same at two stops. The
presets' stick-slip is a limit cycle; these schedules make scenarios whose cycles vary as a rig's do.

Both are seeded and deterministic (the same seed, the same schedule), piecewise constant (the simulator
integrates each piece exactly), and scale-free: every time in them is a multiple of the stick-slip
period the caller gives (a lab rig's 0.4 s, a field string's 4-20 s).

* ``wob_schedule``: the WOB schedule multiplied by 1 + x(t), x a discretised Ornstein-Uhlenbeck process
  (correlation time ``correlation_periods`` periods, standard deviation ``fraction``/2, clipped to
  ±``fraction``), held for a quarter period at a time.
* ``friction_schedule``: μs drawn afresh once a period (about once a stop), uniform within ±``fraction``
  of its nominal value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Schedule = tuple[tuple[float, float], ...]

STEPS_PER_PERIOD = 4  # the WOB is held for a quarter period at a time


@dataclass(frozen=True)
class RigVariation:
    """How a scenario's inputs vary (``Scenario.variation``): laid out as schedules for the length simulated
    (``Scenario.expanded``), so a run of any duration varies throughout."""

    period: float  # s: the stick-slip period, the time scale of the variation
    wob: float = 0.15  # WOB within ±this fraction of its schedule
    correlation_periods: float = 3.0
    mu_s: float = 0.1  # μs within ±this fraction, drawn once a period
    seed: int = 1


def _rng(seed: int, stream: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, stream]))


def _value_at(sched: Schedule, t: float) -> float:
    v = sched[0][1]
    for ti, vi in sched:
        if ti > t:
            break
        v = vi
    return v


def wob_schedule(
    base: Schedule,
    duration: float,
    period: float,
    fraction: float = 0.15,
    correlation_periods: float = 3.0,
    seed: int = 1,
) -> Schedule:
    """``base`` (kg, from t = 0) times 1 + x(t): x an OU process of correlation time ``correlation_periods``
    periods and standard deviation fraction/2, clipped to ±fraction; a new value every quarter period, and
    at each change of ``base``."""
    if not (period > 0 and duration > 0 and 0 <= fraction < 1 and correlation_periods > 0):
        raise ValueError(f"wob_schedule needs period, duration > 0 and 0 <= fraction < 1, got {period}, {fraction}")
    h = period / STEPS_PER_PERIOD
    n = int(math.ceil(duration / h)) + 1
    a = math.exp(-1.0 / (correlation_periods * STEPS_PER_PERIOD))
    sigma = 0.5 * fraction
    e = _rng(seed, 0).normal(0.0, sigma * math.sqrt(1.0 - a * a), n)
    x = np.empty(n)
    x[0] = _rng(seed, 1).normal(0.0, sigma)
    for k in range(1, n):
        x[k] = a * x[k - 1] + e[k]
    x = np.clip(x, -fraction, fraction)
    times = sorted({round(k * h, 9) for k in range(n) if k * h < duration} | {t for t, _ in base})
    idx = [min(int(t / h + 1e-9), n - 1) for t in times]
    return tuple((t, _value_at(base, t) * (1.0 + float(x[i]))) for t, i in zip(times, idx))


def friction_schedule(mu_s: float, duration: float, period: float, fraction: float = 0.1, seed: int = 1) -> Schedule:
    """μs from t = 0, drawn afresh once a period (about once a stop) within ±fraction of ``mu_s``."""
    if not (period > 0 and duration > 0 and 0 <= fraction < 1 and mu_s > 0):
        raise ValueError(f"friction_schedule needs period, duration, mu_s > 0 and 0 <= fraction < 1, got {fraction}")
    n = int(math.ceil(duration / period))
    draws = _rng(seed, 2).uniform(-fraction, fraction, n)
    return tuple((round(k * period, 9), mu_s * (1.0 + float(d))) for k, d in enumerate(draws))


def cycle_train(
    period: float,
    duration: float,
    rate: float,
    speed: float,
    miss: float = 0.06,
    spread: float = 0.1,
    seed: int = 1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A bit speed of stick-slip cycles that vary as a real rig's log does (no simulation: a signal).

    Each cycle (``period`` s within ±``spread``) is a stop of 15-35 % of it, then a slip hump that brings
    the mean to ``speed`` (rad/s) with a peak within ±``spread``; a share ``miss`` of the cycles do not
    quite reach zero (their minimum is 5-25 % of ``speed``). Returns the times (s, at ``rate`` Hz), the bit
    speed and whether the bit is at rest, per sample."""
    rng = _rng(seed, 3)
    t = np.arange(int(duration * rate) + 1) / rate
    bit, rest = np.zeros(t.size), np.zeros(t.size, dtype=bool)
    t0 = 0.0
    while t0 < duration:
        p = period * (1.0 + rng.uniform(-spread, spread))
        stuck = p * rng.uniform(0.15, 0.35)
        low = speed * rng.uniform(0.05, 0.25) if rng.random() < miss else 0.0
        i = (t >= t0) & (t < t0 + p)
        x = t[i] - t0
        slip = x >= stuck
        hump = np.sin(np.pi * (x - stuck) / (p - stuck)) ** 2
        # the hump's mean over the slip is half its height: the cycle's mean is ``speed`` (within the spread)
        height = (speed * p - low * p) / (0.5 * (p - stuck)) * (1.0 + rng.uniform(-spread, spread))
        bit[i] = low + np.where(slip, height * hump, 0.0)
        rest[i] = ~slip & (low == 0.0)
        t0 += p
    return t, bit, rest
