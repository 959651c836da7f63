"""ROS test helpers: domains, contexts, waiting with deadlines."""

from __future__ import annotations

import fcntl
import os
import tempfile
import time
from pathlib import Path

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)

# The test domains: 200..232 (232 is the highest whose ports fit Fast DDS's port formula), apart from the
# fixed ones of bench/run.py (149..160, run by test/bench/test_bench_smoke.py), test/observer/test_bad_files.py
# (199) and the 100..199 of checkouts from before these locks (which take theirs without asking: a run of one
# next to a run of this one could share a domain and see each other's topics).
DOMAINS = list(range(200, 233))
_LOCKS = Path(tempfile.gettempdir()) / "drillstring_monitor-ros-domains"
_HELD: dict[int, int] = {}  # domain -> the fd of its lock file, held by this process
_COUNTER = [0]


def _try_lock(domain: int) -> bool:
    if not _LOCKS.is_dir():
        _LOCKS.mkdir(exist_ok=True)
        try:
            os.chmod(_LOCKS, 0o1777)  # shared by every user of the host, like /tmp
        except PermissionError:  # made by another user meanwhile
            pass
    path = _LOCKS / f"{domain}.lock"
    fd = os.open(path, os.O_RDONLY | os.O_CREAT, 0o666)  # flock needs no write access
    try:
        os.fchmod(fd, 0o666)  # not the umask's: another user opens it too
    except PermissionError:  # another user's file
        pass
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _HELD[domain] = fd
    return True


def release_domain(domain: int) -> None:
    fd = _HELD.pop(domain, None)
    if fd is not None:
        os.close(fd)  # closing the file drops the lock


def next_domain() -> int:
    """A domain id no other test process on this host holds: two pytest runs at once (two people on
    one machine, or a run and a single file) on one domain see each other's topics. Each domain has
    a lock file (flock, dropped by the kernel when the process ends, even on a SIGKILL); this takes
    the next free one after the last this process took, starting from a place set by the pid. The
    caller holds it until ``release_domain`` (the ``domain`` fixture: until the test ends)."""
    start = os.getpid() * 7
    for _ in range(len(DOMAINS)):
        _COUNTER[0] += 1
        d = DOMAINS[(start + _COUNTER[0]) % len(DOMAINS)]
        if d not in _HELD and _try_lock(d):
            return d
    raise RuntimeError(f"every test domain in {DOMAINS[0]}..{DOMAINS[-1]} is held by another process ({_LOCKS})")


@pytest.fixture
def domain():
    d = next_domain()
    yield d
    release_domain(d)


@pytest.fixture
def ctx(domain):
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    yield context
    rclpy.try_shutdown(context=context)


def spin_until(executor, cond, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
        if cond():
            return True
    return cond()


def feed_string_log(node, executor, log, every: int = 50) -> None:
    """A distributed-string log (``StringLog``) into an observer node sample by sample, torque variant (the drive
    torque K·i as its input, the measured surface speed), the executor spun every ``every`` samples."""
    import math

    from drillstring_observer.core.live import LiveSample

    speed, torque = log.surface_speed_measured, log.drive_torque_measured
    for k in range(log.t.size):
        v = float(speed[k])
        node._process(LiveSample(int(round(log.t[k] * 1e9)), float(torque[k]), (v,), math.nan, v))
        if k % every == 0:
            executor.spin_once(timeout_sec=0.0)


def wait_for(cond, timeout: float, step: float = 0.05) -> bool:
    """``cond()`` polled until it holds or ``timeout`` s pass (no executor to spin)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(step)
    return cond()
