"""Reading the messages of an indexed ROS 2 MCAP bag a chunk at a time (file adapter).

rosbags' reader costs ~3 µs of Python per message (a record stream per message, a heap
merge across chunks); a day-long 100 Hz log holds 26 million. This reader takes the
chunk indexes from the file's summary (the ``mcap`` library), decompresses each chunk,
checks its CRC, parses its records with numpy (a repeating run of records as one structured
view, ``_scan``) and hands out, per chunk, the messages of the wanted channels: rows of one
uint8 array (views of the chunk when they are most of it) or lists. The ``mcap`` library's
own reader costs ~20-30 us per message here (bench/io_speed.py read), this one under 1 us. The order is rosbags'
order: chunks in file order, messages in
a chunk sorted by log time (stable), files in the bag's order.

It reads only what it can read exactly like rosbags: ``plan`` returns None (and rosbags
reads the bag) for anything else: not MCAP, no summary or chunk index, chunks that
overlap in time, a channel that maps to no single rosbags connection.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import NamedTuple

import numpy as np
from mcap.opcode import Opcode

_REC = struct.Struct("<BQ")  # opcode, record length
_MSG = struct.Struct("<HIQ")  # channel id, sequence, log time
_MSG_HEAD = _MSG.size + 8  # ... and publish time: the data follows
_CHUNK_HEAD = struct.Struct("<QQQI")  # start, end, uncompressed size, crc
_COMPRESSED_SIZE = struct.Struct("<I")  # the length prefix of the compression string
_RECORDS_SIZE = struct.Struct("<Q")  # the length prefix of the chunk's records


MAX_GROUP = 64  # chunks overlapping in time that are merged in memory, at most


class CorruptChunk(Exception):
    pass


class ChannelMessages(NamedTuple):
    """The wanted messages of one channel in a group of chunks, in rosbags' order."""

    conn: object  # the rosbags Connection of the channel
    positions: np.ndarray  # positions among the group's messages of the wanted channels
    datas: list[bytes] | np.ndarray  # serialized messages, or (messages, length) uint8 rows when all are as long
    log_ns: np.ndarray  # log times


def plan(reader, conns) -> list[tuple[Path, list, dict]] | None:
    """[(file, chunk indexes in file order, {channel id: connection})] for the wanted
    connections of an AnyReader over a ROS 2 bag, or None when rosbags must read it."""
    from mcap.reader import make_reader

    if not reader.is2 or len(reader.readers) != 1:
        return None
    storage = getattr(reader.readers[0], "storage", None)  # a bag directory, or one .mcap file
    parts = getattr(storage, "storages", None) or ([storage] if storage is not None else [])
    files = [Path(p) for p in (getattr(s, "path", None) for s in parts) if p is not None]
    if not files or len(files) != len(parts) or any(p.suffix != ".mcap" or not p.is_file() for p in files):
        return None
    wanted = {(c.topic, c.msgtype): c for c in conns}
    if len(wanted) != len(conns):
        return None  # one topic and type on two connections (QoS): let rosbags tell them apart
    known = {(c.topic, c.msgtype) for c in reader.connections}
    out = []
    for p in files:
        try:
            with open(p, "rb") as fh:
                summary = make_reader(fh).get_summary()
        except Exception:
            return None
        if summary is None or not summary.chunk_indexes:
            return None
        chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        groups: list[list] = []  # runs of chunks overlapping in time: merged like rosbags' heap
        end = None
        for c in chunks:
            if groups and c.message_start_time < end:
                groups[-1].append(c)
                end = max(end, c.message_end_time)
            else:
                groups.append([c])
                end = c.message_end_time
        if max(len(g) for g in groups) > MAX_GROUP:
            return None  # disorder across many chunks: rosbags' merge (memory of the whole run)
        channels = {}
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            key = (ch.topic, schema.name if schema else "")
            if key not in known or ch.message_encoding != "cdr":
                if ch.topic in {c.topic for c in conns}:
                    return None
                continue
            if key in wanted:
                channels[cid] = wanted[key]
        out.append((p, groups, channels))
    return out


