"""The live chain at a high rate: the simulator node, the observer node and the recorder, three
processes on one ROS domain, as a rig runs them (issue 27).

    python bench/live_chain.py --rate 1000 --seconds 60 [--tree DIR] [--json OUT]

The recorder and the observer start first; the simulator publishes ``--seconds`` of simulated time
at ``--rate`` and exits. Read back from the recorder's bag with the ``mcap`` reader (not ours):
how many surface samples the simulator published (stamps 0, 1/rate, ...: a gap is a sample it
never sent), how many estimates the observer published for them, how many of each the bag holds,
how fast the simulated clock ran against the recorder's wall clock (1.0 = real time), and the CPU
seconds each process used (``os.wait4``). ``--tree`` runs another checkout's console scripts (a
pairing against the tree before a change). Prints one JSON object; exit 1 if anything was lost.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SURFACE, ESTIMATE = "/drillstring/surface/joint_states", "/drillstring/estimate/bit"
STREAMS = (
    SURFACE,
    ESTIMATE,
    "/drillstring/motor/power",
    "/drillstring/surface/weight_on_bit",
    "/drillstring/truth/bit",
)

RUN_ENTRY = r"""
import re, sys, importlib
tree, name = sys.argv[1], sys.argv[2]
mod, func = re.search(rf'"{name}\s*=\s*([\w.]+):(\w+)"', open(f"{tree}/setup.py").read()).groups()
sys.path.insert(0, tree)
sys.argv = [name, *sys.argv[3:]]
sys.exit(getattr(importlib.import_module(mod), func)())
"""


def _domains():
    """The tests' per-host domain locks (``test/ros/ros_helpers.py``): ``next_domain``, ``release_domain``."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("ros_helpers", ROOT / "test" / "ros" / "ros_helpers.py")
    helpers = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(helpers)
    return helpers


