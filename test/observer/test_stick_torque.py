"""The stick/slip-aware pass's torque-variant defaults (issue 17, torque variant 100 Hz):
chosen by variant and interval, and what they buy through the analysis' own smoother."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions
from drillstring_observer.core.smoothing import make_smoother
from drillstring_observer.core.smoothing.stick.model import TORQUE_STICK, StickConfig, default_config

P = trajectory().scenario.parameters


@pytest.mark.parametrize("h", [0.001, 0.01, 0.02, 0.05, 0.1, 0.5])
def test_current_variant_keeps_the_common_defaults(h):
    assert default_config(design_observer(P, "kalman", "paper", "current"), h) == StickConfig()


def test_torque_defaults_move_with_the_interval():
    d = design_observer(P, "kalman", "paper", "torque")
    sample_grid = dataclasses.replace(TORQUE_STICK, fine_max=1)  # the torque variant keeps the sample grid
    assert default_config(d, 0.002) == default_config(d, 0.01) == sample_grid
    assert default_config(d, 0.1) == default_config(d, 1.0) == StickConfig(fine_max=1)
    hs = [0.01, 0.014, 0.02, 0.05, 0.1]
    walks = [default_config(d, h).slide_walk for h in hs]
    shifts = [default_config(d, h).shift_fraction for h in hs]
    assert np.all(np.diff(walks) > 0) and np.all(np.diff(shifts) < 0)  # monotone between the ends
    mid = default_config(d, 10**-1.5)  # halfway in log(h): the geometric means
    assert mid.slide_walk == pytest.approx(np.sqrt(TORQUE_STICK.slide_walk * StickConfig().slide_walk))
    assert dataclasses.replace(mid, slide_walk=0.3, shift_fraction=0.06) == StickConfig(
        fine_max=1
    )  # nothing else moves


def _rms(traj, z):
    m = traj.t > 5.0
    return (
        float(np.sqrt(np.mean((z[m, 2] - traj.truth.bit_speed[m]) ** 2))),
        float(np.sqrt(np.mean((z[m, -1] - traj.truth.tob[m]) ** 2))),
    )


def test_torque_100hz_stick_pass_meets_the_issue_target_and_beats_rts():
    traj = trajectory("voltage-step", rate=100.0, noise=True, duration=30.0)
    d = design_observer(P, "kalman", "paper", "torque")
    t_ns, u, y = stamps(traj), traj.motor_torque, traj.surface_speed[:, None]
    out = {}
    for est in ("rts", "smoother"):  # the analysis' smoothers, fed in chunks as drillstring_analyze does
        sm = make_smoother(est, d, P, ObserverOptions(sample_period=0.01))
        parts = [sm.feed(t_ns[a : a + 1000], u[a : a + 1000], y[a : a + 1000]) for a in range(0, t_ns.size, 1000)]
        z = np.concatenate([*parts, sm.finish()])
        assert z.shape == (t_ns.size, d.system.n)
        out[est] = _rms(traj, z)
    (bs, ts), (bk, tk) = out["rts"], out["smoother"]
    assert bk <= 0.10 and tk <= 200.0  # issue 17's torque 100 Hz target (RMS after 5 s)
    assert bk < 0.7 * bs and tk < 0.8 * ts  # the defaults buy a clear margin over the linear smoother
