"""Test plumbing: ``helpers`` and ``ros_helpers`` are importable through pytest.ini's ``pythonpath``
(no sys.path edits); the shared fixtures live here, and the lock that runs the ``exclusive`` tests alone."""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path

import pytest

# `make test` runs on pytest-xdist workers. A test marked ``exclusive`` measures a live rate against the wall clock
# (estimates back from an observer at 1 kHz, a replay at 2x into one executor): beside a busy second worker on 2
# cores it lost samples (2 of 1194 failed at load 6). Every test holds RUN shared; an exclusive one holds it alone.
# GATE makes a waiting exclusive test first in line: a test starts only through the gate, which the exclusive
# test holds while it waits for the running ones to end. Per host (flock, dropped when the process ends), so two
# runs of the suite on one machine (two checkouts) keep out of each other's exclusive tests too.
_LOCKS = Path(tempfile.gettempdir()) / "drillstring_monitor-test-locks"


def _lock_file(name: str) -> int:
    _LOCKS.mkdir(exist_ok=True)
    fd = os.open(_LOCKS / name, os.O_RDONLY | os.O_CREAT, 0o666)  # flock needs no write access
    try:
        os.fchmod(fd, 0o666)
    except PermissionError:  # another user's file
        pass
    return fd


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Setup, call and teardown (module fixtures included) under RUN: shared, or alone for ``exclusive``."""
    gate, run = _lock_file("gate.lock"), _lock_file("run.lock")
    try:
        if item.get_closest_marker("exclusive"):
            fcntl.flock(gate, fcntl.LOCK_EX)
            fcntl.flock(run, fcntl.LOCK_EX)
        else:
            fcntl.flock(gate, fcntl.LOCK_SH)
            fcntl.flock(run, fcntl.LOCK_SH)
            fcntl.flock(gate, fcntl.LOCK_UN)
        yield
    finally:
        os.close(run)  # closing drops the locks
        os.close(gate)


@pytest.fixture
def noisy_trajectory():
    """A cached simulated run with the sensor noise of docs/analysis.md: ``noisy_trajectory(name, rate=100)``."""
    from helpers import trajectory

    return lambda name="voltage-step", rate=100.0, duration=None: trajectory(name, rate, noise=True, duration=duration)
