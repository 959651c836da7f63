"""Output folders, made here only: an analysis' written whole or not at all (file adapter).

The outputs are written into a hidden temporary folder beside the target
(``.NAME.partial-XXXX``) and moved into place only when the run is complete: an
interrupted or failed run leaves nothing that looks like a result, and nothing that
stops a rerun. ``force`` replaces the whole earlier output (no old estimates.csv or
report.png next to a new summary), but only an earlier result: a folder that holds other
files is refused, so ``--output ~ --force`` cannot delete a home directory.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from drillstring_sim.errors import ConfigError

# the files an analysis writes: a folder of these only is an earlier result that --force may replace
RESULT_FILES = frozenset(
    {
        "summary.json",
        "events.csv",
        "stick_phases.csv",
        "estimates.csv",
        "estimates.parquet",
        "report.png",
        "results.mcap",
        "indicators.csv",
        "indicator_events.csv",
    }
)


def check_target(out: Path, force: bool, keep: tuple[Path, ...] = ()) -> None:
    """Refuse a target that is a file, a non-empty folder without ``force``, a folder with files of
    its own, or a folder holding one of ``keep`` (the log being analysed) or the working directory."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: exists and is not a directory")
    if not out.is_dir():
        return
    entries = sorted(p.name for p in out.iterdir())
    if entries and not force:
        raise ConfigError(f"{out}: output directory is not empty (use --force to replace it)")
    here = out.resolve()
    for p in (*keep, Path.cwd()):
        if p.resolve() == here or here in p.resolve().parents:
            raise ConfigError(f"{out}: holds {p}; choose another --output")
    foreign = [e for e in entries if e not in RESULT_FILES]
    if foreign:
        shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
        raise ConfigError(f"{out}: not an earlier result (it holds {shown}); --force replaces only an analysis' output")


def prepare_output(path: str | Path, force: bool) -> Path:
    """A folder to write into as it is (the demo's bag and its analysis): created when missing;
    a file, or a folder with files without ``force``, is refused."""
    out = Path(path)
    if out.exists() and any(out.iterdir()) and not force:
        raise ConfigError(f"{out}: output directory is not empty (use --force to overwrite)")
    return ensure_folder(out)


def ensure_folder(out: Path) -> Path:
    """``out`` as a folder, created with its parents when missing; a file there is refused."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"{out}: cannot create: {err.strerror or err}") from None
    return out


@contextmanager
def staged_output(path: str | Path, force: bool, keep: tuple[Path, ...] = ()) -> Iterator[Path]:
    """A temporary folder beside ``path`` to write into; moved to ``path`` when the block ends
    without an exception (an earlier output is replaced whole), deleted when it does not."""
    out = Path(path)
    check_target(out, force, keep)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
        tmp.chmod(0o777 & ~_umask())  # a folder as mkdir makes it, not mkdtemp's private 0700
    except OSError as err:
        raise ConfigError(f"{out}: cannot create: {err.strerror or err}") from None
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _move_into_place(tmp, out)


def _move_into_place(tmp: Path, out: Path) -> None:
    """``tmp`` becomes ``out``; an earlier ``out`` is moved aside first and deleted after."""
    old = moved = None
    try:
        if out.is_dir():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            moved = old / out.name
            os.replace(out, moved)
        os.replace(tmp, out)
    except OSError as err:
        if moved is not None and moved.exists() and not out.exists():
            os.replace(moved, out)  # the earlier output stays as it was
        shutil.rmtree(tmp, ignore_errors=True)
        raise ConfigError(f"{out}: cannot move the results into place: {err.strerror or err}") from None
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
