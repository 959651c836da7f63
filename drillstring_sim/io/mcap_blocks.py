"""An MCAP writer for blocks of fixed-layout messages (results.mcap; file adapter).

``mcap.writer.Writer`` costs ~4 µs of Python per message; results.mcap of a day-long log
holds 17 million. This writer builds the records of a whole block of messages with numpy
(one structured array per block, the messages of every sample interleaved as the live node
publishes them) and writes the same file layout as the library's writer: header, schemas
and channels, zstd chunks each followed by its message indexes, data end, a summary
(schemas, channels, statistics, chunk indexes) with summary offsets, footer. The record
types and their encodings are the ``mcap`` library's; only the Message and MessageIndex
records of a block are packed here. The CRCs are those of the library's writer with every
CRC on: each chunk's, the data section's (every byte before the DataEnd record) and the
summary's (from the summary's start through the footer's fields before its CRC).
"""

from __future__ import annotations

import struct
import zlib
from collections import defaultdict

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

MAGIC = b"\x89MCAP0\r\n"
_MSG_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, record length, channel id, sequence, log time, publish time
_FOOTER_HEAD = struct.Struct("<BQQQ")  # opcode, record length, summary start, summary offset start
_FOOTER_LENGTH = 8 + 8 + 4  # the footer's fields: summary start, summary offset start, summary crc


