"""What a log source is: the face every log format shows the reader (``LogSource``).

A source opens one log for a field map and hands out, in the log's order, batches of
per-signal (times ns, values) already decoded and converted to SI; ``read_signals`` and
``with_chunks`` align them. A format is one class: ``open`` returns None when the class
cannot read the file (the next one in ``drillstring_observer.io.logs.sources.SOURCES`` is tried)
and raises ``BagError`` when the file is not a readable log at all.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import ClassVar, NamedTuple, Protocol

import numpy as np

from drillstring_observer.io.logs.field_map import FieldMap
from drillstring_observer.io.logs.read_stats import SourceStats

BATCH = 1 << 16  # messages read between two decodes (all topics)

Progress = Callable[[int, int], None] | None  # (messages read, messages in the log)


class CorruptRead(Exception):
    """Reading failed in the middle of the data (a damaged chunk, a file cut short): the
    salvage policy (``drillstring_observer.io.logs.salvage``) reads a salvaged copy instead."""


class Batch(NamedTuple):
    """Decoded samples of the mapped signals, per signal (times ns, values), in log order;
    ``final`` on the last batch of the log."""

    values: dict[str, tuple[np.ndarray, np.ndarray]]
    final: bool = False


class LogSource(Protocol):
    """One log opened for reading the signals of a field map; ``stats`` holds its own counts."""

    kind: ClassVar[str]  # what the read stats call this reader ("chunks", "rosbags", ...)
    stats: SourceStats

    @classmethod
    def open(cls, path: Path, fmap: FieldMap, label: Path) -> LogSource | None:
        """The log at ``path`` opened, or None when this source cannot read it exactly;
        ``label`` names the log in errors."""
        ...

    def counts(self) -> dict[str, int]:
        """{signal name: messages in the log that carry it} for every mapped signal."""
        ...

    def batches(self, progress: Progress = None) -> Iterator[Batch]:
        """The decoded samples, in log order; ``stats`` is complete after the last."""
        ...

    def close(self) -> None: ...