def _decompress(data: bytes, compression: str, size: int) -> bytes:
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    if compression == "":
        return data
    raise CorruptChunk(f"unsupported chunk compression {compression!r}")


def chunks(files: list[tuple[Path, list, dict]]):
    """Per group of chunks: ({channel id: ChannelMessages}, the group's message count over
    the wanted channels), in rosbags' order."""
    for path, groups, channels in files:
        if not channels:
            continue
        try:
            fh = open(path, "rb")  # noqa: SIM115
        except OSError as err:
            raise CorruptChunk(f"{path.name}: {err.strerror or err}") from None
        with fh:
            for group in groups:
                try:
                    raws = [_read_chunk(fh, ci) for ci in group]
                    msgs = _messages(raws, channels)
                except (OSError, struct.error) as err:  # an I/O error, a record cut short
                    raise CorruptChunk(f"{path.name}: {err}") from None
                yield msgs


def _read_chunk(fh, ci) -> bytes:
    fh.seek(ci.chunk_start_offset)
    want = _REC.size + _CHUNK_HEAD.size + _COMPRESSED_SIZE.size
    head = fh.read(want)
    if len(head) < want or head[0] != Opcode.CHUNK:
        raise CorruptChunk("chunk record not where the index says")
    _, _, size, crc = _CHUNK_HEAD.unpack_from(head, _REC.size)
    (n_comp,) = _COMPRESSED_SIZE.unpack_from(head, _REC.size + _CHUNK_HEAD.size)
    fh.seek(n_comp, 1)  # the compression name: the index has it
    (n_rec,) = _RECORDS_SIZE.unpack(fh.read(_RECORDS_SIZE.size))
    data = fh.read(n_rec)
    if len(data) != n_rec:
        raise CorruptChunk("chunk cut short")
    try:
        raw = _decompress(data, ci.compression, size)
    except CorruptChunk:
        raise
    except Exception as err:
        raise CorruptChunk(f"chunk does not decompress: {err}") from None
    if len(raw) != size or (crc and zlib.crc32(raw) != crc):
        raise CorruptChunk("Chunk checksum mismatch.")
    return raw


_GUESS = 32  # records walked one by one before a repeating pattern of their sizes is tried


