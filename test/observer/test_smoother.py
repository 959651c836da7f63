"""The RTS smoother and the stick/slip-aware pass: a per-sample reference, chunking,
irregular intervals and gaps, and the accuracy they buy over the filter."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import stamps, trajectory

from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions
from drillstring_observer.core.smoothing.rts import RtsSmoother, snapped_intervals, steady

P = trajectory().scenario.parameters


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


def reference(design, t_ns, u, y, rate, timeout=1.0):
    """Per-sample RTS over the filter's estimates, segment by segment."""
    xf = run(design, P, t_ns, u, y, ObserverOptions(sample_period=1 / rate)).z
    acc = np.flatnonzero(np.isfinite(xf[:, 0]))
    z = np.full_like(xf, np.nan)
    cuts = np.flatnonzero(np.abs(np.diff(t_ns[acc])) > timeout * 1e9) + 1
    for rows in np.split(acc, cuts):
        used = snapped_intervals(t_ns[rows], 1 / rate, 0.05)
        h_in = np.concatenate((used[:1], used))
        xs = xf[rows[-1]].copy()
        z[rows[-1]] = xs
        for j in range(rows.size - 2, -1, -1):
            k, k1 = rows[j], rows[j + 1]
            Phi, (G1, G2), _, Pp, _ = steady(design, used[j])
            Pf = steady(design, h_in[j])[4]
            A = Pf @ Phi.T @ np.linalg.inv(Pp)
            xp = Phi @ xf[k] + (G1[:, 0] * u[k] + G2[:, 0] * (u[k1] - u[k]))
            xs = xf[k] + A @ (xs - xp)
            z[k] = xs
    return z


def smooth(design, t_ns, u, y, rate, chunk=None):
    sm = RtsSmoother(design, P, ObserverOptions(sample_period=1 / rate))
    step = chunk or t_ns.size
    parts = [sm.feed(t_ns[a : a + step], u[a : a + step], y[a : a + step]) for a in range(0, t_ns.size, step)]
    z = np.concatenate([*parts, sm.finish()])
    assert z.shape == (t_ns.size, design.system.n)
    return z


def assert_close(a, b, scale, tol):
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = np.isfinite(a)
    assert np.max(np.abs(a[ok] - b[ok]) / np.broadcast_to(scale, a.shape)[ok]) <= tol


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_rts_equals_per_sample_reference(variant):
    traj = trajectory(rate=100.0, noise=True, duration=20.0)
    d = design_observer(P, "kalman", "paper", variant)
    t_ns, u, y = irregular(traj, variant)
    assert_close(smooth(d, t_ns, u, y, 100.0), reference(d, t_ns, u, y, 100.0), d.system.state_scale, 1e-9)


@pytest.mark.parametrize("variant", ["current", "torque"])
@pytest.mark.parametrize("chunk", [613, 4000])
def test_rts_chunked_equals_whole(variant, chunk):
    traj = trajectory(rate=100.0, noise=True)
    d = design_observer(P, "kalman", "paper", variant)
    t_ns, u, y = irregular(traj, variant)
    # the end condition of each chunk decays below 1e-10 over the lag (relative to the state scale)
    assert_close(smooth(d, t_ns, u, y, 100.0, chunk), smooth(d, t_ns, u, y, 100.0), d.system.state_scale, 1e-8)


@pytest.mark.parametrize(
    "variant,rate,gains",
    [
        ("current", 100.0, (5.0, 2.5)),
        ("torque", 100.0, (4.0, 2.2)),
        ("current", 10.0, (4.0, 2.5)),
        ("torque", 10.0, (2.0, 2.0)),
    ],
)
def test_rts_beats_the_filter(variant, rate, gains):
    traj = trajectory(rate=rate, noise=True)
    d = design_observer(P, "kalman", "paper", variant)
    u, y = signals(traj, variant)
    zf = run(d, P, stamps(traj), u, y).z
    zs = smooth(d, stamps(traj), u, y, rate)
    m = traj.t > 5.0
    for col, true, gain in ((2, traj.truth.bit_speed, gains[0]), (-1, traj.truth.tob, gains[1])):
        ef = np.sqrt(np.mean((zf[m, col] - true[m]) ** 2))
        es = np.sqrt(np.mean((zs[m, col] - true[m]) ** 2))
        assert es * gain < ef


