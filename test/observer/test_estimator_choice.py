"""The auto estimator (issue 17): the stick/slip-aware estimate kept only where the log
resolves the stuck edges, the linear RTS estimate elsewhere; non-finite estimates rejected."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drillstring_observer.core.analysis import AnalysisConfig, Signals, analyze
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.smoothing.choice import JUMP_LIMITS, choose, edge_jump, jump_limit
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import SensorNoise, preset, simulate


def test_edge_jump_is_the_mean_jump_across_edges_in_stuck_thresholds():
    bit = np.array([3.0, 3.0, 0.0, 0.0, 0.0, 1.0, 3.0])  # entry 3 -> 0, breakaway 0 -> 1
    stuck = bit < 0.5
    assert edge_jump(bit, np.full(7, 2.0), stuck, 0.25) == pytest.approx((3.0 + 1.0) / 2 / 0.5)
    assert np.isnan(edge_jump(bit, np.full(7, 2.0), np.zeros(7, bool), 0.25))


CURRENT = design_observer(DrillStringParams(), "kalman", variant="current")  # states (ϕ, Ωt, Ωb, i, Tob)
TORQUE = design_observer(DrillStringParams(), "kalman", variant="torque")


def _ramps(n_cycles: int = 2) -> np.ndarray:
    """Linear estimates (N, 5) whose bit speed (column 2) ramps 3 -> 0 rad/s and back at
    0.15 rad/s per sample (one stuck threshold of 0.05 x 3 rad/s), stuck for 10 samples."""
    cycle = np.r_[np.linspace(3.0, 0.0, 21)[:-1], np.zeros(10), np.linspace(0.0, 3.0, 21)[:-1], np.full(10, 3.0)]
    z = np.zeros((n_cycles * cycle.size, 5))
    z[:, 2] = np.tile(cycle, n_cycles)
    return z


def test_choose_keeps_a_finite_estimate_where_edges_are_resolved():
    z = _ramps()
    args = (z[:, 2] < 0.15, np.full(z.shape[0], 3.0), 0.05, CURRENT)
    other = z + 0.01
    pick, kept = choose(z, lambda: other, *args)
    assert pick.jump == pytest.approx(1.0) and pick.jump <= jump_limit(CURRENT) and pick.stick and kept is other
    bad = other.copy()
    bad[5, 4] = np.inf
    pick, kept = choose(z, lambda: bad, *args)
    assert pick.why == "non-finite stick/slip-aware estimate" and kept is z
    assert choose(z, lambda: z, *args)[0].why == "no stick-slip found"


@pytest.mark.parametrize("design", [CURRENT, TORQUE], ids=["current", "torque"])
def test_choose_skips_the_pass_where_edges_fall_between_samples(design):
    z = np.zeros((40, 5))
    z[:, 2] = np.where((np.arange(40) // 10) % 2 == 0, 3.0, 0.0)  # 3 rad/s in one sample: 20 thresholds
    args = (z[:, 2] < 0.15, np.full(40, 3.0), 0.05, design)
    ran = []
    pick, kept = choose(z, lambda: ran.append(1) or z + 1.0, *args)
    assert not pick.stick and kept is z and not ran and pick.jump == pytest.approx(20.0)
    assert choose(z, lambda: z + 1.0, *args, gate=False)[0].stick  # --estimator smoother: not gated


def test_limits_per_variant():
    assert jump_limit(CURRENT) == JUMP_LIMITS["current"] < jump_limit(TORQUE) == JUMP_LIMITS["torque"]


def _signals(rate: float) -> tuple[Signals, object]:
    sc = dataclasses.replace(preset("voltage-step"), noise=SensorNoise(0.01, 0.1), duration=30.0)
    tr = simulate(sc, rate=rate)
    sig = Signals(np.round(tr.t * 1e9).astype(np.int64), tr.surface_speed, tr.motor_current, tr.truth.voltage)
    return sig, sc.parameters


# 10 Hz: the samples do not resolve the edges, auto keeps RTS; with --fine-grid the current variant's pass runs
# on the fine grid (stick_fine), where J per fine row passes, and auto keeps it
@pytest.mark.parametrize(
    "rate, fine, share, same_as", [(100.0, 1, 1.0, "smoother"), (10.0, 1, 0.0, "rts"), (10.0, 10, 1.0, "smoother")]
)
def test_auto_is_the_default_and_picks_per_rate(rate, fine, share, same_as):
    sig, p = _signals(rate)
    auto = analyze(sig, p, AnalysisConfig(fine_grid=fine)) if fine > 1 else analyze(sig, p)  # the default configuration
    assert AnalysisConfig().estimator == "auto" and auto.summary.observer.estimator == "auto"
    assert auto.summary.observer.stick_share == share
    other = analyze(sig, p, AnalysisConfig(estimator=same_as, fine_grid=fine))
    np.testing.assert_array_equal(auto.z, other.z)
