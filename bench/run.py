"""Benchmarks against their peers, measured in the same run: `make bench` (about 15 min).

Stores the figures in bench/RESULTS.json and writes bench/RESULTS.md whole from them
(bench/results_md.py: machine, date, figures; nothing hand-written). `--quick` runs every
benchmark with tiny sizes (the test suite does, as a smoke test); `--only NAME` runs one and
keeps the others from RESULTS.json; `--render` measures nothing and rewrites RESULTS.md from
RESULTS.json. Hand-made, dated measurements go to bench/JOURNAL.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import importlib.util
import json
import os
import platform
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from results_md import render  # bench/results_md.py: RESULTS.md from the figures

from drillstring_observer.io.logs.reader import OUT_CHUNK
from drillstring_sim.core.model import rhs
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import preset, simulate

BIN = Path(sys.executable).parent


def timed(fn, repeat: int = 3):
    """min and median wall seconds of fn() over `repeat` runs, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def cycle_metrics(t, wb, t0):
    m = t >= t0
    t, wb = t[m], wb[m]
    stuck = np.abs(wb) < 0.05
    starts = t[1:][stuck[1:] & ~stuck[:-1]]
    period = float(np.mean(np.diff(starts))) if starts.size > 2 else float("nan")
    return float((wb.max() - wb.min()) / (2 * wb.mean())), period


# ----------------------------------------------------------------------------- simulator
def bench_simulator(quick: bool) -> dict:
    from scipy.integrate import solve_ivp

    peer_T = 20.0 if quick else 300.0
    long_T = 60.0 if quick else 3600.0
    params = DrillStringParams(Dv=0.02)  # a band wide enough for fixed 1 ms steps to stick
    sc = dataclasses.replace(preset("voltage-step"), parameters=params)
    v_of = lambda t: 125.0 if t < 20.0 else 200.0
    ours_min, ours_med, traj = timed(lambda: simulate(sc, rate=100.0, step=1e-3, duration=peer_T))
    long_min, long_med, _ = timed(
        lambda: simulate(sc, rate=100.0, step=1e-3, duration=long_T), repeat=1 if not quick else 2
    )
    t_out = traj.t

    def ivp():
        return solve_ivp(
            lambda t, x: rhs(params, x, v_of(t), 15000.0),
            (0.0, peer_T),
            np.zeros(4),
            method="RK45",
            max_step=1e-3,
            t_eval=t_out,
            rtol=1e-6,
            atol=1e-9,
        )

    ivp_min, ivp_med, sol = timed(ivp, repeat=1)

    def rk4():
        h = 1e-3
        n = int(round(peer_T / h))
        x = np.zeros(4)
        out = np.empty((n + 1, 4))
        out[0] = x
        for k in range(n):
            t = k * h
            v = v_of(t)
            k1 = rhs(params, x, v, 15000.0)
            k2 = rhs(params, x + 0.5 * h * k1, v, 15000.0)
            k3 = rhs(params, x + 0.5 * h * k2, v, 15000.0)
            k4 = rhs(params, x + h * k3, v, 15000.0)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            out[k + 1] = x
        return out[::10]

    rk_min, rk_med, rk = timed(rk4, repeat=1)
    t0 = 25.0 if peer_T > 30 else 10.0
    m_ours = cycle_metrics(t_out, traj.truth.bit_speed, t0)
    m_ivp = cycle_metrics(sol.t, sol.y[2], t0)
    m_rk = cycle_metrics(t_out[: rk.shape[0]], rk[:, 2], t0)
    return {
        "peer_duration_s": peer_T,
        "long_duration_s": long_T,
        "ours_s": ours_min,
        "ours_long_s": long_min,
        "ivp_s": ivp_min,
        "rk4_s": rk_min,
        "rt_factor_long": long_T / long_min,
        "speedup_vs_ivp": ivp_min / ours_min,
        "speedup_vs_rk4": rk_min / ours_min,
        "metrics": {"hybrid": m_ours, "solve_ivp": m_ivp, "rk4": m_rk},
    }