class BlockWriter:
    """``add_block`` for N samples of fixed-size payloads on several channels, ``add_message``
    for a single one (an event); chunks of about ``chunk_size`` uncompressed bytes, compressed
    at zstd ``level`` (the mcap library's writer uses zstandard's default, 3)."""

    def __init__(self, fh, profile: str, library: str, chunk_size: int = 1 << 20, level: int = 3) -> None:
        self.fh = fh
        self.chunk_size = chunk_size
        self.data_crc = 0  # CRC-32 of the data section written so far
        self._write(MAGIC)
        self._write_records([Header(profile=profile, library=library)])
        self.schemas: list[Schema] = []
        self.channels: list[Channel] = []
        self.stats = Statistics(
            message_count=0,
            schema_count=0,
            channel_count=0,
            attachment_count=0,
            metadata_count=0,
            chunk_count=0,
            message_start_time=0,
            message_end_time=0,
            channel_message_counts=defaultdict(int),
        )
        self.chunk_indexes: list[ChunkIndex] = []
        self.metadata_indexes: list[MetadataIndex] = []
        self._zstd = zstandard.ZstdCompressor(level=level)
        self._reset_chunk()

    def _write(self, data: bytes) -> None:
        """Append to the data section."""
        self.data_crc = zlib.crc32(data, self.data_crc)
        self.fh.write(data)

    def _write_records(self, records) -> None:
        rb = RecordBuilder()
        for r in records:
            r.write(rb)
        self._write(rb.end())

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        s = Schema(id=len(self.schemas) + 1, name=name, encoding=encoding, data=data)
        self.schemas.append(s)
        self.stats.schema_count += 1
        self._write_records([s])
        return s.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict | None = None) -> int:
        c = Channel(
            id=len(self.channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=metadata or {},
        )
        self.channels.append(c)
        self.stats.channel_count += 1
        self._write_records([c])
        return c.id

    # -- messages ----------------------------------------------------------------------
    def _reset_chunk(self) -> None:
        self.pieces: list = []  # bytes, or uint8 arrays of records
        self.size = 0
        self.index: dict[int, list[np.ndarray]] = defaultdict(list)  # channel: (k, 2) [log time, offset] arrays
        self.t_min: int | None = None
        self.t_max = 0

    def _account(self, channel: int, times: np.ndarray, offsets: np.ndarray) -> None:
        self.index[channel].append(np.column_stack([times.astype("<u8"), offsets.astype("<u8")]))
        lo, hi = int(times.min()), int(times.max())
        self.t_min = lo if self.t_min is None else min(self.t_min, lo)
        self.t_max = max(self.t_max, hi)
        st = self.stats
        st.message_start_time = lo if st.message_count == 0 else min(st.message_start_time, lo)
        st.message_end_time = max(st.message_end_time, hi)
        st.message_count += int(times.size)
        st.channel_message_counts[channel] += int(times.size)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A Metadata record in the data section between chunks, indexed in the summary (as mcap's Writer)."""
        self._finish_chunk()
        offset = self.fh.tell()
        rb = RecordBuilder()
        Metadata(name=name, metadata=data).write(rb)
        raw = rb.end()
        self._write(raw)
        self.metadata_indexes.append(MetadataIndex(offset=offset, length=len(raw), name=name))
        self.stats.metadata_count += 1

    def flush(self) -> None:
        """Close the open chunk and write it out (the caller flushes the file)."""
        self._finish_chunk()

    def add_block(
        self, log_times: np.ndarray, payloads: list[tuple[int, np.ndarray]], publish_times: np.ndarray | None = None
    ) -> None:
        """N samples: for each, one message per (channel, payload row), in this order;
        payloads (N, L) uint8 each. Publish time = log time (the sample's stamp) unless given."""
        log_times = np.asarray(log_times, dtype=np.int64)
        pub_times = log_times if publish_times is None else np.asarray(publish_times, dtype=np.int64)
        n = log_times.size
        if n == 0:
            return
        fields = []
        for j, (_, p) in enumerate(payloads):
            fields += [
                (f"op{j}", "u1"),
                (f"len{j}", "<u8"),
                (f"ch{j}", "<u2"),
                (f"seq{j}", "<u4"),
                (f"log{j}", "<u8"),
                (f"pub{j}", "<u8"),
                (f"data{j}", "u1", (p.shape[1],)),
            ]
        dt = np.dtype(fields)  # packed: no alignment padding, as MCAP records are
        per_sample = dt.itemsize
        lo = 0
        while (
            lo < n
        ):  # each piece fills the open chunk up to chunk_size (a whole-chunk piece on a part-full chunk made 2x chunks)
            hi = min(n, lo + max(1, (self.chunk_size - self.size) // per_sample))
            m = hi - lo
            rec = np.empty(m, dtype=dt)
            t = log_times[lo:hi].astype("<u8")
            tp = pub_times[lo:hi].astype("<u8")
            offsets = self.size + np.arange(m, dtype=np.int64) * per_sample
            inner = 0
            for j, (ch, p) in enumerate(payloads):
                rec[f"op{j}"] = Opcode.MESSAGE
                rec[f"len{j}"] = _MSG_HEAD - 9 + p.shape[1]
                rec[f"ch{j}"] = ch
                rec[f"seq{j}"] = 0
                rec[f"log{j}"] = t
                rec[f"pub{j}"] = tp
                rec[f"data{j}"] = p[lo:hi]
                self._account(ch, log_times[lo:hi], offsets + inner)
                inner += _MSG_HEAD + p.shape[1]
            self.pieces.append(
                rec.view(np.uint8)
            )  # the records' bytes, joined (or compressed as they are) when the chunk is finished
            self.size += m * per_sample
            if self.size >= self.chunk_size:
                self._finish_chunk()
            lo = hi

    def add_message(self, channel: int, log_time: int, data: bytes, publish_time: int | None = None) -> None:
        pub = log_time if publish_time is None else publish_time
        rec = struct.pack("<BQHIQQ", Opcode.MESSAGE, _MSG_HEAD - 9 + len(data), channel, 0, log_time, pub) + data
        self._account(channel, np.array([log_time]), np.array([self.size]))
        self.pieces.append(rec)
        self.size += len(rec)

    def _finish_chunk(self) -> None:
        if not self.size:
            return
        data = self.pieces[0] if len(self.pieces) == 1 else b"".join(self.pieces)
        packed = self._zstd.compress(data)
        chunk = Chunk(
            message_start_time=self.t_min,
            message_end_time=self.t_max,
            uncompressed_size=self.size,
            uncompressed_crc=zlib.crc32(data),
            compression="zstd",
            data=packed,
        )
        start = self.fh.tell()
        rb = RecordBuilder()
        chunk.write(rb)
        raw = rb.end()
        self._write(raw)
        index_start = self.fh.tell()
        offsets = {}
        pos = index_start
        parts = []
        for ch, arrays in sorted(self.index.items()):
            entries = np.concatenate(arrays).tobytes()
            rec = struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 2 + 4 + len(entries), ch, len(entries)) + entries
            offsets[ch] = pos
            pos += len(rec)
            parts.append(rec)
        self._write(b"".join(parts))
        self.chunk_indexes.append(
            ChunkIndex(
                message_start_time=self.t_min,
                message_end_time=self.t_max,
                chunk_start_offset=start,
                chunk_length=len(raw),
                message_index_offsets=offsets,
                message_index_length=pos - index_start,
                compression="zstd",
                compressed_size=len(packed),
                uncompressed_size=self.size,
            )
        )
        self.stats.chunk_count += 1
        self._reset_chunk()

    def finish(self) -> None:
        self._finish_chunk()
        self._write_records([DataEnd(data_section_crc=self.data_crc)])
        summary_start = self.fh.tell()
        rb = RecordBuilder()
        groups = []
        for opcode, records in (
            (Opcode.SCHEMA, self.schemas),
            (Opcode.CHANNEL, self.channels),
            (Opcode.STATISTICS, [self.stats]),
            (Opcode.CHUNK_INDEX, self.chunk_indexes),
            (Opcode.METADATA_INDEX, self.metadata_indexes),
        ):
            g0 = rb.count
            for r in records:
                r.write(rb)
            groups.append(
                SummaryOffset(group_opcode=opcode, group_start=summary_start + g0, group_length=rb.count - g0)
            )
        offsets_start = summary_start + rb.count
        for g in groups:
            g.write(rb)
        summary = rb.end()
        crc = zlib.crc32(
            _FOOTER_HEAD.pack(Opcode.FOOTER, _FOOTER_LENGTH, summary_start, offsets_start), zlib.crc32(summary)
        )
        rb = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=offsets_start, summary_crc=crc).write(rb)
        self.fh.write(summary + rb.end() + MAGIC)
