"""One log of a fleet, analysed where a worker runs it (file adapter; no Dask in here).

``analyze_one`` is the task: ``pipeline.analyze_log`` (``drillstring_analyze``'s own code)
writes the log's outputs into a hidden temporary folder next to ``DIR/<rig>/<log>/``; when
they are complete the folder gets ``fleet_log.json`` (the row, the events, the inputs'
sizes and mtimes, the settings' key) and is renamed to its final name, so a folder with the
final name is always complete. A rerun keeps a folder whose ``fleet_log.json`` matches the
inputs and settings (``done_before``). An expected failure (``DrillstringError``: not a log,
cut short, no such signal) is a ``failed`` row; anything else is raised for Dask to retry.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

from drillstring_observer.io.fleet.inputs import FleetLog
from drillstring_observer.io.fleet.rows import depth_rows, event_rows, failed_row, ok_row
from drillstring_observer.io.outputs import rounded
from drillstring_observer.io.pipeline import analyze_log
from drillstring_sim.errors import DrillstringError

RECORD = "fleet_log.json"  # written last, in the temporary folder: its presence means complete
PARTIAL = ".partial-"


@dataclass(frozen=True)
class Settings:
    """What every log's analysis takes (the same for all; picklable to the workers)."""

    params: object  # DrillStringParams
    cfg: object  # AnalysisConfig
    fmap: object  # FieldMap | None
    csv: bool = False
    figure: bool = True

    @property
    def key(self) -> str:
        """A digest of everything that changes a log's outputs."""
        text = repr((self.params, self.cfg, self.fmap, self.csv, self.figure))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def input_stamp(path: str) -> list[list]:
    """[relative name, size, mtime_ns] of every file of a log (one file, or a bag directory's)."""
    p = Path(path)
    try:
        if p.is_dir():
            files = sorted(q for q in p.rglob("*") if q.is_file())
            return [[q.relative_to(p).as_posix(), q.stat().st_size, q.stat().st_mtime_ns] for q in files]
        st = p.stat()
        return [[p.name, st.st_size, st.st_mtime_ns]]
    except OSError:
        return []


def log_bytes(stamp: list[list]) -> int:
    return sum(size for _, size, _ in stamp)


def output_dir(root: Path, log: FleetLog) -> Path:
    return root / log.rig / log.name


def done_before(log: FleetLog, root: Path, key: str) -> dict | None:
    """The record of a complete earlier analysis of this log with these settings, if its
    inputs are unchanged (size and mtime of each file)."""
    try:
        rec = json.loads((output_dir(root, log) / RECORD).read_text())
    except (OSError, ValueError):
        return None
    if rec.get("key") != key or rec.get("inputs") != input_stamp(log.path) or rec.get("row", {}).get("log") != log.path:
        return None
    return rec


def _publish(tmp: Path, final: Path) -> None:
    """Rename the complete ``tmp`` to ``final``, the old outputs (if any) out of the way first."""
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{uuid.uuid4().hex[:8]}")
        final.rename(old)
    tmp.rename(final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def analyze_one(log: FleetLog, root: Path, settings: Settings) -> dict:
    """The task: the log's outputs in ``DIR/<rig>/<log>/`` and its record (row, events)."""
    final = output_dir(root, log)
    stamp = input_stamp(log.path)  # before reading: a log that changes meanwhile is redone next time
    size = log_bytes(stamp)
    tmp = final.with_name(f".{final.name}{PARTIAL}{uuid.uuid4().hex[:8]}")
    t0 = time.perf_counter()
    try:
        tmp.mkdir(parents=True)
        done = analyze_log(log.path, tmp, settings.params, settings.cfg, settings.fmap, settings.csv, settings.figure)
        doc = json.loads((tmp / "summary.json").read_text())
    except DrillstringError as err:
        shutil.rmtree(tmp, ignore_errors=True)
        return {"row": failed_row(log, str(err), size or None), "events": [], "depths": []}
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    row = ok_row(log, doc, final.relative_to(root).as_posix(), size, time.perf_counter() - t0)
    rec = {
        "key": settings.key,
        "inputs": stamp,
        "row": row,
        "events": rounded(event_rows(log, done.result.detection.events, done.t_start)),
        "depths": rounded(depth_rows(log, doc)),
    }
    (tmp / RECORD).write_text(json.dumps(rec, indent=1, allow_nan=False) + "\n")
    _publish(tmp, final)
    return rec


def remove_partials(root: Path) -> int:
    """Delete what unfinished tasks left (a worker killed mid-write); call when none runs."""
    n = 0
    for p in root.glob(f"*/.*{PARTIAL}*"):
        shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink(missing_ok=True)
        n += 1
    for p in root.glob("*/.*.old-*"):
        shutil.rmtree(p, ignore_errors=True)
    for rig in root.iterdir():
        if rig.is_dir() and not any(rig.iterdir()):
            rig.rmdir()  # a rig whose logs all failed
    return n


def worker_pid() -> int:
    """The process a task runs in (tests and the bench ask the workers)."""
    return os.getpid()
