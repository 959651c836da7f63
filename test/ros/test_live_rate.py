"""The live chain at 1 kHz, as a rig runs it: the guard of issue 27's regression.

Three processes on one domain (``bench/live_chain.py``): the simulator node publishing at 1 kHz,
the observer node and the recorder. Read back from the bag with mcap's reader: every surface sample
from the first both the recorder and the observer hold, an estimate for each, and the simulated
clock keeping the wall clock (within 10 %). Before the lean spin loop (``drillstring_sim/ros/hot_loop.py``) this
failed on 2 cores: rclpy's executor took ~0.5 ms a message, the simulator ran at 0.59x real time
and 2 % of the estimates were missing (45 s, tree 6f80aa0; ``bench/JOURNAL.md``, 2026-12-24).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.exclusive]  # against the wall clock: alone (test/conftest.py)

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    spec = importlib.util.spec_from_file_location("live_chain", ROOT / "bench" / "live_chain.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_live_chain_1khz_keeps_real_time_and_loses_nothing():
    out = _bench().run(ROOT, rate=1000.0, seconds=40.0, reliable=True)
    assert out["samples_expected"] > 35_000, out  # discovery takes the first seconds, not more
    assert out["surface_recorded"] == out["samples_expected"], out
    assert out["estimates_recorded"] == out["samples_expected"], out
    assert not out["recorder_reports_lost"], out
    # the simulator slows its clock rather than lose a sample when the 2 cores are short: 0.967-0.999 measured on
    # this tree (fresh-clone CI runs, 2026-12-24), 0.59 on 6f80aa0
    assert out["simulated_clock_vs_wall"] > 0.9, out
