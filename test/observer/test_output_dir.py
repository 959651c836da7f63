"""drillstring_analyze's output folder is written whole or not at all: an interrupted run
leaves nothing that looks like a result (and says ``interrupted``), a rerun works, and
``--force`` replaces the whole earlier output (issue 16)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from helpers import env, tool

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "bags" / "voltage-step"


def analyze(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*tool("drillstring_analyze"), str(BAG), *args], capture_output=True, text=True, env=env(), timeout=600
    )


def test_ctrl_c_leaves_nothing_and_a_rerun_works(tmp_path):
    out = tmp_path / "res"
    p = subprocess.Popen(
        [*tool("drillstring_analyze"), str(BAG), "--output", str(out), "--csv"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env(),
    )
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and p.poll() is None:  # interrupt once the run is writing its results
        if any((d / "results.mcap").exists() for d in tmp_path.glob(".res.partial-*")):
            break
        time.sleep(0.005)
    assert p.poll() is None, "the run ended before it could be interrupted"
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 130 and err.endswith("drillstring_analyze: interrupted\n") and "Traceback" not in err, err
    assert list(tmp_path.iterdir()) == [], [x.name for x in tmp_path.iterdir()]  # no result, no partial folder
    r = analyze("--output", str(out))
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["stick_slip"]["stick_phases"] > 0
    assert sorted(x.name for x in tmp_path.iterdir()) == ["res"]


def test_force_replaces_the_whole_output(tmp_path):
    out = tmp_path / "res"
    assert analyze("--output", str(out), "--csv").returncode == 0
    assert (out / "estimates.csv").exists() and (out / "report.png").exists()
    old = json.loads((out / "summary.json").read_text())
    r = analyze("--output", str(out), "--force", "--no-figure", "--design", "poles")
    assert r.returncode == 0, r.stderr
    names = [
        "estimates.parquet",
        "events.csv",
        "indicator_events.csv",
        "indicators.csv",
        "results.mcap",
        "stick_phases.csv",
        "summary.json",
    ]
    assert sorted(x.name for x in out.iterdir()) == names
    new = json.loads((out / "summary.json").read_text())
    assert old["observer"]["design"] == "kalman" and new["observer"]["design"].startswith("poles")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["res"]
    mask = os.umask(0o022)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~mask  # a folder as mkdir makes it


@pytest.mark.parametrize(
    ("name", "force", "match"),
    [
        ("notes.txt", True, "not an earlier result (it holds notes.txt)"),
        ("summary.json", False, "not empty (use --force"),
    ],
    ids=["foreign-file-with-force", "no-force"],
)
def test_a_folder_that_is_not_a_result_is_kept(tmp_path, name, force, match):
    out = tmp_path / "res"
    out.mkdir()
    (out / name).write_text("mine")
    before = {x.name: x.read_text() for x in out.iterdir()}
    r = analyze("--output", str(out), *(["--force"] if force else []))
    assert r.returncode == 2 and match in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert {x.name: x.read_text() for x in out.iterdir()} == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["res"]


def test_force_never_removes_the_log(tmp_path):
    import shutil

    out = tmp_path / "res"
    shutil.copytree(BAG, out / "bag")
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(out / "bag"), "--output", str(out), "--force"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 2 and "choose another --output" in r.stderr, r.stderr
    assert (out / "bag" / "metadata.yaml").exists()
