"""Slow fault and soak tests (`make test-slow`): kills, restarts, a full disk, 10 min at 1 kHz."""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import env, tool
from ros_helpers import spin_until
from test_recorder import blast, publisher, read_mcap, read_rosbags, recorder_proc, tool_cmd, wait_matched

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _sub_gids(node, topic: str) -> set[bytes]:
    return {bytes(i.endpoint_gid) for i in node.get_subscriptions_info_by_topic(topic)}


def test_recorder_sigkill_20_times(ctx, domain, tmp_path):
    rng = np.random.default_rng(5)
    # history depth 1000 like our own nodes: with 20000 and SIGKILLed (never acking, still
    # matched until their lease ends) readers, Fast DDS stops delivering to new readers for
    # seconds (seen with a plain rclpy subscriber too)
    node, pubs, JS = publisher(ctx, ["/drillstring/load/a"], depth=1000)
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor

    diag: list = []
    current = [""]

    def on_diag(m):  # the current recorder's (a killed one's last status can arrive late)
        for st in m.status:
            if (
                st.name.endswith("bag")
                and st.hardware_id == current[0]
                and any(kv.key == "count /drillstring/load/a" and int(kv.value) > 0 for kv in st.values)
            ):
                diag.append(st)

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        known: set[bytes] = set()
        for i in range(20):
            bag = tmp_path / f"bag{i}"
            current[0] = str(bag)
            known |= _sub_gids(
                node, "/drillstring/load/a"
            )  # a SIGKILLed recorder stays in the graph until its lease ends
            proc = recorder_proc(bag, domain)
            end = time.monotonic() + 120
            while not (_sub_gids(node, "/drillstring/load/a") - known) and time.monotonic() < end:
                time.sleep(0.05)
            assert wait_matched(pubs) and _sub_gids(node, "/drillstring/load/a") - known, i
            # warm-up samples (position -1) until the recorder says it receives the topic: after a
            # SIGKILL, DDS can take a moment to deliver to the new reader (not the recorder's loss)
            diag.clear()
            end = time.monotonic() + 120
            while not diag and time.monotonic() < end:
                pubs[0].publish(JS(name=["top_drive"], position=[-1.0], velocity=[0.0], effort=[0.0]))
                ex.spin_once(timeout_sec=0.01)
            assert diag, i
            seconds = float(rng.uniform(1.0, 3.0))
            n = blast(pubs, JS, 500.0, seconds)
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)
            if i % 2:
                r = subprocess.run(
                    [*tool_cmd("drillstring_record"), "--repair", str(bag)], capture_output=True, text=True, env=env()
                )
                assert r.returncode == 0, r.stderr
                got = read_rosbags(bag)
                assert "/drillstring/load/a" in got, (
                    i,
                    seconds,
                    r.stdout,
                    r.stderr,
                    {k: len(v) for k, v in got.items()},
                    sorted((p.name, p.stat().st_size) for p in bag.iterdir()),
                )
                values = [m.position[0] for _, m in got["/drillstring/load/a"] if m.position[0] >= 0]
            else:
                from drillstring_observer.io.logs.reader import FieldMap, SignalSpec, read_signals

                # the counter read as a surface speed: scaled into a plausible rad/s range
                fmap = FieldMap(
                    "header",
                    {"surface_speed": SignalSpec("surface_speed", "/drillstring/load/a", "position[0]", scale=1e-3)},
                )
                sig, stats = read_signals(bag, fmap)
                counts = sig.surface_speed[sig.surface_speed >= 0] * 1e3
                assert np.all(np.abs(counts - np.round(counts)) < 1e-9), i
                values = np.round(counts).tolist()
            assert values == [float(k) for k in range(len(values))], i  # a clean prefix, nothing corrupt
            assert len(values) >= n - 500 * 1.5, (i, len(values), n)  # lost at most ~the last second
    finally:
        ex.shutdown()
        node.destroy_node()