# ----------------------------------------------------------------------------- observer
def bench_observer(quick: bool) -> dict:
    from scipy.signal import dlsim

    from drillstring_observer.core.estimation.batch import run
    from drillstring_observer.core.estimation.design import design_observer
    from drillstring_observer.core.estimation.observer import StreamingObserver

    n = 200_000 if quick else 10_000_000
    n_stream = 20_000 if quick else 1_000_000
    p = DrillStringParams()
    base = simulate(
        dataclasses.replace(
            preset("voltage-step"),
            noise=dataclasses.replace(preset("voltage-step").noise, surface_speed=0.01, motor_current=0.1),
        ),
        rate=100.0,
    )
    reps = int(np.ceil(n / base.t.size))
    t_ns = np.arange(n, dtype=np.int64) * 10_000_000
    u = np.tile(base.truth.voltage, reps)[:n]
    y = np.column_stack([np.tile(base.surface_speed, reps)[:n], np.tile(base.motor_current, reps)[:n]])
    d = design_observer(p, "kalman")
    d.discrete(0.01)
    ours_min, ours_med, res = timed(lambda: run(d, p, t_ns, u, y), repeat=3)
    obs = d.discrete(0.01)
    w = np.column_stack([u, y])
    z0 = res.z[0]
    A, B = obs.F, obs.F @ obs.G0 + obs.G1
    C, D = np.eye(A.shape[0]), obs.G0

    def peer():
        # dlsim with the same recursion written as x_{k+1} = A x_k + B w_k, z_k = x_k + G0 w_k
        _, zz, _ = dlsim((A, B, C, D, 0.01), w, x0=z0 - obs.G0 @ w[0])
        return zz

    dl_min, _, zz = timed(peer, repeat=1)

    def stream():
        so = StreamingObserver(d, p)
        out = np.empty((n_stream, A.shape[0]))
        for k in range(n_stream):
            out[k] = so.step(int(t_ns[k]), float(u[k]), y[k])
        return out

    st_min, _, zs = timed(stream, repeat=1)
    scale = np.max(np.abs(res.z), axis=0)
    return {
        "samples": n,
        "ours_s": ours_min,
        "ours_median_s": ours_med,
        "ours_rate": n / ours_min,
        "dlsim_s": dl_min,
        "dlsim_rate": n / dl_min,
        "stream_samples": n_stream,
        "stream_s": st_min,
        "stream_rate": n_stream / st_min,
        "max_rel_diff_dlsim": float(np.max(np.max(np.abs(zz - res.z), axis=0) / scale)),
        "max_rel_diff_stream": float(np.max(np.max(np.abs(zs - res.z[:n_stream]), axis=0) / scale)),
    }


# ----------------------------------------------------------------------------- analyze
def _log(path: Path, duration: float) -> Path:
    if not path.exists():
        subprocess.run(
            [
                str(BIN / "drillstring_sim"),
                "--scenario",
                "voltage-step",
                "--duration",
                str(duration),
                "--output",
                str(path),
            ],
            check=True,
            capture_output=True,
        )
    return path


def _child(cmd: list[str]) -> tuple[float, float, str]:
    """Wall seconds and peak RSS (MB) of a child process."""
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{cmd}: {r.stderr}")
    return wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0, r.stdout


PLAIN_LOOP = r"""
import sys, time
from pathlib import Path
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
t0 = time.perf_counter()
wanted = {"/drillstring/surface/joint_states", "/drillstring/motor/power", "/drillstring/truth/bit"}
out = {t: [] for t in wanted}
with AnyReader([Path(sys.argv[1])], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
    conns = [c for c in r.connections if c.topic in wanted]
    for c, t, raw in r.messages(connections=conns):
        m = r.deserialize(raw, c.msgtype)
        if c.topic == "/drillstring/motor/power":
            out[c.topic].append((m.header.stamp.sec, m.header.stamp.nanosec, m.voltage, m.current))
        else:
            out[c.topic].append((m.header.stamp.sec, m.header.stamp.nanosec, m.velocity[0], m.effort[0]))
print(sum(len(v) for v in out.values()), time.perf_counter() - t0)
"""


def bench_analyze(quick: bool, workdir: Path) -> dict:
    dur = 120.0 if quick else 3600.0
    log = _log(workdir / f"log_{int(dur)}s", dur)
    runs = []
    for i in range(1 if quick else 3):
        out = workdir / f"analysis_{i}"
        wall, rss, _ = _child([str(BIN / "drillstring_analyze"), str(log), "--output", str(out), "--force", "--quiet"])
        runs.append((wall, json.loads((out / "summary.json").read_text())["timing_s"]))
    plain = []
    for _ in range(1 if quick else 3):
        wall, _, stdout = _child([sys.executable, "-c", PLAIN_LOOP, str(log)])
        plain.append(wall)
    best = min(runs, key=lambda r: r[0])
    return {
        "duration_s": dur,
        "ours_s": best[0],
        "breakdown": best[1],
        "plain_loop_s": min(plain),
        "log": str(log),
        "chunk": OUT_CHUNK,
    }


