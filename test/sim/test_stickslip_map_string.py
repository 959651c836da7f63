"""The stick-slip map on the distributed string (issue 23): a long string's geometry in --params."""

from __future__ import annotations

import csv
import math
import subprocess

import pytest
from helpers import ROOT, env, tool

from drillstring_sim.core.distributed import string_preset
from drillstring_sim.core.stickslip_map import boundary, simulate_string_point

GEOMETRY = ROOT / "config" / "rig_geometry.yaml"  # 1000 m of 5" pipe over 200 m of collars: τ 7 % of the period


@pytest.fixture(scope="module")
def points():
    """The 1 km preset's stiff speed control at a slow and a fast set point, 20 t (40 s runs)."""
    scn = string_preset("string-1km")
    return [simulate_string_point(scn, s, 20000.0, 40.0) for s in (1.0, 12.0)]


def test_slow_set_point_sticks_fast_one_does_not(points):
    slow, fast = points
    assert slow.stick_fraction > 0.1 and slow.severity == "severe" and math.isfinite(slow.period)
    assert fast.stick_fraction == 0.0 and fast.severity != "severe"
    for p, s in zip(points, (1.0, 12.0)):  # a stiff speed control holds its set point on average
        assert math.isnan(p.voltage) and p.set_speed == s == p.setting
        assert p.surface_speed == pytest.approx(s, rel=0.05)
    assert boundary(points, 20000.0) == (1.0, 12.0)


def test_dc_motor_point_keeps_the_voltage():
    scn = string_preset("string-3km-dc").replace(geometry=string_preset("string-1km").geometry)
    p = simulate_string_point(scn, 60.0, 20000.0, 20.0)
    assert p.voltage == 60.0 == p.setting and math.isnan(p.set_speed) and p.surface_speed > 0


def _map(tmp_path, *extra):
    return subprocess.run(
        [*tool("drillstring_map"), "--wob", "20000:20000:1", "--output", str(tmp_path / "m"), *extra],
        env=env(),
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_cli_long_string_runs_the_distributed_string(tmp_path):
    r = _map(tmp_path, "--params", str(GEOMETRY), "--surface-speed", "1:12:2", "--duration", "30", "--workers", "2")
    assert r.returncode == 0, r.stderr
    assert "on the distributed string (1000 m of pipe" in r.stdout and "stiff-pi" in r.stdout
    assert "stick-slip ends between 1 rad/s and 12 rad/s" in r.stdout, r.stdout
    rows = list(csv.DictReader((tmp_path / "m" / "map.csv").read_text().splitlines()))
    assert [float(x["set_speed_rad_s"]) for x in rows] == [1.0, 12.0] and rows[0]["voltage_V"] == ""
    assert float(rows[0]["stick_fraction"]) > 0 and float(rows[1]["stick_fraction"]) == 0
    assert (tmp_path / "m" / "map.png").stat().st_size > 10_000


def test_cli_lumped_on_request_and_refusals(tmp_path):
    r = _map(tmp_path, "--params", str(GEOMETRY), "--voltage", "150:150:1", "--duration", "5", "--string", "lumped")
    assert r.returncode == 0 and "distributed" not in r.stdout, r.stderr
    r = _map(tmp_path, "--surface-speed", "1:2:2", "--string", "distributed", "--force")
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "drillstring_map: error: --string distributed needs a geometry: block in --params"
    ]
    r = _map(tmp_path, "--params", str(GEOMETRY), "--surface-speed", "1:2:2", "--start", "both", "--force")
    assert r.returncode == 2 and "from rest only" in r.stderr and "Traceback" not in r.stderr
