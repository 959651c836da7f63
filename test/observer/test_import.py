"""drillstring_import: rig exports (CSV, WITSML in numbered files) written as bags in our topic
table, read back by rosbags (AnyReader) and by mcap (make_reader + mcap_ros2's decoder), and
analysed to the same numbers as the export itself; bad input is one line, exit 2, no output."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from helpers import env, tool, trajectory

from bags.rig_exports import CSV_MAP, RPM, WITSML_MAP, write_csv, write_witsml
from drillstring_sim.io import topics as T

DOWNHOLE_MAP = """time: {column: Time}
signals:
  surface_speed: {column: SURF_RPM}
  surface_torque: {column: TQ}
  bit_speed: {column: BIT_RPM}
  torque_on_bit: {column: TOB}
"""


@pytest.fixture(scope="module")
def sim():
    return trajectory("voltage-step", rate=100.0, noise=True)


def run(*args, **kw):
    return subprocess.run([*args], env=env(), capture_output=True, text=True, timeout=600, **kw)


def downhole_csv(path, sim, n=1500):
    """A CSV with surface and downhole (MWD) columns, a units row and -999.25 gaps."""
    t = sim.t[:n]
    cols = np.column_stack(
        [
            sim.surface_speed[:n] / RPM,
            sim.motor_torque[:n] / 1e3,
            sim.truth.bit_speed[:n] / RPM,
            sim.truth.tob[:n] / 1e3,
        ]
    )
    cols[50::97, 2] = -999.25
    lines = ["Time,SURF_RPM,TQ,BIT_RPM,TOB", "s,rpm,kN.m,rpm,kN.m"]
    lines += [f"{a:.3f}," + ",".join(f"{v:.9g}" for v in row) for a, row in zip(t, cols)]
    path.write_text("\n".join(lines) + "\n")
    return t, cols


def test_import_csv_read_by_rosbags_and_mcap(tmp_path, sim):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    t, cols = downhole_csv(tmp_path / "mwd.csv", sim)
    (tmp_path / "m.yaml").write_text(DOWNHOLE_MAP)
    bag = tmp_path / "bag"
    r = run(
        *tool("drillstring_import"), str(tmp_path / "mwd.csv"), "--map", str(tmp_path / "m.yaml"), "--output", str(bag)
    )
    assert r.returncode == 0, r.stderr
    assert "1500 samples" in r.stdout and not list(tmp_path.glob(".bag.importing-*"))
    stamps = np.round(t * 1e9).astype(np.int64)
    with AnyReader([bag]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert topics == {T.SURFACE_JOINT_STATES: T.JOINT_STATE, T.DOWNHOLE_BIT: T.JOINT_STATE}
        got: dict[str, list] = {T.SURFACE_JOINT_STATES: [], T.DOWNHOLE_BIT: []}
        for conn, log_ns, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            assert ns == log_ns
            got[conn.topic].append((ns, msg.velocity[0], msg.effort[0]))
    surf, bit = (np.array(got[k]) for k in (T.SURFACE_JOINT_STATES, T.DOWNHOLE_BIT))
    assert np.array_equal(surf[:, 0].astype(np.int64), stamps)  # header stamps from the file's index
    assert np.allclose(surf[:, 1], cols[:, 0] * RPM, rtol=1e-8, atol=1e-9) and np.allclose(
        surf[:, 2], cols[:, 1] * 1e3, rtol=1e-8, atol=1e-9
    )
    gap = cols[:, 2] == -999.25
    assert np.isnan(bit[gap, 1]).all() and np.allclose(
        bit[~gap, 1], cols[~gap, 2] * RPM, rtol=1e-8, atol=1e-9
    )  # bit speed rad/s
    assert np.allclose(bit[:, 2], cols[:, 3] * 1e3, rtol=1e-8, atol=1e-9)  # torque on bit N·m
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        n = {}
        for _schema, channel, message, ros in reader.iter_decoded_messages():
            n[channel.topic] = n.get(channel.topic, 0) + 1
            if channel.topic == T.DOWNHOLE_BIT and n[channel.topic] == 1:
                assert (
                    ros.name == [T.BIT_JOINT]
                    and ros.header.stamp.sec * 10**9 + ros.header.stamp.nanosec == message.log_time
                )
        assert n == {T.SURFACE_JOINT_STATES: 1500, T.DOWNHOLE_BIT: 1500}


def _analyze(log, out, *extra):
    r = run(
        *tool("drillstring_analyze"),
        *map(str, log if isinstance(log, list) else [log]),
        "--output",
        str(out),
        "--no-figure",
        "--quiet",
        *extra,
    )
    assert r.returncode == 0, r.stderr
    return json.loads((out / "summary.json").read_text())


def _same_numbers(a, b, path=""):
    """Every number of two summaries equal to 1e-5 (the motor current and voltage are float32 in
    BatteryState, ROS' own type), every other value identical; timing and source aside."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            if k not in ("timing_s", "source"):
                _same_numbers(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same_numbers(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        assert b == pytest.approx(a, rel=1e-5, abs=1e-9), path
    else:
        assert a == b, path


def test_analysis_of_the_imported_bag_equals_the_csv(tmp_path, sim):
    write_csv(tmp_path / "log.csv", sim, null_every=97, duration=40.0)
    (tmp_path / "m.yaml").write_text(CSV_MAP)
    bag = tmp_path / "bag"
    r = run(
        *tool("drillstring_import"), str(tmp_path / "log.csv"), "--map", str(tmp_path / "m.yaml"), "--output", str(bag)
    )
    assert r.returncode == 0, r.stderr
    direct = _analyze(tmp_path / "log.csv", tmp_path / "a", "--map", str(tmp_path / "m.yaml"))
    imported = _analyze(bag, tmp_path / "b")
    assert direct["stick_slip"]["events"] and direct["observer"]["estimated"]
    _same_numbers(direct, imported)
    assert direct["source"]["messages"] == 4001 and imported["source"]["messages"] == 3 * 4001


def test_import_numbered_witsml_files_as_one_log(tmp_path, sim):
    files = write_witsml(tmp_path / "w", sim, rows_per_file=700, duration=20.0)
    (tmp_path / "w.yaml").write_text(WITSML_MAP)
    r = run(
        *tool("drillstring_import"),
        *map(str, files),
        "--map",
        str(tmp_path / "w.yaml"),
        "--output",
        str(tmp_path / "bag"),
    )
    assert r.returncode == 0, r.stderr
    assert "2001 samples over 20.000 s" in r.stdout
    meta = (tmp_path / "bag" / "metadata.yaml").read_text()
    assert f"name: {T.WEIGHT_ON_BIT}" in meta and "message_count: 6003" in meta


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("Time,SURF_RPM,TQ\n0,1,1\n1,abc,1\n", "row 3, column SURF_RPM: 'abc' is not a number"),
        ("Time,SURF_RPM,TQ\n", "no data rows"),
        ("Time,SURF_RPM,TQ\n0,60,1\n1,61,1\n", "probably rpm"),  # an rpm left unconverted, no unit stated
    ],
)
def test_bad_input_is_one_line_and_no_output(tmp_path, content, match):
    (tmp_path / "bad.csv").write_text(content)
    (tmp_path / "m.yaml").write_text(
        "time: {column: Time}\nsignals:\n  surface_speed: {column: SURF_RPM}\n  surface_torque: {column: TQ}\n"
    )
    r = run(
        *tool("drillstring_import"),
        str(tmp_path / "bad.csv"),
        "--map",
        str(tmp_path / "m.yaml"),
        "--output",
        str(tmp_path / "bag"),
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1 and match in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "m.yaml"]  # no bag, no staging folder


def test_an_existing_bag_is_replaced_only_with_force(tmp_path, sim):
    write_csv(tmp_path / "log.csv", sim, duration=5.0)
    (tmp_path / "m.yaml").write_text(CSV_MAP)
    cmd = [
        *tool("drillstring_import"),
        str(tmp_path / "log.csv"),
        "--map",
        str(tmp_path / "m.yaml"),
        "--output",
        str(tmp_path / "bag"),
    ]
    assert run(*cmd).returncode == 0
    r = run(*cmd)
    assert r.returncode == 2 and "exists (use --force" in r.stderr
    r = run(*cmd, "--force", "--quiet")
    assert (
        r.returncode == 0
        and r.stdout == ""
        and sorted(p.name for p in (tmp_path / "bag").iterdir()) == ["bag_0.mcap", "metadata.yaml"]
    )
    (tmp_path / "m2.yaml").write_text("time: log\nsignals: {surface_speed: {topic: /a, field: data}}\n")
    r = run(
        *tool("drillstring_import"),
        str(tmp_path / "log.csv"),
        "--map",
        str(tmp_path / "m2.yaml"),
        "--output",
        str(tmp_path / "x"),
    )
    assert r.returncode == 2 and "needs a map of columns" in r.stderr
