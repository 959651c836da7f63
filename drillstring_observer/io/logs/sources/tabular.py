"""Table logs (CSV, WITSML, LAS) as a log source: columns of one time index.

A format is a ``Table``: its column names and units, an estimate of its rows, and its
data in chunks of pyarrow/numpy columns. ``TableSource`` maps the field map's columns to
signals (the unit from the map or the file, through the unit table), turns the index into
ns, drops rows whose time is missing or not after the last one (counted in
``stats["skipped_rows"]``, which summary.json reports) and hands out per-signal batches.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import ClassVar, NamedTuple, Protocol

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from drillstring_observer.io.logs.field_map import FieldMap, SignalSpec, TimeIndex
from drillstring_observer.io.logs.read_stats import SourceStats
from drillstring_observer.io.logs.sources.base import Batch, Progress
from drillstring_observer.io.units import conversion
from drillstring_sim.errors import BagError, ConfigError

NULLS = (-999.25, -999.0)  # the missing-value markers of rig exports, on every column


class Chunk(NamedTuple):
    """Rows ``row0``.. of a table (row numbers as the file counts them): column index → values."""

    row0: int
    columns: dict[int, pa.Array | np.ndarray]
    rows: int


class Table(Protocol):
    names: list[str]
    units: list[str | None]
    kind: str

    def estimate(self) -> int: ...

    skipped: Counter[str]  # rows the format dropped (ragged ones), by reason

    def chunks(self, wanted: list[int], time_cols: tuple[int, ...]) -> Iterator[Chunk]: ...

    def close(self) -> None: ...


def column_index(table: Table, col: str | int, label, what: str) -> int:
    """The index of a map's column (its name, then its name in any case, or its 0-based index)."""
    names = table.names
    if isinstance(col, int):
        if col >= len(names):
            raise BagError(f"{label}: {what}: column {col} is past the last column ({len(names)} columns)")
        return col
    if col in names:
        return names.index(col)
    low = [n.lower() for n in names]
    if col.lower() in low:
        return low.index(col.lower())
    shown = ", ".join(names[:20]) + (" ..." if len(names) > 20 else "")
    raise BagError(f"{label}: {what}: no column {col!r} (columns: {shown})")


def _float_times(arr, scale: float, label, row0: int) -> np.ndarray:
    try:
        v = pc.cast(arr, pa.float64()) if isinstance(arr, (pa.Array, pa.ChunkedArray)) else np.asarray(arr, float)
    except pa.ArrowInvalid:
        bad = next(i for i, s in enumerate(arr.to_pylist()) if not is_float(s))
        raise BagError(
            f"{label}: row {row0 + bad}, time column: {arr[bad].as_py()!r} is not a time in seconds"
        ) from None
    v = v.to_numpy(zero_copy_only=False) if not isinstance(v, np.ndarray) else v
    out = np.full(v.size, np.iinfo(np.int64).min, dtype=np.int64)
    ok = np.isfinite(v)
    out[ok] = np.round(v[ok] * (scale * 1e9)).astype(np.int64)
    return out


def is_float(s) -> bool:
    try:
        float(s)
    except (TypeError, ValueError):
        return s is None
    return True


def _iso_times(arr: pa.Array, label, row0: int) -> np.ndarray:
    """ISO 8601 strings to UTC ns: with a zone offset (Z, +02:00) as stated, without as UTC."""
    for typ in (pa.timestamp("ns", tz="UTC"), pa.timestamp("ns")):
        try:
            ts = pc.cast(arr, typ)
            break
        except pa.ArrowInvalid:
            continue
    else:
        for i, s in enumerate(arr.to_pylist()):
            if s is None:
                continue
            try:
                pc.cast(pa.array([s]), pa.timestamp("ns", tz="UTC"))
            except pa.ArrowInvalid:
                try:
                    pc.cast(pa.array([s]), pa.timestamp("ns"))
                except pa.ArrowInvalid:
                    raise BagError(f"{label}: row {row0 + i}, time column: {s!r} is not an ISO 8601 time") from None
        raise BagError(f"{label}: rows from {row0}: times mix zone offsets and local times")
    return pc.fill_null(pc.cast(ts, pa.int64()), np.iinfo(np.int64).min).to_numpy()


def times_ns(chunk: Chunk, idx: TimeIndex, ti: int, di: int | None, file_unit: str | None, label) -> np.ndarray:
    """The chunk's index as int64 ns (int64 min where missing): the map's unit, else numbers
    in the file's unit (s when it states none), else ISO 8601."""
    unit = idx.unit
    arr = chunk.columns[ti]
    if di is not None:
        arr = pc.binary_join_element_wise(pc.cast(chunk.columns[di], pa.string()), pc.cast(arr, pa.string()), "T")
        unit = "iso8601"
    if isinstance(arr, pa.ChunkedArray):
        arr = arr.combine_chunks()
    if isinstance(arr, pa.Array) and pa.types.is_timestamp(arr.type):
        return pc.fill_null(pc.cast(pc.cast(arr, pa.timestamp("ns")), pa.int64()), np.iinfo(np.int64).min).to_numpy()
    numeric = not isinstance(arr, pa.Array) or pa.types.is_integer(arr.type) or pa.types.is_floating(arr.type)
    if unit is None:
        unit = (file_unit or "s") if numeric or _looks_numeric(arr) else "iso8601"
    if unit == "iso8601":
        if numeric:
            raise BagError(f"{label}: time column {idx.column}: numbers, but the map says unit: iso8601")
        return _iso_times(arr, label, chunk.row0)
    return _float_times(arr, conversion("time", unit, f"{label}: time column {idx.column}"), label, chunk.row0)


