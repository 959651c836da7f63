"""The vectorised reading and writing paths against independent readers and writers: the
chunk reader's record parse against the mcap library's own chunk parse on chunks whose
repeating record pattern breaks, and estimates.csv's block formatting against np.savetxt."""

from __future__ import annotations

import io
import struct
import zlib

import numpy as np
import pytest
from mcap.data_stream import RecordBuilder
from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import breakup_chunk

from drillstring_observer.io.logs import mcap_chunks
from drillstring_observer.io.outputs.estimates_csv import FLAGS, _format_rows
from drillstring_observer.io.units import iso_utc_array

WANTED = {1: "a", 2: "b", 3: "c"}  # channel id: connection stand-in (channel 4 is not wanted)


def _chunk(seed: int) -> bytes:
    """Chunk records: runs of one sample (a message on each of 4 channels, fixed sizes) broken
    by messages of other sizes, Channel records and a message too short to be a sample."""
    rng = np.random.default_rng(seed)
    rb = RecordBuilder()
    sizes = {1: 50, 2: 80, 3: 21, 4: 9}
    t = 1_000_000_000
    for _ in range(int(rng.integers(2, 6))):
        for _ in range(int(rng.integers(1, 400))):
            t += 10_000_000
            for ch, size in sizes.items():
                Message(channel_id=ch, sequence=0, log_time=t, publish_time=t, data=rng.bytes(size)).write(rb)
        kind = int(rng.integers(0, 3))
        if kind == 0:  # one message longer than its channel's others
            Message(channel_id=2, sequence=0, log_time=t, publish_time=t, data=rng.bytes(81)).write(rb)
        elif kind == 1:
            Channel(id=5, topic="/other", message_encoding="cdr", schema_id=1, metadata={}).write(rb)
        else:  # an empty message
            Message(channel_id=1, sequence=0, log_time=t, publish_time=t, data=b"").write(rb)
    Message(channel_id=3, sequence=0, log_time=t + 1, publish_time=t + 1, data=rng.bytes(21)).write(rb)  # a part period
    return rb.end()


@pytest.mark.parametrize("seed", range(6))
def test_chunk_records_are_what_the_mcap_library_parses(seed):
    raw = _chunk(seed)
    chunk = Chunk(
        message_start_time=0,
        message_end_time=0,
        uncompressed_size=len(raw),
        uncompressed_crc=zlib.crc32(raw),
        compression="",
        data=raw,
    )
    msgs = [r for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message) and r.channel_id in WANTED]
    got, count = mcap_chunks._messages([raw], WANTED)
    assert count == len(msgs)
    pieces, _ = mcap_chunks._scan(raw)
    assert any(isinstance(p, mcap_chunks._Run) for p in pieces)  # the runs were taken as runs
    for ch in WANTED:
        want = [(k, m) for k, m in enumerate(msgs) if m.channel_id == ch]
        cm = got[ch]
        assert cm.positions.tolist() == [k for k, _ in want]
        assert cm.log_ns.tolist() == [m.log_time for _, m in want]
        datas = [bytes(row) for row in cm.datas] if isinstance(cm.datas, np.ndarray) else [bytes(d) for d in cm.datas]
        assert datas == [m.data for _, m in want]


@pytest.mark.parametrize("at", [5, 40, 63])
@pytest.mark.parametrize("length", [0, 52 + 61, 10_000])
def test_a_broken_record_length_inside_a_run_is_read_as_the_library_reads_it(at, length):
    """A record whose length is changed (a chunk that passed its CRC all the same): either
    both the mcap library and the chunk reader fail on it, or they read the same messages."""
    rb = RecordBuilder()
    for k in range(64):
        Message(channel_id=1, sequence=0, log_time=k, publish_time=k, data=bytes([k]) * 30).write(rb)
    raw = bytearray(rb.end())
    raw[61 * at + 1 : 61 * at + 9] = length.to_bytes(8, "little")
    raw = bytes(raw)
    chunk = Chunk(
        message_start_time=0,
        message_end_time=0,
        uncompressed_size=len(raw),
        uncompressed_crc=0,
        compression="",
        data=raw,
    )
    try:
        want = [m for m in breakup_chunk(chunk) if isinstance(m, Message) and m.channel_id == 1]
    except Exception:
        want = None
    try:
        got, _ = mcap_chunks._messages([raw], {1: "a"})
    except (mcap_chunks.CorruptChunk, struct.error):
        got = None
    if want is None or got is None:
        assert got is None  # the chunk reader never reads what the library cannot
        return
    cm = got[1]
    datas = [bytes(row) for row in cm.datas] if isinstance(cm.datas, np.ndarray) else [bytes(d) for d in cm.datas]
    assert datas == [m.data for m in want] and cm.log_ns.tolist() == [m.log_time for m in want]


def _savetxt_reference(stamps, cols, code) -> str:
    """estimates.csv's rows as the writer made them before: np.savetxt, then NaN cells
    emptied and the reason codes of the last column replaced by their words."""
    buf = io.StringIO()
    np.savetxt(
        buf,
        np.column_stack([np.asarray(c, dtype=float) for c in cols] + [code]),
        delimiter=",",
        fmt=["%.6f"] + ["%.9g"] * (len(cols) - 1) + ["%d"],
    )
    text = buf.getvalue().replace("nan", "").replace(",0\n", ",\n")
    for k, name in enumerate(FLAGS):
        if k:
            text = text.replace(f",{k}\n", f",{name}\n")
    if stamps is not None:
        text = "".join(s + "," + line for s, line in zip(stamps.tolist(), text.splitlines(True)))
    return text


@pytest.mark.parametrize("utc", [False, True])
def test_estimates_rows_are_np_savetxts_bytes(utc):
    rng = np.random.default_rng(3)
    n = 5000
    t = 1.7e9 + np.arange(n) * 0.01 if utc else np.arange(n) * 0.01
    cols = [t - t[0]] + [rng.normal(size=n) * 10.0 ** rng.integers(-12, 12, size=n) for _ in range(4)]
    cols[1][::7] = np.nan
    cols[2][::11] = np.inf
    cols[3][::13] = -0.0
    cols[4][::5] = 0.0
    code = rng.integers(0, len(FLAGS), size=n)
    stamps = iso_utc_array(t) if utc else None
    row = ",".join((["%s"] if utc else []) + ["%.6f"] + ["%.9g"] * (len(cols) - 1) + ["%s"]) + "\n"
    assert _format_rows(row, [stamps] if utc else [], cols, code) == _savetxt_reference(stamps, cols, code)
