"""Several files named on the command line as one log: a WITSML log's numbered files (exactly
those given, in their numbered order), CSVs that continue one another; files that are not one
log are one line."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from helpers import env, tool, trajectory

from bags.rig_exports import CSV_MAP, WITSML_MAP, write_csv, write_witsml
from drillstring_observer.io.logs.reader import load_map, read_signals
from drillstring_sim.errors import BagError


@pytest.fixture(scope="module")
def sim():
    return trajectory("voltage-step", rate=100.0, noise=True)


@pytest.fixture
def witsml(tmp_path, sim):
    (tmp_path / "w.yaml").write_text(WITSML_MAP)
    return write_witsml(tmp_path / "w", sim, rows_per_file=700, duration=20.0), load_map(tmp_path / "w.yaml")


def test_numbered_files_given_one_by_one(witsml):
    files, fmap = witsml
    folder, _ = read_signals(files[0].parent, fmap)
    shuffled, stats = read_signals([files[2], files[0], files[1]], fmap)  # read in their numbered order
    assert stats.reader == "witsml" and np.array_equal(shuffled.t_ns, folder.t_ns) and folder.t_ns.size == 2001
    assert np.array_equal(shuffled.surface_speed, folder.surface_speed)
    two, _ = read_signals([files[0], files[2]], fmap)  # exactly the files given (the first alone reads those after it)
    assert two.t_ns.size == 700 + 601 and np.array_equal(
        two.t_ns, np.concatenate([folder.t_ns[:700], folder.t_ns[1400:]])
    )


def test_csv_files_that_continue_one_another(tmp_path, sim):
    whole = write_csv(tmp_path / "whole.csv", sim, duration=20.0)
    lines = whole.read_text().splitlines(keepends=True)
    head, body = lines[:2], lines[2:]
    (tmp_path / "day_1.csv").write_text("".join(head + body[:900]))
    (tmp_path / "day_2.csv").write_text("".join(head + body[900:]))
    (tmp_path / "m.yaml").write_text(CSV_MAP)
    fmap = load_map(tmp_path / "m.yaml")
    one, _ = read_signals(whole, fmap)
    two, stats = read_signals([tmp_path / "day_2.csv", tmp_path / "day_1.csv"], fmap)
    assert stats.reader == "csv" and np.array_equal(one.t_ns, two.t_ns)
    assert np.array_equal(one.surface_torque, two.surface_torque)
    (tmp_path / "other.csv").write_text(
        "Time,SURF_RPM,TORQUE_AVG,MOTOR_I,MOTOR_V,WOB_AVG\ns,rpm,N.m,A,V,klbf\n30,1,1,1,1,1\n"
    )
    with pytest.raises(BagError, match=r"other.csv: its columns or units differ from .*day_1.csv's"):
        read_signals([tmp_path / "day_1.csv", tmp_path / "other.csv"], fmap)
    with pytest.raises(BagError, match="a folder is a log of its own"):
        read_signals([tmp_path / "day_1.csv", tmp_path], fmap)


def test_analyze_takes_numbered_files(tmp_path, witsml):
    files, _ = witsml
    out = tmp_path / "out"
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            *map(str, files),
            "--map",
            str(tmp_path / "w.yaml"),
            "--output",
            str(out),
            "--no-figure",
            "--quiet",
        ],
        env=env(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["source"]["messages"] == 2001 and s["source"]["log"] == " ".join(map(str, files))
    assert s["stick_slip"]["events"] >= 1 and "severe" in (out / "events.csv").read_text()


def test_a_bag_or_a_missing_file_among_several_is_one_line(tmp_path, witsml):
    from helpers import ROOT

    files, _ = witsml
    for other, match in (
        (ROOT / "bags" / "voltage-step" / "voltage-step_0.mcap", "this log is a bag"),
        (tmp_path / "local.csv", "local.csv: no such file"),
    ):
        r = subprocess.run(
            [
                *tool("drillstring_analyze"),
                str(files[0]),
                str(other),
                "--map",
                str(tmp_path / "w.yaml"),
                "--output",
                str(tmp_path / "o"),
            ],
            env=env(),
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert r.returncode == 2 and match in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert not (tmp_path / "o").exists()