def test_stick_aware_at_least_as_good_as_rts():
    from drillstring_observer.core.smoothing.stick.smoother import StickConfig, stick_smooth_segment

    traj = trajectory(rate=100.0, noise=True, duration=30.0)
    d = design_observer(P, "kalman", "paper", "current")
    u, y = signals(traj, "current")
    zs = smooth(d, stamps(traj), u, y, 100.0)
    zk = stick_smooth_segment(d, P, 0.01, u, y, zs, steady(d, 0.01)[4], StickConfig())
    m = traj.t > 5.0
    for col, true in ((2, traj.truth.bit_speed), (-1, traj.truth.tob)):
        es = np.sqrt(np.mean((zs[m, col] - true[m]) ** 2))
        ek = np.sqrt(np.mean((zk[m, col] - true[m]) ** 2))
        assert ek <= es


def _stick_case(variant, rate, name="voltage-step"):
    from drillstring_observer.core.smoothing.stick.smoother import StickConfig, stick_model, stuck_mask

    traj = trajectory(name, rate=rate, noise=True, duration=30.0)
    p = traj.scenario.parameters
    d = design_observer(p, "kalman", "paper", variant)
    u, y = signals(traj, variant)
    zs = smooth(d, stamps(traj), u, y, rate)
    cfg = StickConfig()
    st, period = stuck_mask(zs[:, 2], y[:, 0], 1 / rate, cfg)
    assert np.isfinite(period) and np.count_nonzero(np.diff(st.astype(int)) == 1) >= 4
    M = stick_model(d, p, 1 / rate, cfg, u, y, zs)
    s = d.system.state_scale
    return M, zs[0] / s, steady(d, 1 / rate)[4] / np.outer(s, s), u, y, st


@pytest.mark.parametrize("variant,rate", [("current", 100.0), ("torque", 100.0), ("current", 10.0), ("torque", 10.0)])
def test_vectorised_stick_passes_equal_per_sample_loops(variant, rate):
    """The closed-form covariances per run and the blocked affine scans give the per-sample
    time-varying Kalman filter and RTS pass (bumps, pseudo-measurements, likelihood) to 1e-9."""
    import stick_reference as ref

    from drillstring_observer.core.smoothing.stick.passes import filter_states, rts_states

    M, x0, P0, u, y, st = _stick_case(variant, rate)
    out, ll = ref.filter_pass(M, x0[None], P0[None], u[None], y[None], st[None], ref.bumps(st[None]))
    xr = ref.rts_pass(M, *out)
    xf, Pf, xp, Pp, ll2 = filter_states(M, x0, u, y, P0, st)
    xs = rts_states(M, xf, Pf, xp, Pp)
    scale = np.max(np.abs(xr), axis=0)
    assert np.max(np.abs(xf - out[0][:, 0]) / scale) < 1e-9
    assert np.max(np.abs(Pp - out[3][:, 0])) < 1e-9 * np.max(np.abs(out[3][:, 0]))
    assert np.max(np.abs(xs - xr) / scale) < 1e-9
    assert ll2 == pytest.approx(ll[0], rel=1e-9)


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_vectorised_stick_passes_with_skipped_samples(variant):
    """Samples without the real measurement (isolated, a pair, in stuck and sliding runs):
    prediction only (and the pseudo-measurements while stuck), as the per-sample loops."""
    import stick_reference as ref

    from drillstring_observer.core.smoothing.stick.passes import filter_states, rts_states

    M, x0, P0, u, y, st = _stick_case(variant, 100.0)
    meas = np.ones(st.size, bool)
    stuck_at, slide_at = np.flatnonzero(st[600:])[:40:13] + 600, np.flatnonzero(~st[600:])[:60:17] + 600
    meas[np.r_[stuck_at, slide_at, slide_at + 1]] = False
    y = y.copy()
    y[~meas] = np.nan  # never read
    out, ll = ref.filter_pass(
        M, x0[None], P0[None], u[None], np.nan_to_num(y)[None], st[None], ref.bumps(st[None]), meas=meas
    )
    xr = ref.rts_pass(M, *out)
    xf, Pf, xp, Pp, ll2 = filter_states(M, x0, u, y, P0, st, meas)
    xs = rts_states(M, xf, Pf, xp, Pp)
    scale = np.max(np.abs(xr), axis=0)
    assert np.max(np.abs(xs - xr) / scale) < 1e-9
    assert ll2 == pytest.approx(ll[0], rel=1e-9)