def _start(tree: Path, name: str, args: list[str], env: dict, log: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-c", RUN_ENTRY, str(tree), name, *args]
    return subprocess.Popen(cmd, env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)


def _reap(proc: subprocess.Popen, timeout: float) -> float:
    """Wait for the process (SIGKILL after ``timeout``); its CPU seconds (user + system)."""
    end = time.monotonic() + timeout
    while True:
        pid, _, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            proc.returncode = 0
            return usage.ru_utime + usage.ru_stime
        if time.monotonic() > end:
            proc.kill()
        time.sleep(0.05)


def _wait_graph(env: dict, topics: list[str], timeout: float = 30.0) -> None:
    """Until the recorder and the observer are on the graph (their diagnostics and estimate topics)."""
    probe = (
        "import sys, time, rclpy\nrclpy.init()\nn = rclpy.create_node('live_chain_wait')\n"
        "end = time.monotonic() + float(sys.argv[1])\nwant = set(sys.argv[2:])\n"
        "while time.monotonic() < end and not want <= {t for t, _ in n.get_topic_names_and_types()}:\n"
        "    rclpy.spin_once(n, timeout_sec=0.1)\n"
        "time.sleep(1.0)\n"
    )
    subprocess.run([sys.executable, "-c", probe, str(timeout), *topics], env=env, timeout=timeout + 10, check=True)


def _wait_log(log: Path, line: str, timeout: float = 30.0) -> None:
    """Until ``line`` is in the log (the recorder subscribed to the estimates), and a second more."""
    end = time.monotonic() + timeout
    while line not in log.read_text() and time.monotonic() < end:
        time.sleep(0.1)
    time.sleep(1.0)


def read_bag(bag: Path) -> dict:
    """Per topic: messages, header stamps [s] and log times [s] (mcap's own reader)."""
    from mcap.reader import make_reader

    out: dict[str, dict] = {}
    for f in sorted(bag.glob("*.mcap")):
        with f.open("rb") as fh:
            for _, channel, message in make_reader(fh).iter_messages(log_time_order=False):
                row = out.setdefault(channel.topic, {"n": 0, "stamps": [], "logs": []})
                row["n"] += 1
                row["stamps"].append(message.publish_time * 1e-9)
                row["logs"].append(message.log_time * 1e-9)
    return out


def figures(bag: dict, rate: float, seconds: float) -> dict:
    """What the bag says. The recorder and the observer each match the simulator's publishers a
    moment after it starts (DDS discovery; a volatile topic's earlier samples are gone for them), so
    samples are counted from the first that both the surface topic and the estimates hold: every
    surface sample from there on is expected, and an estimate of each."""
    import numpy as np

    empty = {"n": 0, "stamps": [], "logs": []}
    surface, est = bag.get(SURFACE, empty), bag.get(ESTIMATE, empty)
    st, lg = np.asarray(surface["stamps"]), np.asarray(surface["logs"])
    if st.size < 10:
        return {"surface_recorded": int(st.size), "estimates_recorded": int(est["n"]), "samples_expected": 0}
    k = np.rint(np.sort(st) * rate).astype(np.int64)
    ke = np.unique(np.rint(np.asarray(est["stamps"]) * rate).astype(np.int64))
    first = max(int(k[0]), int(ke[0])) if ke.size else int(k[0])
    k, ke = k[k >= first], ke[ke >= first]
    expected = int(k[-1] - first + 1)
    return {
        "samples_simulated": int(round(seconds * rate)) + 1,
        "first_recorded_s": float(first / rate),
        "samples_expected": expected,
        "surface_recorded": int(np.unique(k).size),
        "estimates_recorded": int(np.intersect1d(k, ke).size),
        "estimates_missing_at_s": (np.setdiff1d(k, ke)[::25][:12] / rate).round(3).tolist(),
        "simulated_clock_vs_wall": float(np.polyfit(lg - lg[0], st, 1)[0]),
    }


def run(tree: Path, rate: float, seconds: float, reliable: bool, keep: Path | None = None) -> dict:
    helpers = _domains()
    domain = helpers.next_domain()
    try:
        return _run(tree, rate, seconds, reliable, keep, domain)
    finally:
        helpers.release_domain(domain)


def _run(tree: Path, rate: float, seconds: float, reliable: bool, keep: Path | None, domain: int) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env["OPENBLAS_NUM_THREADS"] = "1"
    env["PYTHONPATH"] = str(tree)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        bag = d / "bag"
        procs = [_start(tree, "drillstring_record", ["--output", str(bag)], env, d / "rec.log")]
        try:
            obs_args = [
                "--ros-args",
                "-p",
                f"reliable_input:={str(reliable).lower()}",
                "-p",
                f"sample_period:={1 / rate}",
            ]
            procs.append(_start(tree, "drillstring_observer", obs_args, env, d / "obs.log"))
            _wait_graph(env, [ESTIMATE, "/diagnostics"])
            _wait_log(d / "rec.log", f"recording {ESTIMATE} ")
            t0 = time.monotonic()
            sim_args = ["--scenario", "stick-slip", "--rate", str(rate), "--duration", str(seconds)]
            cpu_sim = _reap(_start(tree, "drillstring_sim", sim_args, env, d / "sim.log"), seconds * 20 + 60)
            wall = time.monotonic() - t0
            time.sleep(2.0)
        finally:
            for p in procs:
                p.send_signal(signal.SIGINT)
            cpus = [_reap(p, 30) for p in procs]
        cpu_rec, cpu_obs = cpus
        rec_log = (d / "rec.log").read_text()
        out = figures(read_bag(bag), rate, seconds)
        if keep is not None:
            import shutil

            shutil.copytree(d, keep, dirs_exist_ok=True)
    # the recorder's own report of samples lost on the sample streams (event and status topics are stamped
    # irregularly, by the events' times: their "late" and "lost" judge nothing here)
    lost = [(t, n) for t, n in re.findall(r"(/\S+): (\d+) lost", rec_log) if int(n) > 0 and t in STREAMS]
    out.update(
        rate_hz=rate,
        seconds=seconds,
        reliable_input=reliable,
        sim_wall_s=wall,
        cpu_s={"simulator": cpu_sim, "observer": cpu_obs, "recorder": cpu_rec},
        recorder_reports_lost={t: int(n) for t, n in lost},
    )
    out["nothing_lost"] = (
        out["samples_expected"] > 0
        and out["surface_recorded"] == out["estimates_recorded"] == out["samples_expected"]
        and not lost
    )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--tree", type=Path, default=ROOT, help="checkout whose console scripts run (default this one)")
    ap.add_argument("--best-effort-input", action="store_true", help="the observer's default best-effort input")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures here")
    ap.add_argument("--keep", type=Path, default=None, help="copy the bag and the three logs here")
    a = ap.parse_args(argv)
    out = run(a.tree.resolve(), a.rate, a.seconds, not a.best_effort_input, a.keep)
    text = json.dumps(out, indent=1)
    print(text)
    if a.json is not None:
        a.json.write_text(text + "\n")
    return 0 if out["nothing_lost"] else 1


if __name__ == "__main__":
    sys.exit(main())
