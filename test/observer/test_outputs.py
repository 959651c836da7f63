"""What a driller reads: report.png on any log, estimates.csv flags, --units, ISO times, rounding."""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest
from helpers import ROOT

from drillstring_observer.core.analysis import AnalysisConfig, analyze
from drillstring_observer.io.logs.reader import load_map, read_signals
from drillstring_observer.io.outputs.report import (
    write_estimates_csv,
    write_events_csv,
    write_phases_csv,
    write_report_png,
    write_summary,
)
from drillstring_observer.io.outputs.summary_json import rounded
from drillstring_observer.io.units import FIELD, RAD_S_TO_RPM, SI, iso_utc
from drillstring_sim.core.params import DrillStringParams

BAG = ROOT / "bags" / "voltage-step"


@pytest.fixture(scope="module")
def spiked():
    """The 60 s voltage-step log with a measured bit speed (the truth plus one 1e6 rad/s
    sample), a 1e6 rad/s surface speed sample, a NaN, a duplicate and an out-of-order stamp."""
    sig = read_signals(BAG)[0]
    sig.bit_speed_measured = sig.bit_speed_true.copy()
    sig.bit_speed_measured[2500] = 1e6
    sig.surface_speed[3000] = 1e6
    sig.motor_current[1000] = np.nan
    sig.t_ns[1500] = sig.t_ns[1499]  # (not at the voltage step, 20.00 s: skipping that sample rings the estimate)
    sig.t_ns[4000] = sig.t_ns[3999] - 5_000_000
    return analyze(sig, DrillStringParams(), AnalysisConfig())


def test_figure_ylimits_resist_a_spike(spiked, tmp_path):
    lim = write_report_png(spiked, tmp_path / "report.png", title="spike")
    assert (tmp_path / "report.png").stat().st_size > 10_000
    for panel in ("speeds", "zoom_speeds"):
        lo, hi = lim[panel]
        assert -3 < lo <= 0 and 10 < hi < 20, (panel, lim[panel])  # the real range: about 0..11 rad/s
    lim = write_report_png(spiked, tmp_path / "field.png", units=FIELD)
    assert 10 * RAD_S_TO_RPM < lim["speeds"][1] < 20 * RAD_S_TO_RPM


def test_estimates_csv_flags_skipped_samples(spiked, tmp_path):
    path = tmp_path / "estimates.csv"
    write_estimates_csv(spiked, path)
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    cols = list(rows[0])
    assert cols[-1] == "flag" and cols[0] == "time_s"
    flags = {i: r["flag"] for i, r in enumerate(rows) if r["flag"]}
    assert flags == {1000: "nonfinite", 1500: "duplicate", 3000: "out_of_range", 4000: "out_of_order"}
    for i in flags:
        assert rows[i]["bit_speed_est_rad_s"] == "" and rows[i]["torque_on_bit_est_N_m"] == ""
    assert all(r["bit_speed_est_rad_s"] != "" for i, r in enumerate(rows) if i not in flags)
    assert sum(spiked.summary.observer.samples_skipped.values()) == len(flags)


def test_field_units_in_csv_headers_and_values(spiked, tmp_path):
    for units in (SI, FIELD):
        write_events_csv(spiked, tmp_path / f"events_{units.system}.csv", units)
        write_estimates_csv(spiked, tmp_path / f"est_{units.system}.csv", units)
    with open(tmp_path / "events_field.csv") as fh:
        ev_f = list(csv.DictReader(fh))
    with open(tmp_path / "events_si.csv") as fh:
        ev_s = list(csv.DictReader(fh))
    assert "max_bit_speed_rpm" in ev_f[0] and "max_bit_speed_rad_s" in ev_s[0] and "stuck_share" in ev_f[0]
    for f, s in zip(ev_f, ev_s):
        assert float(f["max_bit_speed_rpm"]) == pytest.approx(float(s["max_bit_speed_rad_s"]) * RAD_S_TO_RPM, rel=1e-5)
        assert 0 <= float(f["stuck_share"]) <= 1
    est_f = np.genfromtxt(tmp_path / "est_field.csv", delimiter=",", names=True, usecols=range(6))
    est_s = np.genfromtxt(tmp_path / "est_si.csv", delimiter=",", names=True, usecols=range(6))
    assert "torque_on_bit_est_kN_m" in est_f.dtype.names and "surface_speed_rpm" in est_f.dtype.names
    ok = np.isfinite(est_s["torque_on_bit_est_N_m"])
    assert np.allclose(est_f["torque_on_bit_est_kN_m"][ok], est_s["torque_on_bit_est_N_m"][ok] * 1e-3, rtol=1e-6)
    assert np.allclose(est_f["bit_speed_est_rpm"][ok], est_s["bit_speed_est_rad_s"][ok] * RAD_S_TO_RPM, rtol=1e-6)


@pytest.fixture(scope="module")
def field_log():
    sig = read_signals(ROOT / "bags" / "field_hf.bag", load_map(ROOT / "bags" / "field_map.yaml"))[0]
    return analyze(sig, DrillStringParams(), AnalysisConfig())


def test_wall_clock_log_gets_iso_times(field_log, tmp_path):
    t0 = float(field_log.signals.t[0])
    assert t0 > 1e9
    write_events_csv(field_log, tmp_path / "events.csv", FIELD)
    write_phases_csv(field_log, tmp_path / "stick_phases.csv")
    write_summary(field_log, tmp_path / "summary.json")
    iso = re.compile(r"^2026-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z$")
    for name, key in (("events.csv", "time_utc"), ("stick_phases.csv", "start_utc")):
        with open(tmp_path / name) as fh:
            rows = list(csv.DictReader(fh))
        assert rows and all(iso.match(r[key]) for r in rows)
        for r in rows:  # never raw epoch seconds
            assert all(not re.fullmatch(r"1\d{9}(\.\d*)?", v) for v in r.values())
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["start_time_utc"] == iso_utc(t0) and s["start_time_s"] == pytest.approx(t0, abs=1e-3)
    lim = write_report_png(field_log, tmp_path / "report.png", units=FIELD)
    assert lim["speeds"][1] < 200  # rpm


def test_summary_numbers_are_rounded(spiked, tmp_path):
    assert rounded(
        {
            "duration_s": 60.00000000000001,
            "x": 0.1 + 0.2,
            "t": {"at_s": 1797000000.1234567},
            "timing_s": {"read": 0.12345678},
            "n": 3,
            "nan": math.nan,
        }
    ) == {
        "duration_s": 60.0,
        "x": 0.3,
        "t": {"at_s": 1797000000.123},
        "timing_s": {"read": 0.123457},
        "n": 3,
        "nan": None,
    }
    write_summary(spiked, tmp_path / "summary.json")
    text = (tmp_path / "summary.json").read_text()
    for num in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", text):
        digits = num.lstrip("-").split("e")[0].replace(".", "").lstrip("0")
        assert len(digits) <= 6 or float(num) > 1e5, num