def _looks_numeric(arr: pa.Array) -> bool:
    first = next((s for s in arr.to_pylist() if s not in (None, "")), "")
    return is_float(first)


class TableSource:
    """The mapped columns of a ``Table`` as per-signal batches on its time index."""

    kind: ClassVar[str] = "table"

    def __init__(self, table: Table, fmap: FieldMap, label: Path) -> None:
        if not fmap.tabular:
            table.close()
            raise BagError(
                f"{label}: a {table.kind} log needs a map with its time column (time: {{column: ...}}) "
                "and signal columns (column: ...)"
            )
        self.table, self.label, self.stats = table, label, SourceStats(table.kind)
        try:
            self._resolve(fmap)
        except BaseException:
            table.close()
            raise

    def _resolve(self, fmap: FieldMap) -> None:
        table, label = self.table, self.label
        idx = fmap.index
        assert idx is not None
        self.index = idx
        self.ti = column_index(table, idx.column, label, "time")
        self.di = None if idx.date is None else column_index(table, idx.date, label, "time date")
        file_unit = table.units[self.ti]
        self.time_unit = _time_unit(file_unit)
        self.mapped = list(fmap.signals)
        self.specs: dict[str, tuple[int, SignalSpec]] = {}
        for name, spec in fmap.signals.items():
            try:
                i = column_index(table, spec.column, label, f"signal {name}")
            except BagError:
                if fmap.strict or name == "surface_speed":
                    raise
                continue
            try:
                self.specs[name] = (i, spec.resolved(table.units[i], label))
            except ConfigError as err:
                raise BagError(str(err)) from None

    def signal_specs(self) -> dict[str, SignalSpec]:
        """The mapped signals found in the table, with the units the map or the file states."""
        return {name: spec for name, (_, spec) in self.specs.items()}

    def counts(self) -> dict[str, int]:
        n = self.table.estimate()
        return {name: (n if name in self.specs else 0) for name in self.mapped}

    def batches(self, progress: Progress = None) -> Iterator[Batch]:
        st = self.stats
        skipped: Counter[str] = Counter()
        last = np.iinfo(np.int64).min
        rows = 0
        wanted = sorted({self.ti, *([self.di] if self.di is not None else []), *(i for i, _ in self.specs.values())})
        time_cols = (self.ti,) if self.di is None else (self.ti, self.di)
        for chunk in self.table.chunks(wanted, time_cols):
            t = times_ns(chunk, self.index, self.ti, self.di, self.time_unit, self.label)
            rows += t.size
            missing = t == np.iinfo(np.int64).min
            prev = np.maximum.accumulate(np.concatenate([[last], t]))[:-1]
            keep = (t > prev) & ~missing
            skipped["no_time"] += int(missing.sum())
            skipped["time_not_increasing"] += int((~keep & ~missing).sum())
            if t.size:
                last = int(max(last, t.max()))
            out = {}
            for name, (i, spec) in self.specs.items():
                out[name] = (t[keep], _values(chunk.columns[i], spec)[keep])
            yield Batch(out)
            if progress is not None:
                progress(rows, max(rows, self.table.estimate()))
        st.messages = rows
        skipped.update(self.table.skipped)
        st.skipped_messages += sum(skipped.values())
        st.skipped_rows = {k: v for k, v in skipped.items() if v}
        yield Batch({}, final=True)

    def close(self) -> None:
        self.table.close()


def _values(col, spec: SignalSpec) -> np.ndarray:
    if isinstance(col, (pa.Array, pa.ChunkedArray)):
        col = pc.cast(col, pa.float64()).to_numpy(zero_copy_only=False)
    v = np.array(col, dtype=float)
    nulls = NULLS + spec.null
    v[np.isin(v, nulls)] = np.nan
    return v * spec.scale + spec.offset


def _time_unit(unit: str | None) -> str | None:
    """A time column's unit as a file states it: s, ms, or None (decide from the values)."""
    if not unit:
        return None
    u = unit.strip().lower()
    if u in ("s", "sec", "secs", "second", "seconds"):
        return "s"
    if u in ("ms", "msec", "millisecond", "milliseconds"):
        return "ms"
    return None  # a date-time unit (ISO 8601, "UTC", "yyyy-mm-ddThh:mm:ss"): from the values
