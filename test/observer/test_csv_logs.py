"""Rig recorder CSVs through the CSV source, the aligner and drillstring_analyze (real files,
real processes), and every kind of bad CSV as one line or a counted skip."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from helpers import env, tool, trajectory

from bags.rig_exports import CSV_MAP, KLBF, RPM, write_csv
from drillstring_observer.io.logs.reader import load_map, read_signals
from drillstring_sim.errors import BagError

MAP = """time: {column: Time}
signals:
  surface_speed: {column: SURF_RPM}
  surface_torque: {column: TQ}
"""


@pytest.fixture(scope="module")
def sim():
    return trajectory("voltage-step", rate=100.0, noise=True)


def _read(tmp_path, text: str, fmap: str = MAP, name: str = "log.csv"):
    (tmp_path / name).write_text(text)
    (tmp_path / "m.yaml").write_text(fmap)
    return read_signals(tmp_path / name, load_map(tmp_path / "m.yaml"))


@pytest.mark.parametrize("iso", [False, True])
def test_csv_signals_in_si(tmp_path, sim, iso):
    write_csv(tmp_path / "log.csv", sim, iso=iso, duration=20.0)
    (tmp_path / "m.yaml").write_text(CSV_MAP)
    sig, stats = read_signals(tmp_path / "log.csv", load_map(tmp_path / "m.yaml"))
    n = 2001
    assert stats.reader == "csv" and sig.t_ns.size == n and stats.messages == n
    assert np.allclose(sig.surface_speed, sim.surface_speed[:n], atol=1e-5 * 60 * RPM + 1e-6)
    assert np.allclose(sig.surface_torque, sim.motor_torque[:n], rtol=1e-5, atol=1e-2)
    assert np.allclose(sig.weight_on_bit, sim.truth.wob[:n], rtol=1e-5)
    assert np.allclose(np.diff(sig.t_ns), 10_000_000, atol=1_000_000)
    assert KLBF > 4000


def test_analyze_csv_cli(tmp_path, sim):
    write_csv(tmp_path / "log.csv", sim, null_every=97)
    (tmp_path / "m.yaml").write_text(CSV_MAP)
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            str(tmp_path / "log.csv"),
            "--map",
            str(tmp_path / "m.yaml"),
            "--output",
            str(tmp_path / "out"),
            "--no-figure",
            "--quiet",
        ],
        env=env(),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["source"]["messages"] == 6001
    assert any(e["severity"] == "severe" for e in summary.get("events", [])) or "severe" in json.dumps(summary)


def test_units_row_headerless_index_and_nulls(tmp_path):
    sig, _ = _read(
        tmp_path,
        "0.0,60,1\n0.5,-999.25,2\n1.0,,3\n1.5,90,-999\n",
        "time: {column: 0}\nsignals:\n  surface_speed: {column: 1, unit: rpm}\n  surface_torque: "
        "{column: 2, unit: kN.m}\n",
    )
    assert sig.t_ns.tolist() == [0, 500_000_000, 1_000_000_000, 1_500_000_000]
    assert np.isnan(sig.surface_speed[1:3]).all() and sig.surface_speed[0] == pytest.approx(2 * np.pi)
    assert sig.surface_torque[:3].tolist() == [1000.0, 2000.0, 3000.0] and np.isnan(sig.surface_torque[3])


def test_time_zones_and_ms(tmp_path):
    sig, _ = _read(tmp_path, "Time,SURF_RPM,TQ\n2026-01-01T02:00:00+02:00,6,5000\n2026-01-01T00:00:01Z,6,5000\n")
    assert np.diff(sig.t_ns).tolist() == [1_000_000_000]
    sig, _ = _read(tmp_path, "Time,SURF_RPM,TQ\nms,rpm,kN.m\n0,60,5\n250,60,5\n", name="ms.csv")
    assert sig.t_ns.tolist() == [0, 250_000_000] and sig.surface_torque[0] == 5000.0


def test_date_and_time_columns(tmp_path):
    sig, _ = _read(
        tmp_path,
        "DATE,TIME,SURF_RPM,TQ\n2026-01-01,23:59:59.5,6,900\n2026-01-02,00:00:00.0,6,900\n",
        "time: {date: DATE, column: TIME}\nsignals:\n  surface_speed: {column: SURF_RPM}\n  surface_torque: "
        "{column: TQ}\n",
    )
    assert np.diff(sig.t_ns).tolist() == [500_000_000]


def test_ragged_and_decreasing_rows_are_skipped_and_counted(tmp_path):
    sig, stats = _read(tmp_path, "Time,SURF_RPM,TQ\n0,1,99\n1,1\n2,1,99\n2,1,99\n1.5,1,99\n3,1,99\n")
    assert sig.t_ns.tolist() == [0, 2_000_000_000, 3_000_000_000]
    assert stats.skipped_rows == {"ragged_row": 1, "time_not_increasing": 2}


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"", "empty file"),
        (b"Time,SURF_RPM,TQ\n", "no data rows"),
        (b"Time,SURF_RPM,TQ\ns,rpm,kN.m\n", "no data rows"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" * 20, "binary content, not a CSV"),
        (b"Time,SURF_RPM,TQ\n0,1,1\n1,abc,1\n", r"row 3, column SURF_RPM: 'abc' is not a number"),
        (b"Time,SURF_RPM,TQ\n0,1,1\ns,rpm,kN.m\n", r"row 3, column SURF_RPM: 'rpm' is not a number"),
        (b"Time,RPM,TQ\n0,1,1\n", r"no column 'SURF_RPM' \(columns: Time, RPM, TQ\)"),
        (b"Time,SURF_RPM,TQ\nx,furlong/s,N.m\n0,1,1\n", r"column SURF_RPM\): unit 'furlong/s'"),
    ],
)
def test_bad_csv_is_one_line(tmp_path, content, match):
    (tmp_path / "bad.csv").write_bytes(content)
    (tmp_path / "m.yaml").write_text(MAP)
    with pytest.raises(BagError, match=match):
        read_signals(tmp_path / "bad.csv", load_map(tmp_path / "m.yaml"))


def test_bad_csv_cli_exit_2(tmp_path):
    (tmp_path / "bad.csv").write_text("Time,SURF_RPM,TQ\n0,1,1\n1,abc,1\n")
    (tmp_path / "m.yaml").write_text(MAP)
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            str(tmp_path / "bad.csv"),
            "--map",
            str(tmp_path / "m.yaml"),
            "--output",
            str(tmp_path / "out"),
        ],
        env=env(),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "row 3, column SURF_RPM" in r.stderr
