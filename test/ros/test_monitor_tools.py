"""``drillstring_monitor status`` and ``set`` against a real ``drillstring_monitor run`` process;
``run`` stopped by SIGINT says nothing on stderr."""

from __future__ import annotations

import re
import signal
import subprocess
import time

import pytest
from helpers import env, tool
from ros_helpers import spin_until

from drillstring_sim.io import topics as T

pytestmark = pytest.mark.ros


def _env(domain: int) -> dict:
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    e["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return e


def _monitor(args: list[str], domain: int, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*tool("drillstring_monitor"), *args], env=_env(domain), capture_output=True, text=True, timeout=timeout
    )


def _monitors(runs: dict[str, list[str]], domain: int, timeout: float = 300.0) -> dict:
    """{name: the finished ``drillstring_monitor`` run} of several runs at once: each only reads the graph or
    sets one parameter, and the graph they look at runs (and takes CPU) for as long as the longest, not the sum."""
    procs = {
        name: subprocess.Popen(
            [*tool("drillstring_monitor"), *args],
            env=_env(domain),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name, args in runs.items()
    }
    done = {}
    try:
        for name, p in procs.items():
            out, err = p.communicate(timeout=timeout)
            done[name] = subprocess.CompletedProcess(p.args, p.returncode, out, err)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    return done


@pytest.fixture
def running(ctx, domain, tmp_path):
    """``drillstring_monitor run`` (simulator + observer) as a process, once its estimates flow; a
    stick-slip event (the observer's own message type, from ``event_status``) was published
    transient-local before any ``status`` process exists (on a loaded machine the simulation can take
    minutes to reach its first stick-slip event). Yields the process and its stderr file."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from drillstring_observer.core.detection.records import Event
    from drillstring_observer.ros.observer_node import event_status
    from drillstring_sim.ros.qos import LATCHED

    err = tmp_path / "run.err"
    with open(tmp_path / "run.out", "w") as out, open(err, "w") as errf:
        proc = subprocess.Popen(
            [*tool("drillstring_monitor"), "run", "--real-time-factor", "4"],
            env=_env(domain),
            stdout=out,
            stderr=errf,
            text=True,
        )
    probe = rclpy.create_node("probe", context=ctx)
    got = {"estimates": 0}
    probe.create_subscription(
        JointState, T.ESTIMATE_BIT, lambda m: got.__setitem__("estimates", got["estimates"] + 1), 100
    )
    latched = probe.create_publisher(DiagnosticArray, T.STICK_SLIP, LATCHED)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(probe)
    try:
        assert spin_until(ex, lambda: got["estimates"] > 20, 600.0), f"{got['estimates']} estimates within 600 s"
        event = Event(12.345, "start", "severe", 1.5, 3.9, 0.4, 0.0, 8.3, 12.345)
        latched.publish(DiagnosticArray(status=[event_status(event)]))
        yield proc, err
    finally:
        ex.shutdown()
        probe.destroy_node()
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_status_set_and_a_quiet_sigint(running, domain):
    proc, err = running
    runs = _monitors(
        {
            "status": ["status", "--window", "4", "--discovery", "120"],  # it starts once the first topic is seen
            "set": ["set", "drillstring_simulator", "motor_voltage", "250", "--timeout", "120"],
            "refused": ["set", "drillstring_observer", "mild_ssi", "-3", "--timeout", "120"],
            # waits the whole timeout (the node never comes), and must have discovered the others by then
            "missing": ["set", "no_such_node", "x", "1", "--timeout", "10"],
        },
        domain,
    )
    st = runs["status"]
    print(st.stdout)
    assert st.returncode == 0, st.stderr
    lines = st.stdout.splitlines()
    rates = {ln.split()[0]: ln for ln in lines if ln.startswith("  /")}
    for topic in (*T.SIMULATOR_TOPICS, T.ESTIMATE_BIT, T.ESTIMATE_STATE, T.DIAGNOSTICS):
        assert topic in rates, st.stdout
        assert float(rates[topic].split()[-2]) > 0, rates[topic]  # "... 1 publisher   98.5 msg/s"
    assert rates[T.STICK_SLIP].endswith("latched")
    # the event was published before this process existed: transient-local brings it
    assert any(
        re.match(r"latest stick-slip event: (OK|WARN|ERROR) stick-slip (start|change|clear): ", ln) for ln in lines
    ), st.stdout
    assert any(ln.startswith("stick-slip status: ") and "SSI" in ln for ln in lines), st.stdout
    assert any("drillstring_observer: observer:" in ln and "input_rate_hz" in ln for ln in lines), st.stdout

    # an integer for a double parameter, read back from the node
    s = runs["set"]
    assert s.returncode == 0, s.stderr
    assert s.stdout.strip().endswith("-> 250.0") and "motor_voltage" in s.stdout, s.stdout

    refused = runs["refused"]
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert (
        len(refused.stderr.strip().splitlines()) == 1 and "mild_ssi" in refused.stderr and "refused" in refused.stderr
    ), refused.stderr

    missing = runs["missing"]
    assert missing.returncode == 2 and len(missing.stderr.strip().splitlines()) == 1
    assert "/no_such_node not found" in missing.stderr and "/drillstring_observer" in missing.stderr, missing.stderr

    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 0
    time.sleep(0.1)
    text = err.read_text()
    assert "exception was never retrieved" not in text and "Traceback" not in text, text


def test_status_of_an_empty_graph_is_one_line(domain):
    r = _monitor(["status", "--window", "0.5", "--discovery", "1"], domain)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "no drillstring topics" in r.stderr, (
        r.stderr
    )


@pytest.mark.parametrize(
    "text, value",
    [("250", 250), ("250.0", 250.0), ("1e3", 1000.0), ("true", True), ("kalman", "kalman"), ("[1, 2]", [1, 2])],
)
def test_set_values_are_yaml(text, value):
    from drillstring_observer.ros.param_set import parse_value

    got = parse_value(text)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("text", ["{a: 1}", "~", "[1, a]"])
def test_set_refuses_values_a_parameter_cannot_hold(text):
    from drillstring_observer.ros.param_set import parse_value
    from drillstring_sim.errors import ConfigError

    with pytest.raises(ConfigError, match="value"):
        parse_value(text)
