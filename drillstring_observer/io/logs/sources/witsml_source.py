"""WITSML 1.4.1.1 ``<logs>`` documents, parsed incrementally (``lxml.etree.iterparse``,
each element let go once read: memory bounded by ``ROWS`` rows, not the document).

Curves come from ``logCurveInfo`` (mnemonic, unit) and ``logData``'s ``mnemonicList`` /
``unitList``; the comma-separated ``<data>`` rows are parsed ``ROWS`` at a time by pyarrow's
CSV parser; the index is ISO 8601 (UTC) or seconds; ``nullValue`` marks missing values. A
long log in numbered files (``log_0001.xml``, ``log_0002.xml``, ...) given as its folder or
as its first file is read as one log. An unknown namespace or version is one error.
"""

from __future__ import annotations

import io
import re
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar

import pyarrow as pa
import pyarrow.csv as pcsv

from drillstring_observer.io.logs.field_map import FieldMap
from drillstring_observer.io.logs.sources.tabular import Chunk, TableSource, is_float
from drillstring_sim.errors import BagError

NS = "http://www.witsml.org/schemas/1series"
VERSIONS = ("1.4.1.1", "1.4.1.0")
ROWS = 10_000  # <data> rows parsed together
_NUMBERED = re.compile(r"^(.*?)(\d+)$")


def is_witsml_head(head: bytes) -> bool:
    return b"<logs" in head[:4096] or (head.lstrip().startswith(b"<") and b"witsml" in head[:4096].lower())


def files_of(path: Path) -> list[Path] | None:
    """The files of one log: a folder's .xml files, or a numbered file and those after it."""
    if path.is_dir():
        files = sorted(path.glob("*.xml"), key=witsml_order)
        return files or None
    m = _NUMBERED.match(path.stem)
    if not m:
        return [path]
    prefix, num = m.group(1), int(m.group(2))
    sib = [
        p
        for p in path.parent.glob(f"{prefix}*{path.suffix}")
        if (n := _NUMBERED.match(p.stem)) and n.group(1) == prefix and int(n.group(2)) >= num
    ]
    return sorted(sib, key=witsml_order)


def witsml_order(p: Path):
    m = _NUMBERED.match(p.stem)
    return (m.group(1), int(m.group(2))) if m else (p.stem, -1)


def _local(tag) -> str:
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


