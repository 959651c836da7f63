"""The report figure of a long log: drawn from a min/max envelope, stick phases merged."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_observer.io.outputs.report import PLOT_BUCKETS, _spans, envelope


def test_envelope_keeps_every_extreme_and_short_series():
    t = np.arange(1_000_000) * 0.01
    y = np.sin(t) + 0.1 * np.random.default_rng(0).standard_normal(t.size)
    y[123_456] = 9.0  # one spike
    y[500_000:500_050] = np.nan
    te, ye = envelope(t, y)
    assert te.size == ye.size <= 2 * PLOT_BUCKETS
    assert np.nanmax(ye) == 9.0 and np.nanmin(ye) == np.nanmin(y)
    assert np.all(np.diff(te) >= 0)
    short_t, short_y = envelope(t[:6000], y[:6000])
    assert np.array_equal(short_t, t[:6000])
    assert np.array_equal(short_y, y[:6000])


def test_spans_merge_only_below_a_bucket():
    few = [(1.0, 2.0), (3.0, 4.0)]
    assert _spans(few, 100.0) == few
    many = [(k * 4.0, k * 4.0 + 1.5) for k in range(20_000)]  # 22 h of 4 s cycles
    merged = _spans(many, 80_000.0)
    assert len(merged) < len(many) and merged[0][0] == 0.0 and merged[-1][1] == many[-1][1]
    assert all(a < b for a, b in merged)


def test_block_writer_writes_what_the_mcap_library_writes(tmp_path):
    """results.mcap is packed a block at a time: the same messages as mcap's own Writer,
    readable by mcap's seeking and streaming readers (CRCs checked) and by rosbags, over
    several chunks, with single messages between blocks."""
    from pathlib import Path

    from mcap.reader import make_reader
    from mcap.stream_reader import StreamReader
    from mcap.writer import CompressionType, Writer
    from rosbags.highlevel import AnyReader

    from drillstring_sim.io.bag_writer import message_definition
    from drillstring_sim.io.cdr import encode_joint_states_array
    from drillstring_sim.io.mcap_blocks import BlockWriter

    rng = np.random.default_rng(5)
    t = 1_797_000_000 * 10**9 + np.arange(30_000, dtype=np.int64) * 10_000_000
    a = encode_joint_states_array(
        t, "drill", ["bit"], [rng.standard_normal(t.size)], [rng.standard_normal(t.size)], None
    )
    b = encode_joint_states_array(
        t, "drill", ["x", "y"], [rng.standard_normal(t.size), rng.standard_normal(t.size)], None, None
    )
    schema = message_definition("sensor_msgs/msg/JointState").encode()
    cuts = [0, 7, 12_000, 30_000]

    ours = tmp_path / "ours.mcap"
    with open(ours, "wb") as fh:
        w = BlockWriter(fh, "ros2", "test", chunk_size=256 * 1024)
        sid = w.register_schema("sensor_msgs/msg/JointState", "ros2msg", schema)
        ca, cb = w.register_channel("/a", "cdr", sid), w.register_channel("/b", "cdr", sid)
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            w.add_block(t[lo:hi], [(ca, a[lo:hi]), (cb, b[lo:hi])])
            w.add_message(cb, int(t[hi - 1]), bytes(b[0]))
        w.finish()
    ref = tmp_path / "ref.mcap"
    with open(ref, "wb") as fh:
        w = Writer(fh, compression=CompressionType.ZSTD, chunk_size=256 * 1024)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("sensor_msgs/msg/JointState", "ros2msg", schema)
        ca, cb = w.register_channel("/a", "cdr", sid), w.register_channel("/b", "cdr", sid)
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            for k in range(lo, hi):
                w.add_message(ca, int(t[k]), bytes(a[k]), int(t[k]))
                w.add_message(cb, int(t[k]), bytes(b[k]), int(t[k]))
            w.add_message(cb, int(t[hi - 1]), bytes(b[0]), int(t[hi - 1]))
        w.finish()

    def read(p, order):
        with open(p, "rb") as fh:
            r = make_reader(fh)
            msgs = [(c.topic, m.log_time, m.publish_time, m.data) for _, c, m in r.iter_messages(log_time_order=order)]
            return msgs, r.get_summary().statistics

    for order in (False, True):
        (mo, so), (mr, sr) = read(ours, order), read(ref, order)
        assert mo == mr and len(mo) == 2 * t.size + 3
    assert (so.message_count, dict(so.channel_message_counts)) == (sr.message_count, dict(sr.channel_message_counts))
    assert so.chunk_count > 5 and (so.message_start_time, so.message_end_time) == (
        sr.message_start_time,
        sr.message_end_time,
    )
    with open(ours, "rb") as fh:
        assert sum(1 for _ in StreamReader(fh, validate_crcs=True).records) > 0
    with AnyReader([Path(ours)]) as r:
        assert {c.topic: c.msgcount for c in r.connections} == {"/a": t.size, "/b": t.size + 3}
        m = next(r.deserialize(raw, c.msgtype) for c, _, raw in r.messages())
        assert m.name == ["bit"] and m.header.frame_id == "drill"


def test_block_writer_crcs_are_checked_on_reading(tmp_path):
    """results.mcap carries the data section CRC (every byte before DataEnd) and the summary
    CRC (summary start through the footer's fields) as mcap's Writer computes them: mcap's
    readers with CRC validation on read it back, and a byte flipped in the data section is
    caught."""
    import io
    import zlib

    from mcap.opcode import Opcode
    from mcap.reader import make_reader
    from mcap.records import DataEnd, Footer
    from mcap.stream_reader import CRCValidationError, StreamReader

    from drillstring_sim.io.bag_writer import message_definition
    from drillstring_sim.io.cdr import encode_joint_states_array
    from drillstring_sim.io.mcap_blocks import BlockWriter

    t = 1_797_000_000 * 10**9 + np.arange(5_000, dtype=np.int64) * 10_000_000
    a = encode_joint_states_array(t, "drill", ["bit"], [np.sin(t * 1e-9)], [np.cos(t * 1e-9)], None)
    path = tmp_path / "results.mcap"
    with open(path, "wb") as fh:
        w = BlockWriter(fh, "ros2", "test", chunk_size=32 * 1024)
        sid = w.register_schema(
            "sensor_msgs/msg/JointState", "ros2msg", message_definition("sensor_msgs/msg/JointState").encode()
        )
        ch = w.register_channel("/drillstring/crc_check", "cdr", sid)
        w.add_block(t[:3000], [(ch, a[:3000])])
        w.add_message(ch, int(t[2999]), bytes(a[0]))
        w.add_block(t[3000:], [(ch, a[3000:])])
        w.finish()
    data = path.read_bytes()

    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        assert sum(1 for _ in reader.iter_messages()) == t.size + 1
        assert reader.get_summary().statistics.chunk_count > 1
    records = list(StreamReader(io.BytesIO(data), validate_crcs=True).records)
    data_end = next(r for r in records if isinstance(r, DataEnd))
    footer = next(r for r in records if isinstance(r, Footer))
    data_end_at = footer.summary_start - (1 + 8 + 4)  # opcode, length, crc: DataEnd sits right before the summary
    assert data[data_end_at] == Opcode.DATA_END
    assert data_end.data_section_crc == zlib.crc32(data[:data_end_at]) != 0
    assert (
        footer.summary_crc == zlib.crc32(data[footer.summary_start : len(data) - 8 - 4]) != 0
    )  # up to the crc, magic after it

    bad = bytearray(data)
    bad[data.index(b"/drillstring/crc_check") + 1] ^= 0x01  # the channel record, in the data section outside any chunk
    with pytest.raises(CRCValidationError):
        list(StreamReader(io.BytesIO(bytes(bad)), validate_crcs=True).records)
