"""Indexed ROS 2 MCAP logs read a whole chunk at a time (``drillstring_observer.io.logs.mcap_chunks``):
the same messages in the same order as rosbags reads them, ~10x faster. rosbags' reader
still opens the log (connections, message counts, types for the messages that the
vectorised decoder cannot take); a log the chunk reader cannot read exactly is left to
``RosbagsSource``."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar

from drillstring_observer.io.logs import mcap_chunks
from drillstring_observer.io.logs.decode import Bucket, Decoder, decode_all
from drillstring_observer.io.logs.field_map import FieldMap
from drillstring_observer.io.logs.read_stats import SourceStats
from drillstring_observer.io.logs.sources import base
from drillstring_observer.io.logs.sources.base import Batch, CorruptRead, Progress
from drillstring_observer.io.logs.sources.rosbags_source import Selection, opened_selection


def _may_be_mcap(path: Path) -> bool:
    """A cheap look before rosbags opens the log: an .mcap file or a folder holding some."""
    if path.is_dir():
        return any(path.rglob("*.mcap"))
    return path.suffix == ".mcap"


class McapChunkSource:
    """Whole chunks of an indexed MCAP log at a time, decoded in buckets per connection."""

    kind: ClassVar[str] = "chunks"

    def __init__(self, reader, sel: Selection, plan: list, fmap: FieldMap, label: Path) -> None:
        self.reader = reader
        self.sel = sel
        self.plan = plan
        self.stats = SourceStats(self.kind)
        self.decoder = Decoder(reader, fmap, label, self.stats)

    @classmethod
    def open(cls, path: Path, fmap: FieldMap, label: Path) -> McapChunkSource | None:
        if not _may_be_mcap(path):
            return None
        reader, sel = opened_selection(path, fmap, label)
        try:
            plan = mcap_chunks.plan(reader, sel.conns)
        except BaseException:
            reader.close()
            raise
        if plan is None:
            reader.close()  # the next source opens it again: only for MCAP logs the chunk reader declines
            return None
        return cls(reader, sel, plan, fmap, label)

    def counts(self) -> dict[str, int]:
        return self.sel.counts

    def batches(self, progress: Progress = None) -> Iterator[Batch]:
        sel = self.sel
        buckets = {c.id: Bucket(c) for c in sel.conns}
        total = sel.total
        step = max(total // 20, 1)
        k = held = 0
        try:
            for per_channel, count in mcap_chunks.chunks(self.plan):
                for m in per_channel.values():
                    buckets[m.conn.id].extend(m.datas, m.log_ns, m.positions + k)
                k += count
                held += count
                if held >= base.BATCH:
                    yield Batch(decode_all(self.decoder, buckets, sel.by_topic))
                    held = 0
                if progress is not None and k // step != (k - count) // step:
                    progress(k, total)
        except mcap_chunks.CorruptChunk as err:
            raise CorruptRead(str(err)) from None
        self.stats.messages = k
        yield Batch(decode_all(self.decoder, buckets, sel.by_topic), final=True)

    def close(self) -> None:
        self.reader.close()