def _start(cmd, domain):
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return subprocess.Popen(cmd, env=e, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _probe(ctx):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    probe = rclpy.create_node("probe", context=ctx)
    est, truth = {}, {}

    def key(m):
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec

    probe.create_subscription(
        JointState, "/drillstring/estimate/bit", lambda m: est.__setitem__(key(m), m.velocity[0]), 2000
    )
    probe.create_subscription(
        JointState, "/drillstring/truth/bit", lambda m: truth.__setitem__(key(m), m.velocity[0]), 2000
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(probe)
    return ex, probe, est, truth


def _rms_after(est, truth, t0_ns, lo=2.0, hi=6.0):
    keys = [k for k in est if k in truth and t0_ns + lo * 1e9 <= k < t0_ns + hi * 1e9]
    return (np.sqrt(np.mean([(est[k] - truth[k]) ** 2 for k in keys])) if keys else np.inf), len(keys)


def test_observer_killed_and_restarted(ctx, domain):
    noise = ["-p", "noise_surface_speed:=0.01", "-p", "noise_motor_current:=0.1"]
    sim = _start([*tool("drillstring_sim"), "--ros-args", "-p", "real_time_factor:=2.0", *noise], domain)
    obs_cmd = [*tool("drillstring_observer"), "--ros-args", "-p", "use_sim_time:=true"]
    obs = _start(obs_cmd, domain)
    ex, probe, est, truth = _probe(ctx)
    try:
        assert spin_until(ex, lambda: len(est) > 1500, 300.0)
        os.kill(obs.pid, signal.SIGKILL)
        obs.wait(5)
        killed_at = max(truth)
        obs = _start(obs_cmd, domain)
        # the new process's first estimate (an estimate of the old one can still be in flight)
        assert spin_until(ex, lambda: any(k > killed_at + 5e8 for k in est), 300.0)
        restart = min(k for k in est if k > killed_at + 5e8)
        assert spin_until(ex, lambda: any(k > restart + 6.5e9 for k in est), 300.0)
        rms, n = _rms_after(est, truth, restart)
        assert n > 200 and rms < 0.4, (n, rms)
    finally:
        ex.shutdown()
        probe.destroy_node()
        for p in (obs, sim):
            p.send_signal(signal.SIGINT)
            p.wait(60)


def test_simulator_restart_resets_the_observer(ctx, domain):
    from rclpy.parameter import Parameter

    from drillstring_observer.ros.observer_node import ObserverNode

    sim_cmd = [*tool("drillstring_sim"), "--ros-args", "-p", "real_time_factor:=3.0"]
    sim = _start(sim_cmd, domain)
    obs = ObserverNode(context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)])
    ex, probe, est, truth = _probe(ctx)
    ex.add_node(obs)
    try:
        assert spin_until(ex, lambda: len(est) > 4000, 300.0)  # 40 s: room below old_end for the new run's 12 s
        sim.send_signal(signal.SIGINT)
        sim.wait(60)
        old_end = max(est)
        est.clear()
        truth.clear()
        sim = _start(sim_cmd, domain)  # starts again at t = 0: the stamps jump back

        def new_run() -> list[int]:  # (an estimate of the old run can still be in flight: later than old_end)
            return sorted(k for k in est if k < old_end - 1e9)

        # judged from the new run's first estimate: the new process publishes from its start, and what it
        # sends before discovery matched it to this observer is never seen (in a loaded suite, its first 8 s)
        assert spin_until(ex, lambda: len(ks := new_run()) > 1 and ks[-1] - ks[0] > 12e9, 300.0)
        assert obs.observer.resets["time_jump_back"] >= 1, (dict(obs.observer.resets), new_run()[:3], len(est))
        rms, n = _rms_after(est, truth, new_run()[0], 2.0, 12.0)
        assert n > 500 and rms < 0.4, (rms, n, new_run()[0])
    finally:
        ex.shutdown()
        obs.destroy_node()
        probe.destroy_node()
        sim.send_signal(signal.SIGINT)
        sim.wait(60)


