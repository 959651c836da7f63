"""Shared test helpers (imported as `helpers`)."""

from __future__ import annotations

import dataclasses
import os
import sys
from pathlib import Path

import numpy as np

from drillstring_sim.core.scenarios import SensorNoise, Trajectory, preset, simulate

ROOT = Path(__file__).resolve().parents[1]

NOISE = SensorNoise(surface_speed=0.01, motor_current=0.1)
_CACHE: dict = {}


def trajectory(
    name: str = "voltage-step", rate: float = 100.0, noise: bool = False, duration: float | None = None
) -> Trajectory:
    key = (name, rate, noise, duration)
    if key not in _CACHE:
        sc = preset(name)
        if noise:
            sc = dataclasses.replace(sc, noise=NOISE)
        _CACHE[key] = simulate(sc, rate=rate, duration=duration)
    return _CACHE[key]


def stamps(traj: Trajectory) -> np.ndarray:
    return np.round(traj.t * 1e9).astype(np.int64)


def true_stick_phases(traj: Trajectory, threshold: float = 0.05, min_len: float = 0.2, after: float = 5.0):
    st = traj.truth.bit_speed < threshold
    t = traj.t
    on = np.flatnonzero(st & ~np.r_[False, st[:-1]])
    off = np.flatnonzero(~st & np.r_[False, st[:-1]])
    out = []
    for a in on:
        j = np.searchsorted(off, a)
        b = off[j] if j < off.size else t.size - 1
        if t[b] - t[a] >= min_len and t[a] >= after:
            out.append((float(t[a]), float(t[b])))
    return out


def tool(name: str) -> list[str]:
    """Command line of a console script of this package, installed or from source."""
    exe = Path(sys.executable).parent / name
    if exe.exists():
        return [str(exe)]
    module = {
        "drillstring_sim": "drillstring_sim.cli.sim",
        "drillstring_analyze": "drillstring_observer.cli.analyze",
        "drillstring_replay": "drillstring_observer.cli.replay",
        "drillstring_record": "drillstring_observer.cli.record",
        "drillstring_observer": "drillstring_observer.cli.observer",
        "drillstring_monitor": "drillstring_observer.cli.monitor",
        "drillstring_fleet": "drillstring_observer.cli.fleet",
        "drillstring_map": "drillstring_sim.cli.map",
        "drillstring_calibrate": "drillstring_observer.cli.calibrate",
        "drillstring_import": "drillstring_observer.cli.import",
    }[name]
    return [sys.executable, "-m", module]


def env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = str(ROOT) + os.pathsep + e.get("PYTHONPATH", "")
    return e
