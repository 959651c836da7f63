"""Inputs that vary like a rig's (issue 24): seeded, bounded, on the period's time scale."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_sim.core.scenarios import preset, simulate
from drillstring_sim.core.variation import cycle_train, friction_schedule, wob_schedule
from drillstring_sim.errors import ParameterError


@pytest.mark.parametrize("period", [0.4, 3.9, 12.0])
def test_wob_varies_within_its_band_with_a_correlation_of_periods(period):
    sched = wob_schedule(((0.0, 1000.0),), 400 * period, period, seed=4)
    assert sched == wob_schedule(((0.0, 1000.0),), 400 * period, period, seed=4)  # deterministic
    assert sched != wob_schedule(((0.0, 1000.0),), 400 * period, period, seed=5)
    t, w = np.array(sched).T
    assert t[0] == 0.0 and np.allclose(np.diff(t), period / 4, rtol=1e-6)
    x = w / 1000.0 - 1.0
    assert np.abs(x).max() <= 0.15 + 1e-12 and 0.04 < x.std() < 0.1
    lag = 3 * 4  # three periods: correlation exp(-1)
    r = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert 0.15 < r < 0.6


def test_friction_is_drawn_once_a_period():
    sched = friction_schedule(0.6, 100.0, 0.5, seed=2)
    t, mu = np.array(sched).T
    assert len(sched) == 200 and np.allclose(np.diff(t), 0.5)
    assert np.all(np.abs(mu / 0.6 - 1.0) <= 0.1) and len(set(mu)) == 200


def test_varying_presets_keep_their_stick_slip():
    traj = simulate(preset("lab-rig-varying"), rate=1000.0)
    st = traj.truth.stuck
    on = traj.t[1:][st[1:] & ~st[:-1]]
    assert on.size > 250 and on[-1] > 115.0  # every cycle stops, to the end
    period = np.diff(on)
    assert 0.40 < np.median(period) < 0.46 and np.percentile(period, 90) - np.percentile(period, 10) > 0.02
    assert 0.84 < traj.truth.wob.min() / 60.0 < 0.9 and traj.truth.wob.max() / 60.0 > 1.1


def test_static_friction_must_stay_above_the_dynamic():
    from dataclasses import replace

    with pytest.raises(ParameterError, match="static_friction"):
        replace(preset("lab-rig"), static_friction=((0.0, 0.2),))


def test_a_cycle_train_has_its_mean_and_misses():
    t, b, rest = cycle_train(0.4, 100.0, 1000.0, 7.0, miss=0.2, seed=1)
    assert abs(b.mean() / 7.0 - 1.0) < 0.1 and 0.1 < rest.mean() < 0.3
    assert np.all(b[rest] == 0.0) and b.min() == 0.0


def test_a_longer_run_varies_throughout():
    """--duration beyond the preset's: the variation is laid out for the length simulated."""
    traj = simulate(preset("field-varying"), rate=10.0, duration=900.0)
    late = traj.truth.wob[traj.t > 600.0]
    assert late.std() / late.mean() > 0.03
    assert traj.scenario.variation is None and traj.scenario.static_friction[-1][0] > 850.0
