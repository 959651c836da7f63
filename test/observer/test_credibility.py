"""Innovation-based credibility (issue 16): the NIS test holds a consistent filter and flags
one whose innovations are far above the noise model; offline through the CLI."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from helpers import env, stamps, tool, trajectory

from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.credibility import InnovationMonitor, NisStats, noise_model, settle_time
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions

P = trajectory().scenario.parameters
DT = 0.01


def linear_log(scale: float, n: int = 8000, seed: int = 3):
    """Samples of the Kalman design's own stochastic model (voltage held at 150 V), the
    measurement noise ``scale`` times the model's; the Kalman filter's estimates of them."""
    d = design_observer(P, "kalman", "paper", "current")
    mdl = noise_model(d, DT)
    from drillstring_observer.core.estimation.gains import kalman_model

    _, _, Qd, R = kalman_model(d, DT)
    rng = np.random.default_rng(seed)
    u = np.full(n, 150.0)
    x = np.zeros((n, d.system.n))
    x[0] = [0.0, 10.0, 10.0, 50.0, 0.0]
    wq = rng.multivariate_normal(np.zeros(d.system.n), Qd, n)
    for k in range(1, n):
        x[k] = mdl.Phi @ x[k - 1] + mdl.Gam1 * u[k - 1] + wq[k]
    y = x @ mdl.C.T + scale * rng.multivariate_normal(np.zeros(2), R, n)
    t = np.arange(n, dtype=np.int64) * int(DT * 1e9)
    res = run(d, P, t, u, y, ObserverOptions(sample_period=DT))
    return d, t, u, y, res.z


def test_consistent_filter_passes_with_mean_nis_near_one():
    d, t, u, y, z = linear_log(1.0)
    mon = InnovationMonitor(d, DT)
    assert 0.5 < mon.settle == settle_time(d, DT) < 3.0
    assert mon.feed(t, u, y, z) == np.count_nonzero(t >= mon.settle * 1e9)  # judged once the start has decayed
    c = mon.judge()
    assert c.credible is True and 0.9 < c.nis < 1.1 and c.nis < c.nis_bound, c.reason


def test_noise_three_times_the_model_is_flagged():
    d, t, u, y, z = linear_log(3.0)
    mon = InnovationMonitor(d, DT)
    mon.feed(t, u, y, z)
    c = mon.judge()
    assert c.credible is False and c.nis > c.nis_bound and "not credible" in c.reason
    assert c.nis == pytest.approx(9.0, rel=0.15)  # 3x the noise: 9x the variance (R dominates S)


def test_chunked_feed_equals_whole():
    d, t, u, y, z = linear_log(1.0, n=3000)
    whole, parts = InnovationMonitor(d, DT), InnovationMonitor(d, DT)
    whole.feed(t, u, y, z)
    for lo in range(0, t.size, 777):
        parts.feed(t[lo : lo + 777], u[lo : lo + 777], y[lo : lo + 777], z[lo : lo + 777])
    a, b = whole.judge(), parts.judge()
    assert a.samples == b.samples and a.nis == pytest.approx(b.nis, rel=1e-12)
    assert a.effective_samples == pytest.approx(b.effective_samples, rel=1e-9)


def test_effective_samples_of_correlated_sequence():
    rng = np.random.default_rng(0)
    white = rng.normal(size=20000)
    st = NisStats(1)
    st.add(white, np.zeros((white.size, 1)))
    assert st.effective_samples() > 0.8 * white.size
    ar = np.zeros(20000)
    for k in range(1, ar.size):  # AR(1), rho = 0.9: worth (1 - 0.9) / (1 + 0.9) of its samples
        ar[k] = 0.9 * ar[k - 1] + white[k]
    st = NisStats(1)
    st.add(ar, np.zeros((ar.size, 1)))
    assert st.effective_samples() == pytest.approx(ar.size * 0.1 / 1.9, rel=0.3)


def test_simulated_noisy_log_poles_not_credible_kalman_credible():
    traj = trajectory(rate=100.0, noise=True)
    t = stamps(traj)
    u, y = traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current])
    verdict = {}
    for name in ("kalman", "poles"):
        d = design_observer(P, name, "paper", "current")
        mon = InnovationMonitor(d, DT)
        mon.feed(t, u, y, run(d, P, t, u, y, ObserverOptions(sample_period=DT)).z)
        verdict[name] = mon.judge()
    assert verdict["kalman"].credible is True and verdict["poles"].credible is False
    assert verdict["poles"].innovation_rms["current"] > 3 * verdict["poles"].model_std["current"]


@pytest.fixture(scope="module")
def noisy_bag(tmp_path_factory):
    d = tmp_path_factory.mktemp("noisy")
    sc = d / "noisy.yaml"
    sc.write_text(
        "name: noisy-step\nduration: 15\nvoltage: [[0, 125], [8, 200]]\nnoise: "
        "{surface_speed: 0.01, motor_current: 0.1}\n"
    )
    subprocess.run(
        [*tool("drillstring_sim"), "--scenario", str(sc), "--output", str(d / "bag")],
        check=True,
        capture_output=True,
        env=env(),
    )
    return d / "bag"


@pytest.mark.parametrize("design, credible", [("poles", False), ("kalman", True)])
def test_cli_flags_poles_on_a_noisy_log(noisy_bag, tmp_path, design, credible):
    out = tmp_path / "o"
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(noisy_bag), "--output", str(out), "--design", design, "--no-figure"],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr  # still a result: written, exit 0, but not silent
    s = json.loads((out / "summary.json").read_text())
    assert s["estimate_credible"] is credible
    cr = s["credibility"]
    assert cr["samples"] > 500 and set(cr["rms"]) == set(cr["model_std"]) == {"top_speed", "current"}
    assert (cr["nis"] > cr["nis_bound"]) is (not credible)
    assert ("WARNING: estimate not credible" in r.stderr) is (not credible)
    if not credible:
        assert cr["reason"].startswith("estimate not credible: innovation RMS of the current") and "poles(" in r.stderr
        assert (out / "events.csv").exists()
