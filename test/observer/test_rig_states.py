"""Rig states beside the class, and summary figures robust to long stops (issue 24).

A stopped rig is neither clear nor stuck; on/off bottom follows the rig's own WOB scale; a stop
longer than a cycle is a long stop, counted apart from the stick-slip cycles.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_observer.core.analysis import analyze
from drillstring_observer.core.analysis.signals import Signals
from drillstring_observer.core.detection.rig_state import (
    NOT_ROTATING,
    OFF_BOTTOM,
    ON_BOTTOM,
    ROTATING,
    STALLED,
    RigState,
)
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.variation import cycle_train


def test_chunks_and_samples_give_the_same_states():
    rng = np.random.default_rng(0)
    n = 5000
    s = np.abs(np.cumsum(rng.normal(0, 0.3, n))) % 3
    s[rng.random(n) < 0.01] = np.nan
    w = np.where(rng.random(n) < 0.5, 100 + rng.normal(0, 50, n), 5.0)
    w[:300] = np.nan
    w[rng.random(n) < 0.05] = np.nan
    e = np.abs(rng.normal(1, 0.7, n))
    a = RigState()
    cuts = [0, 137, 1137, 1138, n]
    vec = np.concatenate([a.feed(s[i:j], w[i:j], e[i:j]) for i, j in zip(cuts, cuts[1:])])
    b = RigState()
    one = np.array([b.step(float(x), float(y), float(z)) for x, y, z in zip(s, w, e)])
    assert np.array_equal(vec, one) and set(vec.tolist()) == {NOT_ROTATING, STALLED, ROTATING, OFF_BOTTOM, ON_BOTTOM}


@pytest.mark.parametrize("wob", [60.0, 15000.0])  # a lab rig's kg, a field string's
def test_on_bottom_follows_the_rig_scale(wob):
    speed = np.r_[np.zeros(100), np.full(300, 7.0)]
    w = np.r_[np.zeros(100), np.full(100, 0.05 * wob), np.full(100, wob), np.full(100, 0.1 * wob)]
    codes = RigState().feed(speed, w)
    assert (codes[:100] == NOT_ROTATING).all()
    assert (codes[200:300] == ON_BOTTOM).all() and (codes[300:] == OFF_BOTTOM).all()


def test_a_stalled_top_drive():
    speed = np.r_[np.full(100, 10.0), np.zeros(100), np.zeros(100)]
    current = np.r_[np.full(100, 50.0), np.full(100, 80.0), np.zeros(100)]
    codes = RigState().feed(speed, None, current)
    assert (codes[:100] == ROTATING).all() and (codes[100:200] == STALLED).all() and (codes[200:] == NOT_ROTATING).all()


def signals_with_stops():
    """Lab-scale stick-slip on bottom for 60 s, a 2 s stop of the rig, 20 s more, then off bottom."""
    t, b, _ = cycle_train(0.4, 100.0, 1000.0, 7.0, miss=0.0, seed=3)
    s = np.full(t.size, 7.0)
    w = np.full(t.size, 60.0)
    stop = (t >= 60.0) & (t < 62.0)
    s[stop], b[stop] = 0.0, 0.0
    off = t >= 82.0
    w[off], b[off] = 2.0, 7.0 + 0.1 * np.sin(2 * np.pi * t[off] / 0.4)
    return Signals(t_ns=np.round(t * 1e9).astype(np.int64), surface_speed=s, bit_speed_measured=b, weight_on_bit=w)


def test_summary_has_the_states_and_long_stops_apart():
    res = analyze(signals_with_stops(), DrillStringParams())
    rs, ss = res.summary.rig_states, res.summary.stick_slip
    assert rs is not None and rs.basis == "on bottom"
    assert rs.time_by_state_s["not rotating"] == pytest.approx(2.0, abs=0.01)
    assert rs.time_by_state_s["on bottom"] == pytest.approx(80.0, abs=0.05)
    assert rs.time_by_state_s["off bottom"] == pytest.approx(18.0, abs=0.05)
    assert 0.8 < rs.stick_slip_share["severe"] <= 1.0  # of the on-bottom time
    assert ss.long_stops == 1 and ss.long_stop_time_s > 1.5
    assert 0.36 < ss.period_p10_s <= ss.median_period_s <= ss.period_p90_s < 0.44  # cycles of 0.4 s ± 10 %
    assert ss.mean_period_s < 0.45  # the long stop is not folded into the cycles
    states = [e.state for e in res.detection.events]
    assert states[0] == "on bottom" and all(states)


def test_no_state_before_a_surface_speed():
    speed = np.r_[np.full(50, np.nan), np.full(50, 7.0)]
    a, b = RigState(), RigState()
    codes = np.concatenate([a.feed(speed[:20]), a.feed(speed[20:])])
    assert (codes[:50] == -1).all() and (codes[50:] == ROTATING).all()
    assert [b.step(float(x)) for x in speed] == codes.tolist()


def test_a_wob_spike_does_not_raise_the_on_bottom_threshold():
    speed = np.full(300, 7.0)
    w = np.full(300, 60.0)
    w[100] = 6000.0  # one sample of a hook-load spike
    codes = RigState().feed(speed, w)
    assert (codes[5:] == ON_BOTTOM).all()
