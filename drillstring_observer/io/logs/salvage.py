"""The one salvage policy of every reader of a log (analysis, streaming, replay).

A log is read as it is unless it must be salvaged first (a bag directory whose
metadata.yaml is unusable, a bag or .mcap cut short), or until reading it fails in the
middle (``CorruptRead``: a damaged chunk); then the readable part is salvaged into a
temporary copy (``bag_repair.salvage_to``) and that copy is read instead.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from drillstring_observer.io.logs.repair import RepairReport, check_bag_dir, needs_salvage, salvage_to
from drillstring_observer.io.logs.sources import CorruptRead
from drillstring_sim.errors import BagError

T = TypeVar("T")


@dataclass(frozen=True)
class Salvage:
    """Why a log was salvaged (``note``, None when it was only cut short) and what was kept."""

    note: str | None
    report: RepairReport

    def describe(self) -> str:
        return (self.note + "; " if self.note else "") + self.report.describe()


def salvaging(path: Path, attempt: Callable[[Path, Salvage | None], Iterator[T]]) -> Iterator[T]:
    """What ``attempt(log, None)`` yields on the log itself, or, when the log needs salvage
    or the attempt raises ``CorruptRead``, what ``attempt(copy, salvage)`` yields on a
    salvaged copy (alive while the generator runs). A failed first attempt may have yielded
    part of its items already: the second attempt is told of the salvage and starts over."""
    note = check_bag_dir(path)  # refuses paths outside the bag; says when metadata.yaml is unusable
    if note is None and not needs_salvage(path):
        try:
            yield from attempt(path, None)
            return
        except CorruptRead as err:
            note = f"reading stopped ({err}): salvaged the readable chunks"
    with tempfile.TemporaryDirectory(prefix="drillstring_salvage_") as tmp:
        fixed, report = salvage_to(path, Path(tmp))
        try:
            yield from attempt(fixed, Salvage(note, report))
        except CorruptRead as err:
            raise BagError(f"{path}: unreadable even after salvage: {err}") from None
