"""Test plumbing: ``helpers`` and ``ros_helpers`` are importable through pytest.ini's ``pythonpath``
(no sys.path edits); the shared fixtures live here."""

from __future__ import annotations

import pytest


@pytest.fixture
def noisy_trajectory():
    """A cached simulated run with the sensor noise of docs/analysis.md: ``noisy_trajectory(name, rate=100)``."""
    from helpers import trajectory

    return lambda name="voltage-step", rate=100.0, duration=None: trajectory(name, rate, noise=True, duration=duration)
