from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import env, tool  # noqa: E402


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("an") / "bag"
    subprocess.run([*tool("drillstring_sim"), "--scenario", "voltage-step", "--output", str(out)], check=True, capture_output=True, env=env())
    return out


def test_outputs_and_columns(bag, tmp_path):
    out = tmp_path / "res"
    r = subprocess.run([*tool("drillstring_analyze"), str(bag), "--output", str(out), "--csv"], capture_output=True, text=True, env=env())
    assert r.returncode == 0, r.stderr
    with open(out / "estimates.csv") as fh:
        header = next(csv.reader(fh))
    assert header == ["time_s", "surface_speed", "bit_speed_est", "torque_on_bit_est", "bit_speed_true", "torque_on_bit_true"]
    with open(out / "events.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["time_s", "kind", "severity", "ssi", "period_s", "min_bit_speed", "max_bit_speed"]
    assert rows[0]["kind"] == "start" and any(r["severity"] == "severe" for r in rows)
    with open(out / "stick_phases.csv") as fh:
        assert next(csv.reader(fh)) == ["start_s", "end_s"]
    s = json.loads((out / "summary.json").read_text())
    assert s["observer"]["design"] == "kalman" and s["sample_rate_hz"] == pytest.approx(100.0)
    assert s["estimation_error"]["bit_speed_rms"] < 0.3
    assert s["stick_slip"]["episodes_by_severity"]["severe"] >= 1
    assert (out / "report.png").stat().st_size > 10_000


def test_poles_design_and_params_file(bag, tmp_path):
    params = tmp_path / "rig.yaml"
    params.write_text("Jb: 127.27\n")
    out = tmp_path / "res"
    r = subprocess.run([*tool("drillstring_analyze"), str(bag), "--output", str(out), "--design", "poles", "--poles", "paper-perturbed",
                        "--params", str(params), "--no-figure"], capture_output=True, text=True, env=env())
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["observer"]["design"].startswith("poles(-10,-100")


@pytest.mark.parametrize(
    "args,match",
    [
        (["--poles", "1,2"], "need 5 poles"),
        (["--params", "missing.yaml"], "missing.yaml: no such file"),
    ],
)
def test_errors_are_one_line(bag, tmp_path, args, match):
    r = subprocess.run([*tool("drillstring_analyze"), str(bag), "--output", str(tmp_path / "o"), "--design", "poles", *args],
                       capture_output=True, text=True, env=env())
    assert r.returncode == 2 and match in r.stderr and r.stderr.count("\n") == 1


def test_not_a_bag(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"hello world" * 10)
    r = subprocess.run([*tool("drillstring_analyze"), str(junk), "--output", str(tmp_path / "o")], capture_output=True, text=True, env=env())
    assert r.returncode == 2 and "junk.mcap" in r.stderr and "Traceback" not in r.stderr


ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name,expect", [("voltage-step", "severe"), ("wob-step", "clear"), ("perturbed-wob", "severe")])
def test_sample_bags(name, expect, tmp_path):
    out = tmp_path / "res"
    r = subprocess.run([*tool("drillstring_analyze"), str(ROOT / "bags" / name), "--output", str(out), "--no-figure"],
                       capture_output=True, text=True, env=env())
    assert r.returncode == 0, r.stderr
    with open(out / "events.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert any(r["severity"] == expect or r["kind"] == expect for r in rows)
    assert (out / "results.mcap").stat().st_size > 0


def test_sample_field_log_with_its_map(tmp_path):
    out = tmp_path / "res"
    r = subprocess.run([*tool("drillstring_analyze"), str(ROOT / "bags" / "field_hf.bag"), "--map", str(ROOT / "bags" / "field_map.yaml"),
                        "--output", str(out)], capture_output=True, text=True, env=env())
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["observer"]["variant"] == "torque" and s["stick_slip"]["stick_phases"] > 5
