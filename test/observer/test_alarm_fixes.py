"""The small fixes found with issue 24: a rosbag2 folder named *.bag, lab-scale precision, the unit
check on the rig's own scale, the console line of a log sampled every 3 s."""

from __future__ import annotations

import shutil
import subprocess
from types import SimpleNamespace

import numpy as np
from helpers import ROOT, env, tool

from drillstring_observer.io.logs.field_map import SignalSpec
from drillstring_observer.io.logs.plausibility import MIN_SURFACE_TORQUE, check_units, small_torque
from drillstring_observer.io.outputs.console import estimation_line, headline
from drillstring_observer.io.units import SI
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.io.config import load_params


def test_a_rosbag2_folder_named_dot_bag_is_read_by_its_content(tmp_path):
    log = tmp_path / "lab.bag"
    shutil.copytree(ROOT / "bags" / "voltage-step", log)
    assert (log / "metadata.yaml").exists()
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(log), "--output", str(tmp_path / "o"), "--no-figure"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert "not a readable bag" not in r.stderr and (tmp_path / "o" / "summary.json").exists()


def test_the_unit_check_uses_the_rig_scale():
    lab = load_params(ROOT / "config" / "lab_rig.yaml")
    assert small_torque(DrillStringParams().k) == MIN_SURFACE_TORQUE
    assert small_torque(lab.k) < 1.0
    spec = SignalSpec("surface_torque", "/t", "effort[0]", unit="N.m")
    v = {"surface_torque": np.full(100, 5.6)}
    assert check_units("log", {"surface_torque": spec}, v)  # the paper's string: a lab rig's 5.6 N·m is small
    assert not check_units("log", {"surface_torque": spec}, v, small_torque(lab.k))  # the lab rig's own scale


def summary(rate, tob_rms=0.567):
    obs = SimpleNamespace(estimated=False, reason="no current")
    return SimpleNamespace(
        observer=obs,
        sample_rate_hz=rate,
        duration_s=27997.0,
        stick_slip=SimpleNamespace(stick_phases=0),
        detector_input=SimpleNamespace(value="none"),
        estimation_error=SimpleNamespace(after_s=5.0, bit_speed_rms=0.17, torque_on_bit_rms=tob_rms),
    )


def test_a_slow_log_is_not_at_0_hz():
    line = headline(SimpleNamespace(summary=summary(1 / 3)), "log")
    assert "0 Hz" not in line and "every 3 s" in line
    assert " at 100 Hz" in headline(SimpleNamespace(summary=summary(100.0)), "log")


def test_lab_scale_errors_keep_their_digits():
    assert "torque-on-bit 0.567 N·m RMS" in estimation_line(summary(100.0), SI)
    assert "torque-on-bit 348 N·m RMS" in estimation_line(summary(100.0, 348.2), SI)
