"""LAS 2.0 logs with a time index, read with lasio (the whole file: LAS logs are small).

Recognised from the content (the first section is ``~V``). The index is the first curve;
it must be a time (TIME/ETIM/DATE mnemonic, or a unit of s or ms): a depth-indexed LAS is
one error. The curves' units come from the ~Curve section; ``NULL`` marks missing values.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar

import numpy as np

from drillstring_observer.io.logs.field_map import FieldMap
from drillstring_observer.io.logs.sources.tabular import Chunk, TableSource
from drillstring_sim.errors import BagError

ROWS = 1 << 16  # rows per chunk handed out
TIME_MNEMONICS = ("TIME", "ETIM", "ETIME", "DATE", "DATETIME", "TIM", "ELAPSED")
TIME_UNITS = ("s", "sec", "ms", "msec")


def _is_las_head(head: bytes) -> bool:
    for line in head.decode("latin-1").splitlines():
        s = line.strip()
        if s and not s.startswith("#"):
            return s[:2].upper() == "~V"
    return False


class LasTable:
    """The curves of one LAS file (index first)."""

    kind: ClassVar[str] = "las"

    def __init__(self, path: Path, label: Path) -> None:
        import lasio

        self.label = label
        self.skipped: Counter[str] = Counter()
        try:
            las = lasio.read(str(path), ignore_header_errors=False)
        except Exception as err:  # lasio raises many types for unreadable input
            raise BagError(
                f"{label}: not a readable LAS file: {str(err).splitlines()[0] if str(err) else type(err).__name__}"
            ) from None
        if not las.curves:
            raise BagError(f"{label}: no curves in the ~Curve section")
        idx = las.curves[0]
        mn, unit = idx.mnemonic.upper(), (idx.unit or "").strip()
        if mn not in TIME_MNEMONICS and unit.lower() not in TIME_UNITS:
            raise BagError(
                f"{label}: the index curve is {idx.mnemonic} ({unit or 'no unit'}), not a time: "
                "a LAS log needs a time index (TIME in s or ms)"
            )
        self.names = [c.mnemonic for c in las.curves]
        self.units = [(c.unit or "").strip() or None for c in las.curves]
        self.data = np.asarray(las.data, dtype=float) if las.data.size else np.zeros((0, len(self.names)))
        if self.data.shape[0] == 0:
            raise BagError(f"{label}: no data rows in the ~A section")
        self.first_row = 1

    def estimate(self) -> int:
        return int(self.data.shape[0])

    def chunks(self, wanted: list[int], time_cols: tuple[int, ...] = ()) -> Iterator[Chunk]:
        n = self.data.shape[0]
        for a in range(0, n, ROWS):
            b = min(a + ROWS, n)
            yield Chunk(a + 1, {i: self.data[a:b, i] for i in wanted}, b - a)

    def close(self) -> None:
        self.data = np.zeros((0, len(self.names)))


class LasSource(TableSource):
    """A LAS 2.0 file with a time index."""

    kind: ClassVar[str] = "las"

    @classmethod
    def open(cls, path: Path, fmap: FieldMap, label: Path) -> LasSource | None:
        if path.is_dir():
            return None
        with open(path, "rb") as fh:
            if not _is_las_head(fh.read(4096)):
                return None
        return cls(LasTable(path, label), fmap, label)
