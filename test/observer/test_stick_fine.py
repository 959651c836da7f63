"""The stick/slip-aware pass's finer internal grid at low rates (issue 17, item 4): rows per
interval from the stick-slip period, the fine rows, the refinement's likelihood over the real
samples only, and what it buys at 10 Hz (and that 100 Hz is untouched)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions
from drillstring_observer.core.smoothing.rts import RtsSmoother, steady
from drillstring_observer.core.smoothing.stick.fine import fine_grid, fine_model, fine_steps, grid_steps
from drillstring_observer.core.smoothing.stick.smoother import (
    StickConfig,
    stick_model,
    stick_smooth_segment,
    stuck_mask,
)

P = trajectory().scenario.parameters


@pytest.mark.parametrize(
    "h,period,m",
    [
        (0.01, 4.0, 1),
        (0.02, 4.0, 1),
        (0.05, 4.0, 3),
        (0.1, 4.0, 5),
        (0.1, 2.0, 10),
        (1.0, 4.0, 10),
        (0.1, float("nan"), 1),
    ],
)
def test_rows_per_interval_follow_the_period(h, period, m):
    assert fine_steps(h, period, StickConfig(fine_max=10)) == m
    assert fine_steps(h, period, StickConfig(fine_max=1)) == 1


@pytest.mark.parametrize("foh", [False, True])
def test_fine_rows_hold_the_samples(foh):
    rng = np.random.default_rng(3)
    u, y, x = rng.normal(size=7), rng.normal(size=(7, 2)), rng.normal(size=(7, 5))
    meas = np.ones(7, bool)
    meas[4] = False
    uf, yf, xf, mf = fine_grid(u, y, x, meas, 4, foh)
    assert uf.shape == (25,) and yf.shape == (25, 2) and xf.shape == (25, 5)
    assert np.array_equal(uf[::4], u) and np.array_equal(xf[::4], x)
    assert np.array_equal(np.flatnonzero(mf), [0, 4, 8, 12, 20, 24]) and not yf[~mf].any()
    assert np.array_equal(yf[mf], y[meas])
    half = uf[1:-1:4] if not foh else uf[2::4]
    assert np.allclose(half, u[:-1] if not foh else 0.5 * (u[:-1] + u[1:]))  # held or linear between samples
    assert np.allclose(xf[2::4], 0.5 * (x[:-1] + x[1:]))


def _case(variant, rate, duration=30.0, name="voltage-step"):
    traj = trajectory(name, rate=rate, noise=True, duration=duration)
    p = traj.scenario.parameters
    d = design_observer(p, "kalman", "paper", variant)
    u = traj.truth.voltage if variant == "current" else traj.motor_torque
    y = (
        np.column_stack([traj.surface_speed, traj.motor_current])
        if variant == "current"
        else traj.surface_speed[:, None]
    )
    sm = RtsSmoother(d, p, ObserverOptions(sample_period=1 / rate))
    zs = np.concatenate([sm.feed(stamps(traj), u, y), sm.finish()])
    return traj, d, u, y, zs


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_window_likelihood_over_real_samples_equals_per_sample_filter(variant):
    """The refinement's windows on a fine grid: likelihood of the real samples only, the
    pseudo-measurements at every stuck row, equal to the per-sample filter."""
    import stick_reference as ref

    from drillstring_observer.core.smoothing.stick.refine import _template, _window_loglik

    traj, d, u, y, zs = _case(variant, 10.0)
    cfg = StickConfig(fine_max=10)
    M = fine_model(stick_model(d, P, 0.1, cfg, u, y, zs), d, P, 0.1, cfg, 4)
    uf, yf, xf, mf = fine_grid(u, y, zs, None, 4, d.input_foh)
    s = d.system.state_scale
    W, D = 22, 5
    first = 2 * D + 1 + np.arange(-D, D + 1)
    modes = np.arange(W)[None, :] >= first[:, None]
    w0 = np.array([40, 121, 402])  # three phases against the samples
    pat = mf[w0[0] : w0[0] + W]
    rows = w0[:, None] + np.arange(W)
    x0 = xf[w0] / s
    P0 = steady(d, 0.1)[4] / np.outer(s, s)
    for e in range(3):
        pat = mf[rows[e]]
        tpl = _template(M, P0, modes, first, maps=True, meas=pat)
        assert tpl[0] == "steps"
        ll = _window_loglik(M, tpl, x0[e : e + 1], uf[rows[e : e + 1]], yf[rows[e : e + 1]])
        llr = ref.window_loglik(M, P0, modes, x0[e : e + 1], uf[rows[e : e + 1]], yf[rows[e : e + 1]], meas=pat)
        assert np.allclose(ll, llr, rtol=1e-9, atol=1e-9)


def _rms(traj, z):
    m = traj.t > 5.0
    return (
        float(np.sqrt(np.mean((z[m, 2] - traj.truth.bit_speed[m]) ** 2))),
        float(np.sqrt(np.mean((z[m, -1] - traj.truth.tob[m]) ** 2))),
    )


def test_fine_grid_beats_the_sample_grid_and_rts_at_10hz():
    """Current variant, 10 Hz, Table 1's rig: on the sample grid the pass is worse than the
    linear smoother (edges on samples where the bit already slides); on the fine grid better."""
    traj, d, u, y, zs = _case("current", 10.0, duration=60.0)
    cfg = StickConfig(fine_max=10)
    assert fine_steps(0.1, stuck_mask(zs[:, 2], y[:, 0], 0.1, cfg)[1], cfg) > 1
    P0 = steady(d, 0.1)[4]
    fine = _rms(traj, stick_smooth_segment(d, P, 0.1, u, y, zs, P0, cfg))
    coarse = _rms(traj, stick_smooth_segment(d, P, 0.1, u, y, zs, P0, dataclasses.replace(cfg, fine_max=1)))
    rts = _rms(traj, zs)
    assert fine[0] < rts[0] < coarse[0] and fine[1] < rts[1] < coarse[1]


@pytest.mark.parametrize(
    "name,variant", [("voltage-step", "current"), ("voltage-step", "torque"), ("lab-rig", "current")]
)
def test_100hz_stays_on_the_sample_grid(name, variant):
    """100 Hz resolves the edges (J within the limit), also on the lab rig, whose 0.4 s period
    alone would ask for 5 rows per interval: the pass's estimate is the sample grid's, bitwise."""
    traj, d, u, y, zs = _case(variant, 100.0, name=name)
    p = traj.scenario.parameters
    cfg = StickConfig(fine_max=10)
    st, period = stuck_mask(zs[:, 2], y[:, 0], 0.01, cfg)
    assert grid_steps(d, 0.01, zs[:, 2], y[:, 0], st, period, cfg) == 1
    assert fine_steps(0.01, period, cfg) == (5 if name == "lab-rig" else 1)
    P0 = steady(d, 0.01)[4]
    a = stick_smooth_segment(d, p, 0.01, u, y, zs, P0, cfg)
    b = stick_smooth_segment(d, p, 0.01, u, y, zs, P0, dataclasses.replace(cfg, fine_max=1))
    assert np.array_equal(a, b) and not np.array_equal(a, zs)


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_fine_grid_passes_equal_per_sample_loops(variant):
    """On a fine grid (real measurements every 6th row, pseudo-measurements at every stuck row)
    the vectorised filter and RTS pass equal the per-sample loops."""
    import stick_reference as ref

    from drillstring_observer.core.smoothing.stick.passes import filter_states, rts_states

    traj, d, u, y, zs = _case(variant, 10.0)
    cfg = StickConfig(fine_max=10)
    m = 6
    M = fine_model(stick_model(d, P, 0.1, cfg, u, y, zs), d, P, 0.1, cfg, m)
    uf, yf, xl, mf = fine_grid(u, y, zs, None, m, d.input_foh)
    st = stuck_mask(xl[:, 2], np.interp(np.arange(uf.size) / m, np.arange(u.size), y[:, 0]), 0.1 / m, cfg)[0]
    assert st.any() and (~st).any()
    s = d.system.state_scale
    x0, P0 = xl[0] / s, steady(d, 0.1)[4] / np.outer(s, s)
    out, ll = ref.filter_pass(M, x0[None], P0[None], uf[None], yf[None], st[None], ref.bumps(st[None]), meas=mf)
    xr = ref.rts_pass(M, *out)
    xf, Pf, xp, Pp, ll2 = filter_states(M, x0, uf, yf, P0, st, mf)
    xs = rts_states(M, xf, Pf, xp, Pp)
    scale = np.max(np.abs(xr), axis=0)
    assert np.max(np.abs(Pp - out[3][:, 0])) < 1e-9 * np.max(np.abs(out[3][:, 0]))
    assert np.max(np.abs(xs - xr) / scale) < 1e-9
    assert ll2 == pytest.approx(ll[0], rel=1e-9)
