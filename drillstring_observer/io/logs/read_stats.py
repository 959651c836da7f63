"""What reading a log counted: each source's own counts, and the read's whole (``ReadStats``)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class SourceStats:
    """What one source counted while it read: the reader that read it, the messages (rows) read
    and skipped (undecodable, or a table's rows without a valid time: ``skipped_rows`` says why),
    the messages the vectorised decoder took, and the time spent decoding."""

    reader: str = ""
    messages: int = 0
    skipped_messages: int = 0
    fast_decoded: int = 0
    decode_s: float = 0.0
    skipped_rows: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class ReadStats:
    """What one read of a log counted and found: the source's counts, the aligner's samples that
    came later than a newer one of their signal (``late_samples``) and its time, the messages of
    the base signal, the mapped signals the log has, unit warnings, and what a salvage kept."""

    reader: str
    messages: int
    skipped_messages: int
    fast_decoded: int
    decode_s: float
    skipped_rows: dict[str, int]
    late_samples: int
    align_s: float
    base_messages: int
    signals: tuple[str, ...]
    warnings: tuple[str, ...]
    salvaged: str | None = None
    skipped_chunks: int | None = None
