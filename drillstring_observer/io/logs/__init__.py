"""Reading logs: the field map, the log formats (sources), aligned signals, salvage of damaged bags."""

from __future__ import annotations

from drillstring_observer.io.logs.field_map import FieldMap, load_map
from drillstring_observer.io.logs.read_stats import ReadStats
from drillstring_observer.io.logs.reader import ChunkRead, iter_signals, log_paths, read_signals, with_chunks
from drillstring_observer.io.logs.repair import check_healthy, repair
from drillstring_observer.io.logs.salvage import salvaging

__all__ = [
    "ChunkRead",
    "FieldMap",
    "ReadStats",
    "check_healthy",
    "iter_signals",
    "load_map",
    "log_paths",
    "read_signals",
    "repair",
    "salvaging",
    "with_chunks",
]
