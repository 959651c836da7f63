"""CSV exports of a rig's data recorder, read in blocks by pyarrow's streaming CSV reader
(``pyarrow.csv.open_csv``: memory bounded by the block, not the file).

Recognised from the content, not the name: text whose first line has a delimiter (``,``,
``;`` or tab). A header row of names (or none: columns by 0-based index), optionally a row
of units under it; rows are numbered as the file's lines (the header is row 1). Ragged rows
are skipped and counted; a cell that is not a number is one error naming row and column.
"""

from __future__ import annotations

import csv
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar

import pyarrow as pa
import pyarrow.csv as pcsv

from drillstring_observer.io.logs.field_map import FieldMap
from drillstring_observer.io.logs.sources.tabular import Chunk, TableSource, is_float
from drillstring_sim.errors import BagError

SNIFF = 1 << 16  # bytes looked at to recognise the format, the header and the units row
BLOCK = 1 << 20  # bytes per block of the streaming reader: Arrow holds ~40 blocks' worth (4 MB blocks: 160 MB)
NULL_STRINGS = ["", "NaN", "nan", "NA", "N/A", "null", "NULL"]
TEXT_SUFFIXES = (".csv", ".txt", ".tsv")


def _head(path: Path) -> bytes:
    with open(path, "rb") as fh:
        return fh.read(SNIFF)


def _is_binary(head: bytes) -> bool:
    if b"\x00" in head:
        return True
    ctrl = sum(1 for b in head[:4096] if b < 32 and b not in (9, 10, 13))
    return ctrl > len(head[:4096]) // 100


def _text(head: bytes) -> str:
    try:
        return (
            head.decode("utf-8-sig", errors="strict")
            if len(head) < SNIFF
            else head[: head.rfind(b"\n") + 1].decode("utf-8-sig")
        )
    except UnicodeDecodeError:
        return head.decode("latin-1")


class CsvTable:
    """One CSV file: its layout from the first lines, its data in pyarrow blocks."""

    kind: ClassVar[str] = "csv"

    def __init__(self, path: Path, label: Path, text: str) -> None:
        self.path, self.label = path, label
        lines = [ln for ln in text.splitlines() if ln.strip()]
        first = lines[0]
        self.delimiter = max(",;\t", key=first.count)
        rows = list(csv.reader(lines[:3], delimiter=self.delimiter))
        header = [c.strip() for c in rows[0]]
        self.has_header = not all(is_float(c) or _looks_time(c) for c in header if c)
        n = len(header)
        self.names = header if self.has_header else [str(i) for i in range(n)]
        second = rows[1] if self.has_header and len(rows) > 1 else None
        self.has_units = (
            second is not None
            and not any(is_float(c) for c in second if c.strip())
            and not any(_looks_time(c) for c in second)
        )
        self.units: list[str | None] = (
            [c.strip() or None for c in second] + [None] * (n - len(second))
            if self.has_units and second
            else [None] * n
        )
        self.first_row = 1 + self.has_header + self.has_units  # file line of the first data row
        self.skipped: Counter[str] = Counter()
        sample = lines[self.first_row - 1 : self.first_row + 200]
        self.line_bytes = max(sum(len(s) + 1 for s in sample) / max(len(sample), 1), 1.0)

    def estimate(self) -> int:
        return max(int(self.path.stat().st_size / self.line_bytes) - self.first_row + 1, 1)

    def _ragged(self, row) -> str:
        self.skipped["ragged_row"] += 1
        return "skip"

    def chunks(self, wanted: list[int], time_cols: tuple[int, ...] = ()) -> Iterator[Chunk]:
        names = [f"c{i}" for i in range(len(self.names))]
        types = {names[i]: (pa.string() if i in time_cols else pa.float64()) for i in wanted}
        try:
            reader = self._open(names, wanted, types)
        except pa.ArrowInvalid as err:  # the first block is read (and converted) on opening
            raise self._locate(err, wanted, time_cols) from None
        row = self.first_row
        rows = 0
        while True:
            try:
                batch = reader.read_next_batch()
            except StopIteration:
                break
            except pa.ArrowInvalid as err:
                raise self._locate(err, wanted, time_cols) from None
            yield Chunk(row, {i: batch.column(names[i]) for i in wanted}, batch.num_rows)
            row += batch.num_rows
            rows += batch.num_rows
        if rows == 0:
            what = "a header and a units row" if self.has_units else "a header"
            raise BagError(f"{self.label}: no data rows (the file has only {what})")

    def _open(self, names: list[str], wanted: list[int], types: dict):
        return pcsv.open_csv(
            self.path,
            read_options=pcsv.ReadOptions(block_size=BLOCK, column_names=names, skip_rows=self.first_row - 1),
            parse_options=pcsv.ParseOptions(delimiter=self.delimiter, invalid_row_handler=self._ragged),
            convert_options=pcsv.ConvertOptions(
                include_columns=[names[i] for i in wanted],
                column_types=types,
                null_values=NULL_STRINGS,
                strings_can_be_null=True,
            ),
        )

    def _locate(self, err: Exception, wanted: list[int], time_cols) -> BagError:
        """The first cell that is not a number, found by reading the file again (error path only)."""
        with open(self.path, newline="", encoding="utf-8", errors="replace") as fh:
            for line, cells in enumerate(csv.reader(fh, delimiter=self.delimiter), start=1):
                if line < self.first_row or len(cells) != len(self.names):
                    continue
                for i in wanted:
                    c = cells[i].strip()
                    if i not in time_cols and c not in NULL_STRINGS and not is_float(c):
                        return BagError(f"{self.label}: row {line}, column {self.names[i]}: {c!r} is not a number")
        return BagError(f"{self.label}: {str(err).splitlines()[0]}")

    def close(self) -> None:
        pass


def _looks_time(c: str) -> bool:
    c = c.strip()
    return (len(c) >= 8 and c[:4].isdigit() and c[4:5] in "-/") or (
        c.count(":") >= 1 and c.replace(":", "").replace(".", "").isdigit()
    )


class CsvSource(TableSource):
    """A rig recorder's CSV export."""

    kind: ClassVar[str] = "csv"

    @classmethod
    def open(cls, path: Path, fmap: FieldMap, label: Path) -> CsvSource | None:
        if path.is_dir():
            return None
        named = path.suffix.lower() in TEXT_SUFFIXES
        head = _head(path)
        if not head.strip():
            if named:
                raise BagError(f"{label}: empty file")
            return None
        if _is_binary(head):
            if named:
                raise BagError(f"{label}: binary content, not a CSV text file")
            return None
        text = _text(head)
        first = text.lstrip().splitlines()[0] if text.strip() else ""
        if first.startswith(("<", "~", "#")) or not any(d in first for d in ",;\t"):
            if named:
                raise BagError(f"{label}: not a CSV: the first line has no delimiter (, ; or tab)")
            return None
        return cls(CsvTable(path, label, text), fmap, label)