@pytest.mark.parametrize(
    "n,N,chunk", [(4, 1, 4096), (4, 37, 4096), (5, 1000, 4096), (4, 37, 7), (5, 1000, 128), (5, 256, 128)]
)
def test_affine_scan_equals_the_recursion(n, N, chunk):
    from drillstring_observer.core.smoothing.stick.passes import affine_scan

    rng = np.random.default_rng(n + N)
    F = rng.normal(size=(N, n, n)) * (0.9 / np.sqrt(n))
    b = rng.normal(size=(N, n))
    x = rng.normal(size=n)
    x0 = x.copy()
    want = np.empty((N, n))
    for k in range(N):
        x = F[k] @ x + b[k]
        want[k] = x
    assert np.max(np.abs(affine_scan(F, b, x0, chunk) - want)) < 1e-12 * max(1.0, np.max(np.abs(want)))


def test_refined_edges_are_closer_to_the_true_stops():
    """Moving each edge to its most likely position brings the stuck mask closer to the
    simulator's own stuck state than the threshold on the linear smoother's bit speed."""
    from drillstring_observer.core.smoothing.stick.passes import filter_states
    from drillstring_observer.core.smoothing.stick.smoother import StickConfig, refine_edges

    M, x0, P0, u, y, st = _stick_case("current", 100.0)
    xf, Pf, _, _, _ = filter_states(M, x0, u, y, P0, st)
    new = refine_edges(M, st, xf, Pf, u, y, int(round(StickConfig().shift_fraction * 3.4 / 0.01)))
    true = trajectory("voltage-step", rate=100.0, noise=True, duration=30.0).truth.bit_speed < 1e-3
    m = slice(500, None)
    assert np.count_nonzero(new[m] != true[m]) < np.count_nonzero(st[m] != true[m])


@pytest.mark.parametrize("chunk", [700, 100_000])
def test_stick_aware_streamed_in_windows(chunk):
    """Fed in chunks, the stick/slip-aware pass runs window by window (20 s + 5 s lead-in and
    look-ahead here): one row out per row in, in order, every one estimated but those the
    filter skipped, and the result is as close to the truth as the pass over the whole log."""
    from drillstring_observer.core.smoothing.rts import RtsSmoother
    from drillstring_observer.core.smoothing.stick.smoother import StickAwareSmoother, StickConfig, stick_smooth_segment

    traj = trajectory(rate=100.0, noise=True)
    d = design_observer(P, "kalman", "paper", "current")
    u, y = signals(traj, "current")
    t_ns = stamps(traj)
    y = y.copy()
    y[[2345, 2346, 4000], 0] = np.nan  # skipped by the filter: no estimate there, the pass runs through
    sm = StickAwareSmoother(RtsSmoother(d, P, ObserverOptions(sample_period=0.01)), P, window=20.0, overlap=5.0)
    parts = [sm.feed(t_ns[a : a + chunk], u[a : a + chunk], y[a : a + chunk]) for a in range(0, t_ns.size, chunk)]
    z = np.concatenate([*parts, sm.finish()])
    assert z.shape == (t_ns.size, d.system.n)
    assert np.array_equal(np.flatnonzero(~np.isfinite(z).all(axis=1)), [2345, 2346, 4000])
    zs = smooth(d, t_ns, u, y, 100.0)
    ok = np.isfinite(zs).all(axis=1) & np.isfinite(y).all(axis=1)
    zw = stick_smooth_segment(d, P, 0.01, u, y, zs, steady(d, 0.01)[4], StickConfig(), meas=ok)
    m = (traj.t > 5.0) & ok
    for col, true in ((2, traj.truth.bit_speed), (-1, traj.truth.tob)):
        e_rts, e_win, e_whole = (np.sqrt(np.mean((a[m, col] - true[m]) ** 2)) for a in (zs, z, zw))
        assert e_win < e_rts and e_win < 1.15 * e_whole


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_backward_real_products_equal_the_complex_scan(variant):
    """The backward pass's real-arithmetic scan (``run_real``, cache-sized blocks) equals the
    batch filter's complex modal scan (``run_linear``) on the same recursion to 1e-12."""
    from drillstring_observer.core.estimation.linear_run import run_linear, run_real
    from drillstring_observer.core.smoothing.rts import backward_observer

    d = design_observer(P, "kalman", "paper", variant)
    rng = np.random.default_rng(3)
    s = d.system.state_scale
    N = 20_000  # more than one block
    xf, u = rng.normal(size=(N, d.system.n)) * s, rng.normal(size=N) * 100.0
    for obs in (backward_observer(d, 0.01, 0.01), d.discrete(0.01)):
        ny = obs.G0.shape[1] - 1
        w = xf[:, :ny] if ny < d.system.n else xf
        want = run_linear(obs, s, xf[-1], u[::-1], w[::-1])
        got = run_real(obs, s, xf[-1], u[::-1], w[::-1])
        assert np.max(np.abs(got - want) / np.max(np.abs(want), axis=0)) < 1e-12


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_rts_forward_pass_is_the_batch_filter_bitwise(variant):
    """The smoother's forward pass is the batch filter untouched (bitwise: ``run`` and the
    filter inside ``RtsSmoother``), and its backward pass equals the complex scan of the
    same backward recursion to 1e-9 relative (the estimate before the real-product scan)."""
    from drillstring_observer.core.estimation.linear_run import run_linear
    from drillstring_observer.core.smoothing.rts import backward_observer

    traj = trajectory(rate=100.0, noise=True, duration=20.0)
    d = design_observer(P, "kalman", "paper", variant)
    t_ns, (u, y) = stamps(traj), signals(traj, variant)
    sm = RtsSmoother(d, P, ObserverOptions(sample_period=0.01))
    xf = sm.filter.feed(t_ns, u, y).z
    assert np.array_equal(xf, run(d, P, t_ns, u, y, ObserverOptions(sample_period=0.01)).z)
    want = np.empty_like(xf)
    want[-1] = xf[-1]
    run_linear(backward_observer(d, 0.01, 0.01), d.system.state_scale, xf[-1], u[::-1], xf[::-1], out=want[:-1][::-1])
    z = smooth(d, t_ns, u, y, 100.0, chunk=700)
    assert np.max(np.abs(z - want) / np.max(np.abs(want), axis=0)) < 1e-9


