"""Log sources: one module per way of reading a log, tried in the order of ``SOURCES``.

Adding a format (CSV, WITSML, LAS) is one class with the ``LogSource`` face, registered
here: the first class whose ``open`` does not return None reads the log.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from drillstring_observer.io.logs.field_map import FieldMap
from drillstring_observer.io.logs.sources.base import Batch, CorruptRead, LogSource
from drillstring_observer.io.logs.sources.csv_source import CsvSource
from drillstring_observer.io.logs.sources.las_source import LasSource
from drillstring_observer.io.logs.sources.mcap_chunk_source import McapChunkSource
from drillstring_observer.io.logs.sources.rosbags_source import RosbagsSource, open_reader, open_rosbags
from drillstring_observer.io.logs.sources.witsml_source import WitsmlSource
from drillstring_sim.errors import BagError

__all__ = [
    "SOURCES",
    "Batch",
    "CorruptRead",
    "CsvSource",
    "LasSource",
    "LogSource",
    "McapChunkSource",
    "RosbagsSource",
    "WitsmlSource",
    "open_reader",
    "open_rosbags",
    "open_source",
    "open_sources",
]

# the table formats look at the content first (cheap); rosbags takes whatever is left
SOURCES: tuple[type[LogSource], ...] = (McapChunkSource, WitsmlSource, LasSource, CsvSource, RosbagsSource)


def open_source(path: Path, fmap: FieldMap, label: Path) -> LogSource:
    """The log opened by the first source of ``SOURCES`` that can read it."""
    for cls in SOURCES:
        src = cls.open(path, fmap, label)
        if src is not None:
            return src
    raise BagError(f"{label}: no reader for this kind of log")


def open_sources(paths: Sequence[Path], fmap: FieldMap, label: Path) -> LogSource:
    """One log in one or several files: several are a table log's files read one after another."""
    if len(paths) == 1:
        return open_source(paths[0], fmap, label)
    from drillstring_observer.io.logs.sources.chain import open_chain

    return open_chain(tuple(paths), fmap, label, open_source)
