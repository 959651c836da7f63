"""The stick-slip map (issue 14, part 2): exact runs over voltage × WOB, statistics of each run's
second half; the boundary where stick-slip ends is the model's own."""

from __future__ import annotations

import csv
import subprocess

import numpy as np
from helpers import env, tool

from drillstring_sim.core.model import steady_slip_speed
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.stickslip_map import boundary, simulate_point, voltage_for_speed


def test_voltage_for_speed_inverts_steady_rotation():
    p = DrillStringParams()
    for v, w in ((125.0, 15000.0), (250.0, 8000.0)):
        assert np.isclose(voltage_for_speed(p, steady_slip_speed(p, v, w), w), v)


def test_the_boundary_from_rest_lies_within_one_cell_of_the_model_figure():
    """At Table 1-2 and 15 t, from rest, stick-slip ends between 205.47 and 205.66 V (docs/analysis.md)."""
    p = DrillStringParams()
    points = [simulate_point(p, v, 15000.0, 60.0) for v in (204.0, 205.0, 206.0, 207.0)]
    lo, hi = boundary(points, 15000.0)
    assert hi - lo == 1.0 and lo - 1.0 <= 205.47 and hi + 1.0 >= 205.66
    assert points[0].severity == "severe" and points[-1].severity == "none"
    assert 3.2 < points[0].period < 3.6  # the 200 V-like cycle near the boundary


def test_the_tool_writes_the_map(tmp_path):
    out = tmp_path / "map"
    r = subprocess.run(
        [
            *tool("drillstring_map"),
            "--surface-speed",
            "2:6:3",
            "--wob",
            "10000:15000:2",
            "--duration",
            "20",
            "--at",
            "125",
            "15000",
            "--output",
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "map.csv").read_text().splitlines()))
    assert list(rows[0]) == [
        "voltage_V",
        "surface_speed_rad_s",
        "wob_kg",
        "start",
        "ssi",
        "stick_fraction",
        "period_s",
        "severity",
        "set_speed_rad_s",
    ]
    assert len(rows) == 6 and (out / "map.png").stat().st_size > 10_000
    slow = [r for r in rows if float(r["surface_speed_rad_s"]) < 2.5 and float(r["wob_kg"]) == 15000.0]
    assert slow and slow[0]["severity"] == "severe"  # 2 rad/s at 15 t: the bit stops
    assert "WOB 15.0 t" in r.stdout


def test_bad_range_is_one_line(tmp_path):
    r = subprocess.run(
        [*tool("drillstring_map"), "--voltage", "100:50", "--wob", "1:2:2", "--output", str(tmp_path / "m")],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 2 and "LO:HI:N" in r.stderr and "Traceback" not in r.stderr


def test_a_stick_slip_start_made_once_per_row_gives_the_same_numbers():
    """The developed stick-slip state is computed once per WOB row and copied for each point: the
    point is the same as with the state computed afresh, and the state is not changed by its use."""
    import drillstring_sim.core.stickslip_map as sm

    p = DrillStringParams()
    sm._STARTS.clear()
    first = [simulate_point(p, v, 15000.0, 10.0, "stick-slip", pre_voltage=125.0, pre=10.0) for v in (150.0, 250.0)]
    assert len(sm._STARTS) == 1
    sm._STARTS.clear()
    again = simulate_point(p, 150.0, 15000.0, 10.0, "stick-slip", pre_voltage=125.0, pre=10.0)
    assert again == first[0] and first[0].stick_fraction > 0 and first[1].stick_fraction == 0


def test_both_starts_report_both_boundaries(tmp_path):
    """Bistable (issue 14): at 15 t stick-slip from rest ends at 205.5 V, a developed stick-slip
    needs more; ``--start both`` runs each cell from both and reports both boundaries."""
    out = tmp_path / "map"
    r = subprocess.run(
        [
            *tool("drillstring_map"),
            "--voltage",
            "200:215:4",
            "--wob",
            "15000:15000:1",
            "--start",
            "both",
            "--output",
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "map.csv").read_text().splitlines()))
    assert sorted({row["start"] for row in rows}) == ["rest", "stick-slip"] and len(rows) == 8
    line = next(ln for ln in r.stdout.splitlines() if "WOB 15.0 t" in ln)
    assert "from rest between 205.00 V and 210.00 V" in line, line  # docs/analysis.md: 205.47-205.66 V
    rest, stick = (
        next(r for r in rows if r["start"] == st and float(r["voltage_V"]) == 205.0) for st in ("rest", "stick-slip")
    )
    assert "from stick-slip between " in line and float(stick["stick_fraction"]) >= float(rest["stick_fraction"]) > 0, (
        line
    )
    assert (out / "map.png").stat().st_size > 10_000
