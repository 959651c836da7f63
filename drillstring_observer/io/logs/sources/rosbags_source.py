"""Logs read message by message through rosbags' ``AnyReader``: ROS 1 ``.bag``, ROS 2
``.db3`` and ``.mcap`` files and bag directories (the source that reads everything)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from drillstring_observer.io.logs.decode import Bucket, Decoder, decode_all
from drillstring_observer.io.logs.field_map import FieldMap, SignalSpec
from drillstring_observer.io.logs.read_stats import SourceStats
from drillstring_observer.io.logs.sources import base
from drillstring_observer.io.logs.sources.base import Batch, CorruptRead, Progress
from drillstring_sim.errors import BagError

CHUNK = 100_000  # messages of one connection decoded together at most


def _first_line(err: Exception) -> str:
    return str(err).splitlines()[0] if str(err) else type(err).__name__


def open_reader(path: Path):
    """An AnyReader on ``path`` with our ROS 2 Jazzy type store (not opened yet). A directory is a rosbag2
    whatever its name: AnyReader takes any path named ``*.bag`` for a ROS 1 file, and refused ``lab.bag/``
    (a rosbag2 directory, its metadata.yaml and .mcap inside) as "Is a directory"."""
    from rosbags.highlevel import AnyReader

    from drillstring_sim.io.bag_writer import typestore

    reader = AnyReader([path], default_typestore=typestore())
    if not reader.is2 and path.is_dir():
        from rosbags.rosbag2 import Reader as Reader2

        reader.is2, reader.readers = True, [Reader2(path)]
    return reader


def open_rosbags(path: Path, label: Path | None = None):
    """An open AnyReader on ``path``; ``BagError`` (naming ``label``) when it is not a readable bag."""
    try:
        reader = open_reader(path)
        reader.open()
    except BagError:
        raise
    except Exception as err:  # rosbags raises many types for unreadable input
        raise BagError(f"{label if label is not None else path}: not a readable bag: {_first_line(err)}") from None
    return reader


@dataclass(frozen=True)
class Selection:
    """The connections of an open reader that carry mapped signals."""

    conns: list
    by_topic: dict[str, list[SignalSpec]]  # the signals of each mapped topic
    counts: dict[str, int]  # signal name: messages of its topic

    @property
    def total(self) -> int:
        return sum(c.msgcount for c in self.conns)


def select(reader, fmap: FieldMap, label: Path) -> Selection:
    """The mapped connections; ``BagError`` when a required topic is not in the log."""
    if fmap.tabular:
        raise BagError(
            f"{label}: the map names columns of a table (time: {{column: ...}}), this log is a bag: "
            "map topics (topic: ..., field: ...)"
        )
    by_topic: dict[str, list[SignalSpec]] = {}
    for spec in fmap.signals.values():
        by_topic.setdefault(spec.topic, []).append(spec)
    conns = [c for c in reader.connections if c.topic in by_topic]
    present = {c.topic for c in conns}
    for spec in fmap.signals.values():
        required = fmap.strict or spec.name == "surface_speed"
        if required and spec.topic not in present:
            known = ", ".join(sorted(c.topic for c in reader.connections)) or "none"
            raise BagError(f"{label}: signal {spec.name}: topic {spec.topic} is not in the log (topics: {known})")
    per_topic: dict[str, int] = {}
    for c in conns:
        per_topic[c.topic] = per_topic.get(c.topic, 0) + c.msgcount
    return Selection(conns, by_topic, {n: per_topic.get(s.topic, 0) for n, s in fmap.signals.items()})


def opened_selection(path: Path, fmap: FieldMap, label: Path):
    """(open reader, its Selection); the reader is closed again when selecting fails."""
    reader = open_rosbags(path, label)
    try:
        return reader, select(reader, fmap, label)
    except BaseException:
        reader.close()
        raise


class RosbagsSource:
    """Messages one at a time from rosbags, decoded in buckets per connection."""

    kind: ClassVar[str] = "rosbags"

    def __init__(self, reader, sel: Selection, fmap: FieldMap, label: Path) -> None:
        self.reader = reader
        self.sel = sel
        self.stats = SourceStats(self.kind)
        self.decoder = Decoder(reader, fmap, label, self.stats)

    @classmethod
    def open(cls, path: Path, fmap: FieldMap, label: Path) -> RosbagsSource:
        reader, sel = opened_selection(path, fmap, label)
        return cls(reader, sel, fmap, label)

    def counts(self) -> dict[str, int]:
        return self.sel.counts

    def batches(self, progress: Progress = None) -> Iterator[Batch]:
        sel = self.sel
        buckets = {c.id: Bucket(c) for c in sel.conns}
        total = sel.total
        step = max(total // 20, 1)
        k = held = 0
        messages = self.reader.messages(connections=sel.conns)
        while True:
            try:
                conn, log_ns, data = next(messages)
            except StopIteration:
                break
            except Exception as err:  # rosbags: CRC mismatch, truncated record, bad compression...
                raise CorruptRead(_first_line(err)) from None
            b = buckets[conn.id]
            b.add(data, log_ns, k)
            k += 1
            held += 1
            if held >= base.BATCH or len(b.datas) >= CHUNK:
                yield Batch(decode_all(self.decoder, buckets, sel.by_topic))
                held = 0
            if progress is not None and k % step == 0:
                progress(k, total)
        self.stats.messages = k
        yield Batch(decode_all(self.decoder, buckets, sel.by_topic), final=True)

    def close(self) -> None:
        self.reader.close()