class WitsmlTable:
    """The curves and data rows of one WITSML log in one or more files."""

    kind: ClassVar[str] = "witsml"

    def __init__(self, files: list[Path], label: Path) -> None:
        self.files, self.label = files, label
        self.skipped: Counter[str] = Counter()
        self.names, self.units, self.null = self._header(files[0])

    def _events(self, path: Path, events=("start", "end")):
        from lxml import etree

        try:
            yield from etree.iterparse(str(path), events=events, huge_tree=True, remove_comments=True)
        except etree.XMLSyntaxError as err:
            raise BagError(f"{path}: not well-formed XML: {str(err).splitlines()[0]}") from None

    def _check_root(self, path: Path, el) -> None:
        ns = el.tag.split("}")[0][1:] if el.tag.startswith("{") else ""
        version = el.get("version")
        if _local(el.tag) != "logs" or ns != NS:
            raise BagError(
                f"{path}: not a WITSML 1.4.1.1 <logs> document (root {_local(el.tag)!r}, namespace {ns!r}; "
                f"expected {NS})"
            )
        if version not in VERSIONS:
            raise BagError(f"{path}: WITSML version {version!r} is not read here (1.4.1.1)")

    def _header(self, path: Path):
        """Mnemonics, units and the null value, from logCurveInfo and mnemonicList/unitList."""
        curves: list[tuple[str, str | None]] = []
        mnemonics = units = None
        null = None
        for ev, el in self._events(path):
            tag = _local(el.tag)
            if ev == "start":
                if tag == "logs" or el.getparent() is None:
                    self._check_root(path, el)
                if tag == "data":
                    break
                continue
            if tag == "logCurveInfo":
                m, u = el.findtext(f"{{{NS}}}mnemonic"), el.findtext(f"{{{NS}}}unit")
                curves.append(((m or "").strip(), (u or "").strip() or None))
            elif tag == "nullValue" and el.text:
                null = float(el.text) if is_float(el.text) else None
            elif tag == "mnemonicList" and el.text:
                mnemonics = [s.strip() for s in el.text.split(",")]
            elif tag == "unitList" and el.text:
                units = [s.strip() or None for s in el.text.split(",")]
        if mnemonics is None:
            mnemonics = [m for m, _ in curves]
        if not mnemonics:
            raise BagError(f"{path}: no curves (no logCurveInfo nor mnemonicList)")
        by_curve = dict(curves)
        if units is None or len(units) != len(mnemonics):
            units = [by_curve.get(m) for m in mnemonics]
        return mnemonics, units, null

    def estimate(self) -> int:
        return max(sum(p.stat().st_size for p in self.files) // (12 * len(self.names) + 20), 1)

    def chunks(self, wanted: list[int], time_cols: tuple[int, ...] = ()) -> Iterator[Chunk]:
        row = 1
        total = 0
        for path in self.files:
            rows: list[str] = []
            for ev, el in self._events(path, ("start", "end")):
                if ev == "start":
                    if el.getparent() is None:
                        self._check_root(path, el)
                    continue
                if _local(el.tag) == "data":
                    rows.append(el.text or "")
                    el.clear()
                    parent = el.getparent()
                    while parent is not None and el.getprevious() is not None:
                        del parent[0]
                    if len(rows) >= ROWS:
                        yield self._parse(path, rows, row, wanted, time_cols)
                        row += len(rows)
                        total += len(rows)
                        rows = []
            if rows:
                yield self._parse(path, rows, row, wanted, time_cols)
                row += len(rows)
                total += len(rows)
        if total == 0:
            raise BagError(f"{self.label}: no <data> rows")

    def _parse(self, path: Path, rows: list[str], row0: int, wanted: list[int], time_cols) -> Chunk:
        names = [f"c{i}" for i in range(len(self.names))]
        types = {names[i]: (pa.string() if i in time_cols else pa.float64()) for i in wanted}
        nulls = ["", "NaN", "nan"] + ([] if self.null is None else [repr(self.null), f"{self.null:g}", str(self.null)])
        try:
            tbl = pcsv.read_csv(
                io.BytesIO("\n".join(rows).encode()),
                read_options=pcsv.ReadOptions(column_names=names, use_threads=False),
                parse_options=pcsv.ParseOptions(invalid_row_handler=lambda r: self._ragged()),
                convert_options=pcsv.ConvertOptions(
                    include_columns=[names[i] for i in wanted],
                    column_types=types,
                    null_values=nulls,
                    strings_can_be_null=True,
                ),
            )
        except pa.ArrowInvalid as err:
            raise self._locate(path, rows, row0, wanted, time_cols, err) from None
        return Chunk(row0, {i: tbl.column(names[i]) for i in wanted}, tbl.num_rows)

    def _ragged(self) -> str:
        self.skipped["ragged_row"] += 1
        return "skip"

    def _locate(self, path, rows, row0, wanted, time_cols, err) -> BagError:
        for k, text in enumerate(rows):
            cells = text.split(",")
            if len(cells) != len(self.names):
                continue
            for i in wanted:
                c = cells[i].strip()
                if i not in time_cols and c not in ("", "NaN", "nan") and not is_float(c):
                    return BagError(f"{path}: data row {row0 + k}, column {self.names[i]}: {c!r} is not a number")
        return BagError(f"{path}: {str(err).splitlines()[0]}")

    def close(self) -> None:
        pass


class WitsmlSource(TableSource):
    """A WITSML 1.4.1.1 log (one file, numbered files, or their folder)."""

    kind: ClassVar[str] = "witsml"

    @classmethod
    def open(cls, path: Path, fmap: FieldMap, label: Path) -> WitsmlSource | None:
        if path.is_dir():
            if (path / "metadata.yaml").exists() or any(path.glob("*.mcap")) or any(path.glob("*.db3")):
                return None
        elif path.suffix.lower() != ".xml":
            with open(path, "rb") as fh:
                if not is_witsml_head(fh.read(4096)):
                    return None
        files = files_of(path)
        if not files:
            return None
        return cls(WitsmlTable(files, label), fmap, label)
