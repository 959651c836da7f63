"""The edge refinement's likelihoods (one matrix product for all edges and shifts) equal
the per-sample filter run for every shift."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions
from drillstring_observer.core.smoothing.rts import RtsSmoother, steady
from drillstring_observer.core.smoothing.stick.passes import filter_states
from drillstring_observer.core.smoothing.stick.refine import _template, _window_loglik
from drillstring_observer.core.smoothing.stick.smoother import StickConfig, stick_model, stuck_mask


def _case(variant, rate):
    traj = trajectory("voltage-step", rate=rate, noise=True, duration=30.0)
    p = traj.scenario.parameters
    d = design_observer(p, "kalman", "paper", variant)
    if variant == "current":
        u, y = traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])
    else:
        u, y = traj.motor_torque, traj.surface_speed[:, None]
    sm = RtsSmoother(d, p, ObserverOptions(sample_period=1 / rate))
    zs = np.concatenate([sm.feed(stamps(traj), u, y), sm.finish()])
    cfg = StickConfig()
    st, period = stuck_mask(zs[:, 2], y[:, 0], 1 / rate, cfg)
    M = stick_model(d, p, 1 / rate, cfg, u, y, zs)
    s = d.system.state_scale
    P0 = steady(d, 1 / rate)[4] / np.outer(s, s)
    return M, zs[0] / s, P0, u, y, st, int(round(cfg.shift_fraction * period * rate))


@pytest.mark.parametrize("form", ["maps", "steps"])
@pytest.mark.parametrize("variant,rate", [("current", 100.0), ("torque", 100.0), ("torque", 10.0)])
def test_window_loglik_equals_the_per_sample_filter(variant, rate, form, monkeypatch):
    """Both forms of the refinement's likelihoods (one product with the tabulated maps; the
    step recursion that long periods use, here by a zero ``MAPS_MAX``) equal the reference."""
    import stick_reference as ref

    from drillstring_observer.core.smoothing.stick import refine as stick_refine

    if form == "steps":
        monkeypatch.setattr(stick_refine, "MAPS_MAX", 0)

    M, x0, P0, u, y, st, D = _case(variant, rate)
    D = min(D, 8)  # the reference loops over shifts and steps: keep it small
    xf, Pf, _, _, _ = filter_states(M, x0, u, y, P0, st, loglik=False)
    edges = np.flatnonzero(st[1:] & ~st[:-1]) + 1  # stick entries
    edges = edges[(edges > 2 * D + 1) & (edges + 2 * D + 1 <= st.size)][:6]
    assert edges.size >= 3
    W, shifts = 4 * D + 2, np.arange(-D, D + 1)
    first = 2 * D + 1 + shifts
    modes = np.arange(W)[None, :] >= first[:, None]
    w0 = edges - 2 * D - 1
    rows = w0[:, None] + np.arange(W)[None, :]
    Pw = Pf[w0].mean(axis=0)
    tpl = _template(M, Pw, modes, first)
    assert tpl[0] == form
    got = _window_loglik(M, tpl, xf[w0], u[rows], y[rows])
    want = ref.window_loglik(M, Pw, modes, xf[w0], u[rows], y[rows])
    assert got.shape == (edges.size, shifts.size)
    assert np.max(np.abs(got - want)) < 1e-9 * np.max(np.abs(want))
    assert np.array_equal(np.argmax(got, axis=1), np.argmax(want, axis=1))


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_stored_rts_gains_equal_computed_ones(variant):
    """The RTS gains copied from stored run schedules (a first pass stores the runs without
    them, the first final pass fills in the rows it uses, the next copies them) give the
    smoothed states of the gains computed from P and P⁻, to rounding."""
    from drillstring_observer.core.smoothing.stick.passes import rts_states, schedules

    M, x0, P0, u, y, st, _ = _case(variant, 100.0)
    filter_states(M, x0, u, y, P0, st, loglik=False)  # stores the runs, without A
    filled = schedules(M).entries()
    assert filled and not any(int(e[-1]) for e in filled)
    outs = []
    for _ in range(2):  # fills A in, then copies it
        xf, Pf, xp, Pp, _, A = filter_states(M, x0, u, y, P0, st, loglik=False, gains=True)
        outs.append((rts_states(M, xf, Pf, xp, Pp, A), rts_states(M, xf, Pf, xp, Pp)))
    assert any(int(e[-1]) for e in filled)  # rows of A stored
    for got, want in outs:
        scale = np.max(np.abs(want), axis=0)
        assert np.max(np.abs(got - want) / scale) < 1e-12
