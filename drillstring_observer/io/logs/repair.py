"""Salvage and repair of MCAP bag directories cut short (SIGKILL, power loss, disk full).

A killed recorder leaves ``.mcap`` files without their summary and footer, and no
``metadata.yaml``. Everything up to the last complete chunk is recoverable: the
records are streamed in order, every chunk is checked (CRC, decompression) before
any of its messages is kept, a damaged chunk is skipped whole, and reading stops at
the first truncated record. The result is written as complete MCAP files plus a
rebuilt ``metadata.yaml`` (like ``ros2 bag reindex``). File adapter, no ROS needed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.records import Header as McapHeader
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

from drillstring_sim.errors import BagError
from drillstring_sim.io.bag_writer import BagFileInfo, BagTopicInfo, bag_metadata, write_metadata


@dataclass
class FileReport:
    name: str
    messages: int = 0
    skipped_chunks: int = 0
    complete: bool = False
    stopped: str = ""
    start: int = 2**63 - 1
    end: int = 0


@dataclass
class RepairReport:
    files: list[FileReport] = field(default_factory=list)

    @property
    def messages(self) -> int:
        return sum(f.messages for f in self.files)

    @property
    def skipped_chunks(self) -> int:
        return sum(f.skipped_chunks for f in self.files)

    def describe(self) -> str:
        parts = []
        for f in self.files:
            s = f"{f.name}: {f.messages} messages"
            if f.skipped_chunks:
                s += f", {f.skipped_chunks} damaged chunk(s) skipped"
            if not f.complete:
                s += f", cut short ({f.stopped})" if f.stopped else ", cut short"
            parts.append(s)
        return "; ".join(parts)


def _records(path: Path, report: FileReport):
    """Valid records of one MCAP file in order; damaged chunks skipped, stops at truncation."""
    with open(path, "rb") as fh:
        reader = StreamReader(fh, emit_chunks=True, validate_crcs=False, record_size_limit=256 * 2**20)
        it = reader.records
        while True:
            try:
                rec = next(it)
            except StopIteration:
                return
            except Exception as err:
                report.stopped = type(err).__name__
                return
            if isinstance(rec, Chunk):
                try:
                    inner = list(breakup_chunk(rec, validate_crc=True))
                except Exception:
                    report.skipped_chunks += 1
                    continue
                yield from inner
            else:
                if isinstance(rec, Footer):
                    report.complete = True
                yield rec


def check_bag_dir(path: Path) -> str | None:
    """Refuse a bag directory whose metadata.yaml names files outside it; say (return a
    note) when metadata.yaml is unusable so the .mcap files are read directly."""
    if not path.is_dir():
        return None
    meta = path / "metadata.yaml"
    if not meta.exists():
        return None
    try:
        info = yaml.safe_load(meta.read_text(encoding="utf8"))["rosbag2_bagfile_information"]
        files = list(info.get("relative_file_paths") or []) + [f["path"] for f in info.get("files") or []]
        storage = info.get("storage_identifier")
    except (yaml.YAMLError, OSError, UnicodeDecodeError, KeyError, TypeError, AttributeError) as err:
        return f"metadata.yaml unusable ({type(err).__name__}): read the .mcap files directly"
    root = path.resolve()
    for f in files:
        if not isinstance(f, str) or not (root / f).resolve().is_relative_to(root):
            raise BagError(f"{path}/metadata.yaml: file {f!r} is outside the bag directory: refused")
    if storage not in ("mcap", "sqlite3"):
        return f"metadata.yaml names storage {storage!r}: read the .mcap files directly"
    if storage == "mcap" and any(not (path / f).exists() for f in files):
        return "metadata.yaml lists missing files: read the .mcap files present"
    return None


def salvage_file(src: Path, dst: Path, topics: dict) -> FileReport:
    """Copy the valid part of ``src`` into a complete MCAP ``dst``; collect topic info."""
    report = FileReport(dst.name)
    schemas: dict[int, Schema] = {}
    new_schema: dict[int, int] = {}
    new_channel: dict[int, int] = {}
    channels: dict[int, Channel] = {}
    with open(dst, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="drillstring_monitor repair")
        for rec in _records(src, report):
            if isinstance(rec, McapHeader) and rec.profile != "ros2":
                raise BagError(f"{src}: MCAP profile {rec.profile!r} is not ros2 (not a ROS 2 bag)")
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is None:
                    continue
                if rec.channel_id not in new_channel:
                    sc = schemas.get(ch.schema_id)
                    if sc is None:
                        continue
                    if sc.id not in new_schema:
                        new_schema[sc.id] = w.register_schema(sc.name, sc.encoding, sc.data)
                    new_channel[rec.channel_id] = w.register_channel(
                        ch.topic, ch.message_encoding, new_schema[sc.id], ch.metadata
                    )
                    topics.setdefault(
                        ch.topic, {"type": sc.name, "qos": ch.metadata.get("offered_qos_profiles", ""), "count": 0}
                    )
                w.add_message(new_channel[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
                topics[ch.topic]["count"] += 1
                report.messages += 1
                report.start = min(report.start, rec.log_time)
                report.end = max(report.end, rec.log_time)
        w.finish()
    return report


def check_healthy(directory: str | os.PathLike) -> RepairReport | None:
    """What a bag directory holds when it needs no repair, None when it does: metadata.yaml
    usable, listing exactly the .mcap files present and their message count, and every file
    complete (footer read) with every chunk intact (CRC). Reads the files, writes nothing."""
    src_dir = Path(directory)
    if not src_dir.is_dir() or not (src_dir / "metadata.yaml").exists() or check_bag_dir(src_dir) is not None:
        return None
    info = yaml.safe_load((src_dir / "metadata.yaml").read_text(encoding="utf8"))["rosbag2_bagfile_information"]
    listed = [f["path"] for f in info.get("files") or []] or list(info.get("relative_file_paths") or [])
    files = sorted(src_dir.glob("*.mcap"), key=_file_order)
    if not files or sorted(listed) != sorted(f.name for f in files):
        return None
    report = RepairReport()
    for f in files:
        rep = FileReport(f.name)
        rep.messages = sum(isinstance(rec, Message) for rec in _records(f, rep))
        if not rep.complete or rep.skipped_chunks or rep.stopped:
            return None
        report.files.append(rep)
    return report if info.get("message_count") == report.messages else None


def repair(directory: str | os.PathLike, output: str | os.PathLike | None = None) -> RepairReport:
    """Repair a bag directory in place (originals kept as ``*.mcap.orig``) or into ``output``."""
    src_dir = Path(directory)
    if not src_dir.is_dir():
        raise BagError(f"{src_dir}: not a bag directory")
    files = sorted(src_dir.glob("*.mcap"), key=_file_order)
    if not files:
        raise BagError(f"{src_dir}: no .mcap files to repair")
    dst_dir = Path(output) if output is not None else src_dir
    dst_dir.mkdir(parents=True, exist_ok=True)
    topics: dict[str, dict] = {}
    report = RepairReport()
    for f in files:
        tmp = dst_dir / (f.name + ".tmp")
        rep = salvage_file(f, tmp, topics)
        rep.name = f.name
        if output is None:
            f.replace(f.with_name(f.name + ".orig"))
        tmp.replace(dst_dir / f.name)
        report.files.append(rep)
    _write_metadata(dst_dir, report, topics)
    return report


def _write_metadata(directory: Path, report: RepairReport, topics: dict[str, dict]) -> None:
    """metadata.yaml of the repaired files (``topics`` as ``salvage_file`` collects them)."""
    meta = bag_metadata(
        [BagFileInfo(r.name, r.start, r.end, r.messages) for r in report.files],
        [BagTopicInfo(name, t["type"], _qos_list(t["qos"]), "", t["count"]) for name, t in topics.items()],
    )
    write_metadata(directory, meta)


def _qos_list(text: str) -> list:
    try:
        value = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return value if isinstance(value, list) else []


def _file_order(p: Path):
    stem = p.stem
    tail = stem.rsplit("_", 1)[-1]
    return (int(tail) if tail.isdigit() else -1, p.name)


def needs_salvage(path: Path) -> bool:
    """A bag directory without metadata.yaml, or an MCAP without its footer."""
    if path.is_dir():
        if not (path / "metadata.yaml").exists():
            return any(path.glob("*.mcap"))
        files = sorted(path.glob("*.mcap"))
        if not files:
            return False
    elif path.suffix == ".mcap":
        files = [path]
    else:
        return False
    for f in files:
        try:
            with open(f, "rb") as fh:
                fh.seek(0, os.SEEK_END)
                size = fh.tell()
                if size < 8 + 37:
                    return True
                fh.seek(size - 8)
                if fh.read(8) != b"\x89MCAP0\r\n":
                    return True
        except OSError:
            return True
    return False


def salvage_to(path: Path, workdir: Path) -> tuple[Path, RepairReport]:
    """Readable copy of a cut-short bag (directory or single .mcap) in ``workdir``."""
    if path.is_dir():
        out = workdir / path.name
        return out, repair(path, out)
    topics: dict[str, dict] = {}
    out = workdir / path.stem
    out.mkdir(parents=True, exist_ok=True)
    report = RepairReport([salvage_file(path, out / path.name, topics)])
    _write_metadata(out, report, topics)
    return out, report
