"""The observer node on a long string, on a real DDS graph: with the string's geometry in ``params_file`` the
node publishes the wave relation's bit estimate on /drillstring/estimate/bit_wave, its stated lag (≥ τ) behind,
stamped with the sample's time and within the offline figures of bench/long_string.md; with the lumped fields
only (or a short string) it publishes nothing there."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_helpers import feed_string_log, spin_until

pytestmark = pytest.mark.ros

WAVE = "/drillstring/estimate/bit_wave"


def geometry_file(tmp_path, g) -> str:
    from drillstring_sim.io.config import geometry_yaml

    path = tmp_path / "string.yaml"
    path.write_text(geometry_yaml(g))
    return str(path)


def run_node(ctx, params_file: str, log):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from drillstring_observer.ros.observer_health import observer_status
    from drillstring_observer.ros.observer_node import ObserverNode

    overrides = [Parameter("variant", value="torque"), Parameter("params_file", value=params_file)]
    obs = ObserverNode(context=ctx, parameter_overrides=overrides)
    probe = rclpy.create_node("probe", context=ctx)
    got: list[tuple[int, float, float]] = []
    probe.create_subscription(
        JointState,
        WAVE,
        lambda m: got.append((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, m.velocity[0], m.effort[0])),
        10000,  # every estimate of the log: the executor takes one message a spin, the feed spins every 50 samples
    )
    ex = SingleThreadedExecutor(context=ctx)
    for n in (obs, probe):
        ex.add_node(n)
    try:
        assert spin_until(ex, lambda: obs.pubs.wave.get_subscription_count() >= 1, 20.0)
        feed_string_log(obs, ex, log)
        done = obs.wave.published if obs.wave is not None else 0
        # all of them arrive (a depth of 1000 dropped the rest, and this waited out its whole 20 s)
        assert spin_until(ex, lambda: len(got) >= done, 20.0), (len(got), done)
        health = {kv.key: kv.value for kv in observer_status(obs, obs.health, "observer").values}
        assert ("wave_lag_s" in health) == (obs.wave is not None)
        return obs.wave, got
    finally:
        obs.close()
        ex.shutdown()
        for n in (obs, probe):
            n.destroy_node()


def test_a_long_string_gets_the_wave_estimate_live(ctx, tmp_path):
    from drillstring_observer.core.wave import WaveString
    from drillstring_sim.core.distributed import simulate_string, string_preset

    # 40 s: the smoothing is fixed from the first periods and 30 s gave no estimate yet; the RMS after 10 s is
    # 0.041 rad/s here (0.035 over 60 s) against the 0.197 allowed
    scn = string_preset("string-3km").replace(duration=40.0, elements=30)
    log = simulate_string(scn)
    wave, got = run_node(ctx, geometry_file(tmp_path, scn.geometry), log)
    assert wave is not None and got, "no wave estimate published"
    tau = WaveString.from_geometry(scn.geometry).total_travel_time
    assert wave.lag >= tau  # an exact estimate is at least τ late
    stamps = np.array([g[0] for g in got])
    assert np.all(np.diff(stamps) > 0) and stamps[-1] * 1e-9 <= log.t[-1] - tau
    t = stamps * 1e-9
    true = np.interp(t, log.t, log.bit_speed)
    settled = t >= 10.0
    rms = float(np.sqrt(np.mean((np.array([g[1] for g in got])[settled] - true[settled]) ** 2)))
    print(f"live wave estimate: lag {wave.lag:.2f} s (τ {tau:.2f} s), bit-speed RMS {rms:.3f} rad/s")
    assert rms <= 0.10 * float(np.mean(log.top_speed)), rms  # the target: 10 % of the mean surface speed


def test_without_the_geometry_no_wave_estimate(ctx, tmp_path):
    from drillstring_sim.core.distributed import simulate_string, string_preset
    from drillstring_sim.core.params import from_geometry

    scn = string_preset("string-3km").replace(duration=8.0, elements=20)
    log = simulate_string(scn)
    lumped = tmp_path / "lumped.yaml"
    lumped.write_text("".join(f"{k}: {v!r}\n" for k, v in from_geometry(scn.geometry).as_dict().items()))
    wave, got = run_node(ctx, str(lumped), log)
    assert wave is None and not got
