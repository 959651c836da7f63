"""The entry points as separate processes on an isolated domain; SIGINT stops each cleanly."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import env, tool
from ros_helpers import spin_until

pytestmark = pytest.mark.ros


def start(cmd, domain):
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return subprocess.Popen(cmd, env=e, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop(proc, sig=signal.SIGINT, timeout=60.0) -> int:
    proc.send_signal(sig)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise AssertionError(f"{proc.args[0]} did not stop within {timeout} s after {sig.name}") from None


def test_sim_and_observer_processes(ctx, domain):
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    # real time x2, not x4: at x4 (1600 messages/s into the observer process) a machine at load 4 overflowed the
    # observer's 1000-deep input queue, and the re-initialisation on the gap spoiled the last 800 samples (RMS 1.8)
    sim = start(
        [
            *tool("drillstring_sim"),
            "--ros-args",
            "-p",
            "real_time_factor:=2.0",
            "-p",
            "noise_surface_speed:=0.01",
            "-p",
            "noise_motor_current:=0.1",
        ],
        domain,
    )
    # reliable input: this test is about the processes (start, estimates against deadlines, SIGINT);
    # a best-effort subscription on a loaded 2-core machine drops samples at the observer's start-up
    # (issue 16 reports the losses), and one lost across the 20 s voltage step spoils the RMS
    obs = start(
        [*tool("drillstring_observer"), "--ros-args", "-p", "use_sim_time:=true", "-p", "reliable_input:=true"], domain
    )
    import rclpy

    probe = rclpy.create_node("probe", context=ctx)
    est, truth, arrivals = {}, {}, []

    def key(m):
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec

    def on_est(m):
        est[key(m)] = m.velocity[0]
        arrivals.append(time.monotonic())

    probe.create_subscription(JointState, "/drillstring/estimate/bit", on_est, 1000)
    probe.create_subscription(
        JointState, "/drillstring/truth/bit", lambda m: truth.__setitem__(key(m), m.velocity[0]), 1000
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(probe)
    try:

        def since():  # after the first 5 s and 5 s after the observer's first estimate (on a
            # loaded machine the observer process can start while the simulation is mid stick-slip)
            return (
                max(5e9, min(est) + 5e9) if est else math.inf
            )  # 5 s: under CPU load the observer process can start late and lag

        def settled():
            t0 = since()
            return sum(1 for k in truth if k > t0 and k in est) > 800

        assert spin_until(ex, settled, 600.0), f"{len(est)} estimates, {len(truth)} truths"
        # correctness against deadlines (the rate is the benchmark's, bench/): the estimates keep
        # arriving without a stall
        n, i = len(est), len(arrivals) - 1
        assert spin_until(ex, lambda: len(est) >= n + 200, 120.0), f"{len(est) - n} new estimates in 120 s"
        assert max(np.diff(arrivals[i:])) < 5.0, "the estimates stalled"
        stamps = np.array(sorted(est))
        assert np.median(np.diff(stamps)) == 10_000_000
        # the last 800 paired samples: the accuracy once converged (a loaded machine can delay the
        # observer's first samples or re-initialise it on a wall-clock gap; it then converges again)
        common = [k for k in sorted(set(est) & set(truth)) if k > since()][-800:]
        err = np.array([est[k] - truth[k] for k in common])
        assert len(common) == 800 and np.sqrt(np.mean(err**2)) < 0.3
    finally:
        ex.shutdown()
        probe.destroy_node()
        codes = [stop(obs), stop(sim)]
    assert codes == [0, 0], [p.stdout.read()[-3000:] for p in (obs, sim)]


def test_bad_start_parameter_exits_2(domain):
    p = start([*tool("drillstring_observer"), "--ros-args", "-p", "window:=-3.0"], domain)
    out, _ = p.communicate(timeout=300)  # a process start (imports, rclpy, DDS) takes tens of seconds at load
    assert p.returncode == 2 and "window" in out and "Traceback" not in out


def test_help_of_every_executable():
    for name in (
        "drillstring_sim",
        "drillstring_observer",
        "drillstring_record",
        "drillstring_analyze",
        "drillstring_monitor",
    ):
        exe = Path(sys.executable).parent / name
        r = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0 and "usage" in r.stdout.lower(), name


def test_rig_style_install_tree(tmp_path):
    """What `ros2 run` needs: the ament index entry and lib/drillstring_monitor/<executable>."""
    root = Path(__file__).resolve().parents[2]
    prefix = tmp_path / "install"
    r = subprocess.run(
        [
            sys.executable,
            "setup.py",
            "-q",
            "build",
            "--build-base",
            str(tmp_path / "build"),
            "install",
            "--prefix",
            str(prefix),
            "--single-version-externally-managed",
            "--record",
            str(tmp_path / "record.txt"),
        ],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    e = dict(os.environ)
    site = next(prefix.glob("lib/python3*/site-packages"))
    e["AMENT_PREFIX_PATH"] = str(prefix)
    e["PYTHONPATH"] = str(site)
    code = "from ament_index_python.packages import get_package_share_directory as g; print(g('drillstring_monitor'))"
    r = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == str(prefix / "share" / "drillstring_monitor"), r.stderr
    assert (prefix / "share/drillstring_monitor/package.xml").exists()
    assert (prefix / "share/drillstring_monitor/config/observer.yaml").exists()
    for name in (
        "drillstring_sim",
        "drillstring_observer",
        "drillstring_record",
        "drillstring_analyze",
        "drillstring_monitor",
    ):
        exe = prefix / "lib" / "drillstring_monitor" / name
        assert exe.exists(), name
        r = subprocess.run([sys.executable, str(exe), "--help"], env=e, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, (name, r.stderr)
