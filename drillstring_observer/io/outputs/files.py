"""Opening output files: an OSError becomes one BagError naming the file (file adapter)."""

from __future__ import annotations

from pathlib import Path

from drillstring_sim.errors import BagError


def open_output(path: Path, mode: str):
    """``open(path, mode)`` for writing (text files without newline translation)."""
    try:
        return open(path, mode, newline="" if "b" not in mode else None)
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None


def cannot_write(path: Path, err: OSError) -> BagError:
    """The error of a write that failed part-way."""
    return BagError(f"{path}: cannot write: {err.strerror or err}")
