"""drillstring_calibrate on a long string (issue 23): the law fitted from the wave relation's estimates and checked
on the distributed string of the params file's geometry, not on the two-inertia model (whose check of the first
200 s of this well was 439 % off on the period, docs/calibration.md)."""

from __future__ import annotations

import subprocess

import numpy as np
from helpers import env, tool

from bags.edr_logs import Well, simulate
from drillstring_sim.core.distributed import rig_geometry
from drillstring_sim.io.config import geometry_yaml

GEOMETRY = geometry_yaml(rig_geometry(3000.0))  # the 3 km bench well's string
MAP = "time: {column: Time}\nsignals:\n  surface_speed: {column: RPM}\n  surface_torque: {column: TORQUE}\n"


def test_calibrate_a_3_km_string_checked_on_the_distributed_string(tmp_path):
    log = simulate(Well("cal-3km", 3000.0, ((0.0, 2.0),), duration=150.0))
    with (tmp_path / "log.csv").open("w") as fh:
        fh.write("Time,RPM,TORQUE,WOB\ns,rpm,N.m,kg\n")
        rows = np.column_stack(
            [log.t, log.surface_speed_measured * 60 / (2 * np.pi), log.drive_torque_measured, log.wob]
        )
        np.savetxt(fh, rows, delimiter=",", fmt="%.6g")
    (tmp_path / "map.yaml").write_text(MAP + "  weight_on_bit: {column: WOB}\n")
    (tmp_path / "rig.yaml").write_text(GEOMETRY)
    r = subprocess.run(
        [*tool("drillstring_calibrate"), str(tmp_path / "log.csv"), "--map", str(tmp_path / "map.yaml"),
         "--params", str(tmp_path / "rig.yaml"), "--output", str(tmp_path / "fitted.yaml")],
        capture_output=True, text=True, env=env(), timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "the distributed string of the geometry, a stiff speed control" in out
    assert "the string is the params file's geometry" in out and "OUTSIDE" not in out
    period = next(line for line in out.splitlines() if line.strip().startswith("period:"))
    assert "limit ±15 %" in period
    assert (tmp_path / "fitted.yaml").exists() and "geometry" in (tmp_path / "fitted.yaml").read_text()
