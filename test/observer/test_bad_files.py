"""Bad files: truncated, flipped, empty, foreign, hostile. Either the readable part is
processed (and the skip reported) or one clear BagError; never another exception."""

from __future__ import annotations

import shutil
import subprocess
import time

import numpy as np
import pytest
import yaml
from helpers import env, tool

from drillstring_observer.io.logs.reader import read_signals
from drillstring_sim.errors import BagError, DrillstringError


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("bad") / "bag"
    subprocess.run(
        [*tool("drillstring_sim"), "--duration", "20", "--output", str(out)], check=True, capture_output=True, env=env()
    )
    return out


def one(path):
    t0 = time.monotonic()
    try:
        sig, stats = read_signals(path)
        outcome = ("ok", sig.t_ns.size, stats)
    except DrillstringError as err:
        assert str(err) and "\n" not in str(err)
        outcome = ("error", str(err), None)
    assert time.monotonic() - t0 < 10.0  # bounded, never a hang
    return outcome


@pytest.mark.slow  # a fault sweep (100 truncations, a tool run each): make test-slow
def test_truncated_at_100_random_offsets(small_bag, tmp_path):
    src = next(small_bag.glob("*.mcap"))
    data = src.read_bytes()
    rng = np.random.default_rng(7)
    full = one(small_bag)[1]
    kept = []
    for i, cut in enumerate(sorted(rng.integers(0, len(data), 100))):
        d = tmp_path / f"t{i}"
        d.mkdir()
        (d / src.name).write_bytes(data[:cut])
        shutil.copy(small_bag / "metadata.yaml", d / "metadata.yaml")
        kind, n, stats = one(d)
        if kind == "ok":
            assert n <= full and stats.salvaged is not None
            kept.append((cut, n))
    # the more of the file is there, the more samples are read back (prefixes only)
    assert kept and all(b[1] >= a[1] for a, b in zip(kept, kept[1:]))
    assert kept[-1][1] > 0.8 * full


def test_flipped_bytes_inside_chunks(small_bag, tmp_path):
    src = next(small_bag.glob("*.mcap"))
    data = bytearray(src.read_bytes())
    rng = np.random.default_rng(11)
    full = one(small_bag)[1]
    outcomes = []
    for i in range(20):
        d = tmp_path / f"f{i}"
        d.mkdir()
        bad = bytearray(data)
        for off in rng.integers(2000, len(data) - 2000, 3):
            bad[off] ^= 0xFF
        (d / src.name).write_bytes(bytes(bad))
        shutil.copy(small_bag / "metadata.yaml", d / "metadata.yaml")
        kind, n, stats = one(d)
        outcomes.append(kind)
        if kind == "ok":
            assert n <= full
    assert "ok" in outcomes  # damaged chunks are skipped, the rest is read


@pytest.mark.parametrize("case", ["empty_file", "empty_dir", "no_messages", "not_a_bag", "foreign_profile", "missing"])
def test_empty_foreign_and_missing(case, tmp_path):
    if case == "empty_file":
        p = tmp_path / "x.mcap"
        p.write_bytes(b"")
    elif case == "empty_dir":
        p = tmp_path / "d"
        p.mkdir()
    elif case == "no_messages":
        from drillstring_sim.io.bag_writer import BagWriter

        p = tmp_path / "nomsg"
        with BagWriter(p) as w:
            w.add_topic("/drillstring/surface/joint_states", "sensor_msgs/msg/JointState")
    elif case == "not_a_bag":
        p = tmp_path / "notes.txt"
        p.write_text("drilling report\n" * 100)
    elif case == "foreign_profile":
        from mcap.writer import Writer

        p = tmp_path / "proto.mcap"
        with open(p, "wb") as fh:
            w = Writer(fh)
            w.start(profile="protobuf", library="x")
            sid = w.register_schema("foo.Bar", "protobuf", b"\x00")
            cid = w.register_channel("/drillstring/surface/joint_states", "protobuf", sid)
            w.add_message(cid, 1, b"\x01\x02", 1)
            w.finish()
    else:
        p = tmp_path / "nothing_here"
    kind, msg, _ = one(p)
    assert kind == "error" and str(p.name) in msg


def test_metadata_outside_the_bag_is_refused(small_bag, tmp_path):
    d = tmp_path / "evil"
    shutil.copytree(small_bag, d)
    meta = yaml.safe_load((d / "metadata.yaml").read_text())
    meta["rosbag2_bagfile_information"]["relative_file_paths"] = ["../../etc/passwd"]
    (d / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(BagError, match="outside the bag directory"):
        read_signals(d)


def test_malformed_metadata_reads_the_mcap_files(small_bag, tmp_path):
    d = tmp_path / "meta"
    shutil.copytree(small_bag, d)
    (d / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    sig, stats = read_signals(d)
    assert sig.t_ns.size == one(small_bag)[1] and "metadata.yaml unusable" in stats.salvaged


@pytest.mark.parametrize("prog", ["drillstring_analyze", "drillstring_replay"])
def test_cli_one_line_exit_2(prog, tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\n" + b"\xff" * 100)
    args = (
        [str(junk), "--output", str(tmp_path / "o")] if prog == "drillstring_analyze" else [str(junk), "--delay", "0"]
    )
    r = subprocess.run(
        [*tool(prog), *args], capture_output=True, text=True, env={**env(), "ROS_DOMAIN_ID": "199"}, timeout=600
    )
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "junk.mcap" in lines[0] and "Traceback" not in r.stderr


def test_outputs_are_not_overwritten(small_bag, tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(small_bag), "--output", str(out)], capture_output=True, text=True, env=env()
    )
    assert r.returncode == 2 and "--force" in r.stderr and (out / "summary.json").read_text() == "{}"
