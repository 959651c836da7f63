"""The fleet run's progress over logs and bytes, with an ETA (console adapter, tqdm).

On a terminal: one tqdm bar over the logs' bytes, ``k/N logs`` in front of it, redrawn in
place. Anywhere else (a log file, a batch job's output, a pipe): the same meter as a plain
line every ``every_s`` seconds (and once at the end), so a long run's output shows it going
on without a line per redraw. A failed log is always one line of its own (``FAILED``), and
with ``verbose`` every finished log is.
"""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO

EVERY_S = 10.0  # seconds between two progress lines when the output is not a terminal
SIZE = (100, 24)  # the bar's columns and rows on a terminal that reports no size (a bare pty, a serial console: 0 x 0)


def _sized(stream: TextIO) -> bool:
    """Whether the terminal reports its size (tqdm draws nothing on one of 0 columns or 0 rows)."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):
        return False
    return size.columns > 0 and size.lines > 0


class FleetProgress:
    """Logs and bytes done of a fleet run; ``done(line, ok, nbytes)`` per finished log, ``tick()``
    while waiting, ``close()`` at the end."""

    def __init__(
        self,
        logs: int,
        nbytes: int,
        stream: TextIO | None = None,
        tty: bool | None = None,
        every_s: float = EVERY_S,
        verbose: bool = False,
    ) -> None:
        from tqdm import tqdm

        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.logs, self.total = logs, max(int(nbytes), 0)
        self.n = self.bytes = 0
        self.every_s, self.verbose = every_s, verbose
        self.t0 = self.last = time.monotonic()
        self._meter = tqdm.format_meter
        # tqdm sizes its bar to the terminal; one that reports 0 x 0 would get no bar at all
        size = {"dynamic_ncols": True} if _sized(self.stream) else dict(zip(("ncols", "nrows"), SIZE))
        self.bar = (
            tqdm(total=self.total, unit="B", unit_scale=True, file=self.stream, desc=self._desc(), leave=True, **size)
            if self.tty and self.total
            else None
        )

    def _desc(self) -> str:
        return f"{self.n}/{self.logs} logs"

    def line(self) -> str:
        """The meter as one plain line: logs, bytes, elapsed < ETA, rate."""
        return "progress: " + self._meter(
            self.bytes,
            self.total or None,
            time.monotonic() - self.t0,
            unit="B",
            unit_scale=True,
            prefix=self._desc(),
            ascii=True,
            ncols=100,
        )

    def _print(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def skipped(self, line: str | None = None) -> None:
        """A log complete from an earlier run (its bytes are not counted)."""
        self.n += 1
        if self.verbose and line:
            self._print(line)
        if self.bar is not None:
            self.bar.set_description(self._desc())

    def done(self, line: str, ok: bool, nbytes: int) -> None:
        """A log analysed (or failed) now: its line if it failed (or ``verbose``), the meter."""
        self.n += 1
        self.bytes += int(nbytes)
        if not ok or self.verbose:
            self._print(line)
        if self.bar is not None:
            self.bar.set_description(self._desc(), refresh=False)
            self.bar.update(int(nbytes))
        else:
            self.tick()

    def tick(self, force: bool = False) -> None:
        """A plain line if ``every_s`` has passed since the last (not on a terminal: tqdm redraws there)."""
        if self.bar is not None:
            self.bar.refresh()
            return
        now = time.monotonic()
        if force or now - self.last >= self.every_s:
            self.last = now
            print(self.line(), file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        else:
            self.tick(force=True)
