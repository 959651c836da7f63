"""drillstring_replay takes a WITSML log's numbered files one by one (with --map): one log."""

from __future__ import annotations

import subprocess

import pytest
from helpers import env, tool, trajectory

from bags.rig_exports import WITSML_MAP, write_witsml

pytestmark = pytest.mark.ros


def test_replay_numbered_witsml_files(tmp_path, domain):
    files = write_witsml(tmp_path / "w", trajectory("voltage-step", rate=100.0), rows_per_file=400, duration=10.0)
    (tmp_path / "w.yaml").write_text(WITSML_MAP)
    e = env()
    e["ROS_DOMAIN_ID"] = str(domain)
    r = subprocess.run(
        [
            *tool("drillstring_replay"),
            str(files[0]),
            str(files[2]),
            "--map",
            str(tmp_path / "w.yaml"),
            "--rate",
            "0",
            "--delay",
            "0",
        ],
        env=e,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    # 400 + 201 rows, each a joint state and a motor power message
    assert f"{2 * 601} messages replayed from {files[0]} {files[2]}" in r.stderr
    r = subprocess.run(
        [*tool("drillstring_replay"), str(files[0]), str(files[1]), "--delay", "0"],
        env=e,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "only for a rig export read with --map" in r.stderr and "Traceback" not in r.stderr
