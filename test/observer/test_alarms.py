"""A severity a driller can act on (issue 24): no chattering on cycles that vary like a real rig's.

A real lab log's class flipped severe <-> mild 18 times a minute: its cycles vary (WOB ±14 %,
friction from stop to stop, some cycles do not quite reach zero) and the class was judged over one
period. Now the class is judged over several periods (judge.py): on such cycles, at most one event a
minute after the onset, the class the same as on the true bit speed for >= 90 % of the time, on the
lab (0.4 s) and the field (4 s) scale, with the same defaults.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.detection.config import SEVERITY_LEVEL
from drillstring_observer.core.detection.detector import DetectorConfig, detect
from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_sim.core.variation import cycle_train

RPM = 2 * np.pi / 60
ONE_PERIOD = DetectorConfig(dwell_periods=0.5, judge_periods=0.5)  # the class judged over one period (before)


def estimated(traj):
    p = traj.scenario.parameters
    d = design_observer(p, "kalman")
    y = np.column_stack([traj.surface_speed, traj.motor_current])
    return run(d, p, stamps(traj), traj.truth.voltage, y).z[:, 2]


def measured(traj, seed=3):
    rng = np.random.default_rng(seed)
    b = traj.truth.bit_speed + rng.normal(0.0, 4 * RPM, traj.t.size)
    hit = rng.random(traj.t.size) < 0.002
    b[hit] += rng.choice([-1.0, 1.0], hit.sum()) * rng.uniform(20.0, 80.0, hit.sum()) * RPM
    return b


def per_minute(res, end):
    """Events a minute after the onset (the first event)."""
    onset = res.events[0].time
    return (len(res.events) - 1) / ((end - onset) / 60.0)


def levels(stats, grid, attr="severity"):
    """The class of the detection at each time of grid (-1 where no block covers it)."""
    end = np.array([s.time for s in stats])
    start = end - np.array([s.duration for s in stats])
    lv = np.array([SEVERITY_LEVEL[getattr(s, attr)] for s in stats])
    i = np.minimum(np.searchsorted(end, grid), end.size - 1)
    return np.where((start[i] <= grid) & (grid <= end[i]), lv[i], -1)


def agreement(res, truth, t_end):
    """The share of the classified time after the onset whose class is the one judged on the true bit speed."""
    grid = np.arange(res.events[0].time, t_end, 0.01)
    a, b = levels(res.stats, grid), levels(truth.stats, grid)
    ok = (a >= 0) & (b >= 0)
    return float(np.mean(a[ok] == b[ok]))


SCALES = {"lab": (0.39, 1000.0, 7.0, 120.0, 4 * RPM), "field": (4.0, 100.0, 10.0, 1200.0, 0.2)}


@pytest.mark.parametrize("scale", list(SCALES))
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_varying_cycles_do_not_chatter(scale, seed):
    """6 % of the cycles do not reach zero, periods and peaks within ±10 %, noise: the one-period
    class chatters (as on the real log), the judged one reports the onset and stays."""
    period, rate, speed, duration, noise = SCALES[scale]
    t, b, _ = cycle_train(period, duration, rate, speed, seed=seed)
    b = b + np.random.default_rng(seed).normal(0.0, noise, b.size)
    t_ns, s = np.round(t * 1e9).astype(np.int64), np.full(t.size, speed)
    res, before = detect(t_ns, b, s), detect(t_ns, b, s, ONE_PERIOD)
    assert per_minute(res, duration) <= 1.0, res.events
    assert res.events[-1].severity == "severe"
    assert res.events[0].time <= before.events[0].time + 1e-9  # the onset is as fast as before
    assert res.events[0].time <= 3.5 * period
    if scale == "lab":
        assert per_minute(before, duration) >= 3.0  # the test has teeth: one period chatters here


@pytest.mark.parametrize("name", ["lab-rig-varying", "field-varying"])
def test_rig_like_scenarios_hold_their_class(name):
    """Random WOB ±15 % and μs from stop to stop, sensor noise: <= 1 event a minute after the onset,
    the class that of the true bit speed >= 90 % of the classified time."""
    lab = name.startswith("lab")
    traj = trajectory(name, rate=1000.0 if lab else 100.0)
    bit = measured(traj) if lab else estimated(traj)
    res = detect(stamps(traj), bit, traj.surface_speed)
    truth = detect(stamps(traj), traj.truth.bit_speed, traj.surface_speed)
    assert per_minute(res, traj.t[-1]) <= 1.0, res.events
    assert agreement(res, truth, traj.t[-1]) >= 0.9
    assert res.events[0].severity == "severe"


def test_the_cycle_class_is_kept_beside_the_judged_one():
    """One missing stop: the window's own class (cycle_severity) shows it, the judged class does not."""
    t, b, rest = cycle_train(0.4, 60.0, 1000.0, 7.0, miss=0.0, seed=5)
    miss = (t > 30.0) & (t < 30.4)
    b = np.where(miss & (b < 1.0), 1.0, b)  # the cycle at 30 s does not reach zero
    res = detect(np.round(t * 1e9).astype(np.int64), b, np.full(t.size, 7.0))
    assert [e.severity for e in res.events] == ["severe"]
    around = [s for s in res.stats if 30.0 < s.time < 31.5]
    assert {s.severity for s in around} == {"severe"}
    assert "mild" in {s.cycle_severity for s in around}


def test_a_long_stop_is_not_a_clear():
    """The bit held for 2 s (5 periods) under a turning top drive: no "clear, none, stuck 100 %"."""
    t, b, _ = cycle_train(0.4, 60.0, 1000.0, 7.0, miss=0.0, seed=4)
    b = np.where((t > 30.0) & (t < 32.0), 0.0, b)
    res = detect(np.round(t * 1e9).astype(np.int64), b, np.full(t.size, 7.0))
    assert [(e.kind, e.severity) for e in res.events] == [("start", "severe")]
    assert any(b - a > 1.9 for a, b in res.phases)  # the stop is seen (a long stop in the summary)
