"""``drillstring_import FILE... --map MAP --output BAG``: a rig export as a rosbag2 MCAP bag in
our topic table (``drillstring_observer.io.import_bag``), for every tool that reads bags.

(The module is named for its console script; ``import`` being a keyword, it is loaded by name:
``python -m drillstring_observer.cli.import`` or the entry point.)
"""

from __future__ import annotations

import argparse
import sys
import time

from drillstring_observer.io.logs import load_map
from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import ConfigError

PROG = "drillstring_import"


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        PROG,
        __doc__.split("\n\n")[0],
        [
            "drillstring_import bags/rig_export.csv --map bags/rig_export_csv.yaml --output out/rig_bag",
            "drillstring_import bags/rig_export_witsml --map bags/rig_export_witsml.yaml --output out/witsml_bag",
        ],
    )
    ap.add_argument(
        "files",
        nargs="+",
        metavar="FILE",
        help="CSV, WITSML 1.4.1.1 (a file, its numbered files, or their folder) or LAS 2.0; several files are one log",
    )
    ap.add_argument("--map", required=True, help="field map YAML: the time column and the signal columns")
    ap.add_argument("--output", required=True, help="the bag directory to write (rosbag2, MCAP storage)")
    ap.add_argument("--force", action="store_true", help="replace an earlier bag at --output, whole")
    ap.add_argument("--quiet", action="store_true", help="no summary line (warnings are still printed)")
    return ap


def _main(argv: list[str]) -> int:
    from drillstring_observer.io.import_bag import import_log

    args = build_parser().parse_args(argv)
    fmap = load_map(args.map)
    if not fmap.tabular:
        raise ConfigError(
            f"{args.map}: drillstring_import needs a map of columns (time: {{column: ...}}); "
            "a bag is read as it is by every tool"
        )
    t0 = time.perf_counter()
    rep = import_log(args.files if len(args.files) > 1 else args.files[0], fmap, args.output, args.force)
    for w in rep.stats.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    averaged = [f"{name} ({s.average:g} s)" for name, s in fmap.signals.items() if s.average > 0]
    if averaged:  # the bag holds the values, not what they are averages of: say so where the user looks
        print(
            f"{PROG}: warning: the map's averaged channels {', '.join(averaged)} are written as they are; the bag "
            "does not carry the averaging interval: analyse it with a map that states average: again",
            file=sys.stderr,
        )
    if not args.quiet:
        skipped = rep.stats.skipped_rows
        topics = ", ".join(f"{name} ({n})" for name, n in rep.topics.items())
        span = (rep.last_ns - rep.first_ns) * 1e-9
        print(
            f"{PROG}: {rep.samples} samples over {span:.3f} s from {' '.join(args.files)} to {rep.output}/ "
            f"in {time.perf_counter() - t0:.2f} s: {topics}"
            + (f"; skipped rows: {', '.join(f'{k} {v}' for k, v in skipped.items())}" if skipped else "")
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_cli(PROG, _main, argv)


if __name__ == "__main__":
    sys.exit(main())
