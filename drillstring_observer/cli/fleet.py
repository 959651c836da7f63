"""``drillstring_fleet LOGS... --output DIR``: drillstring_analyze over a fleet's logs on a Dask cluster.

Every log is one task running drillstring_analyze's own code (``io.pipeline.analyze_log``);
its outputs go to ``DIR/<rig>/<log>/``, and DIR gets fleet.parquet, fleet.csv (one row per
log), fleet_events.parquet (every event) and fleet.png (stick-slip share per rig over time).
A rerun skips the logs whose outputs are complete and whose files are unchanged (--force:
all again). The exit code is 0 when the tables are written, failed logs included (their rows
say why); 2 for a bad option or input.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from drillstring_observer.cli.common import add_detector_args, add_observer_args, analysis_config, run_cli
from drillstring_observer.io.fleet import (
    EVERY_S,
    OK,
    Done,
    FleetProgress,
    Settings,
    close,
    connect,
    draw_fleet,
    failed,
    find_logs,
    run_fleet,
    write_tables,
)
from drillstring_observer.io.logs import load_map
from drillstring_observer.io.outputs import ensure_folder
from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.io.config import load_params


def _workers(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return n


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        "drillstring_fleet",
        "Analyse many logs on a Dask cluster (each as drillstring_analyze would) into one table of stick-slip per rig.",
        [
            "drillstring_fleet logs/ --output out/fleet --workers 2 --no-figure",
            "drillstring_fleet logs.txt --scheduler tcp://host:8786 --output out/fleet",
        ],
    )
    ap.add_argument(
        "logs",
        nargs="+",
        metavar="LOGS",
        help=(
            "logs (bag directories, .mcap, .db3, ROS 1 .bag), folders searched for logs, globs, or text files "
            "listing them"
        ),
    )
    ap.add_argument(
        "--output", required=True, help="directory for the tables and each log's outputs (DIR/<rig>/<log>/)"
    )
    ap.add_argument("--map", default=None, help="field map YAML: where each signal is in the logs")
    ap.add_argument(
        "--pattern",
        default=None,
        help="regex with named groups rig (and well) searched in each log's path "
        "(default: the map's fleet.path_pattern, else the log's folder is the well, its parent the rig)",
    )
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_workers, default=None, help="local worker processes (default: one per core)")
    where.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786"
    )
    ap.add_argument("--csv", action="store_true", help="also write each log's estimates.csv")
    ap.add_argument("--no-figure", action="store_true", help="skip each log's report.png (fleet.png is always drawn)")
    ap.add_argument("--force", action="store_true", help="analyse every log again, even those done before")
    ap.add_argument("--quiet", action="store_true", help="no progress: only a line per failed log and the last line")
    ap.add_argument("--verbose", action="store_true", help="a line per log, not only per failed log")
    ap.add_argument(
        "--progress-every",
        type=float,
        default=EVERY_S,
        metavar="S",
        help=f"seconds between two progress lines when stderr is not a terminal (default {EVERY_S:g})",
    )
    add_observer_args(ap)
    add_detector_args(ap)
    return ap


def _clock(s: float | None) -> str:
    if s is None:
        return "-"
    s = int(round(s))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def progress_line(d: Done) -> str:
    row = d.record["row"]
    head = f"[{d.index}/{d.total}] {d.log.label}"
    if row["status"] != OK:
        return f"{head}: FAILED: {row['reason']}"
    how = "done before, kept" if d.skipped else f"{row['elapsed_s']:.1f} s"
    share = row["stick_slip_share"]
    what = (
        f"{row['duration_s']:.0f} s of log, stick-slip {100 * share:.0f} %"
        if share is not None
        else f"{row['duration_s']:.0f} s of log"
    )
    return f"{head}: ok ({what}; {how})" + ("" if d.skipped else f"  ETA {_clock(d.eta_s)}")


class _Watch:
    """The progress on stderr: a bar (a terminal) or a line every few seconds, a line per failed log."""

    def __init__(self, quiet: bool, verbose: bool, every_s: float = EVERY_S) -> None:
        self.quiet, self.verbose, self.every_s = quiet, verbose, every_s
        self.bar: FleetProgress | None = None

    def plan(self, logs: int, nbytes: int) -> None:
        if not self.quiet:
            self.bar = FleetProgress(logs, nbytes, sys.stderr, every_s=self.every_s, verbose=self.verbose)

    def report(self, d: Done) -> None:
        ok = d.record["row"]["status"] == OK
        if self.bar is None:
            if not ok or self.verbose:
                print(progress_line(d), file=sys.stderr, flush=True)
        elif d.skipped:
            self.bar.skipped(progress_line(d))
        else:
            self.bar.done(progress_line(d), ok, d.nbytes)

    def tick(self) -> None:
        if self.bar is not None:
            self.bar.tick()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _output(path: str) -> Path:
    return ensure_folder(Path(path))


def _main(argv) -> int:
    args = build_parser().parse_args(argv)
    settings = Settings(
        load_params(args.params), analysis_config(args), load_map(args.map), args.csv, not args.no_figure
    )
    logs = find_logs(args.logs, args.pattern, settings.fmap.path_pattern)
    out = _output(args.output)
    t0 = time.perf_counter()
    client = connect(args.workers, args.scheduler)
    watch = _Watch(args.quiet, args.verbose, args.progress_every)
    try:
        records = run_fleet(client, logs, out, settings, args.force, watch)
    finally:
        watch.close()
        close(client)
    rows = [r["row"] for r in records]
    depths = [d for r in records for d in r.get("depths", [])]  # a record of an older run has none
    write_tables(rows, [e for r in records for e in r["events"]], out, depths)
    draw_fleet(rows, out / "fleet.png")
    bad = failed(records)
    print(
        f"{len(rows)} logs: {len(rows) - len(bad)} ok, {len(bad)} failed, in {time.perf_counter() - t0:.1f} s; "
        f"{out}/fleet.parquet, fleet.csv, fleet_events.parquet, fleet.png"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_cli("drillstring_fleet", _main, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
