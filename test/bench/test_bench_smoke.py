"""`bench/run.py --quick`: every benchmark runs end to end on tiny sizes (the real figures
come from `make bench`; this only keeps the harness working and its checks honest)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

# exclusive: the latency probe needs estimates back from an observer fed at 1 kHz (test/conftest.py)
pytestmark = [pytest.mark.ros, pytest.mark.exclusive]

ROOT = Path(__file__).resolve().parents[2]


def test_quick_bench_runs_every_benchmark(tmp_path):
    out = tmp_path / "RESULTS.md"
    r = subprocess.run(
        [
            sys.executable,
            str(ROOT / "bench" / "run.py"),
            "--quick",
            "--output",
            str(out),
            "--workdir",
            str(tmp_path / "work"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(out.with_suffix(".json").read_text())
    assert set(res) == {"simulator", "observer", "analyze", "latency", "recorder", "memory", "measured_at", "written"}
    assert set(res["measured_at"]) == set(res) - {"measured_at", "written"}
    assert res["written"]["quick"] and out.read_text().count("Reproduce: `python bench/run.py --only ") == 6
    sim = res["simulator"]["metrics"]
    assert abs(sim["hybrid"][0] - sim["solve_ivp"][0]) < 0.1 * sim["hybrid"][0]  # the peers compute the same stick-slip
    obs = res["observer"]
    assert obs["max_rel_diff_dlsim"] < 1e-9 and obs["max_rel_diff_stream"] < 1e-9
    assert res["recorder"]["lost"] == 0
    for rate in ("100 Hz", "1000 Hz"):
        assert res["latency"][rate]["observer"]["n"] > 0 and res["latency"][rate]["echo"]["n"] > 0
    text = out.read_text()
    for section in (
        "## Simulator",
        "## Batch observer",
        "## drillstring_analyze",
        "## Scale and memory",
        "## Live latency",
        "## Recorder",
    ):
        assert section in text
