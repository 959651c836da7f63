"""A log too short to classify says so (summary.json, console, figure) and still reports what
it saw; a classified log is unchanged (issue 16: a 10 s log full of stick-slip said
``no stick-slip events`` and ``none: 8.5 s``)."""

from __future__ import annotations

import json
import subprocess

import pytest
from helpers import ROOT, env, tool


@pytest.fixture(scope="module")
def short_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("short") / "bag"
    subprocess.run(
        [*tool("drillstring_sim"), "--duration", "10", "--output", str(out)], check=True, capture_output=True, env=env()
    )
    return out


def analyze(bag, out):
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(bag), "--output", str(out), "--no-figure"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    return r.stdout, json.loads((out / "summary.json").read_text())


def test_a_short_log_is_too_short_to_classify(short_bag, tmp_path):
    stdout, s = analyze(short_bag, tmp_path / "o")
    ss = s["stick_slip"]
    assert ss["too_short_to_classify"] is True and ss["events"] == 0
    assert ss["time_by_severity_s"] == {"none": 0.0, "mild": 0.0, "severe": 0.0}  # not a verdict of "none"
    assert ss["unclassified_s"] == pytest.approx(s["duration_s"], abs=0.2)
    assert ss["stick_phases"] >= 1 and ss["stuck_share"] > 0.3 and s["ssi"]["max"] > 1.0  # what it saw
    assert "no stick-slip events" not in stdout
    line = next(ln for ln in stdout.splitlines() if "too short to classify" in ln)
    assert "no stick-slip period could be measured in 10.0 s" in line and "stick phase" in line and "SSI max" in line


def test_a_classified_log_is_not_too_short(tmp_path):
    stdout, s = analyze(ROOT / "bags" / "voltage-step", tmp_path / "o")
    ss = s["stick_slip"]
    assert ss["too_short_to_classify"] is False and ss["time_by_severity_s"]["severe"] > 30
    assert 0 < ss["unclassified_s"] < 20  # settling while the period is measured
    assert sum(ss["time_by_severity_s"].values()) + ss["unclassified_s"] == pytest.approx(
        s["duration_s"], abs=0.5
    )  # the windows' blocks
    assert "too short" not in stdout
