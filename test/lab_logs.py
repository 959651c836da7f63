"""Simulated lab-rig logs for the calibration tests: WOB varying cycle to cycle, bit speed and TOB measured.

The WOB is a seeded, deterministic sequence of levels, each held for one torsional period of the rig
(2π·sqrt(Jb/k)) and drawn uniformly within ±``swing`` of the mean: the cycle-to-cycle variation a real
rig's hook load shows (±14 % on the log of issue 26).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import LAB_RIG, Scenario, SensorNoise, simulate

VOLTS = 15.0  # V: with WOB 80 kg, the rig stays in stick-slip through the WOB swings (20 V and 60 kg
# escape into steady rotation on some seeds: the Karnopp law has both)
WOB = 80.0  # kg


def lab_truth(cutting_torque: float, base: DrillStringParams = LAB_RIG) -> DrillStringParams:
    """The lab rig with k +20 %, Jb -15 % and the given cutting torque [N·m] (as epsilon at its depth of cut)."""
    eps = 2.0 * cutting_torque / (base.Rbit**2 * base.depth_of_cut)
    return base.replace(k=1.2 * base.k, Jb=0.85 * base.Jb, epsilon=eps)


def wob_schedule(params: DrillStringParams, duration: float, mean: float, swing: float, seed: int):
    """((t, WOB), ...): one level per torsional period, uniform within ±swing·mean (seeded)."""
    hold = 2.0 * math.pi * math.sqrt(params.Jb / params.k)
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, duration, hold)
    levels = mean * (1.0 + swing * rng.uniform(-1.0, 1.0, times.size))
    return tuple((float(t), float(w)) for t, w in zip(times, levels))


def lab_log(truth: DrillStringParams, duration: float = 30.0, swing: float = 0.15, seed: int = 3, rate: float = 1e3):
    """(trajectory, measured bit speed, measured TOB, measured top speed): bit speed σ 0.01 rad/s, TOB σ 0.5 %."""
    sc = Scenario(
        duration=duration,
        voltage=((0.0, VOLTS),),
        weight_on_bit=wob_schedule(truth, duration, WOB, swing, seed) if swing else ((0.0, WOB),),
        parameters=truth,
        noise=SensorNoise(0.01, 0.01),
        seed=seed,
    )
    tr = simulate(sc, rate=rate)
    rng = np.random.default_rng(seed + 1000)
    bit = tr.truth.bit_speed + rng.normal(0.0, 0.01, tr.t.size)
    tob = tr.truth.tob + rng.normal(0.0, 0.005 * np.mean(np.abs(tr.truth.tob)), tr.t.size)
    return tr, bit, tob, tr.surface_speed