def _u64_at(buf: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The little-endian uint64 at each byte offset ``at`` of ``buf``."""
    return np.ascontiguousarray(buf[at[:, None] + np.arange(8)]).view("<u8").ravel()


class _Run(NamedTuple):
    """``reps`` repeats of one period of records (sizes ``sizes``, heads included) from ``start``."""

    start: int
    sizes: tuple[int, ...]
    reps: int


def _scan(raw: bytes) -> tuple[list[np.ndarray | _Run], int]:
    """The records of a chunk, in file order: walked record starts and periodic runs; and
    where the last record ends.

    A chunk written by a logger repeats a few record sizes (one message per topic, again and
    again): a few records are walked one by one, then the repeating period is laid over the
    rest of the chunk as one numpy structured view (no copy) and every record's own length
    is checked against the period (a chain: each record ends where the next starts). The
    first period that does not match ends the run and the walk goes on one by one there."""
    n, head, rec = len(raw), _REC.size, _REC.unpack_from
    out: list[np.ndarray | _Run] = []
    pos = 0
    while pos < n:
        walked = []
        while pos < n and len(walked) < _GUESS:
            _, length = rec(raw, pos)
            walked.append(pos)
            pos += head + length
        out.append(np.array(walked, dtype=np.int64))
        if pos >= n or len(walked) < 4:
            continue
        sizes = np.diff(np.array(walked + [pos], dtype=np.int64))
        period = next(
            (p for p in range(1, sizes.size // 2 + 1) if np.array_equal(sizes[-p:], sizes[-2 * p : -p])), None
        )
        if period is None or sizes[-period:].min() <= head:
            continue
        pattern = tuple(int(x) for x in sizes[-period:])
        reps = (n - pos) // sum(pattern)
        if not reps:
            continue
        view = _run_view(raw, _Run(pos, pattern, reps), ("len",))
        ok = np.ones(reps, dtype=bool)
        for j, size in enumerate(pattern):
            ok &= view[f"len{j}"] == size - head
        k = reps if ok.all() else int(np.argmin(ok))  # the periods before the first mismatch
        if k:
            out.append(_Run(pos, pattern, k))
            pos += k * sum(pattern)
    return out, pos


# the fields of a record read from a run: (name, offset in the record, dtype)
_RUN_FIELDS = {"op": (0, "u1"), "len": (1, "<u8"), "ch": (_REC.size, "<u2"), "log": (_REC.size + 6, "<u8")}


def _run_view(raw: bytes, run: _Run, names: tuple[str, ...]) -> np.ndarray:
    """The run as a (reps,) structured view of ``raw``: fields ``name + j`` of the period's
    record j (``ch`` and ``log`` only of records long enough to hold a Message's head)."""
    fields, offs, at = [], [], 0
    for j, size in enumerate(run.sizes):
        for name in names:
            off, dt = _RUN_FIELDS[name]
            if name in ("ch", "log") and size < _REC.size + _MSG_HEAD:
                continue
            fields.append((f"{name}{j}", dt))
            offs.append(at + off)
        at += size
    dt = np.dtype({"names": [f[0] for f in fields], "formats": [f[1] for f in fields], "offsets": offs, "itemsize": at})
    return np.ndarray((run.reps,), dtype=dt, buffer=raw, offset=run.start)


def _walked_records(buf: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, ...]:
    """(record starts, opcodes, lengths, channel ids, log times) of walked records, gathered
    (channel -1 and time 0 for records that are not messages)."""
    ops = buf[starts].astype(np.int64)
    is_msg = ops == int(Opcode.MESSAGE)
    msg = starts[is_msg]
    if msg.size and int(msg[-1]) + _REC.size + _MSG.size > buf.size:
        raise struct.error("message record cut short")
    lengths = _u64_at(buf, starts + 1).astype(np.int64)
    cid, times = np.full(starts.size, -1, dtype=np.int64), np.zeros(starts.size, dtype=np.int64)
    body = msg + _REC.size
    cid[is_msg] = buf[body].astype(np.int64) | (buf[body + 1].astype(np.int64) << 8)
    times[is_msg] = _u64_at(buf, body + 6).astype(np.int64)
    return starts, ops, lengths, cid, times


def _run_records(raw: bytes, run: _Run) -> tuple[np.ndarray, ...]:
    """``_walked_records`` of a run, read from its structured view."""
    view = _run_view(raw, run, ("op", "ch", "log"))
    p, reps = len(run.sizes), run.reps
    offs = np.cumsum((0,) + run.sizes[:-1])
    starts = (run.start + np.arange(reps, dtype=np.int64)[:, None] * sum(run.sizes) + offs).ravel()
    ops = np.empty((reps, p), dtype=np.int64)
    cid = np.full((reps, p), -1, dtype=np.int64)
    times = np.zeros((reps, p), dtype=np.int64)
    for j in range(p):
        ops[:, j] = view[f"op{j}"]
        if f"ch{j}" in view.dtype.names:
            cid[:, j] = view[f"ch{j}"]
            times[:, j] = view[f"log{j}"].astype(np.int64)
        elif (view[f"op{j}"] == int(Opcode.MESSAGE)).any():
            raise struct.error("message record cut short")
    lengths = np.tile(np.asarray(run.sizes, dtype=np.int64) - _REC.size, reps)
    return starts, ops.ravel(), lengths, cid.ravel(), times.ravel()


def _records(raw: bytes, channels: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(channel ids, log times, data starts, data ends) of the wanted messages of a chunk."""
    pieces, end = _scan(raw)
    if end != len(raw):
        raise CorruptChunk("chunk records overrun the chunk")
    buf = np.frombuffer(raw, dtype=np.uint8)
    cols = [
        _run_records(raw, p) if isinstance(p, _Run) else _walked_records(buf, p)
        for p in pieces
        if isinstance(p, _Run) or p.size
    ]
    if not cols:
        e = np.zeros(0, dtype=np.int64)
        return e, e, e, e
    starts, ops, lengths, cid, times = (np.concatenate(c) for c in zip(*cols))
    wanted = np.zeros((1 << 16) + 1, dtype=bool)  # by channel id (uint16); -1, not a message, is the last: False
    wanted[list(channels)] = True
    want = (ops == int(Opcode.MESSAGE)) & wanted[cid]
    body = starts[want] + _REC.size
    return cid[want], times[want], body + _MSG_HEAD, body + lengths[want]


def _strided(at: np.ndarray, size: int) -> int | None:
    """The step between the starts ``at`` when they are evenly spaced (a logger's repeating
    records) and rows of ``size`` do not overlap, else None."""
    if at.size < 2:
        return None
    step = int(at[1] - at[0])
    return step if step >= size and not np.any(np.diff(at) != step) else None


def _messages(raws: list[bytes], channels: dict) -> tuple[dict, int]:
    cols = [[], [], [], [], [], []]  # channel, time, start, end, chunk, position in the chunk's time order
    for j, raw in enumerate(raws):
        cids, times, starts, ends = _records(raw, channels)
        t = np.asarray(times, dtype=np.int64)
        rank = np.arange(t.size)
        if np.any(np.diff(t) < 0):  # rosbags sorts a chunk's messages by log time (stable)
            rank = np.empty(t.size, dtype=np.int64)
            rank[np.argsort(t, kind="stable")] = np.arange(t.size)
        for col, v in zip(cols, (cids, t, starts, ends, np.full(t.size, j), rank)):
            col.append(np.asarray(v, dtype=np.int64))
    cid, t, st, en, ch, rank = (np.concatenate(c) if len(c) > 1 else c[0] for c in cols)
    if not t.size:
        return {}, 0
    if len(raws) > 1 or np.any(np.diff(t) < 0):  # merge by (time, chunk, order in chunk), as rosbags' heap does
        order = np.lexsort((rank, ch, t))
        cid, t, st, en, ch = cid[order], t[order], st[order], en[order], ch[order]
    buf = (
        np.frombuffer(raws[0], dtype=np.uint8)
        if len(raws) == 1
        else np.concatenate([np.frombuffer(r, dtype=np.uint8) for r in raws])
    )
    base = np.cumsum([0] + [len(r) for r in raws[:-1]])
    found = []  # (channel, rows, starts in buf, size, step of evenly spaced starts or None)
    for c in sorted(channels):
        rows = np.flatnonzero(cid == c)
        if not rows.size:
            continue
        a, b = st[rows], en[rows]
        size = int(b[0] - a[0])
        one = size > 0 and not np.any(b - a != size)  # one length: the messages as rows of one array
        at = base[ch[rows]] + a if one else None
        found.append((c, rows, at, size if one else None, _strided(at, size) if one else None))
    # evenly spaced rows are handed out as views of the chunk (no copy) when they are most of it,
    # so the views keep at most twice the bytes of copies alive; the decoder reads their fields
    view = 2 * sum(r.size * size for _, r, _, size, step in found if step is not None) >= buf.size
    out: dict = {}
    for c, rows, at, size, step in found:
        if size is None:
            a, b = st[rows], en[rows]
            datas = [raws[k][x:y] for k, x, y in zip(ch[rows].tolist(), a.tolist(), b.tolist())]
        elif step is not None:
            datas = np.lib.stride_tricks.as_strided(
                buf[int(at[0]) :], shape=(at.size, size), strides=(step, 1), writeable=False
            )
            datas = datas if view else datas.copy()
        else:
            datas = buf[at[:, None] + np.arange(size)]
        out[c] = ChannelMessages(channels[c], rows, datas, t[rows])
    return out, int(t.size)
