"""Accuracy targets of the issue, and the two faces agreeing."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.estimation.batch import BatchObserver, run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions, StreamingObserver

P = trajectory().scenario.parameters


def observe(traj, design="kalman", poles="paper", variant="current", options=None):
    d = design_observer(P, design, poles, variant)
    if variant == "current":
        u, y = traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])
    else:
        u, y = traj.motor_torque, traj.surface_speed[:, None]
    return d, run(d, P, stamps(traj), u, y, options), u, y


def rms_errors(traj, res, after=5.0):
    m = traj.t > after
    eb = res.z[m, 2] - traj.truth.bit_speed[m]
    et = res.z[m, -1] - traj.truth.tob[m]
    return float(np.sqrt(np.mean(eb**2))), float(np.sqrt(np.mean(et**2)))


def test_poles_paper_noise_free_1khz():
    traj = trajectory(rate=1000.0)
    bit, tob = rms_errors(traj, observe(traj, "poles")[1])
    assert bit < 0.1 and tob < 300.0


def test_kalman_with_noise_100hz_and_poles_far_worse():
    traj = trajectory(rate=100.0, noise=True)
    bit, tob = rms_errors(traj, observe(traj, "kalman")[1])
    assert bit < 0.3 and tob < 400.0
    pbit, ptob = rms_errors(traj, observe(traj, "poles")[1])
    assert pbit > 30 * bit and ptob > 30 * tob  # the paper's gains amplify the noise


def test_kalman_with_noise_10hz():
    traj = trajectory(rate=10.0, noise=True)
    bit, tob = rms_errors(traj, observe(traj, "kalman")[1])
    assert bit < 0.4 and tob < 450.0


def test_torque_variant_converges():
    traj = trajectory(rate=100.0)
    bit, tob = rms_errors(traj, observe(traj, "kalman", variant="torque")[1])
    assert bit < 0.8 and tob < 600.0


def assert_same(a, b, rel=1e-9):
    a, b = np.asarray(a), np.asarray(b)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    scale = np.nanmax(np.abs(b), axis=0)
    assert np.all(np.nanmax(np.abs(a - b), axis=0) <= rel * scale)


@pytest.mark.parametrize("design", ["kalman", "poles"])
@pytest.mark.parametrize("variant", ["current", "torque"])
def test_streaming_equals_batch(design, variant):
    traj = trajectory(rate=100.0, noise=True, duration=30.0)
    d, res, u, y = observe(traj, design, variant=variant)
    so = StreamingObserver(d, P)
    zs = np.array([so.step(int(t), float(uu), yy) for t, uu, yy in zip(stamps(traj), u, y)])
    assert_same(zs, res.z)


def test_streaming_equals_batch_on_messy_input():
    traj = trajectory(rate=100.0, noise=True, duration=30.0)
    t = stamps(traj).copy()
    rng = np.random.default_rng(3)
    t += rng.integers(-200_000, 200_000, t.size)  # ±0.2 ms jitter
    t[1000:] += 2_000_000_000  # a 2 s dropout: re-initialise
    t[1500:1510] -= 3_000  # slightly out of order... (still increasing: only jitter)
    t[2000] = t[1999]  # duplicate
    t[2100] = t[2099] - 5_000_000  # out of order
    t[2500:] += 3_000_000  # an irregular interval (30 % longer than nominal) once
    u = traj.truth.voltage.copy()
    y = np.column_stack([traj.surface_speed, traj.motor_current])
    y[300, 0] = np.nan
    y[301, 1] = np.inf
    u[302] = np.nan
    d = design_observer(P, "kalman")
    res = run(d, P, t, u, y)
    so = StreamingObserver(d, P)
    zs = np.array(
        [z if (z := so.step(int(a), float(b), c)) is None else z.copy() for a, b, c in zip(t, u, y)], dtype=object
    )
    stream = np.array([np.full(5, np.nan) if z is None else z for z in zs])
    assert_same(stream, res.z)
    assert res.skipped == so.skipped and res.resets == so.resets
    assert res.skipped["nonfinite"] == 3 and res.skipped["duplicate"] == 1 and res.skipped["out_of_order"] == 1
    assert res.resets["gap"] == 1
    assert np.all(np.isfinite(res.z[res.accepted]))


def messy_input():
    traj = trajectory(rate=100.0, noise=True, duration=30.0)
    t = stamps(traj).copy()
    t[1000:] += 2_000_000_000  # a dropout
    t[2000] = t[1999]  # duplicate
    t[2100] = t[2099] - 5_000_000  # out of order
    t[2500:] += 3_000_000  # an irregular interval
    t[2800:] -= 20_000_000_000  # the log loops back
    u = traj.truth.voltage.copy()
    y = np.column_stack([traj.surface_speed, traj.motor_current])
    y[300:340, 0] = np.nan
    return t, u, y


@pytest.mark.parametrize("sizes", [[1], [7, 1, 250], [999], [1000, 1, 1], [2999, 1]])
def test_chunked_batch_equals_whole(sizes):
    """The analysis feeds a long log in chunks: any cut gives the whole-array estimates,
    whatever falls on the cut (a gap, a duplicate, a skipped sample, a jump back)."""
    t, u, y = messy_input()
    d = design_observer(P, "kalman")
    whole = run(d, P, t, u, y)
    bo = BatchObserver(d, P)
    parts, lo, k = [], 0, 0
    while lo < t.size:
        hi = min(t.size, lo + sizes[k % len(sizes)])
        parts.append(bo.feed(t[lo:hi], u[lo:hi], y[lo:hi]))
        lo, k = hi, k + 1
    z = np.concatenate([r.z for r in parts])
    assert_same(z, whole.z, rel=1e-12)
    assert parts[-1].skipped == whole.skipped and parts[-1].resets == whole.resets
    assert np.array_equal(np.concatenate([r.accepted for r in parts]), whole.accepted)
    assert whole.resets["gap"] == 1 and whole.resets["time_jump_back"] == 1 and whole.skipped["duplicate"] == 1


def test_time_jump_back_resets_and_reconverges():
    traj = trajectory(rate=100.0, noise=True)
    t = stamps(traj).copy()
    t[3000:] -= 25_000_000_000  # the log loops back 25 s
    d = design_observer(P, "kalman")
    res = run(d, P, t, traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current]))
    assert res.resets["time_jump_back"] == 1
    after = slice(3000 + 200, None)  # 2 s after the jump
    err = res.z[after, 2] - traj.truth.bit_speed[after]
    assert np.sqrt(np.mean(err**2)) < 0.4


def test_absurd_values_are_skipped():
    d = design_observer(P, "kalman")
    so = StreamingObserver(d, P, ObserverOptions())
    assert so.step(0, 125.0, [2.9, 130.0]) is not None
    assert so.step(10_000_000, 125.0, [500.0, 130.0]) is None
    assert so.step(20_000_000, 125.0, [2.9, 2e4]) is None
    assert so.skipped["out_of_range"] == 2


def test_batch_handles_a_million_samples_quickly_enough_to_be_vectorised():
    n = 1_000_000
    t = np.arange(n, dtype=np.int64) * 1_000_000
    rng = np.random.default_rng(0)
    y = np.column_stack([2.9 + 0.01 * rng.standard_normal(n), 130 + 0.1 * rng.standard_normal(n)])
    d = design_observer(P, "kalman")
    res = run(d, P, t, np.full(n, 125.0), y)
    assert np.all(np.isfinite(res.z))


@pytest.mark.parametrize("design", ["kalman", "poles"])
def test_modal_and_schur_solutions_agree(design):
    """The batch fast path (modal) and its fallback for ill-conditioned eigenvectors
    (Schur) solve the same recursion: compared with each other and with `step`."""
    from drillstring_observer.core.estimation.linear_run import _run_linear_schur, run_linear

    traj = trajectory(rate=100.0, noise=True, duration=20.0)
    d = design_observer(P, design)
    obs = d.discrete(0.01)
    u = traj.truth.voltage
    y = np.column_stack([traj.surface_speed, traj.motor_current])
    so = StreamingObserver(d, P)
    zs = np.array([so.step(int(t), float(a), b).copy() for t, a, b in zip(stamps(traj), u, y)])
    modal = run_linear(obs, d.system.state_scale, zs[0], u, y)
    schur = _run_linear_schur(obs, d.system.state_scale, zs[0], np.column_stack([u, y]))
    assert_same(modal, zs[1:])
    assert_same(schur, zs[1:])


def test_step_takes_a_measurement_record():
    from drillstring_observer.core.estimation.observer import Measurement

    traj = trajectory(rate=100.0, noise=True, duration=3.0)
    d = design_observer(P, "kalman")
    u, y = traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])
    by_args, by_record = StreamingObserver(d, P), StreamingObserver(d, P)
    for t, a, b in zip(stamps(traj), u, y):
        za, zr = by_args.step(int(t), float(a), b), by_record.step(Measurement(int(t), float(a), tuple(b)))
        assert np.array_equal(za, zr)


def test_batch_caches_live_as_long_as_their_discrete_observer():
    import gc

    from drillstring_observer.core.estimation.discretise import DiscreteObserver
    from drillstring_observer.core.estimation.linear_run import _MODAL, run_linear

    d = design_observer(P, "kalman")
    src = d.discrete(0.01)
    obs = DiscreteObserver(src.dt, src.F.copy(), src.G1.copy(), src.G0.copy())
    z0 = np.array([1.0, 3.0, 3.0, 100.0, 5000.0])
    run_linear(obs, d.system.state_scale, z0, np.full(4, 125.0), np.full((4, 2), [3.0, 130.0]))
    assert obs in _MODAL
    n = len(_MODAL)
    del obs
    gc.collect()
    assert len(_MODAL) == n - 1
