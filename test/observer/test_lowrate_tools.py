"""The logs rigs keep through the tools (issue 25): an EDR-like CSV through drillstring_analyze, then imported
into bags and run as a fleet; every output read back by an independent reader."""

from __future__ import annotations

import csv
import json
import subprocess

import pyarrow.csv as pacsv
import pytest
from helpers import env, tool
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from bags.edr_logs import Well, simulate, to_edr, write_csv, write_witsml
from drillstring_sim.core.distributed import rig_geometry
from drillstring_sim.io.config import geometry_yaml

GEOMETRY = geometry_yaml(rig_geometry(3000.0))  # the 3 km bench well's string


@pytest.fixture(scope="module")
def edr(tmp_path_factory):
    d = tmp_path_factory.mktemp("edr")
    w = Well("tools-3km", 3000.0, ((0.0, 2.0), (90.0, 6.0)), duration=170.0)
    log = simulate(w)
    (d / "rig.yaml").write_text(GEOMETRY)
    return {
        "raw": write_csv(d / "raw.csv", to_edr(log, "raw-1hz", w.depth), null_every=23),
        "mma": write_csv(d / "mma.csv", to_edr(log, "mma-3s", w.depth)),
        "witsml": write_witsml(d / "witsml", to_edr(log, "mma-3s", w.depth)),
        "params": d / "rig.yaml",
    }


def _run(*args, timeout=600):
    return subprocess.run(list(args), capture_output=True, text=True, env=env(), timeout=timeout)


def test_an_edr_csv_through_drillstring_analyze(edr, tmp_path):
    out = tmp_path / "res"
    log = edr["raw"]
    r = _run(*tool("drillstring_analyze"), str(log), "--map", str(log.with_suffix(".yaml")), "--params",
             str(edr["params"]), "--output", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "no observer estimate" in r.stdout and "surface indicators: window 16.1 s" in r.stdout
    s = json.loads((out / "summary.json").read_text())
    ind = s["surface_indicators"]
    assert ind["windows"] >= 9 and ind["on_bottom_from"] == "wob" and ind["cannot"] == []
    assert ind["share_by_class"]["severe"] > 0.3 and ind["share_by_class"]["none"] > 0.2
    assert ind["depth_ranges"][0]["from_m"] == 3200.0 and ind["depth_ranges"][0]["period_s"] == pytest.approx(
        8.05, 0.01
    )
    rows = list(csv.DictReader((out / "indicators.csv").open()))
    assert len(rows) == ind["windows"] and {r["class"] for r in rows} >= {"severe", "none"}
    events = list(csv.DictReader((out / "indicator_events.csv").open()))
    assert events[0]["kind"] == "start" and events[0]["severity"] == "severe" and events[0]["rig_state"] == "on bottom"
    with (out / "results.mcap").open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        msgs = [m for _, ch, _, m in reader.iter_decoded_messages() if ch.topic == "/drillstring/surface_indicators"]
    assert len(msgs) == ind["windows"] and list(msgs[0].name)[:3] == [
        "torque_spread_index",
        "rpm_spread",
        "bit_ssi_est",
    ]
    assert (out / "report.png").stat().st_size > 10_000


def test_imported_edr_logs_run_as_a_fleet(edr, tmp_path):
    root = tmp_path / "logs"
    for name, well in (("raw", "well1"), ("mma", "well2")):
        log = edr[name]
        r = _run(*tool("drillstring_import"), str(log), "--map", str(log.with_suffix(".yaml")), "--output",
                 str(root / "rigA" / well / name))  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert "/drillstring/surface/depth" in r.stdout
        if name == "mma":  # the bag keeps the values, not the averaging interval: said
            assert "averaging interval" in r.stderr and "/drillstring/surface/interval" in r.stdout
    out = tmp_path / "fleet"
    r = _run(*tool("drillstring_fleet"), str(root), "--output", str(out), "--params", str(edr["params"]),
             "--workers", "1", "--no-figure")  # fmt: skip
    assert r.returncode == 0, r.stderr
    fleet = pacsv.read_csv(out / "fleet.csv").to_pylist()
    assert len(fleet) == 2 and all(row["status"] == "ok" and row["surface_counted_s"] > 100 for row in fleet)
    assert all(row["depth_from_m"] == 3200.0 and row["surface_severe_share"] > 0.3 for row in fleet)
    wells = pacsv.read_csv(out / "fleet_wells.csv").to_pylist()
    assert [w["well"] for w in wells] == ["well1", "well2"] and all(w["logs"] == 1 for w in wells)
    assert all(
        w["surface_severe_share"] + w["surface_mild_share"] + w["surface_none_share"] == pytest.approx(1) for w in wells
    )
    depths = pacsv.read_csv(out / "fleet_depths.csv").to_pylist()
    assert len(depths) == 2 and all(d["depth_from_m"] == 3200.0 and d["time_severe_s"] > 0 for d in depths)


def test_a_witsml_log_of_3_s_intervals(edr, tmp_path):
    """A WITSML 1.4.1.1 time log every 3 s with TORQUE_AVG/MIN/MAX (the shape of an offshore field's logs)."""
    log = edr["witsml"]
    out = tmp_path / "res"
    r = _run(*tool("drillstring_analyze"), str(log), "--map", str(log.parent / "map.yaml"), "--params",
             str(edr["params"]), "--output", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "every 3 s" in r.stdout and "at 0 Hz" not in r.stdout
    s = json.loads((out / "summary.json").read_text())
    ind = s["surface_indicators"]
    assert s["start_time_utc"].startswith("2026") and ind["window_s"] == 24.0 and ind["lower_bound_windows"] == 0
    assert ind["share_by_class"]["severe"] > 0.3 and ind["episodes"][0]["severity"] == "severe"
    rows = list(csv.DictReader((out / "indicators.csv").open()))
    assert rows[0]["start_utc"].startswith("2026") and len(rows) == ind["windows"]
