"""`bench/run.py --quick`: every benchmark runs end to end on tiny sizes (the real figures
come from `make bench`; this only keeps the harness working and its checks honest).

Two runs: the offline benchmarks beside the other tests, the live ones (latency, recorder) alone
(``exclusive``: the latency probe needs estimates back from an observer fed at 1 kHz, the recorder
every message; test/conftest.py). One run of all six held both workers for ~60 s, ~35 s of it offline. Both are
in ``make test-slow`` (65 s of the 9 min ``make test`` was theirs, 39 s of it with the other worker held; issue 27's
≤ 5 min): ``make bench`` runs the same harness at full size."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def quick_bench(tmp_path: Path, names: tuple[str, ...]) -> tuple[dict, str]:
    out = tmp_path / "RESULTS.md"
    only = [arg for name in names for arg in ("--only", name)]
    cmd = [sys.executable, str(ROOT / "bench" / "run.py"), "--quick", *only, "--output", str(out)]
    r = subprocess.run([*cmd, "--workdir", str(tmp_path / "work")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.loads(out.with_suffix(".json").read_text())
    assert set(res) == {*names, "measured_at", "written"}
    assert set(res["measured_at"]) == set(names)
    text = out.read_text()
    assert res["written"]["quick"] and text.count("Reproduce: `python bench/run.py --only ") == len(names)
    return res, text


@pytest.mark.slow
def test_quick_bench_runs_every_offline_benchmark(tmp_path):
    res, text = quick_bench(tmp_path, ("simulator", "observer", "analyze", "memory"))
    sim = res["simulator"]["metrics"]
    assert abs(sim["hybrid"][0] - sim["solve_ivp"][0]) < 0.1 * sim["hybrid"][0]  # the peers compute the same stick-slip
    obs = res["observer"]
    assert obs["max_rel_diff_dlsim"] < 1e-9 and obs["max_rel_diff_stream"] < 1e-9
    for section in ("## Simulator", "## Batch observer", "## drillstring_analyze", "## Scale and memory"):
        assert section in text


@pytest.mark.slow
@pytest.mark.ros
@pytest.mark.exclusive
def test_quick_bench_runs_every_live_benchmark(tmp_path):
    res, text = quick_bench(tmp_path, ("latency", "recorder"))
    assert res["recorder"]["lost"] == 0
    for rate in ("100 Hz", "1000 Hz"):
        assert res["latency"][rate]["observer"]["n"] > 0 and res["latency"][rate]["echo"]["n"] > 0
    for section in ("## Live latency", "## Recorder"):
        assert section in text
