"""ROS test helpers: domains, contexts, waiting with deadlines."""

from __future__ import annotations

import os
import time

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)

_COUNTER = [0]


def next_domain() -> int:
    """A fresh domain id in 100..199 for each test of this process."""
    _COUNTER[0] += 1
    return 100 + (os.getpid() * 7 + _COUNTER[0]) % 100


@pytest.fixture
def domain() -> int:
    return next_domain()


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