def test_disk_full_while_recording(ctx, domain, tmp_path):
    """A size-limited file (RLIMIT_FSIZE) stands in for a full disk."""
    node, pubs, JS = publisher(ctx, ["/drillstring/load/a"])
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    limit = 40_000  # bytes: zstd packs ~8000 counter messages into ~60 kB

    def limited():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    bag = tmp_path / "bag"
    proc = subprocess.Popen(
        [*tool_cmd("drillstring_record"), "--output", str(bag)],
        env=e,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=limited,
    )
    try:
        assert wait_matched(pubs)
        time.sleep(0.3)
        blast(pubs, JS, 1000.0, 8.0)
        time.sleep(1.0)
    finally:
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=120)
        node.destroy_node()
    assert "recording stopped" in out and ("File too large" in out or "No space" in out), out[-2000:]
    assert "Traceback" not in out
    r = subprocess.run(
        [*tool_cmd("drillstring_record"), "--repair", str(bag)], capture_output=True, text=True, env=env()
    )
    assert r.returncode == 0, r.stderr
    values = [m.position[0] for _, m in read_rosbags(bag)["/drillstring/load/a"]]
    assert len(values) > 500 and values == [float(k) for k in range(len(values))]


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


SOAK_SECONDS = float(os.environ.get("DRILLSTRING_SOAK_SECONDS", "600"))


def test_soak_observer_1khz(ctx, domain, tmp_path):
    """10 min at 1 kHz into the observer node (separate process, reliable input), the recorder
    recording everything beside it: no sample dropped, every estimate in the bag, resident memory
    flat, p99 latency stable from the first minute to the last."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_run", Path(__file__).resolve().parents[2] / "bench" / "run.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)

    obs = _start(
        [*tool("drillstring_observer"), "--ros-args", "-p", "reliable_input:=true", "-p", "sample_period:=0.001"],
        domain,
    )
    rec = recorder_proc(tmp_path / "bag", domain)
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    probe = subprocess.Popen(
        [
            sys.executable,
            "-c",
            bench.FEED_PROBE,
            "1000",
            str(SOAK_SECONDS),
            "/drillstring/estimate/bit",
            str(tmp_path / "lat.npy"),
        ],
        env=e,
        stdout=subprocess.PIPE,
        text=True,
    )
    rss = []
    t0 = time.monotonic()
    while probe.poll() is None:
        rss.append((time.monotonic() - t0, _rss_mb(obs.pid), _rss_mb(rec.pid)))
        time.sleep(5.0)
    out = probe.stdout.read()
    obs.send_signal(signal.SIGINT)
    obs.wait(10)
    time.sleep(1.0)
    rec.send_signal(signal.SIGINT)
    rec.communicate(timeout=60)
    sent, received = (int(x) for x in out.split()[:2])
    assert received == sent, out
    in_bag = {t: len(v) for t, v in read_mcap(tmp_path / "bag").items()}
    assert in_bag.get("/drillstring/estimate/bit") == sent, in_bag
    lat = np.load(tmp_path / "lat.npy")
    per_min = [
        np.percentile(lat[(lat[:, 0] >= m * 60) & (lat[:, 0] < (m + 1) * 60), 1], 99)
        for m in range(int(SOAK_SECONDS // 60))
    ]
    r = np.array(rss[2:])
    slope, rec_slope = (np.polyfit(r[:, 0], r[:, j], 1)[0] * 60.0 for j in (1, 2))  # MB per minute
    print(
        f"soak: {sent} samples, p99 per minute {np.round(per_min, 3).tolist()} ms, RSS {r[0, 1]:.0f} -> "
        f"{r[-1, 1]:.0f} MB, slope {slope:.3f} MB/min; recorder RSS {r[0, 2]:.0f} -> {r[-1, 2]:.0f} MB, "
        f"slope {rec_slope:.3f} MB/min"
    )
    assert per_min[-1] < max(2.0, 2 * per_min[0])
    assert slope < 0.5 and rec_slope < 0.5