def test_batched_small_solves_equal_lapack():
    """The vectorised elimination equals np.linalg.solve, a zero leading pivot included
    (that entry goes to LAPACK)."""
    from drillstring_observer.core.smoothing.stick.passes import _rsolve, _solve

    rng = np.random.default_rng(5)
    for n in (1, 2, 4, 5):
        A = rng.normal(size=(600, n, n))
        A = A @ np.swapaxes(A, 1, 2) + 0.1 * np.eye(n)
        if n > 1:
            A[7] = np.eye(n)[::-1]  # pivot 0 without row exchanges
        B = rng.normal(size=(600, n, 3))
        assert np.allclose(_solve(A, B), np.linalg.solve(A, B), rtol=1e-10, atol=1e-12)
        Bt = np.swapaxes(B, 1, 2)
        assert np.allclose(_rsolve(Bt, A) @ A, Bt, rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize("variant", ["current", "torque"])
def test_reused_run_schedules_equal_computed_ones(variant):
    """Runs whose covariance schedule is copied from an earlier run with a start within
    reuse_tol (1e-9 × max|P̄|) give the estimates of the pass that computes every run to
    1e-8 of each state's range; the second pass over the same modes reuses every run."""
    import dataclasses

    from drillstring_observer.core.smoothing.stick.passes import filter_states, rts_states, schedules

    M, x0, P0, u, y, st = _stick_case(variant, 100.0)
    M0 = dataclasses.replace(M) if dataclasses.is_dataclass(M) else type(M).__new__(type(M))
    M0.__dict__.update(M.__dict__)
    M0.reuse_tol = 0.0
    want = rts_states(M0, *filter_states(M0, x0, u, y, P0, st)[:4])
    got = rts_states(M, *filter_states(M, x0, u, y, P0, st)[:4])
    assert schedules(M0).hits == 0
    scale = np.max(np.abs(want), axis=0)
    assert np.max(np.abs(got - want) / scale) < 1e-8
    runs = np.count_nonzero(np.diff(st.astype(int))) + 1
    before = schedules(M).hits
    again = rts_states(M, *filter_states(M, x0, u, y, P0, st)[:4])
    assert schedules(M).hits - before >= runs - 2  # every run but the first (its start is P0's)
    assert np.max(np.abs(again - want) / scale) < 1e-8
