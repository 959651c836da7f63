"""Edge refinement on long stick-slip periods at high rates: the candidate shifts thin out past
``MAX_SHIFTS`` (the schedule grows as shifts × window, 1.5 GB for a 20 s period at 200 Hz with
every shift), and the edges still move to the measurements' most likely place."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions
from drillstring_observer.core.smoothing.rts import RtsSmoother, steady
from drillstring_observer.core.smoothing.stick import refine as stick_refine
from drillstring_observer.core.smoothing.stick.passes import filter_states
from drillstring_observer.core.smoothing.stick.refine import MAX_SHIFTS, candidate_shifts, refine_edges
from drillstring_observer.core.smoothing.stick.smoother import StickConfig, stick_model


@pytest.mark.parametrize("D", [1, 12, 120, 121, 400, 1200])
def test_candidate_shifts(D):
    s = candidate_shifts(D)
    assert s.size <= MAX_SHIFTS and 0 in s and np.array_equal(s, -s[::-1]) and s[-1] <= D
    assert np.all(np.diff(s) == np.diff(s)[0])
    if 2 * D + 1 <= MAX_SHIFTS:  # every sample up to D = 120: the presets' edges are refined as before
        assert np.array_equal(s, np.arange(-D, D + 1))
    else:
        assert s[-1] > D - np.diff(s)[0]  # the range still reaches D within one stride


def _edges(st):
    return np.flatnonzero(st[1:] != st[:-1]) + 1


def test_strided_refinement_moves_displaced_edges_back(monkeypatch):
    monkeypatch.setattr(stick_refine, "MAX_SHIFTS", 9)  # D = 20 here: a stride of 5 samples
    traj = trajectory("stick-slip", rate=100.0, noise=True, duration=20.0)
    p = traj.scenario.parameters
    d = design_observer(p, "kalman", "paper", "torque")
    u, y = traj.motor_torque, traj.surface_speed[:, None]
    sm = RtsSmoother(d, p, ObserverOptions(sample_period=0.01))
    zs = np.concatenate([sm.feed(stamps(traj), u, y), sm.finish()])
    cfg = StickConfig()
    M = stick_model(d, p, 0.01, cfg, u, y, zs)
    s = d.system.state_scale
    P0 = steady(d, 0.01)[4] / np.outer(s, s)
    truth = traj.truth.stuck.copy()
    shifted = np.roll(truth, 10)  # every edge 10 samples late
    xf, Pf, _, _, _ = filter_states(M, zs[0] / s, u, y, P0, shifted, loglik=False)
    D = 20
    out = refine_edges(M, shifted, xf, Pf, u, y, D)
    assert all(tpl[0][1].shape[0] <= 9 for tpl in M.templates.values())  # the schedules of 9 shifts, not 41
    e_in, e_out = _edges(shifted), _edges(out)
    inner = (e_in > 2 * D + 1) & (e_in + 2 * D + 1 <= truth.size)
    assert e_out.size == e_in.size
    moved = e_out[inner] - e_in[inner]
    assert np.all(moved % 5 == 0)
    err_in = np.abs(e_in[inner] - _edges(truth)[inner]).mean()
    err_out = np.abs(e_out[inner] - _edges(truth)[inner]).mean()
    assert err_out < 0.5 * err_in