def bench_memory(quick: bool, workdir: Path) -> dict:
    out = {}
    for label, dur in (("1 h", 120.0 if quick else 3600.0), ("24 h", 240.0 if quick else 86400.0)):
        log = _log(workdir / f"log_{int(dur)}s", dur)
        code = (
            "import resource, subprocess, sys, time; t0 = time.perf_counter(); "
            "subprocess.run(sys.argv[1:], check=True, capture_output=True); "
            "print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)"
        )
        r = subprocess.run(
            [
                sys.executable,
                "-c",
                code,
                str(BIN / "drillstring_analyze"),
                str(log),
                "--output",
                str(workdir / f"mem_{int(dur)}"),
                "--force",
                "--quiet",
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        wall, rss = (float(x) for x in r.stdout.split())
        summary = json.loads((workdir / f"mem_{int(dur)}" / "summary.json").read_text())
        out[label] = {
            "duration_s": dur,
            "samples": summary["samples"],
            "wall_s": wall,
            "peak_rss_mb": rss,
            "bag_mb": sum(f.stat().st_size for f in log.iterdir()) / 1e6,
            "timing": summary["timing_s"],
            "chunk": OUT_CHUNK,
        }
    return out


# ----------------------------------------------------------------------------- live
FEED_PROBE = r"""
# Feeds the observer's inputs at RATE Hz for SECONDS (stamp = wall clock at publish), takes
# what comes back on OUT_TOPIC and saves (s since the first sample, latency ms) rows to OUT.
import sys, time, numpy as np, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, BatteryState
from std_msgs.msg import Header
from builtin_interfaces.msg import Time
rate, seconds, out_topic, out = float(sys.argv[1]), float(sys.argv[2]), sys.argv[3], sys.argv[4]
rclpy.init()
node = rclpy.create_node("feed_probe")
qos = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
pj = node.create_publisher(JointState, "/drillstring/surface/joint_states", qos)
pp = node.create_publisher(BatteryState, "/drillstring/motor/power", qos)
lat = []
t_start = time.monotonic()
def cb(m):
    sent = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
    lat.append((time.monotonic() - t_start, (time.time_ns() - sent) / 1e6))
sub = node.create_subscription(JointState, out_topic, cb, qos)
# replies are taken from a kept wait set holding only their subscription, everything queued at once (the
# observer's lean loop, drillstring_sim/ros/hot_loop.py): rclpy's executor would spend ~0.5 ms of the 2 cores
# on every reply, which the node under test then lacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
def take(timeout_s):
    ws.clear_entities()
    ws.add_subscription(sub.handle)
    ws.wait(int(timeout_s * 1e9))
    if ws.get_ready_entities("subscription"):
        while (m := sub.handle.take_message(sub.msg_type, False)) is not None:
            cb(m[0])
end = time.monotonic() + 30
def matched():
    return node.count_subscribers("/drillstring/surface/joint_states") > 0 and node.count_publishers(out_topic) > 0
while time.monotonic() < end and not matched():
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(1.0)
n = int(rate * seconds)
t_start = time.monotonic()
t0 = time.perf_counter()
with sub.handle, node.context.handle:
    ws = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)
    for k in range(n):
        ns = time.time_ns()
        h = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="drillstring")
        speed = 2.9 + 0.01 * np.sin(k / 50)
        pj.publish(JointState(header=h, name=["top_drive"], position=[0.0], velocity=[speed], effort=[5600.0]))
        pp.publish(BatteryState(header=h, voltage=125.0, current=130.0))
        deadline = t0 + (k + 1) / rate
        while True:  # take replies until the next sample is due, sleeping in rcl_wait (no busy loop:
            left = deadline - time.perf_counter()  # on 2 cores it would starve the node under test)
            if left <= 0:
                break
            take(left)
    end = time.monotonic() + 5
    while time.monotonic() < end and len(lat) < n:
        take(0.01)
np.save(out, np.array(lat).reshape(-1, 2))
print(n, len(lat))
"""

ECHO = r"""
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("echo")
qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
pub = node.create_publisher(JointState, "/echo/joint_states", qos)
node.create_subscription(JointState, "/drillstring/surface/joint_states", pub.publish, qos)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
    pass
"""


def _free_domain() -> int:
    """A ROS domain no other run on this host holds: the tests' lock files (``test/ros/ros_helpers.py``), held
    until this process ends, so a benchmark beside a test run (or another benchmark) never shares a graph."""
    spec = importlib.util.spec_from_file_location("ros_helpers", ROOT / "test" / "ros" / "ros_helpers.py")
    helpers = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(helpers)
    return helpers.next_domain()


def _ros_env(domain: int | None = None) -> dict:
    e = dict(os.environ)
    e["ROS_DOMAIN_ID"] = str(_free_domain() if domain is None else domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return e


def bench_latency(quick: bool) -> dict:
    seconds = 3.0 if quick else 20.0
    out = {}
    for rate in (100.0, 1000.0):
        row = {}
        for label, cmd, topic in (
            (
                "observer",
                [
                    str(BIN / "drillstring_observer"),
                    "--ros-args",
                    "-p",
                    "reliable_input:=true",
                    "-p",
                    "sample_period:=" + str(1 / rate),
                ],
                "/drillstring/estimate/bit",
            ),
            ("echo", [sys.executable, "-c", ECHO], "/echo/joint_states"),
        ):
            env = _ros_env()
            server = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            with tempfile.TemporaryDirectory() as tmp:
                try:
                    r = subprocess.run(
                        [sys.executable, "-c", FEED_PROBE, str(rate), str(seconds), topic, f"{tmp}/lat.npy"],
                        env=env,
                        capture_output=True,
                        text=True,
                        timeout=120,
                    )
                finally:
                    server.send_signal(signal.SIGINT)
                    server.wait(timeout=10)
                if r.returncode != 0 or len(r.stdout.split()) != 2:
                    raise RuntimeError(f"latency probe failed for {label} at {rate} Hz: {r.stdout} {r.stderr[-2000:]}")
                lat = np.load(f"{tmp}/lat.npy")[:, 1][int(rate) :]  # the first second warms up
            if not lat.size:
                raise RuntimeError(f"latency probe for {label} at {rate:g} Hz: no estimate after its first second")
            row[label] = {
                "n": int(lat.size),
                "p50_ms": float(np.percentile(lat, 50)),
                "p99_ms": float(np.percentile(lat, 99)),
                "max_ms": float(np.max(lat)),
            }
        out[f"{int(rate)} Hz"] = row
    r = subprocess.run(
        [sys.executable, "-c", NODE_WORK, str(2000 if quick else 20000)],
        env=_ros_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    if r.returncode != 0:
        raise RuntimeError(f"node work probe failed: {r.stderr[-2000:]}")
    p50, p99, mx = (float(x) for x in r.stdout.split()[-3:])
    out["node_work"] = {"p50_ms": p50, "p99_ms": p99, "max_ms": mx}
    return out


NODE_WORK = r"""
# The observer node's own work per sample (both callbacks, pairing, observer, detector,
# publish), called in-process without the executor or the network: what of the latency is ours.
import sys, time, numpy as np, rclpy
from sensor_msgs.msg import JointState, BatteryState
from drillstring_observer.ros.observer_node import ObserverNode
n = int(sys.argv[1])
rclpy.init()
node = ObserverNode()
# a reader: publish really sends
sub = node.create_subscription(JointState, "/drillstring/estimate/bit", lambda m: None, 10)
time.sleep(1.0)  # the background design of the off-nominal intervals is done
durs = np.empty(n)
t0 = time.time_ns()
for k in range(n):
    t = t0 + k * 1_000_000
    js = JointState(name=["top_drive"], position=[0.0], velocity=[2.9 + 0.01 * np.sin(k / 50)], effort=[6000.0])
    js.header.stamp.sec, js.header.stamp.nanosec = divmod(t, 10**9)
    pw = BatteryState(voltage=125.0, current=130.0)
    pw.header.stamp = js.header.stamp
    a = time.perf_counter()
    node._on_top(js)
    node._on_power(pw)
    durs[k] = time.perf_counter() - a
d = durs[n // 10:] * 1e3
print(np.percentile(d, 50), np.percentile(d, 99), d.max())
node.destroy_node()
rclpy.shutdown()
"""


RECORD_LOAD = r"""
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import Header
from builtin_interfaces.msg import Time
rate, seconds, ntopics = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
rclpy.init()
node = rclpy.create_node("load")
qos = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
pubs = [node.create_publisher(JointState, f"/drillstring/load/t{i}", qos) for i in range(ntopics)]
written = {}  # the recorder's own counts, from its /diagnostics (1 Hz)
def on_diag(m):
    for st in m.status:
        written.update({kv.key[6:]: int(kv.value) for kv in st.values if kv.key.startswith("count ")})
node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
end = time.monotonic() + 120
while time.monotonic() < end and not all(p.get_subscription_count() for p in pubs):
    time.sleep(0.05)
time.sleep(0.5)
n = int(rate * seconds)
t0 = time.perf_counter()
for k in range(n):
    ns = k * int(1e9 / rate)
    h = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9))
    m = JointState(header=h, name=["top_drive"], position=[float(k)], velocity=[0.0], effort=[0.0])
    for p in pubs:
        p.publish(m)
    d = t0 + (k + 1) / rate - time.perf_counter()
    if d > 0:
        time.sleep(d)
# until the recorder wrote all (a loaded machine runs it seconds behind; a fixed wait counted its lag as a loss),
# or 60 s: then what is missing is lost
end = time.monotonic() + 60
while time.monotonic() < end and not all(written.get(p.topic_name, 0) >= n for p in pubs):
    rclpy.spin_once(node, timeout_sec=0.1)
print(n)
"""


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench_recorder(quick: bool, workdir: Path) -> dict:
    seconds = 5.0 if quick else 60.0
    env = _ros_env()
    bag = workdir / "rec_bag"
    rec = subprocess.Popen(
        [str(BIN / "drillstring_record"), "--output", str(bag), "--force"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        t0 = time.perf_counter()
        c0 = _cpu_seconds(rec.pid)
        r = subprocess.run(
            [sys.executable, "-c", RECORD_LOAD, "1000", str(seconds), "5"],
            env=env,
            capture_output=True,
            text=True,
            timeout=seconds + 300,
        )
        wall = time.perf_counter() - t0
        cpu = _cpu_seconds(rec.pid) - c0
    finally:
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=20)
    published = int(r.stdout.strip())
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as rd:
        counts = {c.topic: c.msgcount for c in rd.connections if c.topic.startswith("/drillstring/load/")}
    return {
        "seconds": seconds,
        "published_per_topic": published,
        "recorded": counts,
        "lost": sum(published - v for v in counts.values()),
        "cpu_share": cpu / wall,
    }


# ----------------------------------------------------------------------------- report
def machine() -> str:
    cpu = "unknown CPU"
    try:
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in Path("/proc/cpuinfo").read_text().splitlines()
            if line.startswith("model name")
        )
    except (OSError, StopIteration):
        pass
    host = platform.node() or "host"
    return f"{host}: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument(
        "--only",
        action="append",
        default=None,
        help="run only this benchmark (repeatable); the others are kept from RESULTS.json",
    )
    ap.add_argument("--output", default=str(ROOT / "bench" / "RESULTS.md"))
    ap.add_argument("--render", action="store_true", help="measure nothing: rewrite --output from the .json beside it")
    ap.add_argument("--workdir", default=None, help="where logs are made (kept between runs)")
    args = ap.parse_args(argv)
    previous = Path(args.output).with_suffix(".json")
    if args.render:
        Path(args.output).write_text(render(json.loads(previous.read_text())))
        return 0
    work = Path(args.workdir or (tempfile.mkdtemp(prefix="drill_bench_") if args.quick else ROOT / "bench" / "out"))
    work.mkdir(parents=True, exist_ok=True)
    todo = args.only or ["simulator", "observer", "analyze", "latency", "recorder", "memory"]
    res = {}
    if args.only and previous.exists() and not args.quick:
        res = json.loads(previous.read_text())  # re-running some benchmarks keeps the others
    for name in todo:
        t0 = time.perf_counter()
        fn = globals()[f"bench_{name}"]
        res[name] = fn(args.quick, work) if name in ("analyze", "memory", "recorder") else fn(args.quick)
        res.setdefault("measured_at", {})[name] = datetime.datetime.now().isoformat(timespec="seconds")
        print(
            f"{name}: done in {time.perf_counter() - t0:.0f} s: {json.dumps(res[name], default=str)[:400]}", flush=True
        )
    res["written"] = {
        "at": datetime.datetime.now().isoformat(timespec="seconds"),
        "machine": machine(),
        "quick": args.quick,
    }
    text = render(res)
    Path(args.output).write_text(text)
    (Path(args.output).with_suffix(".json")).write_text(json.dumps(res, indent=1, default=str))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
