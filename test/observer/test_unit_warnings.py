"""The unit check: warnings where the unit is stated (a laboratory rig is real), a refusal only
where it is not and the values cannot be SI (a speed left in rpm), a warning when SI is assumed;
warnings on the console and in summary.json."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from helpers import env, tool, trajectory

from bags.rig_exports import CSV_MAP, write_csv
from drillstring_observer.io.logs.field_map import SignalSpec
from drillstring_observer.io.logs.plausibility import assumed_si, check_units
from drillstring_sim.errors import BagError

RPM = 2 * np.pi / 60


def spec(name, unit=None, scaled=False):
    return SignalSpec(name, None, None, column="C", unit=unit, scaled=scaled)


@pytest.mark.parametrize(
    ("name", "unit", "values", "warned"),
    [
        ("surface_speed", "rpm", np.full(10, 200 * RPM), False),  # a lab rig's 200 rpm: plausible
        (
            "surface_speed",
            "rpm",
            np.full(10, 400 * RPM),
            True,
        ),  # above what a rig turns: probably rpm, analysed as stated
        ("surface_torque", "N.m", np.full(10, 3.0), True),  # a lab rig's 3 N·m: a warning, not a refusal
        ("surface_torque", "kN.m", np.full(10, 12e3), False),
        ("motor_current", "kA", np.full(10, 2e5), True),
    ],
)
def test_stated_units_warn_and_never_refuse(name, unit, values, warned):
    w = check_units("log.csv", {name: spec(name, unit)}, {name: values})
    assert bool(w) == warned
    assert all(f"signal {name} (column C, unit {unit})" in x for x in w)


def test_unstated_rpm_is_refused_naming_the_fix():
    # 418 rpm read as rad/s would pass a 60 rad/s limit; a rig turns below 30 rad/s (~290 rpm)
    with pytest.raises(
        BagError,
        match=r"signal surface_speed \(column C, scale 1\): median \|value\| 43.8 rad/s is above 30 rad/s: "
        r"probably rpm \(state the unit: unit: rpm",
    ):
        check_units("log.csv", {"surface_speed": spec("surface_speed")}, {"surface_speed": np.full(10, 43.8)})
    # the override: stating the unit (even rad/s) makes it a warning
    w = check_units("log.csv", {"surface_speed": spec("surface_speed", "rad/s")}, {"surface_speed": np.full(10, 43.8)})
    assert len(w) == 1 and "probably rpm; analysed as stated" in w[0]
    # a scale is a statement too
    assert check_units(
        "log.csv", {"surface_speed": spec("surface_speed", scaled=True)}, {"surface_speed": np.full(10, 43.8)}
    )


def test_no_unit_and_no_scale_warns_that_si_is_assumed():
    w = assumed_si(
        "log.csv",
        {
            "surface_speed": spec("surface_speed"),
            "surface_torque": spec("surface_torque", "N.m"),
            "weight_on_bit": spec("weight_on_bit", scaled=True),
        },
    )
    assert w == [
        "log.csv: signal surface_speed (column C) has no unit and no scale: SI (rad/s) assumed (give unit: in the map)"
    ]


def _analyze(tmp_path, csv, fmap):
    (tmp_path / "m.yaml").write_text(fmap)
    out = tmp_path / "out"
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            str(csv),
            "--map",
            str(tmp_path / "m.yaml"),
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
    return r, (json.loads((out / "summary.json").read_text()) if r.returncode == 0 else None)


def test_lab_rig_csv_is_analysed_with_a_warning(tmp_path):
    """A laboratory rig: ~67 rpm, ~6 N·m of surface torque, units stated in the units row."""
    csv = write_csv(tmp_path / "lab.csv", trajectory("lab-rig", rate=1000.0), rate=200.0, duration=20.0)
    r, summary = _analyze(tmp_path, csv, CSV_MAP)
    assert r.returncode == 0, r.stderr
    (w,) = summary["warnings"]
    assert "signal surface_torque (column TORQUE_AVG, unit kN.m)" in w and "small for a drill string" in w
    assert f"drillstring_analyze: warning: {w}" in r.stderr


def test_unstated_units_in_a_csv(tmp_path):
    rows = "\n".join(f"{0.01 * k:.2f},{43.8 + 0.1 * np.sin(k)},5000" for k in range(500))
    (tmp_path / "x.csv").write_text("Time,SURF,TQ\n" + rows + "\n")
    fmap = "time: {column: Time}\nsignals:\n  surface_speed: {column: SURF}\n  surface_torque: {column: TQ}\n"
    r, _ = _analyze(tmp_path, tmp_path / "x.csv", fmap)
    assert (
        r.returncode == 2 and r.stderr.count("\n") == 1 and "probably rpm" in r.stderr and "Traceback" not in r.stderr
    )
    r, summary = _analyze(tmp_path, tmp_path / "x.csv", fmap.replace("{column: SURF}", "{column: SURF, unit: rpm}"))
    assert r.returncode == 0, r.stderr
    assert summary["warnings"] == [
        f"{tmp_path / 'x.csv'}: signal surface_torque (column TQ) has no unit and no scale: SI (N·m) assumed "
        "(give unit: in the map)"
    ]
