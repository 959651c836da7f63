"""Reading logs: the mapped signals of a log, aligned on the surface speed's time base,
chunk by chunk (file adapter).

Whatever reads the log (``drillstring_observer.io.logs.sources``: the MCAP chunk reader or
rosbags' AnyReader for ROS 1 .bag, ROS 2 .db3/.mcap and bag directories), the samples go
through one aligner (``drillstring_observer.core.analysis.alignment``) and one salvage policy
(``drillstring_observer.io.logs.salvage``). The field map (``field_map``), the decoder
(``decode``) and the unit check (``units``) have their own modules; their names are
importable from here too.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from drillstring_observer.core.analysis import SIGNAL_FIELDS, Aligner, Signals, align, concat_signals
from drillstring_observer.io.logs.field_map import (
    SIGNAL_KEYS,
    SIGNALS,
    FieldMap,
    SignalSpec,
    default_map,
    load_map,
    parse_map,
)
from drillstring_observer.io.logs.plausibility import MIN_SURFACE_TORQUE, assumed_si, check_units
from drillstring_observer.io.logs.read_stats import ReadStats, SourceStats
from drillstring_observer.io.logs.salvage import Salvage, salvaging
from drillstring_observer.io.logs.sources import open_reader, open_sources
from drillstring_sim.errors import BagError

__all__ = [
    "OUT_CHUNK",
    "SIGNALS",
    "SIGNAL_FIELDS",
    "SIGNAL_KEYS",
    "ChunkRead",
    "FieldMap",
    "ReadStats",
    "SignalSpec",
    "align",
    "concat_signals",
    "default_map",
    "iter_signals",
    "load_map",
    "log_paths",
    "open_reader",
    "parse_map",
    "read_signals",
    "with_chunks",
]

OUT_CHUNK = 1 << 15  # base samples per aligned chunk (2^17 peaked 23 % higher on a day, no faster: bench/JOURNAL.md)

LogPath = str | Path | Sequence[str | Path]  # one log: a file or folder, or several files that continue one another


def read_signals(
    path: LogPath, fmap: FieldMap | None = None, max_gap: float = 0.5, progress=None
) -> tuple[Signals, ReadStats]:
    """Read and align the mapped signals of a whole log; returns the signals and read stats.

    The chunks of ``with_chunks`` concatenated: the same values a streaming consumer sees."""

    def collect(chunks: ChunkRead):
        return concat_signals(list(chunks))

    return with_chunks(path, collect, fmap, max_gap, progress)


def with_chunks(
    path: LogPath,
    consume,
    fmap: FieldMap | None = None,
    max_gap: float = 0.5,
    progress=None,
    chunk: int | None = None,
    min_torque: float = MIN_SURFACE_TORQUE,
):
    """``consume(chunks)`` over the log's aligned signals, chunk by chunk (bounded memory at any
    log length; ``chunks`` is a ``ChunkRead``: its ``base_messages`` and ``signals`` are known from
    the first chunk on); returns (what consume returned, the read's ``ReadStats``).

    A log whose reading fails in the middle (a damaged chunk, a file cut short) is salvaged
    to a temporary copy and ``consume`` is run again from the start on it, so what it
    writes is always for one consistent read; ``ReadStats.salvaged`` says what was kept. ``min_torque``:
    the unit check's small surface torque (``plausibility.small_torque`` of the rig analysed)."""
    fmap, paths, size = _source(path, fmap, chunk)

    def attempt(logs: tuple[Path, ...], salvage: Salvage | None):
        chunks = ChunkRead(logs, fmap, max_gap, _label(paths), progress, size, min_torque)
        out = consume(chunks)
        yield out, chunks.stats(salvage)

    ((out, stats),) = _salvaging(paths, attempt)  # one item; the salvaged copy is gone after it
    return out, stats


def iter_signals(path: LogPath, fmap: FieldMap | None = None, max_gap: float = 0.5, chunk: int | None = None):
    """The aligned signals chunk by chunk, as a generator (a replay that publishes as it
    reads). A log whose reading fails part-way is salvaged to a temporary copy and read on
    from the last sample handed out (what was handed out is not handed out again)."""
    fmap, paths, size = _source(path, fmap, chunk)
    last = None

    def attempt(logs: tuple[Path, ...], salvage: Salvage | None):
        nonlocal last
        for sig in ChunkRead(logs, fmap, max_gap, _label(paths), None, size):
            if salvage is None:
                last = int(sig.t_ns[-1])
            elif last is not None:
                keep = sig.t_ns > last
                if not keep.any():
                    continue
                if not keep.all():
                    sig = sig.select(keep)
            yield sig

    yield from _salvaging(paths, attempt)


def log_paths(path: LogPath) -> tuple[Path, ...]:
    """The files of one log as given: a path, or several (a chunked export's numbered files)."""
    paths = (Path(path),) if isinstance(path, (str, Path)) else tuple(Path(p) for p in path)
    if not paths:
        raise BagError("no log given")
    for p in paths:
        if not p.exists():
            raise BagError(f"{p}: no such file or directory")
    if len(paths) > 1:
        if len(set(paths)) != len(paths):
            raise BagError(f"{next(p for p in paths if paths.count(p) > 1)}: given twice")
        folder = next((p for p in paths if p.is_dir()), None)
        if folder is not None:
            raise BagError(f"{folder}: a folder is a log of its own: give it alone, or give its files")
    return paths


def _label(paths: tuple[Path, ...]) -> Path:
    return paths[0] if len(paths) == 1 else Path(f"{paths[0]} (+{len(paths) - 1} files)")


def _salvaging(paths: tuple[Path, ...], attempt):
    """The salvage policy for one log file or folder; several files (table exports) are read as they are."""
    if len(paths) == 1:
        yield from salvaging(paths[0], lambda log, salvage: attempt((log,), salvage))
    else:
        yield from attempt(paths, None)


def _source(path, fmap: FieldMap | None, chunk: int | None) -> tuple[FieldMap, tuple[Path, ...], int]:
    return fmap or default_map(), log_paths(path), chunk or OUT_CHUNK


class ChunkRead:
    """One read of a log: its aligned Signals chunks of ``size`` base samples, in log order (iterate
    once). From the first chunk on ``base_messages`` (the base signal's messages) and ``signals``
    (the mapped signals the log has) are known; ``stats`` gives the whole read's counts after it."""

    def __init__(
        self,
        paths: tuple[Path, ...],
        fmap: FieldMap,
        max_gap: float,
        label: Path,
        progress,
        size: int,
        min_torque: float = MIN_SURFACE_TORQUE,
    ) -> None:
        self.args = (paths, fmap, max_gap, label, progress, size)
        self.min_torque = min_torque
        self.base_messages = 0
        self.signals: tuple[str, ...] = ()
        self.warnings: list[str] = []
        self.source: SourceStats | None = None
        self.aligner: Aligner | None = None

    def __iter__(self):
        paths, fmap, max_gap, label, progress, size = self.args
        src = open_sources(paths, fmap, label)
        self.source = src.stats
        try:
            counts = src.counts()
            has = {n for n, c in counts.items() if c > 0}
            specs = src.signal_specs() if hasattr(src, "signal_specs") else dict(fmap.signals)
            specs = {n: sp for n, sp in specs.items() if n in has}
            warnings = self.warnings
            warnings.extend(assumed_si(label, specs))
            base = "surface_speed" if "surface_speed" in has or "bit_speed" not in has else "bit_speed"
            spec = fmap.signals.get(base)
            missing = (
                f"{label}: no samples of {base} ({spec.where()})" if spec else f"{label}: no surface speed in the log"
            )
            if base not in has:
                raise BagError(missing)
            self.base_messages = counts[base]
            self.signals = tuple(sorted(has))
            self.aligner = al = Aligner(
                base,
                has,
                int(max_gap * 1e9),
                size,
                lambda values: warnings.extend(check_units(label, specs, values, self.min_torque)),
                missing,
            )
            for batch in src.batches(progress):
                yield from al.add(batch.values, final=batch.final)
        finally:
            src.close()

    def stats(self, salvage: Salvage | None = None) -> ReadStats:
        """What this read counted (after the last chunk), with what a salvage kept."""
        src = self.source or SourceStats()
        al = self.aligner
        return ReadStats(
            reader=src.reader,
            messages=src.messages,
            skipped_messages=src.skipped_messages,
            fast_decoded=src.fast_decoded,
            decode_s=src.decode_s,
            skipped_rows=dict(src.skipped_rows),
            late_samples=al.late_samples if al is not None else 0,
            align_s=al.align_s if al is not None else 0.0,
            base_messages=self.base_messages,
            signals=self.signals,
            warnings=tuple(self.warnings),
            salvaged=salvage.describe() if salvage is not None else None,
            skipped_chunks=salvage.report.skipped_chunks if salvage is not None else None,
        )
