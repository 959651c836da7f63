"""rosbag2-compatible bag directories: ``metadata.yaml`` + MCAP files (profile ``ros2``).

Schemas are ``ros2msg`` with the full definition text (dependencies after 80-``=``
separators, ``MSG: pkg/Type``), messages ``cdr``, channel metadata
``offered_qos_profiles``; log time and publish time are kept separately. Chunks are
zstd-compressed and flushed to disk at least every ``flush_period`` seconds (wall
clock), so a killed writer loses at most that much. Files split by size or duration.
This is a file adapter: the offline simulator and the recorder node both use it. The
``metadata.yaml`` content and its write are ``metadata_yaml``'s (its names importable from here too).
"""

from __future__ import annotations

import io
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_typestore

from drillstring_sim.errors import BagError
from drillstring_sim.io.mcap_blocks import BlockWriter
from drillstring_sim.io.metadata_yaml import BagFileInfo, BagTopicInfo, bag_metadata, write_metadata

_TYPESTORE = None


def typestore():
    """The ROS 2 Jazzy type store of rosbags (message definitions and CDR)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def message_definition(msgtype: str) -> str:
    """Full ros2msg definition text of ``pkg/msg/Type`` with its dependencies."""
    try:
        text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
    except KeyError as err:
        raise BagError(f"unknown message type {msgtype!r}") from err
    return text


@dataclass(frozen=True)
class QosProfile:
    """The offered QoS of a recorded publisher, as rosbag2 stores it."""

    reliability: str = "reliable"  # reliable | best_effort
    durability: str = "volatile"  # volatile | transient_local
    history: str = "keep_last"
    depth: int = 100

    def as_dict(self) -> dict:
        inf = {"sec": 2147483647, "nsec": 4294967295}
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": dict(inf),
            "lifespan": dict(inf),
            "liveliness": "automatic",
            "liveliness_lease_duration": dict(inf),
            "avoid_ros_namespace_conventions": False,
        }


def qos_yaml(profiles: list[QosProfile]) -> str:
    return yaml.safe_dump([p.as_dict() for p in profiles], default_flow_style=False).strip()


SENSOR_QOS_YAML = qos_yaml([QosProfile()])


@dataclass
class _Topic:
    name: str
    msgtype: str
    qos: list[QosProfile]
    count: int = 0
    type_hash: str = ""


@dataclass
class _File:
    path: Path
    start: int = 2**63 - 1
    end: int = 0
    count: int = 0
    channels: dict[str, int] = field(default_factory=dict)


class BagWriter:
    """Writes one rosbag2 bag directory (MCAP storage).

    ``max_bag_size`` (bytes) and ``max_bag_duration`` (s) split into ``NAME_0.mcap``,
    ``NAME_1.mcap``, ...; 0 disables. ``flush_period`` (s, wall clock) bounds the data
    a kill can lose; None flushes by chunk size only (offline writers). ``blocks=True`` writes
    through ``mcap_blocks.BlockWriter`` (zstd only), for which ``write_block`` packs a whole block
    of fixed-size messages with numpy (offline writers: the simulator, imports); the file is the
    same valid rosbag2 MCAP, the messages the same bytes.
    """

    def __init__(
        self,
        directory: str | os.PathLike,
        *,
        force: bool = False,
        max_bag_size: int = 0,
        max_bag_duration: float = 0.0,
        flush_period: float | None = 1.0,
        chunk_size: int = 1024 * 1024,
        compression: str = "zstd",
        blocks: bool = False,
    ) -> None:
        if blocks and compression != "zstd":
            raise BagError(f"{directory}: block writing compresses with zstd only, got compression {compression!r}")
        self.dir = Path(directory)
        if self.dir.exists():
            if not force:
                raise BagError(f"{self.dir}: output exists (use --force to overwrite)")
            if not self.dir.is_dir():
                raise BagError(f"{self.dir}: exists and is not a directory")
            for old in list(self.dir.glob("*.mcap")) + [self.dir / "metadata.yaml"]:
                old.unlink(missing_ok=True)
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise BagError(f"{self.dir}: cannot create bag directory: {err.strerror or err}") from err
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(max_bag_duration * 1e9)
        self.flush_period = flush_period
        self.chunk_size = chunk_size
        self.blocks = bool(blocks)
        self.compression = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[
            compression
        ]
        self.topics: dict[str, _Topic] = {}
        self.files: list[_File] = []
        self._writer: Writer | BlockWriter | None = None
        self._stream: io.BufferedWriter | None = None
        self._schemas: dict[str, int] = {}
        self._last_flush = time.monotonic()
        self.closed = False
        self._open_file()

    # ------------------------------------------------------------------ files
    def _open_file(self) -> None:
        path = self.dir / f"{self.dir.name}_{len(self.files)}.mcap"
        try:
            self._stream = open(path, "wb")  # noqa: SIM115 - closed in _close_file
        except OSError as err:
            raise BagError(f"{path}: cannot write: {err.strerror or err}") from err
        if self.blocks:
            self._writer = BlockWriter(
                self._stream, profile="ros2", library="drillstring_monitor", chunk_size=self.chunk_size
            )
        else:
            self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=self.compression)
            self._writer.start(profile="ros2", library="drillstring_monitor")
        self._schemas = {}
        self.files.append(_File(path))
        for topic in self.topics.values():
            self._register(topic)

    def _register(self, topic: _Topic) -> None:
        assert self._writer is not None
        sid = self._schemas.get(topic.msgtype)
        if sid is None:
            sid = self._writer.register_schema(
                name=topic.msgtype,  # rosbag2 names a schema by its type, /msg/ kept
                encoding="ros2msg",
                data=message_definition(topic.msgtype).encode(),
            )
            self._schemas[topic.msgtype] = sid
        meta = {"offered_qos_profiles": qos_yaml(topic.qos)}
        if topic.type_hash:
            meta["topic_type_hash"] = topic.type_hash
        cid = self._writer.register_channel(topic=topic.name, message_encoding="cdr", schema_id=sid, metadata=meta)
        self.files[-1].channels[topic.name] = cid

    def _close_file(self) -> None:
        if self._writer is None:
            return
        path = self.files[-1].path
        stream = self._stream
        assert stream is not None
        try:
            self._writer.add_metadata("rosbag2", {"serialized_metadata": self._metadata_text(self.files[-1:])})
            self._writer.finish()
            stream.flush()
            os.fsync(stream.fileno())
        except OSError as err:  # disk full, file too large: the flushed chunks stay readable (--repair)
            raise BagError(f"{path}: finishing the file failed: {err.strerror or err}") from err
        finally:
            self._writer = None
            self._stream = None
            try:
                stream.close()
            except OSError:
                pass  # the same failure, already reported

    # ------------------------------------------------------------------ API
    def add_topic(self, name: str, msgtype: str, qos: list[QosProfile] | None = None, type_hash: str = "") -> None:
        if name in self.topics:
            return
        topic = _Topic(name, msgtype, qos if qos is not None else [QosProfile()], type_hash=type_hash)
        self.topics[name] = topic
        self._register(topic)

    def write(self, topic: str, data: bytes | memoryview, log_time: int, publish_time: int | None = None) -> None:
        """Append one serialized (CDR) message; times in integer nanoseconds."""
        t = self.topics.get(topic)
        if t is None:
            raise BagError(f"topic {topic!r} was not added to the bag")
        f = self._file_for(log_time)
        assert self._writer is not None
        pub = int(log_time if publish_time is None else publish_time)
        try:
            if self.blocks:
                self._writer.add_message(f.channels[topic], int(log_time), bytes(data), pub)
            else:
                self._writer.add_message(
                    channel_id=f.channels[topic], log_time=int(log_time), data=bytes(data), publish_time=pub
                )
        except OSError as err:
            raise BagError(f"{f.path}: write failed: {err.strerror or err}") from err
        t.count += 1
        f.count += 1
        f.start = min(f.start, log_time)
        f.end = max(f.end, log_time)
        if self.flush_period is not None and time.monotonic() - self._last_flush >= self.flush_period:
            self.flush()

    def _file_for(self, log_time: int) -> _File:
        """The open file, after a split if the next message at ``log_time`` starts a new one."""
        f = self.files[-1]
        if f.count and (
            (self.max_bag_duration_ns and log_time - f.start >= self.max_bag_duration_ns)
            or (self.max_bag_size and self._stream is not None and self._stream.tell() >= self.max_bag_size)
        ):
            self._close_file()
            self._open_file()
            f = self.files[-1]
        return f

    def write_block(self, log_times, payloads: dict[str, np.ndarray], publish_times=None) -> None:
        """N samples at once: for each sample (log times (N,) ns, increasing), one message per topic
        in the dict's order; each payload an (N, L) uint8 array of serialized (CDR) messages of one
        size. Files split between samples as ``write`` splits; other writers take the messages one by one."""
        log_times = np.asarray(log_times, dtype=np.int64)
        pub = log_times if publish_times is None else np.asarray(publish_times, dtype=np.int64)
        for topic in payloads:
            if topic not in self.topics:
                raise BagError(f"topic {topic!r} was not added to the bag")
        if not self.blocks:
            for k in range(log_times.size):
                for topic, p in payloads.items():
                    self.write(topic, p[k].tobytes(), int(log_times[k]), int(pub[k]))
            return
        per_sample = sum(p.shape[1] for p in payloads.values()) + len(payloads) * 33  # + the Message record's head
        piece = max(1, self.chunk_size // max(1, per_sample))
        lo = 0
        while lo < log_times.size:
            f = self._file_for(int(log_times[lo]))
            hi = min(log_times.size, lo + piece)
            if self.max_bag_duration_ns:
                start = f.start if f.count else int(log_times[lo])
                hi = lo + max(1, int(np.searchsorted(log_times[lo:hi], start + self.max_bag_duration_ns)))
            self._write_piece(f, log_times[lo:hi], {t: p[lo:hi] for t, p in payloads.items()}, pub[lo:hi])
            lo = hi

    def _write_piece(self, f: _File, log_times: np.ndarray, payloads: dict[str, np.ndarray], pub: np.ndarray) -> None:
        assert isinstance(self._writer, BlockWriter)
        try:
            self._writer.add_block(log_times, [(f.channels[t], p) for t, p in payloads.items()], pub)
        except OSError as err:
            raise BagError(f"{f.path}: write failed: {err.strerror or err}") from err
        n = int(log_times.size)
        for t in payloads:
            self.topics[t].count += n
        f.count += n * len(payloads)
        f.start = min(f.start, int(log_times.min()))
        f.end = max(f.end, int(log_times.max()))
        if self.flush_period is not None and time.monotonic() - self._last_flush >= self.flush_period:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and push it to the disk (bounded loss on a kill)."""
        if self._writer is None:
            return
        try:
            self._writer.flush()
            assert self._stream is not None
            os.fsync(self._stream.fileno())
        except OSError as err:
            raise BagError(f"{self.files[-1].path}: write failed: {err.strerror or err}") from err
        self._last_flush = time.monotonic()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self._close_file()
        finally:
            write_metadata(self.dir, self._metadata_dict(self.files))

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ metadata
    def _metadata_dict(self, files: list[_File]) -> dict:
        counts = {name: 0 for name in self.topics}
        if files is self.files:
            counts = {name: t.count for name, t in self.topics.items()}
        return bag_metadata(
            [BagFileInfo(f.path.name, f.start, f.end, f.count) for f in files],
            [
                BagTopicInfo(t.name, t.msgtype, [q.as_dict() for q in t.qos], t.type_hash, counts.get(t.name, 0))
                for t in self.topics.values()
            ],
        )

    def _metadata_text(self, files: list[_File]) -> str:
        return yaml.safe_dump(self._metadata_dict(files)["rosbag2_bagfile_information"], sort_keys=False)
