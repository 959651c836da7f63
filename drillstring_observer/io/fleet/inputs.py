"""Which logs a fleet run reads, and whose they are (file adapter).

The command line names logs (bag directories, ``.mcap``, ``.db3``, ROS 1 ``.bag``), folders
searched for logs, globs, or text files listing any of these (one a line, ``#`` comments,
relative to the list's folder). Each log's rig and well come from its path: by default the
log's folder is the well and that folder's parent the rig (``rigs/<rig>/<well>/<log>``); the
field map's ``fleet: {path_pattern: "{rig}/{well}/*.mcap"}`` (a path template matched
against the end of each log's path: ``{rig}`` and ``{well}`` one part of it, ``*`` and ``?``
within a part, ``**`` any parts) or a ``--pattern`` regex with the named groups ``rig`` and
``well`` overrides that (``--pattern`` first; a log neither matches is rig and well
``unknown``, and still analysed).
"""

from __future__ import annotations

import glob
import os
import re
from dataclasses import dataclass
from pathlib import Path

from drillstring_observer.io.logs.field_map import path_template
from drillstring_sim.errors import ConfigError

LOG_SUFFIXES = (".mcap", ".db3", ".bag")
BAG_METADATA = "metadata.yaml"  # what makes a folder a rosbag2 bag directory
UNKNOWN = "unknown"
_GLOB = re.compile(r"[*?\[]")
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


@dataclass(frozen=True)
class FleetLog:
    """One log of the fleet: its path (as named), owner, and folder name under ``DIR/<rig>/``."""

    path: str
    rig: str
    well: str
    name: str

    @property
    def label(self) -> str:
        return f"{self.rig}/{self.name}"


def is_log(p: Path) -> bool:
    """A bag directory (it holds metadata.yaml) or a file with a log's suffix."""
    if p.is_dir():
        return (p / BAG_METADATA).is_file()
    return p.suffix.lower() in LOG_SUFFIXES


def search(folder: Path) -> list[Path]:
    """Every log under ``folder`` (a bag directory is one log: not searched inside)."""
    found = []
    for here, dirs, files in os.walk(folder):
        dirs.sort()
        keep = []
        for d in dirs:
            (found if (Path(here) / d / BAG_METADATA).is_file() else keep).append(Path(here) / d)
        dirs[:] = [p.name for p in keep]
        found += [Path(here) / f for f in sorted(files) if Path(f).suffix.lower() in LOG_SUFFIXES]
    return sorted(found)


def _listed(listing: Path) -> list[Path]:
    """The logs a text file names; a line that names nothing that exists is kept as a log
    (its row says it is missing)."""
    try:
        lines = listing.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{listing}: not a log and not a readable list of logs ({type(err).__name__})") from None
    out = []
    for line in lines:
        entry = line.split("#", 1)[0].strip()
        if not entry:
            continue
        p = Path(entry) if Path(entry).is_absolute() else listing.parent / entry
        out += _expand(str(p), listing) if p.exists() or _GLOB.search(entry) else [p]
    return out


def _expand(arg: str, where: Path | None = None) -> list[Path]:
    p = Path(arg)
    if not p.exists() and _GLOB.search(arg):
        hits = sorted(glob.glob(arg, recursive=True))
        if not hits:
            raise ConfigError(f"{arg}: matches no file{f' (listed in {where})' if where else ''}")
        return [q for h in hits for q in _expand(h, where)]
    if not p.exists():
        raise ConfigError(f"{arg}: no such log, folder or list of logs")
    if is_log(p):
        return [p]
    if p.is_dir():
        return search(p)
    return _listed(p)


def owners(path: Path, pattern: re.Pattern | None, absolute: bool = False) -> tuple[str, str]:
    """(rig, well) of a log, from its path (as named, or ``absolute``)."""
    if pattern is not None:
        m = pattern.search((path.absolute() if absolute else path).as_posix())
        groups = m.groupdict() if m else {}
        return groups.get("rig") or UNKNOWN, groups.get("well") or UNKNOWN
    parents = path.absolute().parents
    well = parents[0].name if len(parents) > 1 else ""
    rig = parents[1].name if len(parents) > 2 else ""
    return rig or UNKNOWN, well or UNKNOWN


def compile_pattern(text: str | None) -> re.Pattern | None:
    if text is None:
        return None
    try:
        pat = re.compile(text)
    except re.error as err:
        raise ConfigError(f"--pattern {text!r}: not a regular expression: {err}") from None
    if "rig" not in pat.groupindex:
        raise ConfigError(f"--pattern {text!r}: needs a named group (?P<rig>...) (and may have (?P<well>...))")
    return pat


def _safe(name: str) -> str:
    return _UNSAFE.sub("_", name).strip("._") or "log"


def find_logs(args: list[str], pattern: str | None = None, template: str | None = None) -> list[FleetLog]:
    """The fleet's logs, each once (in the order named), with unique output folders: a name
    taken in its rig gets the well in front, then a number. Rig and well from the ``pattern``
    regex, else the path ``template`` (the map's fleet.path_pattern), else the folders."""
    pat = (
        compile_pattern(pattern) if pattern is not None else (path_template(template) if template is not None else None)
    )
    seen, logs, taken = set(), [], set()
    for arg in args:
        for p in _expand(arg):
            key = os.path.realpath(p)
            if key in seen:
                continue
            seen.add(key)
            rig, well = owners(p, pat, absolute=pattern is None)
            rig = _safe(rig)
            stem = p.name if p.is_dir() else p.stem
            name = _safe(stem)
            if (rig, name) in taken:
                name = _safe(f"{well}-{stem}")
            base, k = name, 2
            while (rig, name) in taken:
                name, k = f"{base}-{k}", k + 1
            taken.add((rig, name))
            logs.append(FleetLog(str(p), rig, well, name))
    if not logs:
        raise ConfigError(f"no logs found in {' '.join(args)} (bag directories, {', '.join(LOG_SUFFIXES)})")
    return logs
