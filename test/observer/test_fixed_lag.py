"""The fixed-lag smoother (the live node's delayed estimate): it is the RTS smoother of the
log cut at the newest sample, it hands a row out once the lag has passed, its memory stays
bounded, and at 0.5 s (current) / 1 s (torque) it is within 1.3x of the whole-log smoother."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import NOISE, stamps, trajectory

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions, StreamingObserver
from drillstring_observer.core.smoothing.fixed_lag import FixedLagSmoother, fixed_lag_run
from drillstring_observer.core.smoothing.rts import RtsSmoother
from drillstring_sim.core.scenarios import DEEP_WELL, Scenario, simulate

P = trajectory().scenario.parameters
OPTS = ObserverOptions(sample_period=0.01)


def signals(traj, variant):
    if variant == "current":
        return traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])
    return traj.motor_torque, traj.surface_speed[:, None]


def irregular(traj, variant):
    """Stamps with dropped samples, a NaN, a jittered interval and a gap > timeout."""
    t_ns, (u, y) = stamps(traj), signals(traj, variant)
    keep = np.ones(t_ns.size, bool)
    keep[[50, 51, 300, 777, 778, 779]] = False
    t_ns, u, y = t_ns[keep].copy(), u[keep].copy(), y[keep].copy()
    t_ns[1200:] += 2_000_000_000  # a 2 s gap: a new segment
    t_ns[400] += 300_000  # 0.3 ms of jitter: snapped to the nominal period
    y[900, 0] = np.nan  # skipped by the filter
    return t_ns, u, y


def live(design, t_ns, u, y, lag):
    """Sample by sample as the node runs: {row: (smoothed state, the newest row when it came out)}."""
    obs, fl = StreamingObserver(design, P, OPTS), FixedLagSmoother(design, lag)
    row, out = {int(t): k for k, t in enumerate(t_ns)}, {}
    for k in range(t_ns.size):
        z = obs.step(int(t_ns[k]), float(u[k]), y[k])
        if z is not None:
            for t, xs in fl.follow(obs, int(t_ns[k]), float(u[k]), z):
                out[row[t]] = (xs, k)
    return out, fl


def rts_cut(design, t_ns, u, y, end):
    """The whole-log RTS smoother (batch filter + backward pass) of the log cut after row ``end``."""
    sm = RtsSmoother(design, P, OPTS)
    return np.concatenate([sm.feed(t_ns[: end + 1], u[: end + 1], y[: end + 1]), sm.finish()])


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_fixed_lag_is_the_rts_smoother_of_the_log_cut_at_the_newest_sample(variant):
    traj = trajectory(rate=100.0, noise=True, duration=20.0)
    d = design_observer(P, "kalman", "paper", variant)
    t_ns, u, y = irregular(traj, variant)
    out, fl = live(d, t_ns, u, y, 0.5)
    # uniform stretches: out exactly 0.5 s (50 samples) later; near a dropped sample or the gap sooner or later
    waits = np.array([(t_ns[k] - t_ns[r]) * 1e-9 for r, (_, k) in out.items() if k != 1200])  # 1200: after the gap
    assert np.median(waits) == pytest.approx(0.5, abs=1e-6) and np.all(waits <= 0.5 + 0.04)  # 40 ms: 3 samples dropped
    assert fl.fast > 0.6 * len(out) and fl.mixed > 0 and fl.slow > 0  # every path taken
    # the rows of the first segment still held at the gap came out when the gap was seen, smoothed to its end
    assert all(out[r][1] == 1200 for r in range(1151, 1200))
    assert 900 not in out  # the NaN row: skipped by the filter
    # rows 50, 298, 774 come after dropped samples, 400 is jittered, 1200 starts the segment after the gap
    near = [
        0,
        1,
        2,
        30,
        49,
        50,
        51,
        200,
        297,
        298,
        299,
        350,
        399,
        400,
        401,
        700,
        773,
        774,
        775,
        850,
        899,
        901,
        902,
        1150,
        1151,
        1199,
        1200,
        1201,
        1300,
    ]
    for r in near:
        xs, k = out[r]
        ref = rts_cut(d, t_ns, u, y, k - 1 if k == 1200 else k)[r]  # the gap's flush: the segment before it
        assert np.max(np.abs(xs - ref) / d.system.state_scale) < 1e-9, r


def test_windows_with_several_dropped_samples():
    """Every 23rd and 37th sample dropped: windows of 0.5 s hold up to four off-nominal intervals."""
    traj = trajectory(rate=100.0, noise=True, duration=6.0)
    d = design_observer(P, "kalman", "paper", "torque")
    keep = (np.arange(traj.t.size) % 23 != 5) & (np.arange(traj.t.size) % 37 != 9)
    t_ns, (u, y) = stamps(traj)[keep], (a[keep] for a in signals(traj, "torque"))
    out, fl = live(d, t_ns, u, y, 0.5)
    assert fl.mixed > 0.7 * len(out) and fl.slow > 0  # two rows due at once after a drop: one smooth_segment pass
    for r in (0, 3, 4, 5, 21, 22, 60, 100, 200, 300, 400, 480):
        xs, k = out[r]
        assert np.max(np.abs(xs - rts_cut(d, t_ns, u, y, k)[r]) / d.system.state_scale) < 1e-9, r


def test_memory_stays_bounded_and_a_burst_hands_rows_out_early():
    d = design_observer(P, "kalman", "paper", "current")
    fl = FixedLagSmoother(d, 0.5)
    z = np.zeros(d.system.n)
    fl.push(0, 100.0, z, None)
    t = 0
    for k in range(20_000):  # 200 s at 100 Hz
        t += 10_000_000
        fl.push(t, 100.0, z, 0.01)
        assert fl.held == 50 or k < 50
    assert fl.rows.t.size <= 256
    for _ in range(600):  # a burst of 1 ms intervals: not 500 rows per 0.5 s but max_rows
        t += 1_000_000
        fl.push(t, 100.0, z, 0.001)
        assert fl.held <= fl.max_rows == 4 * 50 + 16
    assert fl.rows.t.size <= 1024


def test_the_smoother_needs_the_kalman_design():
    with pytest.raises(ValueError, match="kalman design"):
        FixedLagSmoother(design_observer(P, "poles", "paper", "current"), 0.5)


DEEP_WOB = Scenario(
    name="deep-well-wob",
    duration=60.0,
    parameters=DEEP_WELL,
    seed=2,
    noise=NOISE,
    weight_on_bit=((0.0, 15000.0), (20.0, 20000.0)),
)


def rms(traj, z):
    m = traj.t > 5.0
    return np.array(
        [
            np.sqrt(np.mean((z[m, 2] - traj.truth.bit_speed[m]) ** 2)),
            np.sqrt(np.mean((z[m, -1] - traj.truth.tob[m]) ** 2)),
        ]
    )


@pytest.mark.parametrize("scenario", ["voltage-step", "deep-well-wob"])
@pytest.mark.parametrize(("variant", "lag"), [("current", 0.5), ("torque", 1.0)])
def test_fixed_lag_within_1_3x_of_the_whole_log_smoother(scenario, variant, lag):
    if scenario == "voltage-step":
        traj = trajectory(rate=100.0, noise=True)
    else:
        traj = simulate(DEEP_WOB, rate=100.0)
    p = traj.scenario.parameters
    d = design_observer(p, "kalman", "paper", variant)
    t_ns, (u, y) = stamps(traj), signals(traj, variant)
    sm = RtsSmoother(d, p, OPTS)
    ref = rms(traj, np.concatenate([sm.feed(t_ns, u, y), sm.finish()]))
    got = rms(traj, fixed_lag_run(d, p, t_ns, u, y, lag, OPTS))
    assert np.all(got <= 1.3 * ref), (got, ref)
