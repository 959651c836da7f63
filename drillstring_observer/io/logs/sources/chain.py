"""Several files of one table log read as one (a day of hourly CSVs, a WITSML log in numbered
files named one by one): the files in their numbered order, their rows one after another.

WITSML files go to one ``WitsmlTable`` (it reads numbered files itself); other table files
(CSV, LAS) are opened each by its own source and chained: they must have the same columns
and units, or it is one error naming the file that differs. A bag cannot be chained.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar

from drillstring_observer.io.logs.field_map import FieldMap
from drillstring_observer.io.logs.sources.tabular import Chunk, Table, TableSource
from drillstring_observer.io.logs.sources.witsml_source import WitsmlSource, WitsmlTable, is_witsml_head, witsml_order
from drillstring_sim.errors import BagError


class ChainedTable:
    """Tables with the same columns, read one after the other."""

    def __init__(self, tables: list[Table]) -> None:
        self.tables = tables
        self.names, self.units, self.kind = tables[0].names, tables[0].units, tables[0].kind

    @property
    def skipped(self) -> Counter[str]:
        out: Counter[str] = Counter()
        for t in self.tables:
            out.update(t.skipped)
        return out

    def estimate(self) -> int:
        return sum(t.estimate() for t in self.tables)

    def chunks(self, wanted: list[int], time_cols: tuple[int, ...] = ()) -> Iterator[Chunk]:
        for t in self.tables:
            yield from t.chunks(wanted, time_cols)

    def close(self) -> None:
        for t in self.tables:
            t.close()


class ChainedSource(TableSource):
    kind: ClassVar[str] = "chained"


def _is_witsml(path: Path) -> bool:
    if path.suffix.lower() == ".xml":
        return True
    with open(path, "rb") as fh:
        return is_witsml_head(fh.read(4096))


def open_chain(paths: tuple[Path, ...], fmap: FieldMap, label: Path, open_one) -> TableSource:
    """The files as one table log (``open_one(path, fmap, label)`` opens a single file)."""
    files = sorted(paths, key=witsml_order)
    if all(_is_witsml(p) for p in files):
        return WitsmlSource(WitsmlTable(list(files), label), fmap, label)
    tables: list[Table] = []
    try:
        for p in files:
            src = open_one(p, fmap, p)
            table = getattr(src, "table", None)
            if table is None:
                src.close()
                raise BagError(
                    f"{p}: several files are one log only for table exports (CSV, WITSML, LAS); give a bag alone"
                )
            first = tables[0] if tables else table
            if table.kind != first.kind or table.names != first.names or table.units != first.units:
                table.close()
                raise BagError(f"{p}: its columns or units differ from {files[0]}'s: the files are not one log")
            tables.append(table)
    except BaseException:
        for t in tables:
            t.close()
        raise
    return ChainedSource(ChainedTable(tables), fmap, label)
